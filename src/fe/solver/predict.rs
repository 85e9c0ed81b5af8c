//! The start of an increment: the consistent predictor (the prescribed increment spread into the free DOFs
//! through the last tangent) or, for load-only increments, the linear extrapolation of the last two.

use super::assemble::{error_measure, free_rhs};
use super::increments::symmetric;
use super::state::{move_free_rigid, recover_modes};
use super::{assemble_system as assemble, positions, thermal_strains, Assembled, Assembly, Prepared, SolverOptions};
use super::{State, System, NONE};
use crate::fe::cavity;
use crate::fe::condense::{self, RECOVERY};
use crate::fe::element::{self, MAX_NODES};
use crate::fe::model::Step;
use crate::linalg::SolveParams;

/// Consistent predictor: linearise about the last converged state so the prescribed increment spreads into the
/// free DOFs (K_ff Δu_f = −r_f − K_fp Δu_p) instead of concentrating in the boundary layer of elements.
/// `st` holds the imposed values on entry; it is left unchanged if the predictor fails or inverts an element.
/// `last` is the converged assembly at `old`: when nothing but prescribed motions changed since, its residual
/// and the last factorisation (a tangent from the end of the previous increment) are reused, which saves an
/// assembly and a factorisation per increment. Returns the assembly at the predicted state for Newton.
#[allow(clippy::too_many_arguments)]
pub(super) fn predict(
    prep: &Prepared,
    step: &Step,
    sys: &mut System,
    old: &State,
    st: &mut State,
    v_target: &[f64],
    last: Option<&Assembled>,
    guess: Option<&[f64]>,
) -> Option<Assembled> {
    let mut base = old.clone();
    base.p = st.p.clone();
    base.temp = st.temp.clone();
    base.pressure = st.pressure.clone();
    if load_only(old, st, v_target) {
        return None;
    }
    let du: Vec<f64> = st.u.iter().zip(&old.u).map(|(n, o)| n - o).collect();
    let frozen = step.pressures.is_empty() && base.p == old.p && base.temp == old.temp;
    let mut rhs = None;
    if let (true, Some(a)) = (frozen, last) {
        let mut b = predictor_rhs(prep, sys, a, &base, &du, v_target)?;
        if sys.pattern.solve_from(None, &mut b, guess.unwrap_or(&[]), SolveParams::exact(true)).is_ok() {
            rhs = Some(b);
        }
    }
    // The assembly the predictor linearised (its recovery data gives the condensed modes).
    let mut fresh = None;
    let rhs = match rhs {
        Some(b) => b,
        None => {
            let a = assemble(prep, step, sys, &base, v_target, Assembly::Full).ok()?;
            let mut b = predictor_rhs(prep, sys, &a, &base, &du, v_target);
            let params = SolveParams::exact(symmetric(prep, step));
            let solved = b
                .as_mut()
                .is_some_and(|b| sys.pattern.solve_from(Some(&a.values), b, guess.unwrap_or(&[]), params).is_ok());
            fresh = Some(a);
            match (solved, b) {
                (true, Some(b)) => b,
                _ => {
                    fresh.into_iter().for_each(|a| sys.recycle(a));
                    return None;
                }
            }
        }
    };
    let mut trial = st.clone();
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            trial.u[g] = old.u[g] + rhs[e];
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            trial.p[c] = old.p[c] + rhs[pe];
        }
    }
    move_free_rigid(prep, sys, &mut trial, old, &rhs, 1.0);
    if let Some(lin) = fresh.as_ref().or(last) {
        recover_modes(prep, &mut trial, &base, 1.0, lin);
    }
    if let Some(a) = fresh {
        sys.recycle(a);
    }
    let at = assemble(prep, step, sys, &trial, v_target, Assembly::Full).ok()?;
    *st = trial;
    Some(at)
}

/// The increment moves no prescribed displacement and no cavity volume (only temperatures or pressures change):
/// the consistent predictor has nothing to spread, [`extrapolate`] may start it instead.
pub(super) fn load_only(old: &State, st: &State, v_target: &[f64]) -> bool {
    v_target.is_empty() && st.u == old.u
}

