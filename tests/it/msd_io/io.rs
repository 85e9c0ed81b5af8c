//! MSD readers and writer: fixtures parse to the literal values written in them, auto-detection,
//! CRLF, round trips, and every bad-input case with its `file:line:column`.

use kdfem::anatomy::Unit;
use kdfem::kinematics::{NodePair, Pose, UnitSeries, Vks, VksHistory};
use kdfem::msd_io::{self, Format, Kinematics};
use nalgebra::{Rotation3, Vector3};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> (String, PathBuf) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/msd").join(name);
    (std::fs::read_to_string(&p).unwrap(), p)
}

fn surface(text: &str, name: &str, f: Format) -> VksHistory {
    match msd_io::parse_str(text, Path::new(name), f).unwrap() {
        Kinematics::SurfaceNodes(h) => h,
        Kinematics::JointAngles(_) => panic!("expected surface-node kinematics"),
    }
}

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

fn crlf(s: &str) -> String {
    s.replace('\n', "\r\n")
}

/// The error's Display, asserted to start with `name:line:col: ` and to contain `wording`.
fn err_at(r: kdfem::error::Result<impl std::fmt::Debug>, name: &str, line: usize, col: usize, wording: &str) -> String {
    let e = r.expect_err("expected an error").to_string();
    let prefix = format!("{name}:{line}:{col}: ");
    assert!(e.starts_with(&prefix), "`{e}` does not start with `{prefix}`");
    assert!(e.contains(wording), "`{e}` does not contain `{wording}`");
    e
}

// ---------------------------------------------------------------- fixtures

#[test]
fn anybody_a_full_header_comma() {
    let (text, _) = fixture("anybody_a.txt");
    let h = surface(&text, "anybody_a.txt", Format::AnyBody);
    assert_eq!(h.times, vec![0.0, 0.5, 1.0]);
    assert_eq!(h.input_angle_deg, Some(vec![0.0, -5.0, -10.0]));
    assert_eq!(h.units.keys().copied().collect::<Vec<_>>(), Unit::DISCS.to_vec());
    assert_eq!(h.vks(Unit::L5Sacrum, 0).unwrap(), &Vks { t: v(0.0, 0.009, 0.0), r: v(0.0, 0.0, 0.0) });
    assert_eq!(h.vks(Unit::L4L5, 1).unwrap(), &Vks { t: v(0.0004, 0.0084, 0.00001), r: v(0.0002, -0.0001, -0.007) });
    assert_eq!(h.vks(Unit::T12L1, 2).unwrap(), &Vks { t: v(0.0008, 0.0070, 0.00002), r: v(0.0004, -0.0002, -0.019) });
    assert!(h.units[&Unit::L4L5].force.is_none() && h.units[&Unit::L4L5].pressure.is_none());
    assert_eq!(h.meta.get("Subject").map(String::as_str), Some("Wilke 1999 in vivo subject"));
    assert_eq!(h.meta.len(), 1, "AnyBody's OutFile settings are not meta: {:?}", h.meta);
    let p = &h.initial[&Unit::L4L5];
    assert_eq!(p.upper.r, v(1.2e-3, 1.0825, 0.0));
    assert_eq!(p.lower.r, v(3.0e-4, 1.074, 0.0));
    // Row 0 of Axes0 is {cos, -sin, 0} of -0.1 rad as written in the file.
    assert_eq!(p.upper.axes[(0, 0)], 9.950041652780258e-1);
    assert_eq!(p.upper.axes[(0, 1)], 9.983341664682815e-2);
    assert_eq!(p.upper.axes[(1, 0)], -9.983341664682815e-2);
    assert_eq!(p.lower.axes[(2, 2)], 1.0);
    assert!(h.notes.is_empty(), "{:?}", h.notes);
    assert!(h.validate().is_ok());
}

