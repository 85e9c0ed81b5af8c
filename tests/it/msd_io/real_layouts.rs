//! Real OpenSim and AnyBody layouts (issue 18): lumped lumbar joints distributed by the Jaradat 2022, table 2.1 rhythm,
//! Christophy-style per-level names, unit sanity with its hints, the user column map, and each valid file
//! through `kdfem translate` → `kdfem check` → `kdfem replay`.

use kdfem::anatomy::Unit;
use kdfem::kinematics::{rotvec_to_matrix, VksHistory};
use kdfem::msd_io::{self, AngleUnit, ColumnMap, Format, LengthUnit, ReadOptions};
use nalgebra::{Rotation3, Vector3};
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/msd").join(name)
}

fn kdfem(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(cwd).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Jaradat 2022, table 2.1, typed from the dissertation: (x lateral bending, y axial rotation, z flexion-extension).
const TABLE_2_1: [(Unit, f64, f64, f64); 7] = [
    (Unit::T12L1, 1.0, 1.0, 1.0),
    (Unit::L1L2, 0.9131695, 0.8263391, 0.9131695),
    (Unit::L2L3, 0.7462112, 0.6660833, 0.7462112),
    (Unit::L3L4, 0.5784718, 0.4908604, 0.5784718),
    (Unit::L4L5, 0.4020500, 0.3132395, 0.4020500),
    (Unit::L5Sacrum, 0.2276759, 0.1421123, 0.2276759),
    (Unit::SacrumPelvis, 0.0710562, 0.0, 0.0710562),
];

/// A unit's share of each component: its coefficient over the column's sum, summed here by hand.
fn share(u: Unit) -> (f64, f64, f64) {
    let sx: f64 = TABLE_2_1.iter().map(|r| r.1).sum();
    let sy: f64 = TABLE_2_1.iter().map(|r| r.2).sum();
    let sz: f64 = TABLE_2_1.iter().map(|r| r.3).sum();
    let r = TABLE_2_1.iter().find(|r| r.0 == u).unwrap();
    (r.1 / sx, r.2 / sy, r.3 / sz)
}

/// The rotation of S_upper between frame 0 and frame k, as seen in S_upper's frame-0 axes. With the joint
/// rotation φ inserted between the constant offsets (M = A·R(φ)·B), M0ᵀ·Mk = Bᵀ·R(φ)·B: its angle is |φ|.
fn change(h: &VksHistory, u: Unit, k: usize) -> Rotation3<f64> {
    let m0 = rotvec_to_matrix(&h.vks(u, 0).unwrap().r);
    let mk = rotvec_to_matrix(&h.vks(u, k).unwrap().r);
    Rotation3::from_matrix_unchecked(m0.transpose() * mk)
}

#[test]
fn gait2392_lumped_lumbar_is_distributed_by_the_rhythm() {
    let h = msd_io::read_path(&fixture("opensim_gait2392_lumbar.mot"), Format::Auto).unwrap();
    assert_eq!(h.times, vec![0.0, 0.1, 0.2, 0.3, 0.4]);
    // lumbar_extension is θ_TP in degrees (flexion negative in both OpenSim and kdfem).
    assert_eq!(h.input_angle_deg.as_deref(), Some(&[0.0, -10.0, -20.0, 0.0, 0.0][..]));
    let d = std::f64::consts::PI / 180.0;
    for u in Unit::DISCS {
        let (sx, sy, sz) = share(u);
        // Frames 1, 2: extension −10°, −20°; frame 3: bending 8°; frame 4: rotation 6° (inDegrees=yes).
        for (k, want) in [(1, 10.0 * d * sz), (2, 20.0 * d * sz), (3, 8.0 * d * sx), (4, 6.0 * d * sy)] {
            let got = change(&h, u, k).angle();
            assert!((got - want).abs() < 1e-7, "{u} frame {k}: {got} vs {want}");
        }
    }
    // T12L1 takes 1/3.9386346 of a flexion: 10° → 2.539°.
    assert!((change(&h, Unit::T12L1, 1).angle().to_degrees() - 10.0 / 3.9386346).abs() < 1e-6);
    let note = h.notes.iter().find(|n| n.contains("lumbar rhythm of Jaradat 2022 (table 2.1")).expect("rhythm note");
    assert!(note.contains("`lumbar_extension`") && note.contains("T12L1 25.4 %"), "{note}");
}

#[test]
fn gait2392_flexion_is_negative_z_in_a_sagittal_skeleton() {
    let h = msd_io::read_path(&fixture("opensim_gait2392_lumbar.mot"), Format::Auto).unwrap();
    // Pure extension of −10° is flexion: the L4L5 endplate rotation changes by −0.102·10° about z.
    let dz = h.vks(Unit::L4L5, 1).unwrap().r.z - h.vks(Unit::L4L5, 0).unwrap().r.z;
    let want = -10.0_f64.to_radians() * 0.40205 / 3.9386346;
    assert!((dz - want).abs() < 1e-6, "{dz} vs {want}");
}

fn christophy(name: &str) -> msd_io::JointAngles {
    let p = fixture(name);
    msd_io::read_joint_angles(&std::fs::read_to_string(&p).unwrap(), &p, Format::Auto).unwrap()
}

#[test]
fn christophy_levels_named_both_ways_read_every_coordinate() {
    let long = christophy("christophy_long_names.mot");
    let short = christophy("christophy_short_names.mot");
    assert_eq!(long.rotations, short.rotations);
    let units = vec![Unit::L5Sacrum, Unit::L4L5, Unit::L3L4, Unit::L2L3, Unit::L1L2, Unit::T12L1];
    assert_eq!(long.rotations.keys().copied().collect::<Vec<_>>(), units);
    assert!(!long.notes.iter().any(|n| n.contains("absent")), "{:?}", long.notes);
    assert!(!short.notes.iter().any(|n| n.contains("absent")), "{:?}", short.notes);
    let d = std::f64::consts::PI / 180.0;
    // Frame 2 holds FE −4°, LB 2°, AR 1° times the level's factor 0.5 (L5-S1) … 1.75 (T12-L1).
    for (u, f) in units.iter().zip([0.5, 0.75, 1.0, 1.25, 1.5, 1.75]) {
        let want = (Rotation3::from_axis_angle(&Vector3::z_axis(), -4.0 * f * d)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 2.0 * f * d)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), 1.0 * f * d))
        .scaled_axis();
        let got = long.rotations[u][2];
        assert!((got - want).norm() < 1e-13, "{u}: {got} vs {want}");
        assert!(got.x.abs() > 1e-3 && got.y.abs() > 1e-3, "{u}: bending and rotation read: {got}");
    }
}