/// Start of an increment that moves no prescribed displacement (a temperature, pressure or cavity load changes):
/// the displacements extrapolated linearly from the last two converged increments, u_n + ρ (u_n − u_n−1) with
/// ρ = Δt_new/Δt_old, as ABAQUS/Standard's `*STEP, EXTRAPOLATION=LINEAR` default does, if its residual is
/// smaller than that of the last converged state (otherwise `None`: Newton starts there). `st` holds the
/// imposed values on entry and the chosen start on return.
#[allow(clippy::too_many_arguments)]
pub(super) fn extrapolate(
    prep: &Prepared,
    opts: &SolverOptions,
    step: &Step,
    sys: &System,
    (u_prev, u_now, ratio): (&[f64], &[f64], f64),
    st: &mut State,
    v_target: &[f64],
) -> Option<Assembled> {
    let mut trial = st.clone();
    let free = |g: usize| sys.eq[g] != NONE;
    for g in (0..trial.u.len()).filter(|&g| free(g)).chain(prep.mode_dofs.iter().copied()) {
        trial.u[g] = u_now[g] + ratio * (u_now[g] - u_prev[g]);
    }
    let ex = assemble(prep, step, sys, &trial, v_target, Assembly::Full).ok()?;
    let plain = match assemble(prep, step, sys, st, v_target, Assembly::Residual) {
        Ok(a) => a,
        Err(_) => {
            *st = trial;
            return Some(ex);
        }
    };
    let (e_ex, e_plain) = (error_measure(prep, opts, sys, &ex).0, error_measure(prep, opts, sys, &plain).0);
    log::debug!("  extrapolated start: err {e_ex:.3e} (last converged state {e_plain:.3e})");
    if e_ex < e_plain {
        sys.recycle(plain);
        *st = trial;
        Some(ex)
    } else {
        sys.recycle(ex);
        Some(plain)
    }
}

/// Right-hand side of the predictor at `base` (the last converged displacements): −r_f − K_fp Δu_p for the
/// displacements, the volume defect for cavities; `None` if an element is inverted there.
pub(super) fn predictor_rhs(
    prep: &Prepared,
    sys: &System,
    a: &Assembled,
    base: &State,
    du: &[f64],
    v_target: &[f64],
) -> Option<Vec<f64>> {
    let m = prep.model;
    let mut rhs = free_rhs(sys, a);
    let x = positions(m, &base.u);
    let mut scratch = [0.0; RECOVERY];
    let mut xe = [[0.0; 3]; MAX_NODES];
    let mut out = element::ElementResponse::zero();
    let mut eps = [0.0; MAX_NODES];
    for (ei, e) in m.elements.iter().enumerate() {
        let n = e.nodes.len();
        if e.nodes.iter().all(|&g| (0..3).all(|i| sys.eq[3 * g + i] != NONE || du[3 * g + i] == 0.0)) {
            continue;
        }
        let dofs: Vec<usize> = e.nodes.iter().flat_map(|&g| (0..3).map(move |i| 3 * g + i)).collect();
        for (k, &g) in e.nodes.iter().enumerate() {
            xe[k] = x[g];
        }
        let k = thermal_strains(m, e, &base.temp, &mut eps);
        let th = element::Thermal { strain: &eps[..k], rule: m.thermal_rule };
        let mat = &m.materials[e.material];
        element::respond_into(&prep.pre[ei], &xe[..n], mat, &e.directions, th, true, &mut out)?;
        if prep.condensed(ei).is_some() {
            condense::condense(&mut out, &mut scratch)?;
        }
        for (i, &gi) in dofs.iter().enumerate() {
            let ei_ = sys.eq[gi];
            if ei_ == NONE {
                continue;
            }
            for (j, &gj) in dofs.iter().enumerate() {
                if sys.eq[gj] == NONE {
                    rhs[ei_] -= out.k[i][j] * du[gj];
                }
            }
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            let g = cavity::gradient(&x, &m.cavities[c].faces);
            let dv: f64 = g.iter().enumerate().filter(|(k, _)| sys.eq[*k] == NONE).map(|(k, gk)| gk * du[k]).sum();
            rhs[pe] = -(cavity::volume(&x, &m.cavities[c].faces) + dv - v_target[c]);
        }
    }
    Some(rhs)
}
