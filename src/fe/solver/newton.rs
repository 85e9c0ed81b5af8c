//! Newton iterations of one increment: the error measure, modified Newton's reuse of a factorisation, inexact
//! Newton's forcing terms, the contact active-set correction and the backtracking line search.

use super::assemble::{error_measure, free_rhs, worst_index, worst_node};
use super::increments::symmetric;
use super::state::apply;
use super::terms::contact::relinearise_closures;
use super::{assemble_system as assemble, Assembled, Assembly, Prepared, SolverOptions, State, System};
use crate::fe::model::Step;
use crate::linalg::SolveParams;

/// Why an increment's Newton iterations failed, and where.
pub(super) struct Failure {
    /// What went wrong.
    pub reason: String,
    /// Free-residual norm at the failure.
    pub residual: f64,
    /// Its tolerance.
    pub tolerance: f64,
    /// Label of the node with the largest residual (or of the inverted element's first node).
    pub worst_node: u64,
    /// Label of the inverted element, if one inverted.
    pub worst_element: Option<u64>,
}

/// Newton iterations of one increment; on success returns the converged assembly and the iteration count.
#[allow(clippy::too_many_arguments)]
pub(super) fn newton(
    prep: &Prepared,
    opts: &SolverOptions,
    step: &Step,
    sys: &mut System,
    st: &mut State,
    v_target: &[f64],
    start: Option<Assembled>,
) -> Result<(Assembled, usize), Failure> {
    let label = |ei: usize| prep.model.elements[ei].label;
    let inverted = |ei: usize| Failure {
        reason: format!("element {} inverted (J ≤ 0)", label(ei)),
        residual: f64::NAN,
        tolerance: f64::NAN,
        worst_node: prep.model.elements[ei].nodes.first().map(|&n| prep.model.node_label(n)).unwrap_or(0),
        worst_element: Some(label(ei)),
    };
    let mut a = match start {
        Some(a) => a,
        None => assemble(prep, step, sys, st, v_target, Assembly::Full).map_err(inverted)?,
    };
    let mut frozen = opts.reuse_factorisation && sys.pattern.can_resolve();
    let mut active_set = opts.contact_active_set && !prep.model.contacts.is_empty();
    let mut stalled = 0;
    let (mut rn_prev, mut eta_prev): (Option<f64>, f64) = (None, 0.0);
    for it in 0..=opts.max_iterations {
        let (err, rn, tol) = error_measure(prep, opts, sys, &a);
        log::debug!("  it {it}: err {err:.3e} r {rn:.3e} tol {tol:.3e}");
        if !err.is_finite() {
            return Err(Failure {
                reason: "non-finite residual".into(),
                residual: rn,
                tolerance: tol,
                worst_node: worst_node(prep, sys, &a),
                worst_element: None,
            });
        }
        if err <= 1.0 {
            return Ok((a, it));
        }
        if it == opts.max_iterations {
            return Err(Failure {
                reason: format!("{} iterations without convergence", opts.max_iterations),
                residual: rn,
                tolerance: tol,
                worst_node: worst_node(prep, sys, &a),
                worst_element: None,
            });
        }
        let mut rhs = free_rhs(sys, &a);
        // Modified Newton: while the last factorisation still contracts the error fast, reuse it (a
        // back-substitution instead of a factorisation); otherwise refactorise at the current state.
        if frozen {
            let mut b = rhs.clone();
            if sys.pattern.resolve(&mut b).is_ok() {
                let base = st.clone();
                apply(prep, sys, st, &base, &b, 1.0, &a);
                if let Ok(trial) = assemble(prep, step, sys, st, v_target, Assembly::Full) {
                    let (e2, _, _) = error_measure(prep, opts, sys, &trial);
                    if e2 < err {
                        frozen = e2 < 0.25 * err;
                        sys.recycle(std::mem::replace(&mut a, trial));
                        continue;
                    }
                    sys.recycle(trial);
                }
                *st = base;
            }
        }
        frozen = opts.reuse_factorisation;
        // A line-search trial was assembled without the tangent: this iteration needs it.
        if !a.tangent {
            let full = assemble(prep, step, sys, st, v_target, Assembly::Full).map_err(inverted)?;
            sys.recycle(std::mem::replace(&mut a, full));
        }
        let mut values = std::mem::take(&mut a.values);
        if opts.inexact_newton {
            eta_prev = forcing_term(rn, rn_prev, eta_prev, tol);
        }
        let params = SolveParams::inexact(symmetric(prep, step), eta_prev);
        rn_prev = Some(rn);
        let mut solved = sys.pattern.solve(&values, &mut rhs, params).map(|()| 0);
        if solved.is_ok() && active_set {
            solved = relinearise_closures(prep, sys, st, &a, rn, &mut values, &mut rhs, params);
        }
        let forced = *solved.as_ref().unwrap_or(&0);
        sys.give(values);
        solved.map_err(|e| Failure {
            reason: e.to_string(),
            residual: rn,
            tolerance: tol,
            worst_node: worst_node(prep, sys, &a),
            worst_element: None,
        })?;
        let base = st.clone();
        let (best, last_bad) = line_search(prep, opts, step, sys, (&base, st), v_target, (&rhs, &a), err);
        match best {
            Some((_, sl, trial)) => {
                if log::log_enabled!(log::Level::Debug) {
                    let g = worst_index(sys, &trial);
                    let (xg, wn) = (prep.model.nodes[g], prep.model.node_label(g));
                    let rr: f64 = (0..3).map(|i| trial.r[3 * g + i].powi(2)).sum::<f64>().sqrt();
                    log::debug!("    sl {sl} worst {wn} at {:.1} {:.1} {:.1} |r| {rr:.3e}", xg[0], xg[1], xg[2]);
                }
                // A predicted active set that the line search cuts to a short step iteration after iteration
                // is wrong (the slaves it closes stay open): on the refine-4 disc the same 36 PLL slaves were
                // predicted at every iteration and Newton crept on at 1/16 steps until the increment was cut.
                // After a few such iterations in a row, plain Newton for the rest of the increment. (One short
                // step is no sign: the first iterations of a load step often need the prediction to keep an
                // element from inverting.)
                stalled = if forced > 0 && sl <= SHORT_STEP { stalled + 1 } else { 0 };
                if active_set && stalled >= STALLED_PREDICTIONS {
                    active_set = false;
                    log::debug!("    active-set prediction off for this increment ({stalled} short steps in a row)");
                }
                apply(prep, sys, st, &base, &rhs, sl, &a);
                sys.recycle(std::mem::replace(&mut a, trial));
            }
            None => {
                return Err(match last_bad {
                    Some(ei) => inverted(ei),
                    None => Failure {
                        reason: "non-finite residual at every line-search step".into(),
                        residual: rn,
                        tolerance: tol,
                        worst_node: worst_node(prep, sys, &a),
                        worst_element: None,
                    },
                })
            }
        }
    }
    unreachable!("the loop returns at max_iterations")
}

