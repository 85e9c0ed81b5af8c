//! ESN and DJR solvers (issue 3): zero-load state, symmetry, equilibrium residuals, rhythm, pressure, bad input.

use kdfem::anatomy::subject::Subject;
use kdfem::anatomy::Unit;
use kdfem::kinematics::rotvec_to_matrix;
use kdfem::msd::{solve, Activity, Criterion, Model, SolveOptions, ZeroLoad};
use std::path::Path;

fn run(model: Model, act: &Activity, gravity: bool) -> kdfem::msd::EsnResult {
    run_opts(model, act, SolveOptions { gravity, ..SolveOptions::default() })
}

fn run_opts(model: Model, act: &Activity, opts: SolveOptions) -> kdfem::msd::EsnResult {
    solve(&Subject::default_subject(), act, model, Criterion::Cubic, &opts).unwrap()
}

/// Table 2.2 zero-load heights (m), typed from the dissertation.
const H0: [(Unit, f64); 6] = [
    (Unit::L5Sacrum, 0.00896),
    (Unit::L4L5, 0.00736),
    (Unit::L3L4, 0.00906),
    (Unit::L2L3, 0.00868),
    (Unit::L1L2, 0.00741),
    (Unit::T12L1, 0.00671),
];

#[test]
fn zero_gravity_no_load_sits_at_zero_load_height_with_zero_rotation() {
    // The standing-skeleton reading: with no load, every disc is at its zero-load state.
    let opts = SolveOptions { gravity: false, zero_load: ZeroLoad::StandingSkeleton, ..SolveOptions::default() };
    let r = run_opts(Model::Esn, &Activity::standing(), opts);
    for (u, h0) in H0 {
        let v = r.history.vks(u, 0).unwrap();
        assert!((v.t.y - h0).abs() < 1e-9 && v.t.x.abs() < 1e-9 && v.t.z.abs() < 1e-9, "{u}: {:?}", v.t);
        assert!(v.r.norm() < 1e-9, "{u}: {:?}", v.r);
        let p = r.history.units[&u].pressure.as_ref().unwrap()[0];
        assert!(p.abs() < 1e-3, "{u}: pressure {p} Pa");
    }
}

#[test]
fn parallel_endplates_zero_gravity_keeps_the_wedges_and_table_2_2_moments() {
    // Zero load at parallel endplates (the default): without gravity the driver still holds the thorax at
    // standing, so the discs keep their summed standing wedge, the translations relax to near h0, and every
    // disc's moment is table 2.2's branch polynomial (constant removed) at its own angle.
    let r = run(Model::Esn, &Activity::standing(), false);
    let h = &r.history;
    let wedges: f64 = H0.iter().map(|(u, _)| h.initial_vks(*u).unwrap().r.z).sum();
    let solved: f64 = H0.iter().map(|(u, _)| h.vks(*u, 0).unwrap().r.z).sum();
    assert!(wedges.to_degrees() > 35.0, "standing wedges {}°", wedges.to_degrees());
    assert!((solved - wedges).abs() < 1e-6, "{} vs {}", solved.to_degrees(), wedges.to_degrees());
    for (u, h0) in H0 {
        let v = h.vks(u, 0).unwrap();
        assert!((v.t.y - h0).abs() < 1.5e-3, "{u}: T_y {} against h0 {h0}", v.t.y);
        let th = v.r.z.to_degrees();
        let m = if th >= 0.0 { -0.9036 * th - 0.229 * th * th } else { -0.1876 * th + 0.163 * th * th };
        let mz = h.units[&u].moment.as_ref().unwrap()[0].z;
        assert!((mz - m).abs() < 1e-6 * m.abs().max(1.0), "{u} at {th}°: M_z {mz} vs {m}");
    }
    assert_eq!(h.standing_frame(), Some(0));
}

