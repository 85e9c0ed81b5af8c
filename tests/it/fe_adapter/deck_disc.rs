//! The pipeline's abaqus-dialect L4L5 flexion deck (fluid-cavity nucleus, Yeoh + fibre annulus, ties, rigid
//! vertebrae driven by amplitudes in *TRANSFORM frames) solves to the end through `kdfem check --solve`
//! (coarse disc mesh, 5° frames) and reports the nucleus pressure curve.

use kdfem::anatomy::sn_djr::djr_flexion_history;
use kdfem::inp::{self, Dialect};
use kdfem::tissue::disc::mesh::MeshOptions;
use kdfem::tissue::disc::DiscOptions;
use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};
use std::process::Command;

#[test]
fn abaqus_flexion_deck_with_fluid_cavity_solves_through_check_solve() {
    let h = djr_flexion_history(0.0, -30.0, 5.0);
    let disc = DiscOptions { mesh: MeshOptions { refine: 1, ..Default::default() }, ..Default::default() };
    let (deck, _) = translate_with_tissue(&h, &TranslateOptions::default(), &Tissue::L4L5Disc(disc)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flexion.inp");
    std::fs::write(&path, inp::write(&deck, Dialect::Abaqus).unwrap()).unwrap();
    // The pressure the deck prescribes on the cavity's DOF 8 in the initial step.
    let text = std::fs::read_to_string(&path).unwrap();
    let p0: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("NP_REF, 8, 8,"))
        .and_then(|v| v.trim().parse().ok())
        .expect("an initial cavity pressure BC");

    let out = Command::new(env!("CARGO_BIN_EXE_kdfem"))
        .args(["check", path.to_str().unwrap(), "--solve", "-o", dir.path().to_str().unwrap()])
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    eprintln!("{log}");
    assert_eq!(out.status.code(), Some(0), "{log}");
    // The deck's three hard surface-to-surface pairs are solved, and the solve says how.
    assert!(!log.contains("contact pair(s) not modelled"), "every contact pair is modelled: {log}");
    assert_eq!(log.matches("HARD contact solved as a penalty").count(), 3, "{log}");

    let csv = std::fs::read_to_string(dir.path().join("flexion.increments.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} in {head:?}"));
    let (c_step, c_total, c_p, c_v) =
        (col("step"), col("total_time"), col("nucleus_pressure_mpa"), col("NP_volume_mm3"));
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|f| f.parse().unwrap_or(f64::NAN)).collect()).collect();
    let step1: Vec<&Vec<f64>> = rows.iter().filter(|r| r[c_step] == 1.0).collect();
    let step2: Vec<&Vec<f64>> = rows.iter().filter(|r| r[c_step] == 2.0).collect();
    assert!(!step1.is_empty() && step2.len() >= 6, "{csv}");
    // The initial step ends at the prescribed pressure; the motion step runs to the last frame (1 s + 6 frames).
    let end1 = step1.last().unwrap();
    assert!((end1[c_p] - p0).abs() < 1e-9 * p0, "step 1 ends at {} MPa, prescribed {p0}", end1[c_p]);
    let last = rows.last().unwrap();
    assert!((last[c_total] - 7.0).abs() < 1e-9, "stopped at t = {}", last[c_total]);
    // Incompressible fluid held after the initial step: the cavity volume stays at its end-of-step-1 value.
    for r in &step2 {
        assert!((r[c_v] - end1[c_v]).abs() <= 1e-6 * end1[c_v], "volume {} vs {}", r[c_v], end1[c_v]);
        assert!(r[c_p].is_finite() && r[c_p] > 0.0, "nucleus pressure {} at t = {}", r[c_p], r[c_total]);
    }
    for r in &rows {
        eprintln!("t = {:6.3}  nucleus {:.5} MPa  volume {:.3} mm³", r[c_total], r[c_p], r[c_v]);
    }
    assert!(dir.path().join("flexion.pressure.svg").is_file());
}