#[test]
fn anybody_b_space_separated_three_digit_exponents() {
    let (text, _) = fixture("anybody_b.txt");
    assert!(text.contains("e+000") && text.contains("Main.Model.Study.t "));
    let h = surface(&text, "anybody_b.txt", Format::AnyBody);
    assert_eq!(h.times, vec![0.04, 0.08]);
    assert_eq!(h.input_angle_deg, None);
    assert_eq!(h.units.len(), 2);
    let s = &h.units[&Unit::L4L5];
    assert_eq!(s.vks[0], Vks { t: v(0.0004, 0.0084, 0.00001), r: v(0.0002, -0.0001, -0.007) });
    assert_eq!(s.vks[1], Vks { t: v(0.0008, 0.0083, 0.00002), r: v(0.0004, -0.0002, -0.014) });
    assert_eq!(s.force.as_ref().unwrap()[1], v(14.625, -577.5, -3.75));
    assert_eq!(s.moment.as_ref().unwrap()[1], v(0.375, 0.046875, -3.375));
    assert_eq!(s.pressure, Some(vec![510000.0, 765000.0]));
    assert_eq!(h.units[&Unit::L5Sacrum].pressure, Some(vec![480000.0, 720000.0]));
    assert_eq!(h.units[&Unit::L5Sacrum].force.as_ref().unwrap()[0], v(12.5, -410.0, 3.25));
}

#[test]
fn anybody_c_rotvec_joint_angles() {
    let (text, _) = fixture("anybody_c_rotvec.txt");
    let j = msd_io::read_joint_angles(&text, Path::new("c.txt"), Format::AnyBody).unwrap();
    assert_eq!(j.times, vec![1.6, 1.61, 1.62, 1.63]);
    assert_eq!(j.rotations.keys().copied().collect::<Vec<_>>(), Unit::ALL.to_vec());
    assert_eq!(j.rotations[&Unit::L4L5][0], v(-0.0015, 0.0028, -0.0418));
    assert_eq!(j.rotations[&Unit::L4L5][3], v(-0.00195, 0.00364, -0.05434));
    assert_eq!(j.rotations[&Unit::SacrumPelvis][0], v(0.0012, -0.0031, -0.0105));
    assert_eq!(j.rotations[&Unit::T12L1][1], v(0.00044, -0.00099, -0.00781));
    assert_eq!(j.source_columns.len(), 21);
    assert!(j.source_columns[0].ends_with("SacrumPelvis[0]"));
    // Pelvis position/rotation and the cervical joint are reported as ignored, not silently dropped.
    let note = j.notes.iter().find(|n| n.starts_with("ignored 9 column(s)")).expect("ignored-columns note");
    assert!(note.contains("PelvisPosX") && note.contains("C2C1[2]"), "{note}");
}

#[test]
fn opensim_legacy_degrees() {
    let (text, _) = fixture("opensim_legacy.mot");
    let j = msd_io::read_joint_angles(&text, Path::new("a.mot"), Format::OpenSim).unwrap();
    assert_eq!(j.times, vec![0.0, 0.1, 0.2, 0.3]);
    assert_eq!(j.rotations.keys().copied().collect::<Vec<_>>(), vec![Unit::L5Sacrum, Unit::L4L5, Unit::L3L4]);
    let d = std::f64::consts::PI / 180.0;
    // Single-axis rows: FE only, about z, degrees → rad.
    let r = j.rotations[&Unit::L4L5][1];
    assert!((r - v(0.0, 0.0, -2.0 * d)).norm() < 1e-16, "{r}");
    let r = j.rotations[&Unit::L5Sacrum][1];
    assert!((r - v(0.0, 0.0, -d)).norm() < 1e-16, "{r}");
    // Combined row: FE about z, then LB about x, then AR about y (body-fixed), by nalgebra.
    let want = (Rotation3::from_axis_angle(&Vector3::z_axis(), -4.0 * d)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.75 * d)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), 0.25 * d))
    .scaled_axis();
    let got = j.rotations[&Unit::L4L5][2];
    // nalgebra's scaled_axis is accurate to a few ulps only; another order would be off by ~1e-5.
    assert!((got - want).norm() < 1e-13, "{got} vs {want}");
    let other_order = (Rotation3::from_axis_angle(&Vector3::x_axis(), 0.75 * d)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), 0.25 * d)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), -4.0 * d))
    .scaled_axis();
    assert!((got - other_order).norm() > 1e-6);
    assert!(j.notes.iter().any(|n| n.contains("pelvis_tilt")), "{:?}", j.notes);
}

#[test]
fn opensim4_radians() {
    let (text, _) = fixture("opensim4.sto");
    let j = msd_io::read_joint_angles(&text, Path::new("b.sto"), Format::OpenSim).unwrap();
    assert_eq!(j.times, vec![0.0, 0.01, 0.02]);
    // flex_extension/lat_bending/axial_rotation are the L5-S1 coordinates.
    assert!((j.rotations[&Unit::L5Sacrum][1] - v(0.0, 0.0, -0.012)).norm() < 1e-16);
    assert!((j.rotations[&Unit::L4L5][1] - v(0.0, 0.0, -0.021)).norm() < 1e-16);
    let want = (Rotation3::from_axis_angle(&Vector3::z_axis(), -0.024)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.003)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), -0.002))
    .scaled_axis();
    assert!((j.rotations[&Unit::L5Sacrum][2] - want).norm() < 1e-13);
}