#[test]
fn djr_rotations_are_rhythm_times_input() {
    // c = table 2.1 z coefficient / 3.93863456, typed from the dissertation.
    let c = [
        (Unit::L5Sacrum, 0.2276759),
        (Unit::L4L5, 0.4020500),
        (Unit::L3L4, 0.5784718),
        (Unit::L2L3, 0.7462112),
        (Unit::L1L2, 0.9131695),
        (Unit::T12L1, 1.0),
    ];
    let r = run(Model::Djr, &Activity::flexion(10.0, -30.0, 20.0), true);
    for (i, a) in [10.0f64, -10.0, -30.0].iter().enumerate() {
        for (u, k) in c {
            // Measured from the standing skeleton's wedge (the initial poses are the geometric nodes).
            let mut v = *r.history.vks(u, i).unwrap();
            v.r.z -= r.history.initial_vks(u).unwrap().r.z;
            let expect = k / 3.93863456 * a.to_radians();
            assert!((v.r.z - expect).abs() < 1e-12, "{u} at {a}°: {} vs {expect}", v.r.z);
            assert!(v.r.x.abs() < 1e-12 && v.r.y.abs() < 1e-12);
        }
    }
}

#[test]
fn every_segment_is_in_equilibrium_at_the_solution() {
    for (model, act) in [
        (Model::Djr, Activity::flexion(25.0, -30.0, 27.5)),
        (Model::Esn, Activity::flexion(5.0, -5.0, 5.0)),
        (Model::Djr, Activity::load_posture("extended", -30.0).unwrap()),
    ] {
        let r = run(model, &act, true);
        for f in &r.report.frames {
            assert!(f.residual < 1e-6, "{model:?} at {}°: residual {}", f.angle_deg, f.residual);
        }
    }
}

#[test]
fn left_right_symmetric_case_has_no_lateral_or_axial_components() {
    for (model, act) in
        [(Model::Djr, Activity::flexion(0.0, -30.0, 30.0)), (Model::Esn, Activity::flexion(0.0, -5.0, 5.0))]
    {
        let r = run_opts(model, &act, SolveOptions { mirror_muscles: true, ..SolveOptions::default() });
        for (u, s) in &r.history.units {
            for (i, v) in s.vks.iter().enumerate() {
                // Rotations to 5e-5 rad (0.003°): the soft lateral-bending stiffness amplifies the ≈1e-5 activity accuracy.
                assert!(
                    v.t.z.abs() < 1e-6 && v.r.x.abs() < 5e-5 && v.r.y.abs() < 5e-5,
                    "{model:?} {u} frame {i}: {v:?}"
                );
                let f = s.force.as_ref().unwrap()[i];
                // 0.05 N of ~1400 N: interior-point accuracy of the activities (≈1e-5), not an asymmetry of the model.
                assert!(f.z.abs() < 0.05, "{model:?} {u} frame {i}: lateral force {}", f.z);
            }
        }
    }
}

#[test]
fn esn_pressure_follows_eq_2_23_from_the_written_loads() {
    let r = run(Model::Esn, &Activity::flexion(0.0, -5.0, 5.0), true);
    let s = &r.history.units[&Unit::L4L5];
    for i in 0..r.history.len() {
        let f = s.force.as_ref().unwrap()[i];
        // Eq. 2.22: the force in S_upper's frame = Mᵀ F (M = R(R) relates the node frames); eq. 2.23, A = 18e-4 m².
        let f_up = rotvec_to_matrix(&s.vks[i].r).transpose() * f;
        let p = 1.54 * (f.y.abs() + f_up.y.abs()) / (2.0 * 18e-4);
        assert!((p - s.pressure.as_ref().unwrap()[i]).abs() < 1e-6 * p.max(1.0));
        // Compression pushes the vertebrae apart: T_y below h0 and F_y > 0.
        assert!(f.y > 0.0 && s.vks[i].t.y < 0.00736);
    }
}

