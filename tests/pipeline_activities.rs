//! `kdfem pipeline` for every activity and `kdfem demo`: the folder holds the MSD text, both decks
//! (parseable), the filled Fortran and the report; load postures get the 60 s quasi-static step.

use kdfem::commands::pipeline::{run, PipelineArgs};
use kdfem::inp;
use std::process::Command;

fn args(activity: &str, dir: &std::path::Path) -> PipelineArgs {
    PipelineArgs { subject: None, activity: activity.into(), tissue: "l4l5-disc".into(), output: dir.to_path_buf() }
}

#[test]
fn every_activity_writes_both_decks_the_fortran_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    for act in ["flexion", "chest", "extended", "squat"] {
        let r = run(&args(act, dir.path())).unwrap();
        assert_eq!(r.exit, 0, "{}", r.text);
        assert!(r.text.contains("DJR placeholder"), "the summary must say the kinematics are a placeholder");
        for d in ["abaqus", "calculix"] {
            let p = dir.path().join(format!("l4l5_{act}_{d}.inp"));
            let deck = inp::parse_file(&p).unwrap();
            let m = inp::resolve(&deck).unwrap();
            assert_eq!(m.steps.len(), 2, "{act} {d}");
            let statics: Vec<_> = deck.cards_named("STATIC").collect();
            let period: f64 = statics[1].data.get(0).unwrap().get(1).unwrap().parse().unwrap();
            if act == "flexion" {
                // 31 frames, 1 s apart: 0° → −30°.
                assert_eq!(period, 30.0);
            } else {
                assert_eq!(period, 60.0, "{act}: quasi-static ramp standing → posture");
            }
        }
        let f = dir.path().join(format!("l4l5_{act}_abaqus_uanisohyper_inv.f"));
        assert!(std::fs::read_to_string(&f).unwrap().contains("subroutine uanisohyper_inv"));
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("pipeline_report.json")).unwrap()).unwrap();
        assert_eq!(report["activity"], act);
        assert_eq!(report["initial_pressure_mpa"], 0.5, "no pressure in DJR output: the documented default");
    }
}

#[test]
fn unknown_activity_and_canal_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert!(run(&args("jumping", dir.path())).is_err());
    let mut a = args("flexion", dir.path());
    a.tissue = "canal".into();
    assert_eq!(run(&a).unwrap().exit, 2);
}

#[test]
fn demo_says_where_the_deck_fortran_and_report_are() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(["demo", "-o"]).arg(dir.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in ["abaqus deck:", "calculix deck:", "UANISOHYPER_INV (Fortran):", "report:"] {
        assert!(text.contains(needle), "{needle} missing in:\n{text}");
    }
    assert!(dir.path().join("l4l5_flexion_abaqus_uanisohyper_inv.f").is_file());
}
