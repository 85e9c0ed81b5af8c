//! One assembly of the global system from its terms, and the measures of its residual.

use super::terms::{At, TERMS};
use super::{positions, Assembled, Assembly, Prepared, SolverOptions, State, System, NONE};
use crate::fe::condense::RECOVERY;
use crate::fe::model::Step;

/// Residual (all DOFs), cavity residuals and, for [`Assembly::Full`], the tangent values at `st`; Err(element
/// index) if an element inverts.
pub(super) fn assemble(
    prep: &Prepared,
    step: &Step,
    sys: &System,
    st: &State,
    v_target: &[f64],
    kind: Assembly,
) -> Result<Assembled, usize> {
    let tangent = kind == Assembly::Full;
    let clock = std::time::Instant::now();
    let m = prep.model;
    let x = positions(m, &st.u);
    let ne = m.elements.len();
    let n_cond = prep.cond_prefix[ne];
    let r = sys.take(3 * m.nodes.len());
    let mut a = Assembled {
        rs: if n_cond > 0 { sys.take(r.len()) } else { Vec::new() },
        r,
        recovery: sys.take(n_cond * RECOVERY),
        rv: vec![0.0; m.cavities.len()],
        values: sys.take(sys.pattern.nnz()),
        tangent,
        f_ref: 0.0,
        c_mean: vec![[0.0; 6]; ne],
        rig_load: sys.rig_eq.iter().map(|&(k, _)| st.load_rig[k]).collect(),
    };
    let at = At { prep, sys, step, st, x: &x, v_target, tangent };
    let mut f_sq: f64 = 0.0;
    for term in TERMS {
        f_sq = f_sq.max(term.add(&at, &mut a)?);
    }
    a.f_ref = f_sq.sqrt();
    if let Ok(mut g) = sys.assembly.lock() {
        g.0 += 1;
        g.1 += clock.elapsed().as_secs_f64();
    }
    Ok(a)
}

/// Normalised error (≤ 1 means converged), free-residual norm and its tolerance.
pub(super) fn error_measure(prep: &Prepared, opts: &SolverOptions, sys: &System, a: &Assembled) -> (f64, f64, f64) {
    let mut rn = 0.0;
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            rn += a.r[g] * a.r[g];
        }
    }
    rn += prep.mode_dofs.iter().map(|&g| a.r[g] * a.r[g]).sum::<f64>();
    rn += sys.rigid_residuals(&a.r, a).iter().map(|x| x * x).sum::<f64>();
    let rn = rn.sqrt();
    let tol = opts.force_tol * a.f_ref + prep.f_floor;
    let mut err = rn / tol;
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            let vt = opts.volume_tol * prep.v_ref[c].abs().max(1e-300);
            err = err.max(a.rv[c].abs() / vt);
        }
    }
    (err, rn, tol)
}

pub(super) fn worst_node(prep: &Prepared, sys: &System, a: &Assembled) -> u64 {
    prep.model.node_label(worst_index(sys, a))
}

/// Index of the node with the largest free residual component.
pub(super) fn worst_index(sys: &System, a: &Assembled) -> usize {
    let mut best = (0.0, 0);
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE && a.r[g].abs() >= best.0 {
            best = (a.r[g].abs(), g / 3);
        }
    }
    best.1
}

/// Right-hand side −r* of the global system at an assembly: the condensed free residuals, the volume defects.
pub(super) fn free_rhs(sys: &System, a: &Assembled) -> Vec<f64> {
    free_rhs_of(sys, &a.r, a)
}

/// [`free_rhs`] with the residual `r` in place of the assembly's own.
pub(super) fn free_rhs_of(sys: &System, r: &[f64], a: &Assembled) -> Vec<f64> {
    let mut rhs = vec![0.0; sys.pattern.dim()];
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            rhs[e] = -r[g] - a.rs.get(g).copied().unwrap_or(0.0);
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            rhs[pe] = -a.rv[c];
        }
    }
    for (&(_, e), rr) in sys.rig_eq.iter().zip(sys.rigid_residuals(r, a)) {
        rhs[e] = -rr;
    }
    rhs
}
