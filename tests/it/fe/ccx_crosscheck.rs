//! Cross-check of the reduced FE solver against CalculiX: the calculix-dialect L4L5 flexion deck (coarse
//! disc mesh, 5° frames) is run in ccx 2.20 and, through the deck adapter, in our solver configured to the same
//! model (ccx's neo-Hooke + ELASTIC_FIBER annulus, solid nearly incompressible nucleus pressurised in step 1
//! by the deck's thermal swelling with ccx's thermal kinematics `ThermalRule::Ccx`, the frictionless LINEAR
//! penalty contact pairs, C3D8I as ccx builds it). The nucleus mean pressure histories must agree within 10 %
//! at every increment, the bound (docs/dev/verification.md "Cross-check against CalculiX" has the numbers: 2.6 % at
//! worst).

use crate::common::ccx_or_skip;

use kdfem::anatomy::sn_djr::djr_flexion_history;
use kdfem::fe::{solve, SolverOptions, ThermalRule};
use kdfem::fe_adapter::{model_from_input, DeckOptions};
use kdfem::inp::{self, Dialect};
use kdfem::tissue::disc::mesh::MeshOptions;
use kdfem::tissue::disc::nucleus::{element_pressures, nucleus_pressure, nucleus_source, NucleusSource};
use kdfem::tissue::disc::pressure::{nucleus_pressure as ccx_nucleus_pressure, NP_SET};
use kdfem::tissue::disc::DiscOptions;
use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};

/// Piecewise-linear interpolation of (t, p) samples at t, constant beyond the ends.
fn at(samples: &[(f64, f64)], t: f64) -> f64 {
    kdfem::fe::Amplitude { points: samples.to_vec(), total_time: false }.at(t)
}

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
fn nucleus_pressure_history_matches_ccx_within_10_percent() {
    let Some(ccx) = ccx_or_skip() else { return };
    let h = djr_flexion_history(0.0, -30.0, 5.0);
    // KDFEM_XC_REFINE runs the same comparison on a finer disc mesh (mesh-convergence study, docs/dev/verification.md).
    let refine = std::env::var("KDFEM_XC_REFINE").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    compare_with_ccx(&ccx, &h, refine, "crosscheck");
}

