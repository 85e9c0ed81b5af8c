//! `kdfem esn` end to end: files written only on success, and readable by the MSD reader used by `translate`.

use kdfem::commands::esn::{run, EsnArgs};
use std::path::PathBuf;

fn args(dir: &std::path::Path, subject: Option<PathBuf>, activity: &str) -> EsnArgs {
    EsnArgs {
        subject,
        model: kdfem::msd::Model::Djr,
        activity: activity.into(),
        from: 0.0,
        to: -10.0,
        step: 10.0,
        criterion: kdfem::msd::Criterion::Cubic,
        zero_load: kdfem::msd::ZeroLoad::ParallelEndplates,
        output: dir.join("out.txt"),
    }
}

#[test]
fn writes_msd_text_report_and_plots_that_read_back() {
    let dir = tempfile::tempdir().unwrap();
    run(&args(dir.path(), None, "flexion")).unwrap();
    let h = kdfem::msd_io::read_path(&dir.path().join("out.txt"), kdfem::msd_io::Format::Auto).unwrap();
    assert_eq!(h.len(), 2);
    assert_eq!(h.input_angle_deg.as_deref(), Some(&[0.0, -10.0][..]));
    assert!(h.units[&kdfem::anatomy::Unit::L4L5].pressure.is_some());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out.report.json")).unwrap()).unwrap();
    assert_eq!(report["frames"].as_array().map(Vec::len), Some(2));
    assert!(std::fs::read_to_string(dir.path().join("out.pressure.svg")).unwrap().starts_with("<svg"));
}

#[test]
fn bad_subject_or_activity_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("subject.json");
    std::fs::write(&bad, kdfem::anatomy::subject::DEFAULT_SUBJECT_JSON.replace("1.739", "9.0")).unwrap();
    let e = run(&args(dir.path(), Some(bad), "flexion")).unwrap_err().to_string();
    assert!(e.contains("subject.json:") && e.contains("height_m"), "{e}");
    let e = run(&args(dir.path(), None, "jogging")).unwrap_err().to_string();
    assert!(e.contains("unknown activity"), "{e}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("subject.json")]);
}
