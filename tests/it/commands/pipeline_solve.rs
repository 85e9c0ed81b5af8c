//! `kdfem pipeline` solves its abaqus deck (Yeoh + fibre annulus, fluid-cavity nucleus) with the reduced FE
//! solver from 0° to −30° of flexion and reports the nucleus pressure per frame: frame 0 sits at the pressure
//! the deck prescribes, the solve reaches the last frame, and the incompressible fluid keeps its volume.

use kdfem::commands::pipeline::{run, PipelineArgs};

#[test]
fn pipeline_solves_the_flexion_deck_to_the_end_and_reports_the_pressure_curve() {
    let dir = tempfile::tempdir().unwrap();
    let args = PipelineArgs::new("flexion", dir.path());
    let r = run(&args).unwrap();
    assert_eq!(r.exit, 0, "{}", r.text);
    assert!(r.text.contains("nucleus pressure per frame (angle: MPa): 0°:"), "{}", r.text);
    // The disc is built between the nodes of the reference (first) frame, so every endplate and ligament
    // node lies on the vertebral surface it is tied to (ESN standing differs from the initial poses).
    assert!(!r.text.contains("left untied"), "{}", r.text);

    // The initial cavity pressure the deck prescribes (DOF 8 of the cavity reference node).
    let deck = std::fs::read_to_string(dir.path().join("l4l5_flexion_abaqus.inp")).unwrap();
    let p0: f64 = deck
        .lines()
        .find_map(|l| l.strip_prefix("NP_REF, 8, 8,"))
        .and_then(|v| v.trim().parse().ok())
        .expect("an initial cavity pressure BC");

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pipeline_report.json")).unwrap()).unwrap();
    let fe = &report["fe_solve"];
    assert_eq!(fe["reached_end"], true, "{fe}");
    // Step 1 (1 s) pressurises, step 2 runs the 31 frames 1 s apart.
    assert!((fe["total_time"].as_f64().unwrap() - 31.0).abs() < 1e-9, "{fe}");
    let frames = fe["nucleus_pressure"].as_array().unwrap();
    assert_eq!(frames.len(), 31, "one point per frame");
    let (a0, pf0) = (frames[0]["angle_deg"].as_f64().unwrap(), frames[0]["pressure_mpa"].as_f64().unwrap());
    assert!(a0.abs() < 1e-9 && (pf0 - p0).abs() <= 1e-9 * p0, "frame 0: {a0}° {pf0} MPa, prescribed {p0}");
    let last = &frames[30];
    assert!((last["angle_deg"].as_f64().unwrap() + 30.0).abs() < 1e-9, "{last}");
    for f in frames {
        assert!(f["pressure_mpa"].as_f64().unwrap() > 0.0, "{f}");
    }

    // After step 1 the fluid mass is held (incompressible), so the nucleus volume stays at its step-1 end.
    let stem = dir.path().join("l4l5_flexion_abaqus");
    let csv = std::fs::read_to_string(stem.with_extension("increments.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} in {head:?}"));
    let (c_step, c_v) = (col("step"), col("NP_volume_mm3"));
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|f| f.parse().unwrap_or(f64::NAN)).collect()).collect();
    let v_end1 = rows.iter().rfind(|r| r[c_step] == 1.0).map(|r| r[c_v]).unwrap();
    for r in rows.iter().filter(|r| r[c_step] == 2.0) {
        assert!((r[c_v] - v_end1).abs() <= 1e-6 * v_end1, "volume {} vs {v_end1}", r[c_v]);
    }
    for ext in ["solve.json", "increments.csv", "pressure.svg"] {
        assert!(stem.with_extension(ext).is_file(), "{ext}");
    }
}