#[test]
fn ours_csv() {
    let (text, _) = fixture("ours.csv");
    let h = surface(&text, "ours.csv", Format::Csv);
    assert_eq!(h.times, vec![0.0, 0.25]);
    assert_eq!(h.input_angle_deg, Some(vec![0.0, -4.0]));
    let s = &h.units[&Unit::L4L5];
    assert_eq!(s.vks[1], Vks { t: v(0.0004, 0.0084, 1e-5), r: v(0.0002, -0.0001, -0.007) });
    assert_eq!(s.force.as_ref().unwrap()[1], v(19.5, -770.0, -5.0));
    assert_eq!(s.moment.as_ref().unwrap()[1], v(0.5, 0.0625, -4.5));
    assert_eq!(s.pressure, Some(vec![510000.0, 1020000.0]));
}

#[test]
fn auto_detection_picks_each_format() {
    for (name, want) in [
        ("anybody_a.txt", Format::AnyBody),
        ("anybody_b.txt", Format::AnyBody),
        ("anybody_c_rotvec.txt", Format::AnyBody),
        ("opensim_legacy.mot", Format::OpenSim),
        ("opensim4.sto", Format::OpenSim),
        ("ours.csv", Format::Csv),
    ] {
        let (text, path) = fixture(name);
        assert_eq!(msd_io::detect(&text, &path), want, "{name}");
        // Content alone suffices: the same text under a neutral name.
        assert_eq!(msd_io::detect(&text, Path::new("input.dat")), want, "{name} by content");
        let auto = msd_io::parse_str(&text, &path, Format::Auto).unwrap();
        assert_eq!(auto, msd_io::parse_str(&text, &path, want).unwrap(), "{name}");
    }
}

#[test]
fn crlf_files_parse_the_same() {
    for name in
        ["anybody_a.txt", "anybody_b.txt", "anybody_c_rotvec.txt", "opensim_legacy.mot", "opensim4.sto", "ours.csv"]
    {
        let (text, path) = fixture(name);
        let lf = msd_io::parse_str(&text, &path, Format::Auto).unwrap();
        let cr = msd_io::parse_str(&crlf(&text), &path, Format::Auto).unwrap();
        assert_eq!(lf, cr, "{name}");
    }
}

#[test]
fn read_path_reads_surface_node_fixtures() {
    let (_, p) = fixture("anybody_a.txt");
    let h = msd_io::read_path(&p, Format::Auto).unwrap();
    assert_eq!(h.len(), 3);
    let (_, p) = fixture("ours.csv");
    assert_eq!(msd_io::read_path(&p, Format::Auto).unwrap().len(), 2);
}

#[test]
fn joint_angle_inputs_map_to_surface_nodes_with_a_note() {
    let (_, p) = fixture("anybody_c_rotvec.txt");
    let h = msd_io::read_path(&p, Format::Auto).unwrap();
    assert_eq!(h.times, vec![1.6, 1.61, 1.62, 1.63]);
    assert!(h.notes.iter().any(|n| n.contains("SN-DJR; Jaradat 2022") && n.contains("default subject")));
    assert!(h.validate().is_ok());
}

#[test]
fn single_posture_file_is_valid() {
    let text = "t,L4L5.T[0],L4L5.T[1],L4L5.T[2],L4L5.R[0],L4L5.R[1],L4L5.R[2]\n0.0,0.0,0.0085,0.0,0.0,0.0,-0.0349\n";
    let h = surface(text, "one.csv", Format::Csv);
    assert_eq!(h.times, vec![0.0]);
    assert_eq!(h.vks(Unit::L4L5, 0).unwrap().r, v(0.0, 0.0, -0.0349));
}

