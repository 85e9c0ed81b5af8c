//! `kdfem pipeline` for the load postures and a subject file: the folder holds the MSD text, both decks
//! (parseable), the filled Fortran and the report; load postures get the 60 s quasi-static step. Flexion is
//! `kdfem demo`'s run, in `pipeline_solve`.

use kdfem::anatomy::subject::Subject;
use kdfem::anatomy::Unit;
use kdfem::commands::pipeline::{run, PipelineArgs};
use kdfem::inp;
use kdfem::msd::{solve, Activity, Criterion, Model, SolveOptions};

fn args(activity: &str, dir: &std::path::Path) -> PipelineArgs {
    PipelineArgs::new(activity, dir)
}

/// The ESN L4L5 pressure (MPa) of the default subject standing, from a solve of its own.
pub(super) fn esn_standing_pressure() -> f64 {
    let r = solve(
        &Subject::default_subject(),
        &Activity::standing(),
        Model::Esn,
        Criterion::Cubic,
        &SolveOptions::default(),
    )
    .unwrap();
    r.history.units[&Unit::L4L5].pressure.as_ref().unwrap()[0] * 1e-6
}

#[test]
fn every_load_posture_writes_both_decks_the_fortran_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let standing = esn_standing_pressure();
    for act in ["chest", "extended", "squat"] {
        // The FE solve of one load posture is enough here; the others write their decks only.
        let r = run(&PipelineArgs { solve: act == "chest", ..args(act, dir.path()) }).unwrap();
        assert_eq!(r.exit, 0, "{}", r.text);
        assert!(
            r.text.contains("kinematics: the ESN musculoskeletal model") && r.text.contains("every frame converged"),
            "{}",
            r.text
        );
        // The MSD text holds the ESN solution: model esn, and for a load posture the 20 kg frame after standing.
        let msd =
            kdfem::msd_io::read_path(&dir.path().join(format!("msd_{act}.txt")), kdfem::msd_io::Format::Auto).unwrap();
        assert_eq!(msd.meta.get("model").map(String::as_str), Some("esn"), "{act}");
        assert_eq!(msd.len(), 2, "{act}");
        for d in ["abaqus", "calculix"] {
            let p = dir.path().join(format!("l4l5_{act}_{d}.inp"));
            let deck = inp::parse_file(&p).unwrap();
            let m = inp::resolve(&deck).unwrap();
            assert_eq!(m.steps.len(), 2, "{act} {d}");
            let statics: Vec<_> = deck.cards_named("STATIC").collect();
            let period: f64 = statics[1].data.get(0).unwrap().get(1).unwrap().parse().unwrap();
            assert_eq!(period, 60.0, "{act}: quasi-static ramp standing → posture");
        }
        let f = dir.path().join(format!("l4l5_{act}_abaqus_uanisohyper_inv.f"));
        assert!(std::fs::read_to_string(&f).unwrap().contains("subroutine uanisohyper_inv"));
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("pipeline_report.json")).unwrap()).unwrap();
        assert_eq!(report["activity"], act);
        // The nucleus starts at the ESN standing L4L5 pressure (frame 1 of every activity is standing, unloaded).
        let p0 = report["initial_pressure_mpa"].as_f64().unwrap();
        assert!((p0 - standing).abs() < 1e-6 * standing, "{act}: {p0} vs {standing} MPa");
        assert!(report["pressure_source"].as_str().unwrap().contains("standing"));
        if act == "chest" {
            assert_eq!(report["fe_solve"]["reached_end"], true, "{act}: {}", report["fe_solve"]);
        } else {
            assert!(report.get("fe_solve").is_none() && r.text.contains("FE solve: not run (--no-solve"), "{}", r.text);
        }
    }
}

#[test]
fn subject_file_is_solved_and_a_bad_one_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let subject = dir.path().join("subject.json");
    std::fs::write(&subject, kdfem::anatomy::subject::DEFAULT_SUBJECT_JSON).unwrap();
    let mut a = args("standing", dir.path());
    a.subject = Some(subject.clone());
    // Reading the subject is what is tested; the decks need no FE solve for it.
    a.solve = false;
    let r = run(&a).unwrap();
    assert_eq!(r.exit, 0, "{}", r.text);
    assert!(r.text.contains("subject.json"), "{}", r.text);
    // The same subject as the default one: the same standing pressure.
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pipeline_report.json")).unwrap()).unwrap();
    let standing = esn_standing_pressure();
    assert!((report["initial_pressure_mpa"].as_f64().unwrap() - standing).abs() < 1e-6 * standing);
    // A subject with a non-physical mass is an input error naming the file; nothing new is written.
    let bad = dir.path().join("bad.json");
    let text = kdfem::anatomy::subject::DEFAULT_SUBJECT_JSON.replace("\"mass_kg\": 70.0", "\"mass_kg\": -70.0");
    std::fs::write(&bad, text).unwrap();
    let out = dir.path().join("bad_out");
    std::fs::create_dir(&out).unwrap();
    let mut b = args("standing", &out);
    b.subject = Some(bad);
    let e = run(&b).unwrap_err().to_string();
    assert!(e.contains("bad.json") && e.contains("mass_kg"), "{e}");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
}

#[test]
fn unknown_activity_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert!(run(&args("jumping", dir.path())).is_err());
}
