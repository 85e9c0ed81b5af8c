//! Reduced FE solver on the default subject's L4L5 disc deck, side by side with ccx 2.20 on the same mesh.
//!
//! For each disc mesh refine level, the flexion history 0° → −30° in 1° frames (30 motion increments) is
//! translated to the calculix-dialect deck (as `tests/it/fe/ccx_crosscheck.rs` builds it) and to the abaqus-dialect
//! deck (as `tests/it/fe_adapter/deck_disc.rs`); our solver runs each through `fe::model_from_input` + `solve`, ccx runs
//! the calculix deck. What each solver models is printed (the adapter's `unmodelled` list): see docs/dev/benchmarking.md
//! "Disc benchmark".
//!
//! `cargo bench --bench fe_disc` runs the benchmark docs/dev/benchmarking.md reports: refine 1-4 (516 to 10,752 elements), the
//! calculix deck, the motion step in fixed one-frame increments (10 swelling + 30 motion increments), our solver
//! with the C3D8I solved as mean-dilatation C3D8 (with the modes the refine-4 swelling wanders and the motion
//! stops at -27°: docs/dev/benchmarking.md "C3D8I under large compression"), ccx with its own C3D8I. Env: FE_DISC_REFINE="1,2,3,4"
//! refine levels, FE_DISC_STEP_DEG=1 frame spacing, FE_DISC_DECKS="calculix" which decks our solver runs
//! ("calculix,abaqus" adds the full model), FE_DISC_CCX=0 to skip ccx, FE_DISC_CCX_THREADS=2,
//! FE_DISC_CCX_TIMEOUT=900 seconds, FE_DISC_ORDERING=auto|amd|nd|metis, FE_DISC_REUSE=1 (modified Newton),
//! FE_DISC_FACTOR_THREADS, FE_DISC_KRYLOV=10000 (free DOFs from which corrections are first solved by GMRES on
//! the last factorisation; 0 = off), FE_DISC_FRAME_INC=0 for the deck's own motion increments (0.1 s start,
//! 0.25 s cap: ≥ 120), FE_DISC_KEEP=dir to keep the decks and ccx's output, FE_DISC_MODES=1 to solve C3D8I with
//! its incompatible modes (as the ccx cross-check does), FE_DISC_ACTIVE_SET=0 without the contact active-set
//! correction, FE_DISC_EXTRAPOLATE=0 without the extrapolated start of load-only increments, FE_DISC_FORCE_TOL,
//! FE_DISC_CURVE=1 to print the nucleus curve, KDFEM_LOG=kdfem::profile=debug for the solver's time split.