#[test]
fn opensim4_sto_in_radians_lumped() {
    let h = msd_io::read_path(&fixture("opensim4_rajagopal.sto"), Format::Auto).unwrap();
    let (sx, sy, sz) = share(Unit::L3L4);
    // Frame 1: extension −0.1, bending 0.02, rotation 0.01 rad, composed z·x·y, then split per component.
    let tp = (Rotation3::from_axis_angle(&Vector3::z_axis(), -0.1)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.02)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), 0.01))
    .scaled_axis();
    let phi = Vector3::new(tp.x * sx, tp.y * sy, tp.z * sz);
    let got = change(&h, Unit::L3L4, 1).angle();
    assert!((got - phi.norm()).abs() < 1e-9, "{got} vs {}", phi.norm());
    assert!((h.input_angle_deg.as_ref().unwrap()[2] - (-0.2f64).to_degrees()).abs() < 1e-12);
}

fn err_of(name: &str, text: &str, opts: &ReadOptions) -> String {
    msd_io::read_str_with(text, Path::new(name), Format::Auto, opts).expect_err("expected an error").to_string()
}

#[test]
fn degrees_in_a_radians_file_is_refused_with_the_hint() {
    let p = fixture("opensim4_degrees_as_radians.sto");
    let e = msd_io::read_path(&p, Format::Auto).unwrap_err().to_string();
    // Line 9 is the t = 0.01 row; `lumbar_extension` is its fourth field, after 4 + 8 + 9 characters and 3 tabs.
    let at = format!("{}:9:25: column `lumbar_extension`, frame 2 of 3", p.display());
    assert!(e.starts_with(&at), "{e}");
    assert!(
        e.contains("values look like degrees but the header says radians (inDegrees=no): pass `--angles deg`"),
        "{e}"
    );
    // With the override the file reads as the radians fixture it was made from.
    let opts = ReadOptions { angles: Some(AngleUnit::Deg), ..Default::default() };
    let deg = msd_io::read_path_with(&p, Format::Auto, &opts).unwrap();
    let rad = msd_io::read_path(&fixture("opensim4_rajagopal.sto"), Format::Auto).unwrap();
    for u in Unit::DISCS {
        let (a, b) = (deg.vks(u, 2).unwrap().r, rad.vks(u, 2).unwrap().r);
        assert!((a - b).norm() < 1e-7, "{u}: {a} vs {b}");
    }
}