#[test]
fn variant_c_without_names_uses_variables_block() {
    // ColumnNamesOnOff = Off: the Variables block names the columns.
    let text =
        "Variables (Column# Name): \ncol0  Main.S.t\ncol1  Main.S.Output.L3L4.T[0]\ncol2  Main.S.Output.L3L4.T[1]\n\
                col3  Main.S.Output.L3L4.T[2]\ncol4  Main.S.Output.L3L4.R[0]\ncol5  Main.S.Output.L3L4.R[1]\n\
                col6  Main.S.Output.L3L4.R[2]\n----------------------------------------------------------\n\
                0.0,1e-4,8.2e-3,0.0,0.0,0.0,-1.5e-2\n";
    let h = surface(text, "v.txt", Format::Auto);
    assert_eq!(h.vks(Unit::L3L4, 0).unwrap(), &Vks { t: v(1e-4, 8.2e-3, 0.0), r: v(0.0, 0.0, -1.5e-2) });
}

// ---------------------------------------------------------------- round trips

fn full_history() -> VksHistory {
    let mut h = VksHistory {
        times: vec![0.0, 0.1, 1.0 / 3.0],
        input_angle_deg: Some(vec![0.0, -7.5, -15.000000000000002]),
        ..Default::default()
    };
    for (k, u) in [Unit::L5Sacrum, Unit::L4L5].into_iter().enumerate() {
        let kf = k as f64;
        let series = UnitSeries {
            vks: (0..3)
                .map(|i| {
                    let f = i as f64;
                    Vks {
                        t: v(1e-4 * f + 1e-17, 0.0085 - 1e-4 * f * kf, -3.3e-6 * f),
                        r: v(0.1 / 7.0 * f, -0.0, -0.012_345_678_901_234_567 * f),
                    }
                })
                .collect(),
            force: Some((0..3).map(|i| v(10.0 + i as f64, -400.123456789, 2.0 / 3.0)).collect()),
            moment: Some((0..3).map(|i| v(0.1 * i as f64, 1e-300, -1.25)).collect()),
            pressure: Some(vec![4.8e5, 4.9e5 + kf, 5.0e5 / 3.0]),
        };
        h.units.insert(u, series);
        let ax = Rotation3::from_axis_angle(&Vector3::z_axis(), -0.1 - 0.05 * kf).into_inner();
        h.initial.insert(
            u,
            NodePair {
                upper: Pose { r: v(0.0012, 1.0825 + 0.03 * kf, -1e-9), axes: ax },
                lower: Pose {
                    r: v(0.0003, 1.0740 + 0.03 * kf, 0.0),
                    axes: Rotation3::from_axis_angle(&Vector3::x_axis(), 0.02 * kf).into_inner() * ax,
                },
            },
        );
    }
    // A unit with VKS only (no optional series).
    h.units.insert(Unit::T12L1, UnitSeries { vks: vec![Vks::default(); 3], ..Default::default() });
    h.meta.insert("Subject".into(), "Wilke \"in vivo\" subject, 70 kg".into());
    h.meta.insert("Criterion".into(), "min-max\\cubic".into());
    h.notes.push("first note\nwith a newline".into());
    h.notes.push("second note, with = sign".into());
    h
}

#[test]
fn anybody_text_round_trips_exactly() {
    let h = full_history();
    assert!(h.validate().is_ok());
    let text = msd_io::write_anybody(&h);
    assert!(text.contains("Constants (Name = Value): \n"), "trailing space after the Constants heading");
    assert!(text.contains("Main.Study.Output.L4L5.Upper.Axes0 = {{"));
    assert!(text.contains("\nMain.Study.t,Main.Study.Output.ThoraxPelvis,Main.Study.Output.L5Sacrum.T[0],"));
    assert_eq!(msd_io::detect(&text, Path::new("out.txt")), Format::AnyBody);
    let back = surface(&text, "out.txt", Format::Auto);
    assert_eq!(back, h);
    // Bit-exact, not only ==.
    let bits = |h: &VksHistory| -> Vec<u64> {
        h.units
            .values()
            .flat_map(|s| s.vks.iter().flat_map(|v| v.t.iter().chain(v.r.iter()).map(|x| x.to_bits())))
            .collect()
    };
    assert_eq!(bits(&back), bits(&h));
    // And the CRLF form of our own file.
    assert_eq!(surface(&crlf(&text), "out.txt", Format::AnyBody), h);
}

#[test]
fn csv_round_trips_series() {
    let mut h = full_history();
    h.initial.clear();
    h.meta.clear();
    h.notes.clear();
    let text = msd_io::write_csv(&h);
    assert!(text.starts_with("t,ThoraxPelvis,L5Sacrum.T[0],"));
    assert_eq!(msd_io::detect(&text, Path::new("x.csv")), Format::Csv);
    assert_eq!(surface(&text, "x.csv", Format::Auto), h);
}

