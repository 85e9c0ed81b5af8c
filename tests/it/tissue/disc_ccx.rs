//! The calculix-dialect flexion deck of the default subject with the L4L5 disc runs in ccx 2.20 to
//! completion, with no ignored card or parameter, with its three frictionless contact pairs, and the
//! nucleus reaches the initial pressure in step 1; its pressure per increment goes to CSV.

use crate::common::ccx_or_skip;

use kdfem::anatomy::sn_djr::djr_flexion_history;
use kdfem::inp::{self, Dialect};
use kdfem::tissue::disc::mesh::MeshOptions;
use kdfem::tissue::disc::pressure::write_pressure_csv;
use kdfem::tissue::disc::DiscOptions;
use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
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
    let pairs = deck.cards.iter().filter(|c| c.keyword == "CONTACT PAIR").count();
    assert_eq!(pairs, 3, "ALL–annulus, PLL–L5, PLL–L4");
    // ccx reports the contact elements it generates: the pairs were active, not just read.
    assert!(run.log.contains("contact spring elements"), "{tail}");
    let csv = dir.path().join("np_pressure.csv");
    let rows = write_pressure_csv(&run.dat, &csv).unwrap();
    assert!(!rows.is_empty(), "no nucleus stresses in the .dat");
    for (t, p, _) in &rows {
        eprintln!("t = {t:6.3} s  nucleus pressure {p:.4} MPa");
    }
    let last_time = rows.last().unwrap().0;
    // Step 1 (1 s) + the motion (6 s of frames).
    assert!((last_time - 7.0).abs() < 1e-6, "the run stopped at t = {last_time}");
    // C3D8R nucleus: one integration point per element, all of them in every table.
    let n_np = model.mesh.parts.iter().filter(|p| **p == kdfem::tissue::disc::mesh::Part::Nucleus).count();
    assert!(rows.iter().all(|r| r.1.is_finite() && r.2 == n_np), "{rows:?}");
    // The independent figure: ccx's own mean nucleus pressure at the end of the initial step is the
    // target initial pressure (0.5 MPa, the documented default for DJR kinematics) within 3 %.
    let p0 = model.pressure_mpa;
    assert!((p0 - kdfem::tissue::disc::WILKE_STANDING_MPA).abs() < 1e-12);
    let step1 = rows.iter().find(|r| (r.0 - 1.0).abs() < 1e-9).expect("a stress table at the end of step 1");
    assert!((step1.1 - p0).abs() < 0.03 * p0, "step-1 nucleus pressure {} MPa, target {p0} MPa", step1.1);
    // The swelling ramps in: the pressure grows through step 1.
    let ramp: Vec<f64> = rows.iter().filter(|r| r.0 <= 1.0 + 1e-9).map(|r| r.1).collect();
    assert!(ramp.windows(2).all(|w| w[1] > w[0]), "{ramp:?}");
    // DJR kinematics rotate L4 about a joint inside the disc and carry no compression, so the nucleus
    // volume changes only to second order: the pressure stays within 10 % of p0 (Wilke's in vivo rise
    // with flexion comes with the muscles' compression, which the pipeline's ESN kinematics carry).
    assert!(rows.iter().filter(|r| r.0 > 1.0).all(|r| (r.1 - p0).abs() < 0.1 * p0), "{rows:?}");
    // The CSV holds the same rows.
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), rows.len() + 1);
    let row1: Vec<f64> = text
        .lines()
        .find(|l| l.split(',').nth(1).and_then(|t| t.parse::<f64>().ok()) == Some(1.0))
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((row1[2] - step1.1).abs() < 1e-12 && row1[3] as usize == n_np);
}

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
fn calculix_nucleus_swells_to_a_higher_initial_pressure() {
    let Some(ccx) = ccx_or_skip() else { return };
    // An ESN-like standing pressure above the default: step 1 only.
    let p0 = 1.0;
    let h = djr_flexion_history(0.0, -30.0, 5.0);
    let opts = TranslateOptions { dialect: Dialect::Calculix, ..Default::default() };
    let disc = DiscOptions {
        mesh: MeshOptions { refine: 1, ..Default::default() },
        pressure_mpa: Some(p0),
        ..Default::default()
    };
    let (mut deck, _) = translate_with_tissue(&h, &opts, &Tissue::L4L5Disc(disc)).unwrap();
    let end = deck.cards.iter().position(|c| c.keyword == "END STEP").unwrap();
    deck.cards.truncate(end + 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("disc_step1.inp");
    std::fs::write(&path, inp::write(&deck, Dialect::Calculix).unwrap()).unwrap();
    let run = kdfem::ccx::run(&ccx, &path).unwrap();
    assert!(run.ignored.is_empty() && run.errors.is_empty() && run.status == 0, "{:?} {:?}", run.ignored, run.errors);
    let rows = kdfem::tissue::disc::pressure::nucleus_pressure(&run.dat);
    let last = rows.last().expect("nucleus stresses");
    assert!((last.0 - 1.0).abs() < 1e-9, "step 1 stopped at {}", last.0);
    assert!((last.1 - p0).abs() < 0.03 * p0, "step-1 nucleus pressure {} MPa, target {p0} MPa", last.1);
}

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
fn ccx_calibration_swells_another_disc_to_its_initial_pressure() {
    let Some(ccx) = ccx_or_skip() else { return };
    // DJR kinematics on the earlier default skeleton (MyoTorso's neutral pose flexed 14.5°): a standing geometry
    // other than the default subject's (its L4L5 disc is 5.8 mm high, wedged 2.1°), so the shipped swelling curve
    // does not hold for it; the calibration measures its own.
    let dir = tempfile::tempdir().unwrap();
    let input = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/earlier_skeleton_flexion_djr.txt");
    let args = kdfem::commands::TranslateArgs {
        input,
        format: kdfem::msd_io::Format::Auto,
        mesh: vec![],
        stl_scale: 1000.0,
        dialect: Dialect::Calculix,
        axial: kdfem::translate::AxialDrive::Kinematic,
        output: dir.path().join("other.inp"),
    };
    let disc = DiscOptions { mesh: MeshOptions { refine: 1, ..Default::default() }, ..Default::default() };
    let (uncalibrated, _, model) = kdfem::commands::build_deck_with_tissue(&args, &Tissue::L4L5Disc(disc)).unwrap();
    // The heading's notes, each joined across its continuation lines.
    let heading = |d: &inp::Deck| {
        let text = inp::write(d, Dialect::Calculix).unwrap();
        let lines: Vec<String> = text.lines().skip(1).take_while(|l| !l.starts_with('*')).map(String::from).collect();
        inp::writer::heading::joined(&lines).join("\n")
    };
    assert!(heading(&uncalibrated).contains("not measured on this disc"), "{}", heading(&uncalibrated));
    let p0 = model.unwrap().pressure_mpa;
    let mut deck = uncalibrated.clone();
    let (strain, curve) =
        kdfem::tissue::disc::swelling::calibrate_with_ccx(&ccx, &mut deck, &args.output, p0, dir.path()).unwrap();
    assert!(curve.points.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1), "{curve:?}");
    assert!(heading(&deck).contains("measured on this deck"), "{}", heading(&deck));
    // The independent figure: ccx's own step-1 pressure on the calibrated deck is p0 within 3 % (the
    // interpolation between ramp points 0.004 of strain apart, and ccx's convergence tolerance).
    let end = deck.cards.iter().position(|c| c.keyword == "END STEP").unwrap();
    deck.cards.truncate(end + 1);
    let path = dir.path().join("calibrated_step1.inp");
    std::fs::write(&path, inp::write(&deck, Dialect::Calculix).unwrap()).unwrap();
    let run = kdfem::ccx::run(&ccx, &path).unwrap();
    assert!(run.errors.is_empty() && run.status == 0, "{:?}", run.errors);
    let last = *kdfem::tissue::disc::pressure::nucleus_pressure(&run.dat).last().expect("nucleus stresses");
    assert!((last.0 - 1.0).abs() < 1e-9, "step 1 stopped at {}", last.0);
    assert!(
        (last.1 - p0).abs() < 0.03 * p0,
        "step-1 nucleus pressure {} MPa, target {p0} MPa (strain {strain})",
        last.1
    );
    // Without the calibration the shipped curve misses it by more than that.
    let shipped = kdfem::tissue::disc::swelling::swelling_strain(p0);
    assert!((shipped - strain).abs() > 0.03 * strain, "shipped {shipped}, measured {strain}");
}