#[test]
fn no_in_degrees_line_with_degree_values_is_not_read_as_radians() {
    let t = "ik\nendheader\ntime\tL4_L5_FE\tL4_L5_LB\tL4_L5_AR\n0\t0\t0\t0\n0.01\t-5\t1\t0.5\n0.02\t-10\t2\t1\n";
    let e = err_of("n.mot", t, &ReadOptions::default());
    assert!(e.starts_with("n.mot:5:6: column `L4_L5_FE`, frame 2 of 3"), "{e}");
    assert!(e.contains("the header has no inDegrees line, which OpenSim reads as radians: pass `--angles deg`"), "{e}");
}

#[test]
fn anybody_rotations_in_degrees_are_refused_with_the_hint() {
    // AnyMocap rotvec-trunk layout: rad by definition, here holding degrees.
    let t = "Main.S.t,Main.S.Out.L4L5[0],Main.S.Out.L4L5[1],Main.S.Out.L4L5[2]\n0,0,0,-2\n1,0.5,0.2,-12\n";
    let e = err_of("a.txt", t, &ReadOptions::default());
    // Frame 1's −2 (degrees) is already −2 rad; `0,0,0,` puts it at column 7 of line 2.
    assert!(e.starts_with("a.txt:2:7: column `Main.S.Out.L4L5[2]`, frame 1 of 2: -2 rad"), "{e}");
    assert!(e.contains("values look like degrees but AnyBody and kdfem files hold rotations in radians"), "{e}");
    assert!(e.contains("pass `--angles deg`"), "{e}");
    let opts = ReadOptions { angles: Some(AngleUnit::Deg), ..Default::default() };
    let j = msd_io::read_str_with(t, Path::new("a.txt"), Format::Auto, &opts).unwrap();
    assert_eq!(j.units[&Unit::L4L5].vks.len(), 2);
}

#[test]
fn a_30_rad_spike_is_refused() {
    let p = fixture("opensim4_spike.sto");
    let e = msd_io::read_path(&p, Format::Auto).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:9:6: column `L4_L5_FE`, frame 3 of 5: 30 rad", p.display())), "{e}");
    assert!(e.contains("one frame jumps 30 rad") && e.contains("a corrupt sample?"), "{e}");
}

#[test]
fn a_jump_within_bounds_is_refused_as_a_per_frame_change() {
    // −25° to +25° in one frame, every value within ±30°: 50° in one frame is more than a range of motion.
    let t = "x\ninDegrees=yes\nendheader\ntime\tL4_L5_FE\n0\t-25\n0.01\t25\n0.02\t24\n";
    let e = err_of("j.mot", t, &ReadOptions::default());
    assert!(e.starts_with("j.mot:6:6: column `L4_L5_FE` changes by 0.8727 rad (50.0°) from frame 1"), "{e}");
}

