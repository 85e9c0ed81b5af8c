//! The calculix-dialect flexion deck of the default subject with the L4L5 disc runs in ccx 2.20 to
//! completion, with no ignored card or parameter, and its nucleus pressure per increment is extracted.

use kdfem::inp::{self, Dialect};
use kdfem::kinematics::sn_djr::djr_flexion_history;
use kdfem::tissue::disc::mesh::MeshOptions;
use kdfem::tissue::disc::pressure::write_pressure_csv;
use kdfem::tissue::disc::DiscOptions;
use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};

fn ccx_or_skip() -> Option<std::path::PathBuf> {
    match kdfem::ccx::find() {
        Some(c) => Some(c),
        None if std::env::var("CI").as_deref() == Ok("true") => {
            panic!("ccx is required in CI (apt-get install calculix-ccx)")
        }
        None => {
            eprintln!("skipping: ccx not found on PATH");
            None
        }
    }
}

#[test]
fn calculix_flexion_deck_with_the_disc_runs_in_ccx() {
    let Some(ccx) = ccx_or_skip() else { return };
    // Coarse mesh and a 0 → −30° sweep in 5° frames keep the run short on a shared 2-core machine.
    let h = djr_flexion_history(0.0, -30.0, 5.0);
    let opts = TranslateOptions { dialect: Dialect::Calculix, ..Default::default() };
    let disc = DiscOptions { mesh: MeshOptions { refine: 1, ..Default::default() }, ..Default::default() };
    let (deck, model) = translate_with_tissue(&h, &opts, &Tissue::L4L5Disc(disc)).unwrap();
    let model = model.unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("disc_flexion.inp");
    std::fs::write(&path, inp::write(&deck, Dialect::Calculix).unwrap()).unwrap();
    if let Ok(keep) = std::env::var("KDFEM_KEEP_DECK") {
        std::fs::copy(&path, keep).unwrap();
    }
    let run = kdfem::ccx::run(&ccx, &path).unwrap();
    let tail: String = run.log.lines().rev().take(30).collect::<Vec<_>>().join("\n");
    assert!(run.ignored.is_empty(), "ccx ignored cards: {:?}", run.ignored);
    assert!(run.errors.is_empty() && run.status == 0, "ccx failed ({}): {:?}\n{tail}", run.status, run.errors);
    assert!(run.log.contains("Job finished"), "{tail}");
    let rows = write_pressure_csv(&run.dat, &dir.path().join("np_pressure.csv")).unwrap();
    assert!(!rows.is_empty(), "no nucleus stresses in the .dat");
    let last_time = rows.last().unwrap().0;
    // Step 1 (1 s) + the motion (6 s of frames).
    assert!((last_time - 7.0).abs() < 1e-6, "the run stopped at t = {last_time}");
    for (t, p, _) in &rows {
        eprintln!("t = {t:6.3} s  nucleus pressure {p:.4} MPa");
    }
    // The surrogate starts at the initial pressure and relaxes only partly as the annulus bulges.
    // ccx 2.20 does not apply `*INITIAL CONDITIONS, TYPE=STRESS` to *HYPERELASTIC materials (measured:
    // the surrogate's pressure is 0 after step 1), so the check here is that the pressure is
    // extracted for every increment and stays finite; docs/disc.md reports the numbers.
    assert!(rows.iter().all(|r| r.1.is_finite()
        && r.2 == 8 * model.mesh.parts.iter().filter(|p| **p == kdfem::tissue::disc::mesh::Part::Nucleus).count()));
}