#[test]
fn written_fixture_reads_back() {
    let (text, _) = fixture("anybody_a.txt");
    let h = surface(&text, "a.txt", Format::AnyBody);
    assert_eq!(surface(&msd_io::write_anybody(&h), "w.txt", Format::AnyBody), h);
}

#[test]
fn write_file_is_atomic_and_refuses_bad_histories() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.txt");
    msd_io::write_anybody_file(&full_history(), &good).unwrap();
    assert_eq!(msd_io::read_path(&good, Format::Auto).unwrap(), full_history());

    let mut bad = full_history();
    bad.units.get_mut(&Unit::L4L5).unwrap().vks[1].t.x = f64::NAN;
    let target = dir.path().join("bad.txt");
    let e = msd_io::write_anybody_file(&bad, &target).unwrap_err().to_string();
    assert!(e.contains("non-finite") && e.contains("refusing to write"), "{e}");
    assert!(!target.exists());

    // A parent that is a file: the write fails and leaves nothing behind.
    let blocker = dir.path().join("blocker");
    std::fs::write(&blocker, "x").unwrap();
    assert!(msd_io::write_anybody_file(&full_history(), &blocker.join("out.txt")).is_err());
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "only good.txt and blocker: {names:?}");
}

// ---------------------------------------------------------------- bad input

const HEAD: &str = "t,L4L5.T[0],L4L5.T[1],L4L5.T[2],L4L5.R[0],L4L5.R[1],L4L5.R[2]";

fn csv(rows: &[&str]) -> String {
    let mut s = String::from(HEAD);
    for r in rows {
        s.push('\n');
        s.push_str(r);
    }
    s.push('\n');
    s
}

fn read_csv(text: &str) -> kdfem::error::Result<VksHistory> {
    msd_io::read_str(text, Path::new("bad.csv"), Format::Csv)
}

const ROW1: &str = "0.0,0.0,0.0085,0.0,0.0,0.0,0.0";

#[test]
fn empty_files() {
    for (f, name) in [(Format::Csv, "e.csv"), (Format::AnyBody, "e.txt"), (Format::OpenSim, "e.mot")] {
        err_at(msd_io::read_str("", Path::new(name), f), name, 1, 1, "empty file; expected");
        err_at(msd_io::read_str("\n  \r\n", Path::new(name), f), name, 1, 1, "empty file; expected");
    }
    err_at(msd_io::read_str("", Path::new("e.dat"), Format::Auto), "e.dat", 1, 1, "empty file");
}

#[test]
fn malformed_number() {
    // "0.1,0.0,0.0085," is 15 characters: the bad field starts at column 16.
    err_at(
        read_csv(&csv(&[ROW1, "0.1,0.0,0.0085,x1,0.0,0.0,-0.01"])),
        "bad.csv",
        3,
        16,
        "`x1` is not a number; expected a number for column `L4L5.T[2]`",
    );
    err_at(
        read_csv(&csv(&[ROW1, "0.1,0.0,0.0085,,0.0,0.0,-0.01"])),
        "bad.csv",
        3,
        16,
        "empty field; expected a number",
    );
    // CRLF does not shift columns.
    err_at(read_csv(&crlf(&csv(&[ROW1, "0.1,0.0,0.0085,x1,0.0,0.0,-0.01"]))), "bad.csv", 3, 16, "not a number");
}

#[test]
fn nan_and_inf() {
    err_at(
        read_csv(&csv(&[ROW1, "0.1,0.0,0.0085,NaN,0.0,0.0,-0.01"])),
        "bad.csv",
        3,
        16,
        "non-finite value `NaN`; expected a finite number",
    );
    err_at(read_csv(&csv(&[ROW1, "0.1,0.0,0.0085,0.0,0.0,0.0, -inf"])), "bad.csv", 3, 29, "non-finite value `-inf`");
    err_at(read_csv(&csv(&["inf,0.0,0.0085,0.0,0.0,0.0,0.0"])), "bad.csv", 2, 1, "non-finite value `inf`");
}

#[test]
fn time_not_strictly_increasing() {
    let t = csv(&[ROW1, "0.1,0.0,0.0085,0.0,0.0,0.0,0.0", "0.1,0.0,0.0085,0.0,0.0,0.0,0.0"]);
    err_at(
        read_csv(&t),
        "bad.csv",
        4,
        1,
        "time 0.1 is not greater than the previous row's 0.1 (line 3); expected strictly increasing time",
    );
    let t = csv(&[ROW1, "  -0.5,0.0,0.0085,0.0,0.0,0.0,0.0"]);
    err_at(read_csv(&t), "bad.csv", 3, 3, "expected strictly increasing time");
}

