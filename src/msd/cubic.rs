//! Exact recruitment for the cubic criterion without an interior-point solver: Newton on the dual.
//!
//! Problem: min Σ a_i³ + (ρ/2) Σ (a_i − p_i)² subject to L a = c, a ≥ 0 (ρ ≥ 0 is an optional proximal term
//! around p; ρ = 0 is the plain criterion). For multipliers μ and s = Lᵀμ each activity minimises
//! a³ + (ρ/2)(a − p)² − s a over a ≥ 0 in closed form: 3a² + ρ(a − p) = s, i.e.
//! a = (−ρ + √(ρ² + 12 (s + ρp))) / 6 when s + ρp > 0, else 0 (ρ = 0: a = √(s/3), the KKT relation of the
//! cubic criterion). The dual h(μ) = Σ ψ(s_i) − μᵀc with ψ(s) = max_{a≥0} (s a − a³ − (ρ/2)(a − p)²) is convex
//! and C¹ with ∇h = L a(μ) − c and ∇²h = L diag(da/ds) Lᵀ, da/ds = 1/(6a + ρ) on the active set, so damped
//! Newton with an Armijo line search on h converges; at its minimum L a = c holds and a is the primal optimum.
//! An unbounded dual (no a ≥ 0 satisfies L a = c) shows up as no convergence: the caller then falls back to the
//! interior-point solver, which classifies the failure.

use nalgebra::{DMatrix, DVector};

/// A dual Newton solution.
#[derive(Debug, Clone)]
pub struct DualSolution {
    /// Activities (primal optimum).
    pub activity: DVector<f64>,
    /// Multipliers of L a = c.
    pub multipliers: DVector<f64>,
    /// Newton iterations.
    pub iterations: u32,
}

/// Per-activity response to s: (a, da/ds, ψ(s)).
fn response(s: f64, rho: f64, p: f64) -> (f64, f64, f64) {
    let e = s + rho * p;
    if e <= 0.0 {
        return (0.0, 0.0, -0.5 * rho * p * p);
    }
    let a = if rho > 0.0 { (-rho + (rho * rho + 12.0 * e).sqrt()) / 6.0 } else { (e / 3.0).sqrt() };
    let psi = s * a - a * a * a - 0.5 * rho * (a - p) * (a - p);
    (a, 1.0 / (6.0 * a + rho), psi)
}

fn evaluate(
    l: &DMatrix<f64>,
    c: &DVector<f64>,
    quad: Option<&DMatrix<f64>>,
    mu: &DVector<f64>,
    rho: f64,
    p: &[f64],
) -> (DVector<f64>, f64) {
    let s = l.tr_mul(mu);
    let mut a = DVector::zeros(s.len());
    let mut h = -mu.dot(c) + quad.map_or(0.0, |q| 0.5 * mu.dot(&(q * mu)));
    for i in 0..s.len() {
        let (ai, _, psi) = response(s[i], rho, p.get(i).copied().unwrap_or(0.0));
        a[i] = ai;
        h += psi;
    }
    (a, h)
}

/// Solve the module's problem to `tol` on ‖L a − c‖∞, from multipliers `mu0` (warm start; zeros if `None`).
/// `prox` = (ρ, p). `None` when Newton does not converge in `max_iter` (infeasible, or numerically hard).
pub fn solve_cubic(
    l: &DMatrix<f64>,
    c: &DVector<f64>,
    prox: Option<(f64, &DVector<f64>)>,
    mu0: Option<&DVector<f64>>,
    tol: f64,
    max_iter: u32,
) -> Option<DualSolution> {
    solve_cubic_free(l, None, c, prox, mu0, tol, max_iter)
}