const SN_HEAD: &str = "t,L4L5.T[0],L4L5.T[1],L4L5.T[2],L4L5.R[0],L4L5.R[1],L4L5.R[2]";

#[test]
fn translations_in_millimetres_are_refused_with_the_hint_and_read_with_lengths_mm() {
    let t = format!("{SN_HEAD}\n0,0.4,9.5,0.01,0,0,0.16\n1,0.5,9.4,0.01,0,0,0.15\n");
    let e = err_of("mm.csv", &t, &ReadOptions::default());
    // The first column out of bounds is T[0] (0.4 "m" of shear), at line 2, column 3.
    assert!(e.starts_with("mm.csv:2:3: column `L4L5.T[0]`, frame 1 of 2: 0.4 m"), "{e}");
    assert!(e.contains("values look like millimetres but musculoskeletal-model (MSD) files hold translations in metres: pass `--lengths mm`"));
    let opts = ReadOptions { lengths: Some(LengthUnit::Mm), ..Default::default() };
    let h = msd_io::read_str_with(&t, Path::new("mm.csv"), Format::Csv, &opts).unwrap();
    assert!((h.vks(Unit::L4L5, 0).unwrap().t - Vector3::new(0.4e-3, 9.5e-3, 0.01e-3)).norm() < 1e-15);
}

#[test]
fn the_column_map_gives_roles_and_its_errors_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("map.json");
    std::fs::write(
        &map,
        "{\n  \"L4-5 flexion\": \"-L4L5.FE\",\n  \"L4-5 side\": \"L4L5.LB\",\n  \"junk\": \"ignore\"\n}\n",
    )
    .unwrap();
    let m = ColumnMap::read(&map).unwrap();
    assert_eq!(m.len(), 3);
    let t = "x\ninDegrees=yes\nendheader\ntime\tL4-5 flexion\tL4-5 side\tjunk\n0\t0\t0\t7\n0.1\t10\t2\t7\n";
    let opts = ReadOptions { columns: Some(m), ..Default::default() };
    let j = msd_io::parse_str_with(t, Path::new("m.mot"), Format::Auto, &opts).unwrap();
    let msd_io::Kinematics::JointAngles(j) = j else { panic!("joint angles expected") };
    // 10° of flexion (negated role) then 2° of bending, composed FE about z then LB about x.
    let d = std::f64::consts::PI / 180.0;
    let want = (Rotation3::from_axis_angle(&Vector3::z_axis(), -10.0 * d)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 2.0 * d))
    .scaled_axis();
    assert!((j.rotations[&Unit::L4L5][1] - want).norm() < 1e-13);
    // A role that is not one, and a column that is not in the file, each at the map's line:column.
    std::fs::write(&map, "{\n  \"L4-5 flexion\": \"L4L5.Flexion\"\n}").unwrap();
    let e = ColumnMap::read(&map).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:2:19: `L4L5.Flexion` is not a kdfem role", map.display())), "{e}");
    std::fs::write(&map, "{\"nowhere\": \"L4L5.FE\"}").unwrap();
    let opts = ReadOptions { columns: Some(ColumnMap::read(&map).unwrap()), ..Default::default() };
    let e = msd_io::parse_str_with(t, Path::new("m.mot"), Format::Auto, &opts).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:1:2: column `nowhere` is not in m.mot", map.display())), "{e}");
    assert!(e.contains("`L4-5 flexion`"), "{e}");
}

#[test]
fn nothing_recognised_lists_found_and_expected_names() {
    let t = "x\nendheader\ntime\tback_flex\tback_tilt\n0\t0\t0\n";
    let e = err_of("z.sto", t, &ReadOptions::default());
    assert!(e.contains("no kinematic column among `time`, `back_flex`, `back_tilt`"), "{e}");
    assert!(e.contains("lumbar_extension") && e.contains("L1_T12_") && e.contains("--columns MAP.json"), "{e}");
}

