//! Muscle recruitment with clarabel (docs/theory/esn.md, ESN): minimise the criterion over the activities a = f/N ≥ 0
//! subject to linear equalities `A_a a + A_z z = b`, where z are free unknowns (joint reactions, FDK steps).
//!
//! Cubic: Σ t_i with (t_i, 1, a_i) in the power cone K_pow(1/3), i.e. t_i ≥ a_i³. Quadratic: ½·2Σ a_i² (QP).
//! Min/max: minimise t with a_i ≤ t (LP), plus 1e-6 Σ a_i² so the (otherwise non-unique) solution is defined.
//! Activities are not bounded by 1 (AnyBody's polynomial criterion does not bound them either).

use super::Criterion;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

/// A recruitment solution.
#[derive(Debug, Clone)]
pub struct Recruited {
    /// Activities a_i = f_i / N_i.
    pub activity: DVector<f64>,
    /// The free unknowns z.
    pub free: DVector<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Why recruitment failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RecruitError {
    /// No activities ≥ 0 satisfy the equalities (muscles cannot balance the load).
    #[error(
        "no non-negative muscle forces balance the load (recruitment infeasible: the muscles cannot produce the \
         moments required, e.g. a load beyond what this lumbar model can hold)"
    )]
    Infeasible,
    /// The solver stopped without a solution (status text).
    #[error("the recruitment solver stopped ({0})")]
    Solver(String),
}

/// Solve the recruitment problem (module doc). `a_mat` is m × n (per unit activity), `z_mat` m × k.
pub fn recruit(
    a_mat: &DMatrix<f64>,
    z_mat: &DMatrix<f64>,
    b: &DVector<f64>,
    criterion: Criterion,
) -> Result<Recruited, RecruitError> {
    let (m, n) = a_mat.shape();
    let k = z_mat.ncols();
    let extra = match criterion {
        Criterion::Cubic => n,
        Criterion::Quadratic => 0,
        Criterion::MinMax => 1,
    };
    let nx = n + k + extra;
    let (mut ri, mut ci, mut vv) = (Vec::new(), Vec::new(), Vec::new());
    let mut push = |r: usize, c: usize, v: f64| {
        if v != 0.0 {
            ri.push(r);
            ci.push(c);
            vv.push(v);
        }
    };
    let mut rhs = Vec::new();
    // Equalities first (zero cone).
    for r in 0..m {
        for c in 0..n {
            push(r, c, a_mat[(r, c)]);
        }
        for c in 0..k {
            push(r, n + c, z_mat[(r, c)]);
        }
        rhs.push(b[r]);
    }
    let mut cones = vec![SupportedConeT::ZeroConeT(m)];
    let mut row = m;
    // a ≥ 0.
    for i in 0..n {
        push(row + i, i, -1.0);
        rhs.push(0.0);
    }
    row += n;
    cones.push(SupportedConeT::NonnegativeConeT(n));
    let mut q = vec![0.0; nx];
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    match criterion {
        Criterion::Cubic => {
            for i in 0..n {
                let t = n + k + i;
                q[t] = 1.0;
                push(row, t, -1.0);
                rhs.push(0.0);
                rhs.push(1.0);
                push(row + 2, i, -1.0);
                rhs.push(0.0);
                row += 3;
                cones.push(SupportedConeT::PowerConeT(1.0 / 3.0));
            }
        }
        Criterion::Quadratic => {
            for i in 0..n {
                pi.push(i);
                pj.push(i);
                pv.push(2.0);
            }
        }
        Criterion::MinMax => {
            let t = n + k;
            q[t] = 1.0;
            for i in 0..n {
                push(row + i, i, 1.0);
                push(row + i, t, -1.0);
                rhs.push(0.0);
                pi.push(i);
                pj.push(i);
                pv.push(2e-6);
            }
            row += n;
            cones.push(SupportedConeT::NonnegativeConeT(n));
        }
    }
    let a = CscMatrix::new_from_triplets(row, nx, ri, ci, vv);
    let p = CscMatrix::new_from_triplets(nx, nx, pi, pj, pv);
    let first = solve_once(&p, &q, &a, &rhs, &cones, 1e-9, n, k);
    match first {
        // Tight tolerances sometimes end in a numerical stall: retry once with clarabel's defaults (the caller
        // polishes the equalities to rounding either way).
        Err(RecruitError::Solver(_)) => solve_once(&p, &q, &a, &rhs, &cones, 1e-8, n, k),
        r => r,
    }
}

