//! ccx 2.20 runs the calculix deck of the default pipeline (`kdfem pipeline --ccx`: ESN flexion 0° → −30° in
//! 1° frames, nucleus p0 = the ESN standing L4L5 pressure) to the end, and the pipeline sets its nucleus
//! pressure beside ours (the abaqus deck) at every frame.

use crate::common::ccx_or_skip;

use kdfem::commands::pipeline::{run, PipelineArgs};

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
fn default_pipeline_calculix_deck_runs_in_ccx_to_the_end() {
    let Some(_) = ccx_or_skip() else { return };
    let dir = tempfile::tempdir().unwrap();
    let args = PipelineArgs { ccx: true, ..PipelineArgs::new("flexion", dir.path()) };
    let r = run(&args).unwrap();
    eprintln!("{}", r.text);
    assert_eq!(r.exit, 0, "{}", r.text);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pipeline_report.json")).unwrap()).unwrap();
    assert_eq!(report["ccx_ok"], true, "{}", r.text);
    let frames = report["ccx_nucleus_pressure"].as_array().expect("ccx per-frame pressures");
    // Every frame, 0° to −30°: ccx reached the end of the motion.
    assert_eq!(frames.len(), 31, "{}", r.text);
    assert!((frames.last().unwrap()["angle_deg"].as_f64().unwrap() + 30.0).abs() < 1e-9);
    let p0 = report["initial_pressure_mpa"].as_f64().unwrap();
    for f in frames {
        let (a, pc) = (f["angle_deg"].as_f64().unwrap(), f["ccx_mpa"].as_f64().unwrap());
        let po = f["ours_mpa"].as_f64().expect("our pressure at every frame");
        if a == 0.0 {
            // The default disc's swelling calibration brings ccx to p0 at standing (3 %: tests/disc_ccx.rs).
            assert!((pc - p0).abs() < 0.03 * p0, "ccx {pc} MPa at standing, p0 {p0}");
        }
        // The calculix variant confines the nucleus more softly than the abaqus deck: a neo-Hooke annulus
        // matrix without Yeoh's stiffening C20, C30 terms and a compressible solid nucleus (K = 20 MPa) in
        // place of the incompressible fluid. So under the ESN's compression ccx's pressure rises less than
        // ours: it stays between 0.9 p0 and ours (+3 %, the calibration's tolerance at standing).
        assert!(pc > 0.9 * p0 && pc < 1.03 * po, "{a}°: ccx {pc}, ours {po}, p0 {p0}");
    }
}
