//! `kdfem demo`, the flexion pipeline on the default subject: it says where its files are, writes both
//! decks (two steps, 31 frames 1 s apart), the filled Fortran and the report, and solves its abaqus deck (Yeoh +
//! fibre annulus, fluid-cavity nucleus) with the reduced FE solver from 0° to −30°: frame 0 sits at the pressure
//! the deck prescribes (the ESN standing L4L5 pressure), the solve reaches the last frame, and the
//! incompressible fluid keeps its volume. The other activities are in `pipeline_activities`.

use super::pipeline_activities::esn_standing_pressure;
use kdfem::inp;
use std::process::Command;

#[test]
fn demo_writes_the_flexion_pipeline_and_solves_it_to_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(["demo", "-o"]).arg(dir.path()).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    for needle in ["abaqus deck:", "calculix deck:", "UANISOHYPER_INV (Fortran):", "report:"] {
        assert!(text.contains(needle), "{needle} missing in:\n{text}");
    }
    assert!(
        text.contains("kinematics: the ESN musculoskeletal model") && text.contains("every frame converged"),
        "{text}"
    );
    assert!(text.contains("nucleus pressure per frame (angle: MPa): 0°:"), "{text}");
    // The disc is built between the nodes of the reference (first) frame, so every endplate and ligament
    // node lies on the vertebral surface it is tied to (ESN standing differs from the initial poses).
    assert!(!text.contains("left untied"), "{text}");

    // The MSD text holds the ESN solution, 31 frames; both decks run them 1 s apart in their second step.
    let msd = kdfem::msd_io::read_path(&dir.path().join("msd_flexion.txt"), kdfem::msd_io::Format::Auto).unwrap();
    assert_eq!(msd.meta.get("model").map(String::as_str), Some("esn"));
    assert_eq!(msd.len(), 31);
    for d in ["abaqus", "calculix"] {
        let deck = inp::parse_file(&dir.path().join(format!("l4l5_flexion_{d}.inp"))).unwrap();
        assert_eq!(inp::resolve(&deck).unwrap().steps.len(), 2, "{d}");
        let statics: Vec<_> = deck.cards_named("STATIC").collect();
        let period: f64 = statics[1].data.get(0).unwrap().get(1).unwrap().parse().unwrap();
        assert_eq!(period, 30.0, "{d}");
    }
    let fortran = std::fs::read_to_string(dir.path().join("l4l5_flexion_abaqus_uanisohyper_inv.f")).unwrap();
    assert!(fortran.contains("subroutine uanisohyper_inv"));

    // The initial cavity pressure the deck prescribes (DOF 8 of the cavity reference node).
    let deck = std::fs::read_to_string(dir.path().join("l4l5_flexion_abaqus.inp")).unwrap();
    let p0: f64 = deck
        .lines()
        .find_map(|l| l.strip_prefix("NP_REF, 8, 8,"))
        .and_then(|v| v.trim().parse().ok())
        .expect("an initial cavity pressure BC");

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pipeline_report.json")).unwrap()).unwrap();
    assert_eq!(report["activity"], "flexion");
    let standing = esn_standing_pressure();
    let initial = report["initial_pressure_mpa"].as_f64().unwrap();
    assert!((initial - standing).abs() < 1e-6 * standing, "{initial} vs {standing} MPa");
    assert!((p0 - standing).abs() < 1e-6 * standing, "the deck's {p0} vs {standing} MPa");
    assert!(report["pressure_source"].as_str().unwrap().contains("standing"));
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
