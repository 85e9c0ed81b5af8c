//! Increment control of one step (growth after easy increments, cutbacks after failed ones) and the results
//! recorded per converged increment.

use super::newton::{newton, Failure};
use super::predict::{extrapolate, load_only, predict};
use super::state::{impose, ramp, rigid_translation};
use super::terms::contact::{hold_facets, overslid, pair_results};
use super::terms::damping::{motion_norm, strain_energy, Damping};
use super::terms::TERMS;
use super::{
    log_strain_extremes, positions, Assembled, Drivers, Prepared, Progress, SolverOptions, State, System, NONE,
};
use crate::fe::cavity;
use crate::fe::error::FeError;
use crate::fe::model::Step;
use crate::fe::results::{CavityResult, IncrementResult, RigidReaction, SetStrain, Solution, StabilisedStep};

/// Where a step sits in the whole analysis (for progress reports).
pub(super) struct Clock {
    /// Total time at the step's start.
    pub total0: f64,
    /// Sum of all step durations.
    pub total_duration: f64,
    /// Number of steps.
    pub steps: usize,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn run_step(
    prep: &Prepared,
    opts: &SolverOptions,
    si: usize,
    step: &Step,
    d: &Drivers,
    mut sys: System,
    st: &mut State,
    sol: &mut Solution,
    clock: &Clock,
    progress: &mut dyn FnMut(&Progress),
) -> Result<System, FeError> {
    let total0 = clock.total0;
    let mut t = 0.0;
    let mut dt = step.initial_increment.min(step.duration).max(step.min_increment);
    let mut inc = 0;
    // The converged assembly at `st` (the predictor of the next increment starts from it).
    let mut last: Option<Assembled> = None;
    let mut last_iters = 0;
    // The displacements before the last converged increment and that increment's length (extrapolation).
    let mut before: Option<(Vec<f64>, f64)> = None;
    sys.damping = Damping::default();
    let energy0 = step.stabilize.map(|_| strain_energy(prep, st));
    while t < step.duration * (1.0 - 1e-12) {
        let t_new = (t + dt).min(step.duration);
        let dt_now = t_new - t;
        let saved = st.clone();
        hold_facets(prep, &mut sys, &saved.u);
        if step.stabilize.is_some() {
            sys.damping.u0.clone_from(&saved.u);
            sys.damping.dt = dt_now;
        }
        impose(prep, step, d, t_new, total0 + t_new, st);
        let s = ramp(step, t_new);
        let v_target: Vec<f64> = d.vol_ctrl.iter().map(|v| v.map(|(a, b)| a + s * (b - a)).unwrap_or(0.0)).collect();
        // The factorisation left by the previous increment is a usable predictor tangent only if Newton made it
        // there (after a 0-iteration increment it is older, from a less deformed state).
        let frozen = last.as_ref().filter(|_| last_iters > 0);
        let start = match before.as_ref() {
            Some((u_prev, dt_prev)) if opts.extrapolate && load_only(&saved, st, &v_target) => {
                extrapolate(prep, opts, step, &sys, (u_prev, &saved.u, dt_now / dt_prev), st, &v_target)
            }
            _ => {
                // The last increment's change, rescaled, as the predictor's first guess (the prescribed motion
                // advances steadily, so the linear response changes little between increments).
                let guess = before.as_ref().filter(|_| opts.extrapolate).map(|(u_prev, dt_prev)| {
                    let rho = dt_now / dt_prev;
                    let mut x0 = vec![0.0; sys.pattern.dim()];
                    for (g, &e) in sys.eq.iter().enumerate() {
                        if e != NONE {
                            x0[e] = rho * (saved.u[g] - u_prev[g]);
                        }
                    }
                    x0
                });
                predict(prep, step, &mut sys, &saved, st, &v_target, frozen, guess.as_deref())
            }
        };
        let report = |inc: usize, t: f64, iterations: usize, cutback: bool| Progress {
            step: si + 1,
            steps: clock.steps,
            step_name: &step.name,
            increment: inc,
            time: t,
            duration: step.duration,
            total_time: total0 + t,
            total_duration: clock.total_duration,
            iterations,
            cutback,
        };
        let solved = newton(prep, opts, step, &mut sys, st, &v_target, start).and_then(|(a, iters)| {
            match overslid(prep, &sys, &st.u).filter(|_| dt > step.min_increment * (1.0 + 1e-9)) {
                Some((s, out)) => Err(Failure {
                    reason: format!(
                        "contact slave {} slid {out:.2} of a facet beyond the facet it held",
                        prep.model.node_label(s)
                    ),
                    residual: f64::NAN,
                    tolerance: f64::NAN,
                    worst_node: prep.model.node_label(s),
                    worst_element: None,
                }),
                None => Ok((a, iters)),
            }
        });
        match solved {
            Ok((a, iters)) => {
                inc += 1;
                t = t_new;
                // Once per element and increment: an element is in several sets, and the eigenvalues were
                // 10 % of a disc solve.
                let (strains, abs): (Vec<f64>, Vec<f64>) = a.c_mean.iter().map(log_strain_extremes).unzip();
                let per_element = (strains.as_slice(), abs.as_slice());
                sol.increments.push(record(prep, &sys, si, step, (inc, t, total0 + t, iters), st, &a, per_element));
                if opts.keep_fields {
                    sol.fields.push(st.u.chunks(3).map(|c| [c[0], c[1], c[2]]).collect());
                    sol.element_strains.push(strains);
                    sol.temperatures.push(st.temp.clone());
                }
                if let Some(old) = last.replace(a) {
                    sys.recycle(old);
                }
                if let (Some(fraction), Some(e0)) = (step.stabilize, energy0) {
                    stabilise(prep, &mut sys, st, fraction, e0);
                }
                before = Some((saved.u, dt_now));
                last_iters = iters;
                progress(&report(inc, t, iters, false));
                if iters <= 4 {
                    dt = (dt * 1.5).min(step.max_increment);
                }
            }
            Err(f) => {
                *st = saved;
                // The factorisation left behind belongs to a failed iterate: not a predictor for the retry.
                sys.pattern.forget();
                progress(&report(inc, t, opts.max_iterations, true));
                if dt <= step.min_increment * (1.0 + 1e-9) {
                    return Err(FeError::Diverged {
                        step: si + 1,
                        step_name: step.name.clone(),
                        increment: inc + 1,
                        time: t,
                        dt,
                        reason: f.reason,
                        residual: f.residual,
                        tolerance: f.tolerance,
                        worst_node: f.worst_node,
                        worst_element: f.worst_element,
                    });
                }
                log::debug!("increment at t = {t:.6} + {dt_now:.3e} cut back: {}", f.reason);
                dt = (dt * opts.cutback).max(step.min_increment);
            }
        }
    }
    if let Some(e0) = energy0 {
        sol.stabilised.push(StabilisedStep {
            step: si + 1,
            factor: sys.damping.factor,
            dissipated: sys.damping.dissipated,
            strain_energy: strain_energy(prep, st) - e0,
        });
    }
    Ok(sys)
}

/// After a converged increment of a stabilised step: the first calibrates the damping factor (so that it would
/// have dissipated `fraction` of the strain energy that increment stored, `e0` the step's initial energy); later
/// ones add their dissipated energy.
fn stabilise(prep: &Prepared, sys: &mut System, st: &State, fraction: f64, e0: f64) {
    let d = &sys.damping;
    let motion = motion_norm(prep, sys, &st.u, &d.u0);
    if d.factor > 0.0 {
        sys.damping.dissipated += d.factor * motion / d.dt;
    } else if motion > 0.0 {
        let stored = (strain_energy(prep, st) - e0).abs();
        sys.damping.factor = fraction * stored * d.dt / motion;
        log::debug!("stabilisation: damping factor {:.4e} from {stored:.4e} N·mm stored", sys.damping.factor);
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn record(
    prep: &Prepared,
    sys: &System,
    si: usize,
    step: &Step,
    (inc, t, total, iterations): (usize, f64, f64, usize),
    st: &State,
    a: &Assembled,
    per_element: (&[f64], &[f64]),
) -> IncrementResult {
    let m = prep.model;
    let x = positions(m, &st.u);
    let cavities = m
        .cavities
        .iter()
        .enumerate()
        .map(|(c, cav)| CavityResult {
            name: cav.name.clone(),
            pressure: st.p[c],
            volume: cavity::volume(&x, &cav.faces),
        })
        .collect();
    let reactions = m
        .rigid_bodies
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let t = rigid_translation(prep, st, b);
            let xr = [body.ref_point[0] + t[0], body.ref_point[1] + t[1], body.ref_point[2] + t[2]];
            let mut f = [0.0; 3];
            let mut mo = [0.0; 3];
            for &n in &body.nodes {
                let rn = [a.r[3 * n], a.r[3 * n + 1], a.r[3 * n + 2]];
                let arm: [f64; 3] = std::array::from_fn(|i| x[n][i] - xr[i]);
                let c = cavity::cross(&arm, &rn);
                for i in 0..3 {
                    f[i] += rn[i];
                    mo[i] += c[i];
                }
            }
            RigidReaction { name: body.name.clone(), force: f, moment: mo }
        })
        .collect();
    let (max, abs) = per_element;
    let of = |name: &str, elements: &mut dyn Iterator<Item = usize>| {
        let (mx, ab): (Vec<f64>, Vec<f64>) = elements.filter(|&e| e < max.len()).map(|e| (max[e], abs[e])).unzip();
        SetStrain::of(name, &mx, &ab)
    };
    let mut strains: Vec<SetStrain> =
        m.element_sets.iter().map(|s| of(&s.name, &mut s.elements.iter().copied())).collect();
    if strains.is_empty() && !a.c_mean.is_empty() {
        strains.push(of("ALL", &mut (0..a.c_mean.len())));
    }
    IncrementResult {
        step: si + 1,
        step_name: step.name.clone(),
        increment: inc,
        time: t,
        total_time: total,
        iterations,
        cavities,
        reactions,
        strains,
        contacts: pair_results(prep, sys, &x),
    }
}

/// Whether the step's tangent is symmetric (every term's is, and not ccx's thermal rule), so LDLᵀ applies.
pub(super) fn symmetric(prep: &Prepared, step: &Step) -> bool {
    !prep.unsymmetric && TERMS.iter().all(|t| t.symmetric(step))
}