#[test]
fn ragged_rows() {
    // "0.1,0.0,0.0085,0.0,0.0,0.0" is 26 characters: the missing field would be at column 27.
    err_at(
        read_csv(&csv(&[ROW1, "0.1,0.0,0.0085,0.0,0.0,0.0"])),
        "bad.csv",
        3,
        27,
        "row has 6 fields; expected 7 (one per column named on line 1)",
    );
    // An extra field is pointed at where it starts: column 32.
    err_at(read_csv(&csv(&["0.0,0.0,0.0085,0.0,0.0,0.0,0.0,9"])), "bad.csv", 2, 32, "row has 8 fields; expected 7");
}

#[test]
fn missing_columns_are_listed() {
    let t = "t,L4L5.T[0],L4L5.T[1],L4L5.R[0],L4L5.R[1]\n0,0,0.0085,0,0\n";
    err_at(read_csv(t), "bad.csv", 1, 1, "missing column(s) `L4L5.T[2]`, `L4L5.R[2]`; expected every component");
    let t = format!("{HEAD},L4L5.FE[0]\n{ROW1},1.0\n");
    err_at(read_csv(&t), "bad.csv", 1, 1, "missing column(s) `L4L5.FE[1]`, `L4L5.FE[2]`");
}

#[test]
fn unknown_columns_are_listed() {
    // "t,L4L5.T[0],...,L4L5.R[2]," is 61 characters long, so after the comma the next column starts at 63.
    let t = format!("{HEAD},L4L5.Q[0],L4L5.T[3]\n{ROW1},1,2\n");
    err_at(read_csv(&t), "bad.csv", 1, 63, "unknown column(s) `L4L5.Q[0]`, `L4L5.T[3]`; expected per unit");
}

#[test]
fn unknown_unit_names_are_listed() {
    let t = format!("{HEAD},L6L5.T[0],L5S2.R[1]\n{ROW1},1,2\n");
    err_at(
        read_csv(&t),
        "bad.csv",
        1,
        63,
        "unknown unit name(s) `L6L5`, `L5S2`; expected one of SacrumPelvis, L5Sacrum",
    );
    // The same in an OpenSim coordinate and an AnyMocap joint column.
    let sto = "x\nendheader\ntime\tL6_L5_FE\n0.0\t1.0\n";
    err_at(msd_io::read_str(sto, Path::new("u.sto"), Format::OpenSim), "u.sto", 3, 6, "unknown unit name(s) `L6_L5`");
    let any = "Main.S.t,Main.S.L4L6[0]\n0.0,1.0\n";
    err_at(msd_io::read_str(any, Path::new("u.txt"), Format::AnyBody), "u.txt", 1, 10, "unknown unit name(s) `L4L6`");
}

#[test]
fn no_kinematic_column_lists_found_and_expected() {
    let e =
        err_at(read_csv("time,foo,bar\n0,1,2\n"), "bad.csv", 1, 1, "no kinematic column among `time`, `foo`, `bar`");
    assert!(e.contains("expected surface-node columns ending in `<Unit>.T[0..2]`") && e.contains("L4_L5_FE"), "{e}");
}

#[test]
fn no_data_row() {
    err_at(
        read_csv(&format!("{HEAD}\n")),
        "bad.csv",
        2,
        1,
        "no data row; expected at least one row of 7 numbers after the column names on line 1",
    );
}

#[test]
fn duplicate_columns() {
    let t = format!("{HEAD},Main.X.L4L5.T[0]\n{ROW1},1\n");
    err_at(read_csv(&t), "bad.csv", 1, 63, "duplicate column `Main.X.L4L5.T[0]` (same quantity as `L4L5.T[0]`)");
}

#[test]
fn missing_rotvec_component() {
    let (text, _) = fixture("anybody_c_rotvec.txt");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // Drop column 16 (L4L5[2]) from every line.
    for l in &mut lines {
        let mut f: Vec<&str> = l.split(',').collect();
        f.remove(15);
        *l = f.join(",");
    }
    let t = lines.join("\n");
    err_at(
        msd_io::parse_str(&t, Path::new("c.txt"), Format::AnyBody),
        "c.txt",
        1,
        1,
        "missing column(s) `L4L5[2]` (or `L4L5Jnt.Pos[2]`)",
    );
}