use kdfem::anatomy::sn_djr::djr_flexion_history;
use kdfem::fe::{solve, Ordering, SolverOptions};
use kdfem::fe_adapter::{model_from_input, DeckOptions};
use kdfem::inp::{self, Dialect};
use kdfem::tissue::disc::mesh::MeshOptions;
use kdfem::tissue::disc::nucleus::{nucleus_pressure, nucleus_source};
use kdfem::tissue::disc::pressure::{nucleus_pressure as ccx_nucleus_pressure, NP_SET};
use kdfem::tissue::disc::DiscOptions;
use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// The deck with the data line of every `*STATIC` whose time period is `period` (the motion step) set to
/// 1 s increments, fixed; and whether there was one.
fn one_frame_increments(text: &str, period: f64) -> (String, bool) {
    let mut out = String::with_capacity(text.len());
    let mut after_static = false;
    let mut found = false;
    for line in text.lines() {
        let fields: Vec<f64> = line.split(',').filter_map(|f| f.trim().parse().ok()).collect();
        if after_static && fields.len() == 4 && (fields[1] - period).abs() < 1e-9 {
            out.push_str(&format!("1., {period}., 1.e-5, 1."));
            found = true;
        } else {
            out.push_str(line);
        }
        out.push('\n');
        after_static = line.trim().eq_ignore_ascii_case("*STATIC");
    }
    (out, found)
}

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// Our solve of one deck: prints elements, increments, iterations, time, factorisations and the nucleus curve ends.
fn ours(path: &Path, label: &str, refine: usize, ordering: Ordering) {
    let parsed = match inp::parse_file(path) {
        Ok(p) => p,
        Err(e) => return println!("fe_disc refine {refine} {label}: parse failed: {e}"),
    };
    // ccx 2.20 leaves *INITIAL CONDITIONS, TYPE=STRESS out on hyperelastic materials; match it on its deck.
    let np_hyperelastic = inp::resolve(&parsed).ok().is_some_and(|m| {
        let np = m.sections.iter().find(|s| s.elset == NP_SET).and_then(|s| s.material.clone()).unwrap_or_default();
        m.materials.get(&np).is_some_and(|m| m.options.iter().any(|o| o.keyword == "HYPERELASTIC"))
    });
    let deck_opts = DeckOptions {
        initial_stress: !(label == "calculix" && np_hyperelastic),
        incompatible_modes: std::env::var("FE_DISC_MODES").as_deref() == Ok("1"),
        ..Default::default()
    };
    let model = match model_from_input(&parsed, &deck_opts) {
        Ok(m) => m,
        Err(e) => return println!("fe_disc refine {refine} {label}: adapter failed: {e}"),
    };
    let source = nucleus_source(&model, NP_SET);
    let opts = SolverOptions {
        keep_fields: matches!(source, Some(kdfem::tissue::disc::nucleus::NucleusSource::Solid(_))),
        ordering,
        reuse_factorisation: std::env::var("FE_DISC_REUSE").as_deref() == Ok("1"),
        factor_threads: env("FE_DISC_FACTOR_THREADS", 0),
        krylov_min_dofs: env("FE_DISC_KRYLOV", SolverOptions::default().krylov_min_dofs),
        contact_active_set: std::env::var("FE_DISC_ACTIVE_SET").as_deref() != Ok("0"),
        extrapolate: std::env::var("FE_DISC_EXTRAPOLATE").as_deref() != Ok("0"),
        force_tol: env("FE_DISC_FORCE_TOL", SolverOptions::default().force_tol),
        ..Default::default()
    };
    let t = Instant::now();
    match solve(&model, &opts) {
        Ok(sol) => {
            let s = t.elapsed().as_secs_f64();
            let iters: usize = sol.increments.iter().map(|r| r.iterations).sum();
            let fact: usize = sol.linear.iter().map(|l| l.ldlt + l.lu).sum();
            let fact_s: f64 = sol.linear.iter().map(|l| l.ldlt_s + l.lu_s).sum();
            let fill = sol.linear.iter().map(|l| l.factor_nnz).max().unwrap_or(0);
            let krylov: usize = sol.linear.iter().map(|l| l.krylov).sum();
            let krylov_its: usize = sol.linear.iter().map(|l| l.krylov_its).sum();
            let p = source.as_ref().map(|src| nucleus_pressure(&model, &sol, src)).unwrap_or_default();
            println!(
                "fe_disc refine {refine} {label} ours: {} elements, {} nodes, {} increments, {iters} iterations, \
                 {fact} factorisations + {krylov} GMRES solves ({krylov_its} its) ({fact_s:.1} s, factor nnz {fill}, \
                 ordering {}): {s:.1} s; \
                 nucleus {:.4} → {:.4} MPa at t = {:.2}",
                model.elements.len(),
                model.nodes.len(),
                sol.increments.len(),
                sol.linear.iter().map(|l| l.ordering).collect::<Vec<_>>().join("+"),
                p.first().copied().unwrap_or(f64::NAN),
                p.last().copied().unwrap_or(f64::NAN),
                sol.increments.last().map(|r| r.total_time).unwrap_or(f64::NAN),
            );
            if std::env::var_os("FE_DISC_CURVE").is_some() {
                let curve: Vec<String> = p.iter().map(|v| format!("{v:.6}")).collect();
                println!("    nucleus curve (MPa): {}", curve.join(" "));
            }
            for n in &model.unmodelled {
                println!("    not modelled by ours ({label}): {n}");
            }
        }
        Err(e) => {
            println!("fe_disc refine {refine} {label} ours: failed after {:.1} s: {e}", t.elapsed().as_secs_f64())
        }
    }
}