#[allow(clippy::too_many_arguments)]
fn solve_once(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    rhs: &[f64],
    cones: &[SupportedConeT<f64>],
    tol: f64,
    n: usize,
    k: usize,
) -> Result<Recruited, RecruitError> {
    let settings = DefaultSettings::<f64> {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol * 0.1,
        ..DefaultSettings::default()
    };
    let mut solver =
        DefaultSolver::new(p, q, a, rhs, cones, settings).map_err(|e| RecruitError::Solver(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        // Stalls near the optimum still give a usable point: the caller polishes the equalities and checks them.
        SolverStatus::Solved
        | SolverStatus::AlmostSolved
        | SolverStatus::InsufficientProgress
        | SolverStatus::MaxIterations
            if sol.x.iter().all(|v| v.is_finite()) =>
        {
            Ok(Recruited {
                activity: DVector::from_iterator(n, sol.x[..n].iter().map(|v| v.max(0.0))),
                free: DVector::from_column_slice(&sol.x[n..n + k]),
                iterations: sol.iterations,
            })
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Err(RecruitError::Infeasible),
        s => Err(RecruitError::Solver(format!("{s:?}"))),
    }
}

/// Least-change correction making `M x = rhs` hold to rounding: min Σ δ_i²/w_i s.t. M (x + δ) = rhs.
///
/// Weights w_i ≈ |x_i| (plus a floor) keep inactive muscles inactive; free unknowns get weight 1.
pub(crate) fn polish(m: &DMatrix<f64>, x: &DVector<f64>, rhs: &DVector<f64>, w: &DVector<f64>) -> DVector<f64> {
    let r = rhs - m * x;
    let mw = m * DMatrix::from_diagonal(w);
    let g = &mw * m.transpose();
    let eps = 1e-13 * g.norm().max(1e-300);
    let y = g.pseudo_inverse(eps).map(|gi| gi * r).unwrap_or_else(|_| DVector::zeros(m.nrows()));
    x + mw.transpose() * y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_split_between_two_equal_muscles_is_even() {
        // a1 + a2 = 1, min a1³ + a2³ → a1 = a2 = 0.5 (symmetry + convexity).
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let z = DMatrix::zeros(1, 0);
        let r = recruit(&a, &z, &DVector::from_element(1, 1.0), Criterion::Cubic).unwrap();
        // Interior-point accuracy in x is about the square root of the gap tolerance (1e-9).
        assert!((r.activity[0] - 0.5).abs() < 1e-4 && (r.activity[1] - 0.5).abs() < 1e-4);
    }

    #[test]
    fn cubic_with_unequal_arms_follows_the_kkt_ratio() {
        // 2 a1 + a2 = 1: KKT 3a1² = 2λ, 3a2² = λ → a1 = √2 a2 → a2 = 1/(2√2 + 1).
        let a = DMatrix::from_row_slice(1, 2, &[2.0, 1.0]);
        let r = recruit(&a, &DMatrix::zeros(1, 0), &DVector::from_element(1, 1.0), Criterion::Cubic).unwrap();
        let a2 = 1.0 / (2.0 * 2f64.sqrt() + 1.0);
        assert!((r.activity[1] - a2).abs() < 1e-4 && (r.activity[0] - 2f64.sqrt() * a2).abs() < 1e-4);
    }

    #[test]
    fn quadratic_and_minmax_by_hand() {
        // 2 a1 + a2 = 1: quadratic → a ∝ (2, 1)/5; min/max → a1 = a2 = 1/3.
        let a = DMatrix::from_row_slice(1, 2, &[2.0, 1.0]);
        let b = DVector::from_element(1, 1.0);
        let q = recruit(&a, &DMatrix::zeros(1, 0), &b, Criterion::Quadratic).unwrap();
        assert!((q.activity[0] - 0.4).abs() < 1e-7 && (q.activity[1] - 0.2).abs() < 1e-7);
        let mm = recruit(&a, &DMatrix::zeros(1, 0), &b, Criterion::MinMax).unwrap();
        assert!((mm.activity[0] - 1.0 / 3.0).abs() < 1e-4 && (mm.activity[1] - 1.0 / 3.0).abs() < 1e-4);
    }

    #[test]
    fn pulling_the_wrong_way_is_infeasible() {
        let a = DMatrix::from_row_slice(1, 1, &[1.0]);
        let r = recruit(&a, &DMatrix::zeros(1, 0), &DVector::from_element(1, -1.0), Criterion::Cubic);
        assert!(matches!(r, Err(RecruitError::Infeasible)));
    }
}