#[test]
fn anybody_header_errors() {
    let p = Path::new("h.txt");
    let t = "Constants (Name = Value): \nMain.S.x = 1\nthis line has no equals sign\n---\nMain.S.t,Main.S.L4L5[0]\n";
    err_at(msd_io::read_str(t, p, Format::AnyBody), "h.txt", 3, 1, "in the Constants block; expected `Name = Value`");
    let t = "---- AnyBody Output File ----\nStudy: Main.S\n";
    err_at(
        msd_io::read_str(t, p, Format::AnyBody),
        "h.txt",
        3,
        1,
        "end of file inside the title block that starts on line 1; expected a line of dashes",
    );
    let t = "Variables (Column# Name): \ncol0  Main.S.t\nrow 1\n---\n";
    err_at(msd_io::read_str(t, p, Format::AnyBody), "h.txt", 3, 1, "expected `col<N>  <name>`");
    let t = "1.0,2.0\n";
    err_at(
        msd_io::read_str(t, p, Format::AnyBody),
        "h.txt",
        1,
        1,
        "expected a column-name line (or a Variables block)",
    );
    // Bad initial-pose constants: a value that is not a vector, then a non-rotation.
    let body = format!("---\n{}\n0.0,0.0,0.0085,0.0,0.0,0.0,0.0\n", HEAD.replace("t,", "Main.S.t,"));
    let t = format!("Constants (Name = Value): \nMain.S.Output.L4L5.Upper.r0 = {{1, 2}}\n{body}");
    err_at(msd_io::read_str(&t, p, Format::AnyBody), "h.txt", 2, 31, "expected `{x, y, z}` with three finite numbers");
    let t = format!(
        "Constants (Name = Value): \nMain.S.Output.L4L5.Upper.Axes0 = {{{{2,0,0}},{{0,1,0}},{{0,0,1}}}}\n{body}"
    );
    err_at(msd_io::read_str(&t, p, Format::AnyBody), "h.txt", 2, 34, "expected orthonormal right-handed axes");
    let t = format!("Constants (Name = Value): \nMain.S.Output.L4L5.Upper.r0 = {{1, 2, 3}}\n{body}");
    err_at(
        msd_io::read_str(&t, p, Format::AnyBody),
        "h.txt",
        2,
        1,
        "missing constant(s) `L4L5.Upper.Axes0`, `L4L5.Lower.r0`, `L4L5.Lower.Axes0`",
    );
    let t = format!("Constants (Name = Value): \nMain.S.Output.L9L8.Upper.r0 = {{1, 2, 3}}\n{body}");
    err_at(msd_io::read_str(&t, p, Format::AnyBody), "h.txt", 2, 1, "unknown spinal unit `L9L8`");
}

#[test]
fn opensim_header_errors() {
    let p = Path::new("o.mot");
    let rd = |t: &str| msd_io::read_str(t, p, Format::OpenSim);
    err_at(
        rd("Coordinates\nversion=1\ntime\tL4_L5_FE\n0\t1\n"),
        "o.mot",
        5,
        1,
        "expected an OpenSim header closed by a line `endheader`",
    );
    err_at(rd("C\nnRows=3\nendheader\ntime\tL4_L5_FE\n0\t1\n"), "o.mot", 2, 1, "nRows=3 but the file has 1 data rows");
    err_at(rd("C\nnColumns=3\nendheader\ntime\tL4_L5_FE\n0\t1\n"), "o.mot", 2, 1, "nColumns=3 but line 4 has 2 labels");
    err_at(
        rd("C\ninDegrees=maybe\nendheader\ntime\tL4_L5_FE\n0\t1\n"),
        "o.mot",
        2,
        11,
        "inDegrees=maybe; expected `yes` or `no`",
    );
    err_at(
        rd("C\nDataType=Vec3\nendheader\ntime\tL4_L5_FE\n0\t1\n"),
        "o.mot",
        2,
        10,
        "DataType=Vec3; expected `double`",
    );
    err_at(
        rd("C\nnRows=x\nendheader\ntime\tL4_L5_FE\n0\t1\n"),
        "o.mot",
        2,
        7,
        "nRows=x; expected a non-negative integer",
    );
    err_at(rd("C\nendheader\n\n"), "o.mot", 4, 1, "no column labels after `endheader`");
    // Whitespace-separated OpenSim rows are accepted; a ragged one is located.
    err_at(rd("C\nendheader\ntime L4_L5_FE\n0 1\n0.1\n"), "o.mot", 5, 4, "row has 1 fields; expected 2");
}