/// ccx on the calculix deck (in its folder), with a wall-clock limit.
fn ccx(path: &Path, refine: usize) {
    let Some(ccx) = kdfem::ccx::find() else { return println!("fe_disc refine {refine} ccx: not installed") };
    let threads: usize = env("FE_DISC_CCX_THREADS", 2);
    let timeout: u64 = env("FE_DISC_CCX_TIMEOUT", 900);
    let dir = path.parent().unwrap_or(Path::new("."));
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("deck");
    let t = Instant::now();
    let out = Command::new("timeout")
        .arg(timeout.to_string())
        .arg(&ccx)
        .args(["-i", stem])
        .current_dir(dir)
        .env("OMP_NUM_THREADS", threads.to_string())
        .env("CCX_NPROC_EQUATION_SOLVER", threads.to_string())
        .output();
    let s = t.elapsed().as_secs_f64();
    let Ok(out) = out else { return println!("fe_disc refine {refine} ccx: cannot start") };
    let log = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let dat = std::fs::read_to_string(dir.join(format!("{stem}.dat"))).unwrap_or_default();
    let p = ccx_nucleus_pressure(&dat);
    let incs = log.matches("increment ").count().max(log.matches(" increment").count());
    let errors: Vec<&str> = log.lines().filter(|l| l.contains("*ERROR")).take(3).collect();
    println!(
        "fe_disc refine {refine} ccx ({threads} threads): exit {:?} after {s:.1} s, {} pressure rows, last t = {:.2} \
         ({:.4} MPa), ~{incs} increment lines{}",
        out.status.code(),
        p.len(),
        p.last().map(|r| r.0).unwrap_or(f64::NAN),
        p.last().map(|r| r.1).unwrap_or(f64::NAN),
        if errors.is_empty() { String::new() } else { format!(", errors: {errors:?}") }
    );
}

fn main() {
    kdfem::init_logging();
    let refines = std::env::var("FE_DISC_REFINE").unwrap_or_else(|_| "1,2,3,4".into());
    let step_deg: f64 = env("FE_DISC_STEP_DEG", 1.0);
    let decks = std::env::var("FE_DISC_DECKS").unwrap_or_else(|_| "calculix".into());
    let run_ccx = std::env::var("FE_DISC_CCX").as_deref() != Ok("0");
    let frame_inc = std::env::var("FE_DISC_FRAME_INC").as_deref() != Ok("0");
    let ordering = match std::env::var("FE_DISC_ORDERING").as_deref() {
        Ok("amd") => Ordering::Amd,
        Ok("nd") => Ordering::NestedDissection,
        Ok("metis") => Ordering::Metis,
        _ => Ordering::Auto,
    };
    let tmp = tempfile::tempdir().expect("a temporary folder");
    let keep = std::env::var("FE_DISC_KEEP").ok();
    let dir = keep.as_deref().map(Path::new).unwrap_or(tmp.path());
    let h = djr_flexion_history(0.0, -30.0, step_deg);
    for refine in refines.split(',').filter_map(|r| r.trim().parse::<usize>().ok()) {
        let disc = DiscOptions { mesh: MeshOptions { refine, ..Default::default() }, ..Default::default() };
        for (label, dialect) in [("calculix", Dialect::Calculix), ("abaqus", Dialect::Abaqus)] {
            let needed = decks.contains(label) || (label == "calculix" && run_ccx);
            if !needed {
                continue;
            }
            let opts = TranslateOptions { dialect, ..Default::default() };
            let deck = match translate_with_tissue(&h, &opts, &Tissue::L4L5Disc(disc)) {
                Ok((d, _)) => d,
                Err(e) => {
                    println!("fe_disc refine {refine} {label}: translate failed: {e}");
                    continue;
                }
            };
            let path = dir.join(format!("disc_r{refine}_{label}.inp"));
            // The motion step in fixed 1-frame increments (30) for both solvers, unless FE_DISC_FRAME_INC=0 keeps
            // the deck's 0.1 s start and 0.25 s cap (≥ 120 increments).
            let text = inp::write(&deck, dialect).map(|t| {
                if !frame_inc {
                    return t;
                }
                let period = (30.0 / step_deg).round();
                let (t, found) = one_frame_increments(&t, period);
                if !found {
                    println!(
                        "fe_disc refine {refine} {label}: no motion *STATIC of period {period}, increments unchanged"
                    );
                }
                t
            });
            if let Err(e) = text.map(|t| std::fs::write(&path, t)) {
                println!("fe_disc refine {refine} {label}: cannot write the deck: {e}");
                continue;
            }
            if decks.contains(label) {
                ours(&path, label, refine, ordering);
            }
            if label == "calculix" && run_ccx {
                ccx(&path, refine);
            }
        }
    }
}