/// As [`solve_cubic`] with free unknowns z of cost ½ zᵀΣz in the equalities, L a + K z = c: `quad` is
/// Q = K Σ⁻¹ Kᵀ (the dual gains ½ μᵀQμ) and the caller recovers z = Σ⁻¹ Kᵀ μ from the multipliers.
pub(crate) fn solve_cubic_free(
    l: &DMatrix<f64>,
    quad: Option<&DMatrix<f64>>,
    c: &DVector<f64>,
    prox: Option<(f64, &DVector<f64>)>,
    mu0: Option<&DVector<f64>>,
    tol: f64,
    max_iter: u32,
) -> Option<DualSolution> {
    let (m, n) = l.shape();
    let (rho, p): (f64, Vec<f64>) = match prox {
        Some((r, p)) if r > 0.0 && p.len() == n => (r, p.iter().map(|v| v.max(0.0)).collect()),
        _ => (0.0, Vec::new()),
    };
    let mut mu = match mu0 {
        Some(v) if v.len() == m && v.iter().all(|x| x.is_finite()) => v.clone(),
        _ => DVector::zeros(m),
    };
    // Floor of the activity in da/ds so that a cold start (all s = 0) has a usable curvature.
    let a_floor = 1e-6;
    let grad = |a: &DVector<f64>, mu: &DVector<f64>| {
        let g = l * a - c;
        match quad {
            Some(q) => g + q * mu,
            None => g,
        }
    };
    let (mut a, mut h) = evaluate(l, c, quad, &mu, rho, &p);
    for it in 0..max_iter {
        let g = grad(&a, &mu);
        if g.amax() <= tol {
            return Some(DualSolution { activity: a, multipliers: mu, iterations: it });
        }
        let s = l.tr_mul(&mu);
        // Curvature: active activities by da/ds; inactive ones near the threshold get the floor's curvature so
        // that Newton can switch them on (the exact Hessian ignores them and may be singular).
        let mut w = DVector::zeros(n);
        for i in 0..n {
            let pi = p.get(i).copied().unwrap_or(0.0);
            let e = s[i] + rho * pi;
            w[i] = if e > 0.0 { 1.0 / (6.0 * a[i].max(a_floor) + rho) } else { 0.0 };
        }
        let mut hess = DMatrix::zeros(m, m);
        for i in 0..n {
            if w[i] > 0.0 {
                let col = l.column(i);
                hess.ger(w[i], &col, &col, 1.0);
            }
        }
        if let Some(q) = quad {
            hess += q;
        }
        let scale = (0..m).map(|k| hess[(k, k)]).fold(0.0f64, f64::max);
        let reg = if scale > 0.0 { 1e-10 * scale } else { 1.0 };
        // With no active activity the Hessian is empty: take a gradient step scaled by L's size instead.
        let norm_l: f64 = l.iter().map(|v| v * v).sum::<f64>().max(1e-300);
        for k in 0..m {
            hess[(k, k)] += if scale > 0.0 { reg } else { norm_l / (6.0 * a_floor) / n as f64 };
        }
        let dir = match hess.cholesky() {
            Some(ch) => -ch.solve(&g),
            None => -&g,
        };
        let slope = g.dot(&dir);
        if slope.is_nan() || slope >= 0.0 {
            return None;
        }
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial = &mu + &dir * t;
            let (at, ht) = evaluate(l, c, quad, &trial, rho, &p);
            // Near the optimum the Armijo decrease of h falls below its rounding; a step that halves the
            // gradient is then accepted (Newton's local convergence).
            if ht <= h + 1e-4 * t * slope || grad(&at, &trial).amax() <= 0.5 * g.amax() {
                mu = trial;
                a = at;
                h = ht;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            // Rounding floor of h: accept if the gradient is already tiny relative to c, else give up.
            let g = grad(&a, &mu);
            return (g.amax() <= tol * 1e3).then_some(DualSolution { activity: a, multipliers: mu, iterations: it });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_muscles_unequal_arms_follow_the_kkt_ratio() {
        // 2 a1 + a2 = 1: 3a1² = 2μ, 3a2² = μ → a1 = √2 a2, a2 = 1/(2√2 + 1).
        let l = DMatrix::from_row_slice(1, 2, &[2.0, 1.0]);
        let c = DVector::from_element(1, 1.0);
        let s = solve_cubic(&l, &c, None, None, 1e-13, 60).unwrap();
        let a2 = 1.0 / (2.0 * 2f64.sqrt() + 1.0);
        assert!((s.activity[1] - a2).abs() < 1e-12 && (s.activity[0] - 2f64.sqrt() * a2).abs() < 1e-12);
        // μ = 3 a2².
        assert!((s.multipliers[0] - 3.0 * a2 * a2).abs() < 1e-12);
    }

    #[test]
    fn antagonist_stays_off_and_infeasible_gives_none() {
        // a1 − a2 = 0.5: the antagonist a2 is zero at the optimum, a1 = 0.5.
        let l = DMatrix::from_row_slice(1, 2, &[1.0, -1.0]);
        let s = solve_cubic(&l, &DVector::from_element(1, 0.5), None, None, 1e-13, 60).unwrap();
        assert!((s.activity[0] - 0.5).abs() < 1e-12 && s.activity[1] == 0.0);
        let l = DMatrix::from_row_slice(1, 1, &[1.0]);
        assert!(solve_cubic(&l, &DVector::from_element(1, -1.0), None, None, 1e-12, 60).is_none());
    }

    #[test]
    fn proximal_term_by_hand() {
        // One activity, a = 1 forced: the multiplier is 3 + ρ(1 − p) (stationarity 3a² + ρ(a − p) = s).
        let l = DMatrix::from_row_slice(1, 1, &[1.0]);
        let p = DVector::from_element(1, 0.25);
        let s = solve_cubic(&l, &DVector::from_element(1, 1.0), Some((2.0, &p)), None, 1e-13, 60).unwrap();
        assert!((s.activity[0] - 1.0).abs() < 1e-12);
        assert!((s.multipliers[0] - (3.0 + 2.0 * 0.75)).abs() < 1e-9);
    }
}