#[test]
fn invalid_utf8_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bin.csv");
    std::fs::write(&p, b"t,L4L5.T[0]\n0.0,a\xff\n").unwrap();
    let e = msd_io::read_path(&p, Format::Auto).unwrap_err().to_string();
    assert!(e.ends_with("bin.csv:2:6: invalid UTF-8; expected a text file"), "{e}");
}

#[test]
fn missing_file_is_an_io_error() {
    let e = msd_io::read_path(Path::new("/nonexistent/kdfem/x.txt"), Format::Auto).unwrap_err();
    assert!(matches!(e, kdfem::Error::Io { .. }));
}

// ---------------------------------------------------------------- more joint-angle styles

#[test]
fn anybody_djr_joint_pos_columns() {
    // AMMR DJR outputs: spherical-joint Pos[0..2] (rotation-vector components, rad, as in the file)
    // and a scalar Pos (one angle about z).
    let p = "Main.HumanModel.BodyModel.Trunk.JointsLumbar";
    let t = format!(
        "Main.Study.t {p}.L4L5Jnt.Pos[0] {p}.L4L5Jnt.Pos[1] {p}.L4L5Jnt.Pos[2] {p}.L3L4Jnt.Pos {p}.HipJnt.Pos[0]\n\
         0.0e+000 1.0e-003 -2.0e-003 -3.5e-002 -2.8e-002 0.1\n\
         5.0e-002 1.5e-003 -2.5e-003 -4.0e-002 -3.1e-002 0.2\n"
    );
    let j = msd_io::read_joint_angles(&t, Path::new("djr.txt"), Format::Auto).unwrap();
    assert_eq!(j.times, vec![0.0, 0.05]);
    assert_eq!(j.rotations[&Unit::L4L5], vec![v(1.0e-3, -2.0e-3, -3.5e-2), v(1.5e-3, -2.5e-3, -4.0e-2)]);
    assert_eq!(j.rotations[&Unit::L3L4], vec![v(0.0, 0.0, -2.8e-2), v(0.0, 0.0, -3.1e-2)]);
    assert_eq!(j.rotations.len(), 2, "the hip joint is not a lumbar unit");
    // read_joint_angles refuses a surface-node file.
    let (text, p) = fixture("ours.csv");
    err_at(
        msd_io::read_joint_angles(&text, &p, Format::Auto),
        &p.display().to_string(),
        1,
        1,
        "expected joint-angle columns",
    );
}

#[test]
fn sepsign_from_constants_and_missing_in_degrees() {
    let t = "Constants (Name = Value): \nMain.S.Out.SepSign = \";\"\n---\n\
             Main.S.t;Main.S.Output.L2L3.T[0];Main.S.Output.L2L3.T[1];Main.S.Output.L2L3.T[2];\
             Main.S.Output.L2L3.R[0];Main.S.Output.L2L3.R[1];Main.S.Output.L2L3.R[2]\n\
             0.0;1e-4;7.9e-3;0;0;0;-8.5e-3\n";
    let h = surface(t, "s.txt", Format::Auto);
    assert_eq!(h.vks(Unit::L2L3, 0).unwrap(), &Vks { t: v(1e-4, 7.9e-3, 0.0), r: v(0.0, 0.0, -8.5e-3) });
    // No inDegrees: radians, and the read says so.
    let j = msd_io::read_joint_angles("x\nendheader\ntime\tL5_S1_FE\n0\t-0.01\n", Path::new("n.sto"), Format::Auto)
        .unwrap();
    assert_eq!(j.rotations[&Unit::L5Sacrum][0].z, -0.01);
    assert!(j.notes.iter().any(|n| n.contains("no inDegrees")), "{:?}", j.notes);
    assert!(j.notes.iter().any(|n| n.contains("L5Sacrum: coordinate(s) LB, AR absent")), "{:?}", j.notes);
}

#[test]
fn surface_nodes_win_over_joint_columns() {
    let t = format!("{HEAD},L4L5[0],L4L5[1],L4L5[2]\n{ROW1},0.1,0.2,0.3\n");
    let h = surface(&t, "m.csv", Format::Csv);
    assert_eq!(h.vks(Unit::L4L5, 0).unwrap().t, v(0.0, 0.0085, 0.0));
    assert!(h.notes.iter().any(|n| n.contains("joint-angle columns ignored")), "{:?}", h.notes);
}