#[test]
fn output_text_is_read_back_by_the_msd_reader() {
    let r = run(Model::Djr, &Activity::flexion(0.0, -30.0, 10.0), true);
    let text = kdfem::msd_io::write_anybody(&r.history);
    let back = kdfem::msd_io::read_str(&text, Path::new("esn.txt"), kdfem::msd_io::Format::Auto).unwrap();
    assert_eq!(back.len(), 4);
    for u in Unit::DISCS {
        for i in 0..4 {
            let (a, b) = (r.history.vks(u, i).unwrap(), back.vks(u, i).unwrap());
            assert!((a.t - b.t).norm() < 1e-15 && (a.r - b.r).norm() < 1e-15);
        }
    }
    assert_eq!(back.meta.get("model").map(String::as_str), Some("djr"));
}

#[test]
fn bad_subject_files_name_the_field_and_line() {
    let good = kdfem::anatomy::subject::DEFAULT_SUBJECT_JSON;
    let missing = good.replace("  \"mass_kg\": 70.0,\n", "");
    let e = Subject::from_json(&missing, Path::new("s.json")).unwrap_err().to_string();
    assert!(e.contains("s.json:") && e.contains("mass_kg"), "{e}");
    let negative = good.replace("\"mass_kg\": 70.0", "\"mass_kg\": -70.0");
    let e = Subject::from_json(&negative, Path::new("s.json")).unwrap_err().to_string();
    assert!(e.contains("s.json:5:") && e.contains("mass_kg") && e.contains("not physical"), "{e}");
}