/// Backtracking along the Newton correction `dx` from `base` (assembly `a`, error `err`): halves the step until
/// the error falls by the Armijo factor, at most five trials (one without line search). Returns the best trial
/// (error, step length, its residual-only assembly) and the last element that inverted, if any. `st` is left at
/// the last trial.
#[allow(clippy::too_many_arguments)]
fn line_search(
    prep: &Prepared,
    opts: &SolverOptions,
    step: &Step,
    sys: &System,
    (base, st): (&State, &mut State),
    v_target: &[f64],
    (dx, a): (&[f64], &Assembled),
    err: f64,
) -> (Option<(f64, f64, Assembled)>, Option<usize>) {
    let mut best: Option<(f64, f64, Assembled)> = None;
    let mut last_bad = None;
    let mut step_len = 1.0;
    for _ in 0..if opts.line_search { 5 } else { 1 } {
        apply(prep, sys, st, base, dx, step_len, a);
        // Without the tangent: most trials end the increment or are rejected; the one Newton goes on from
        // gets its tangent at the top of the next iteration.
        match assemble(prep, step, sys, st, v_target, Assembly::Residual) {
            Ok(trial) => {
                let (e2, _, _) = error_measure(prep, opts, sys, &trial);
                // A non-finite trial (an overflowing fibre exponential far along the step) is never kept:
                // as the first trial it would become `best`, and no shorter step could replace it.
                let e2 = if e2.is_finite() { e2 } else { f64::INFINITY };
                log::debug!("      trial {step_len}: err {e2:.3e}");
                let better = e2.is_finite() && best.as_ref().map(|b| e2 < b.0).unwrap_or(true);
                if better {
                    if let Some((_, _, old)) = best.replace((e2, step_len, trial)) {
                        sys.recycle(old);
                    }
                } else {
                    sys.recycle(trial);
                }
                if e2 < (1.0 - 1e-4 * step_len) * err {
                    break;
                }
            }
            Err(ei) => last_bad = Some(ei),
        }
        step_len *= 0.5;
    }
    (best, last_bad)
}

/// Longest line-search step that counts as a failed active-set prediction.
const SHORT_STEP: f64 = 0.125;

/// Failed active-set predictions in a row after which an increment goes on without them.
const STALLED_PREDICTIONS: usize = 3;

/// Share of the force tolerance the first correction's linear residual may take.
const FIRST_SHARE: f64 = 0.1;

/// Loosest relative residual an inexact Newton correction is solved to.
const ETA_MAX: f64 = 1e-2;

/// Relative linear residual for the next Newton correction (inexact Newton, Eisenstat and Walker's second
/// forcing term 0.9 (‖r_k‖/‖r_k−1‖)² with their safeguard): loose while the nonlinear iteration contracts
/// slowly, tight once it converges quadratically, never tighter than needed to bring the residual to half the
/// tolerance `tol`; for the first correction of an increment (`rn_prev` none) the linear residual is a tenth of
/// the tolerance (Eisenstat and Walker's 1e-2 there cost the motion increments an extra iteration: the
/// corrected state's nonlinear residual is already about half the tolerance). A direct solve is exact
/// regardless.
pub(super) fn forcing_term(rn: f64, rn_prev: Option<f64>, eta_prev: f64, tol: f64) -> f64 {
    let Some(p) = rn_prev.filter(|p| *p > 0.0) else { return FIRST_SHARE * tol / rn.max(1e-300) };
    let mut eta = 0.9 * (rn / p).powi(2);
    if 0.9 * eta_prev * eta_prev > 0.1 {
        eta = eta.max(0.9 * eta_prev * eta_prev);
    }
    eta.min(ETA_MAX).max(0.5 * tol / rn.max(1e-300))
}