#[test]
fn the_disc_builder_refuses_a_wedge_outside_adult_discs() {
    let dir = tempfile::tempdir().unwrap();
    // The sample's standing L4 endplate (1.75° in the sagittal plane) turned to −15.12°: with L5's at 10.68° the
    // standing L4L5 disc would be wedged 25.8°, which no adult L4-L5 disc is.
    let sample =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt")).unwrap();
    let a = (-15.12f64).to_radians();
    let (c, s) = (a.cos(), a.sin());
    let line =
        format!("Main.Study.Output.L4L5.Upper.Axes0 = {{{{{c:e}, {s:e}, 0}}, {{{:e}, {c:e}, 0}}, {{0, 0, 1}}}}", -s);
    let t: Vec<String> = sample
        .lines()
        .map(|l| if l.starts_with("Main.Study.Output.L4L5.Upper.Axes0") { line.clone() } else { l.to_string() })
        .collect();
    std::fs::write(dir.path().join("w.txt"), t.join("\n")).unwrap();
    let (code, _, err) = kdfem(&["translate", "w.txt", "--tissue", "l4l5-disc", "-o", "d.inp"], dir.path());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("w.txt: the L4L5 disc built on the input's standing L4-L5 geometry"), "{err}");
    assert!(err.contains("25.8° wedge"), "{err}");
    assert!(err.contains("wedge -5°…20°"), "{err}");
    assert!(!dir.path().join("d.inp").exists());
}

#[test]
fn refused_files_exit_1_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (name, want) in
        [("opensim4_degrees_as_radians.sto", "pass `--angles deg`"), ("opensim4_spike.sto", "one frame jumps 30 rad")]
    {
        let f = fixture(name);
        let (code, _, err) = kdfem(&["translate", f.to_str().unwrap(), "-o", "deck.inp"], dir.path());
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none(), "{name}: something was written");
    }
    // The override on the command line.
    let f = fixture("opensim4_degrees_as_radians.sto");
    let (code, _, err) = kdfem(&["translate", f.to_str().unwrap(), "--angles", "deg", "-o", "deck.inp"], dir.path());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = kdfem(&["translate", f.to_str().unwrap(), "--angles", "grad", "-o", "d2.inp"], dir.path());
    assert_eq!(code, 2, "{err}");
}

#[test]
fn valid_layouts_translate_check_and_replay() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "opensim_gait2392_lumbar.mot",
        "christophy_long_names.mot",
        "christophy_short_names.mot",
        "opensim4_rajagopal.sto",
    ] {
        let f = fixture(name);
        let deck = format!("{name}.inp");
        let (code, out, err) = kdfem(&["translate", f.to_str().unwrap(), "-o", &deck], dir.path());
        assert_eq!(code, 0, "{name}: {err}");
        assert!(out.contains("units: L5Sacrum L4L5 L3L4 L2L3 L1L2 T12L1"), "{name}: {out}");
        let text = std::fs::read_to_string(dir.path().join(&deck)).unwrap();
        if name.contains("gait2392") || name.contains("rajagopal") {
            assert!(
                text.contains("lumbar rhythm of Jaradat 2022 (table 2.1"),
                "{name}: the deck header says how θ_TP was split"
            );
        }
        let (code, out, err) = kdfem(&["check", &deck], dir.path());
        assert_eq!(code, 0, "{name}: check: {out}{err}");
        let (code, out, err) = kdfem(&["replay", &deck, "--vks", f.to_str().unwrap()], dir.path());
        assert_eq!(code, 0, "{name}: replay: {err}");
        let worst = out
            .lines()
            .skip(2)
            .flat_map(|l| l.split_whitespace().skip(1).map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>())
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-9, "{name}: {out}");
    }
}