#[test]
fn bad_activity_and_infeasible_load_give_errors() {
    let e = Activity::from_json(r#"{"name": "x", "frames": [{"angle_deg": 95}]}"#, Path::new("a.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("a.json") && e.contains("±60"), "{e}");
    let e = Activity::from_json(r#"{"name": "x", "frames": [{"angle": 5}]}"#, Path::new("a.json")).unwrap_err();
    assert!(e.to_string().contains("a.json:1:"), "{e}");
    // A load pulling the thorax upward (negative mass is refused; a huge lever arm with a large mass is checked
    // by the solver): 100 kg at 1.5 m in front overwhelms the shipped muscles only if infeasible, so just require
    // that either it solves with activities reported or fails with a sentence naming the frame.
    let heavy = Activity {
        name: "heavy".into(),
        frames: vec![kdfem::msd::Frame {
            angle_deg: 0.0,
            hand_load_kg: 100.0,
            hands_m: Some([1.5, 0.2, 0.0]),
            arms_com_m: None,
        }],
    };
    match solve(&Subject::default_subject(), &heavy, Model::Djr, Criterion::Cubic, &SolveOptions::default()) {
        Ok(r) => assert!(r.report.frames[0].max_activity > 1.0),
        Err(e) => assert!(e.to_string().contains("frame 0"), "{e}"),
    }
}

#[test]
fn esn_full_flexion_sweep_converges_in_one_degree_steps() {
    // Issue 3's sweep +25° → −30° in 1° frames, all 210 fascicles: every frame must meet the 1e-6 residual,
    // including those where a disc sits at the flexion/extension kink (formerly the sweep stopped at −25°).
    let r = run(Model::Esn, &Activity::flexion(25.0, -30.0, 1.0), true);
    assert_eq!(r.report.frames.len(), 56);
    for (i, f) in r.report.frames.iter().enumerate() {
        assert!((f.angle_deg - (25.0 - i as f64)).abs() < 1e-12);
        assert!(f.residual < 1e-6, "at {}°: residual {}", f.angle_deg, f.residual);
        // A disc held at the kink sits at θz = 0 exactly, where both branches of table 2.2 (constants removed)
        // give M_z = 0.
        for name in &f.at_kink {
            let u = &f.units[name];
            assert_eq!(u.r[2], 0.0, "{name} at {}°", f.angle_deg);
            assert!(u.moment[2].abs() < 1e-12, "{name} at {}°: M_z {}", f.angle_deg, u.moment[2]);
        }
    }
    // L4L5 compression grows with flexion beyond −5° (more extensor force against the larger gravity moment).
    let c: Vec<f64> = r.report.frames.iter().map(|f| f.units["L4L5"].compression_n).collect();
    assert!(c[55] > c[30] && c[30] > 0.0, "{} vs {}", c[55], c[30]);
    // The driver turns the thorax by 55° over the sweep; in the (nearly) sagittal motion the discs share it.
    let sum_rz = |f: &kdfem::msd::FrameReport| f.units.values().map(|u| u.r[2]).sum::<f64>();
    let change = (sum_rz(&r.report.frames[55]) - sum_rz(&r.report.frames[0])).to_degrees();
    assert!(change < -53.0 && change > -57.0, "{change}");
}

#[test]
fn esn_reverse_sweep_leaves_the_kink_and_rejoins_the_forward_solution() {
    // Flexion −30° → −15° started from the SN driver: on the way back L5Sacrum reaches the kink and the release
    // test must let it go again to the extension side, so that away from the kink (−19° … −15°, a smooth branch)
    // the equilibrium is the same as the forward sweep's, whatever the path.
    // The standing-skeleton reading, where L5Sacrum crosses the kink on this path.
    let opts = SolveOptions { zero_load: ZeroLoad::StandingSkeleton, ..SolveOptions::default() };
    let back = run_opts(Model::Esn, &Activity::flexion(-30.0, -15.0, 1.0), opts.clone());
    let fwd = run_opts(Model::Esn, &Activity::flexion(25.0, -30.0, 1.0), opts);
    let held: Vec<bool> = back.report.frames.iter().map(|f| f.at_kink.iter().any(|u| u == "L5Sacrum")).collect();
    assert!(held.iter().any(|h| *h), "the reverse sweep never reaches the kink");
    for f in &back.report.frames {
        assert!(f.residual < 1e-6, "at {}°: residual {}", f.angle_deg, f.residual);
    }
    for deg in [-19.0, -18.0, -17.0, -16.0, -15.0] {
        let b = back.report.frames.iter().find(|f| f.angle_deg == deg).unwrap();
        let a = fwd.report.frames.iter().find(|f| f.angle_deg == deg).unwrap();
        assert!(b.at_kink.is_empty() && b.units["L5Sacrum"].r[2] > 0.0, "at {deg}°: {:?}", b.at_kink);
        for (name, u) in &b.units {
            for k in 0..3 {
                let d = (u.r[k] - a.units[name].r[k]).abs().to_degrees();
                assert!(d < 5e-3, "{name} at {deg}°: rotation {k} differs by {d}° between the two paths");
            }
        }
    }
}

#[test]
fn extensor_moment_arms_at_l4l5_are_anatomical() {
    // Sagittal moment arm about the L4L5 disc centre of every strand crossing the disc (one end on L5 or the
    // sacrum, the other on L4 or above), strength-weighted per group. Published erector spinae arms at L4-L5
    // are ≈ 5-6 cm (e.g. McGill & Norman 1987; Jorgensen et al. 2001); multifidus ≈ 4-5 cm.
    use kdfem::anatomy::Segment;
    let ms = kdfem::msd::MsModel::new(&Subject::default_subject()).unwrap();
    let c = ms.joints[&Unit::L4L5].r;
    let below = |s: Segment| matches!(s, Segment::Sacrum | Segment::Pelvis | Segment::L5);
    let mut by: std::collections::BTreeMap<String, (f64, f64)> = Default::default();
    for m in &ms.muscles {
        for s in &m.strands {
            if below(s.a) == below(s.b) {
                continue;
            }
            let e = (s.pb - s.pa).normalize();
            let arm = (s.pa - c).cross(&e).z.abs();
            let g = by.entry(m.group.clone()).or_default();
            g.0 += arm * m.strength;
            g.1 += m.strength;
        }
    }
    for (g, (a, w)) in &by {
        println!("L4L5 moment arm {g}: {:.1} mm", a / w * 1e3);
    }
    let es = ["IL", "LTpL", "LTpT"].iter().filter_map(|g| by.get(*g)).fold((0.0, 0.0), |s, v| (s.0 + v.0, s.1 + v.1));
    let arm = es.0 / es.1;
    assert!(arm > 0.040 && arm < 0.075, "erector spinae arm at L4L5 {:.1} mm", arm * 1e3);
}