/// Run the calculix disc deck of `h` in ccx and in our solver; assert ccx ran to the end and the nucleus
/// pressures agree within 10 % (the bound: the same model, two solvers) at every ccx increment.
fn compare_with_ccx(ccx: &std::path::Path, h: &kdfem::kinematics::VksHistory, refine: usize, name: &str) {
    // Frames 1 s apart.
    assert!(h.times.windows(2).all(|w| (w[1] - w[0] - 1.0).abs() < 1e-9));
    let opts = TranslateOptions { dialect: Dialect::Calculix, ..Default::default() };
    let disc = DiscOptions { mesh: MeshOptions { refine, ..Default::default() }, ..Default::default() };
    let (mut deck, _) = translate_with_tissue(h, &opts, &Tissue::L4L5Disc(disc)).unwrap();
    // The deck caps ccx's motion increments at a twentieth of a frame (docs/theory/disc.md: the pipeline's ESN
    // flexion needs it); on this DJR deck ccx also runs to the end with a quarter, where our solver takes a
    // tenth of the increments, so the solver comparison keeps the quarter.
    let step2 = deck.cards.iter().rposition(|c| c.keyword == "STATIC").unwrap();
    let mut c = kdfem::inp::Card::new("STATIC");
    c.params = deck.cards[step2].params.clone();
    deck.cards[step2] = c.line(["0.01", &format!("{}", h.times.last().unwrap() - h.times[0]), "1.e-5", "0.25"]);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{name}.inp"));
    std::fs::write(&path, inp::write(&deck, Dialect::Calculix).unwrap()).unwrap();
    let period = h.times.last().unwrap() - h.times.first().unwrap();

    let t0 = std::time::Instant::now();
    let run = kdfem::ccx::run(ccx, &path).unwrap();
    let t_ccx = t0.elapsed().as_secs_f64();
    // On the finer meshes ccx stops early (`umat_elastic_fiber`); the study then compares what it wrote.
    if refine == 1 {
        assert!(run.errors.is_empty() && run.status == 0, "ccx failed ({}): {:?}", run.status, run.errors);
    } else if run.status != 0 {
        eprintln!("ccx stopped ({}): {:?}; comparing the increments it wrote", run.status, run.errors);
    }
    let theirs: Vec<(f64, f64)> = ccx_nucleus_pressure(&run.dat).iter().map(|r| (r.0, r.1)).collect();
    assert!(theirs.len() >= 6 || refine != 1, "too few ccx increments: {theirs:?}");
    if refine == 1 {
        let last = theirs.last().map_or(0.0, |r| r.0);
        assert!((last - (1.0 + period)).abs() < 1e-6, "ccx stopped at t = {last} of {}", 1.0 + period);
    }

    let parsed = inp::parse_file(&path).unwrap();
    // ccx 2.20 applies *INITIAL CONDITIONS, TYPE=STRESS to its linear materials but not to hyperelastic ones.
    let np_hyperelastic = {
        let m = inp::resolve(&parsed).unwrap();
        let np = m.sections.iter().find(|s| s.elset == NP_SET).and_then(|s| s.material.clone()).unwrap_or_default();
        m.materials.get(&np).is_some_and(|m| m.options.iter().any(|o| o.keyword == "HYPERELASTIC"))
    };
    let model = model_from_input(
        &parsed,
        &DeckOptions { initial_stress: !np_hyperelastic, thermal: ThermalRule::Ccx, ..Default::default() },
    )
    .unwrap();
    let source = nucleus_source(&model, NP_SET).expect("a nucleus");
    assert!(matches!(source, NucleusSource::Solid(_)), "the calculix deck has a solid nucleus: {source:?}");
    let t1 = std::time::Instant::now();
    let sol = solve(&model, &SolverOptions { keep_fields: true, ..Default::default() }).unwrap();
    let t_ours = t1.elapsed().as_secs_f64();
    // ccx's figure is the plain mean over the nucleus integration points, one per C3D8R element: the same
    // mean over our nucleus elements (each element's own mean pressure).
    let NucleusSource::Solid(set) = source else { unreachable!() };
    let np = &model.element_sets[set].elements;
    let p: Vec<f64> = (0..sol.increments.len())
        .map(|i| {
            let (u, t) = (&sol.fields[i], &sol.temperatures[i]);
            let each = element_pressures(&model, u, t, np);
            each.iter().map(|(_, p)| p).sum::<f64>() / each.len() as f64
        })
        .collect();
    let weighted = nucleus_pressure(&model, &sol, &source);
    let ours: Vec<(f64, f64)> = sol.increments.iter().zip(&p).map(|(r, p)| (r.total_time, *p)).collect();
    let ours_w: Vec<(f64, f64)> = sol.increments.iter().zip(&weighted).map(|(r, p)| (r.total_time, *p)).collect();

    eprintln!("not modelled: {:#?}", model.unmodelled);
    eprintln!("ccx {t_ccx:.1} s ({} incs), ours {t_ours:.1} s ({} incs)", theirs.len(), ours.len());
    let scale = theirs.iter().fold(0.0f64, |m, s| m.max(s.1.abs()));
    assert!(scale > 0.0, "ccx's nucleus pressure stays zero");
    // Step 1 (1 s) swells the nucleus between the held vertebrae; then the motion's frames.
    let (mut worst_swell, mut worst_all) = (0.0f64, 0.0f64);
    for &(t, pc) in &theirs {
        let (po, pw) = (at(&ours, t), at(&ours_w, t));
        let rel = (po - pc) / pc.abs().max(0.1 * scale);
        eprintln!("t = {t:6.3}  ccx {pc:+.5}  ours {po:+.5} ({:+5.1} %)  volume-weighted {pw:+.5}  MPa", 100.0 * rel);
        if t <= 1.0 + 1e-9 {
            worst_swell = worst_swell.max(rel.abs());
        }
        worst_all = worst_all.max(rel.abs());
    }
    eprintln!("worst: {:.1} % in the swelling step, {:.1} % overall", 100.0 * worst_swell, 100.0 * worst_all);
    assert!(worst_all <= 0.10, "nucleus pressure differs from ccx by {:.1} % (issue: 10 %)", 100.0 * worst_all);
}
