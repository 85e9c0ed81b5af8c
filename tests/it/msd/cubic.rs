//! The dual-Newton cubic recruitment against a second solver (clarabel's power-cone interior point).

use kdfem::msd::cubic::solve_cubic;
use kdfem::msd::recruit::recruit;
use kdfem::msd::Criterion;
use nalgebra::{DMatrix, DVector};

/// Deterministic pseudo-random numbers in [−1, 1) (linear congruential; no dependency).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn dual_newton_matches_the_interior_point_solver() {
    let mut seed = 7u64;
    for (m, n) in [(3usize, 40usize), (18, 210)] {
        let l = DMatrix::from_fn(m, n, |_, _| lcg(&mut seed));
        // A right-hand side reachable with positive activities, so the problem is feasible.
        let a0 = DVector::from_fn(n, |_, _| 0.05 + 0.05 * lcg(&mut seed).abs());
        let c = &l * &a0;
        let dual = solve_cubic(&l, &c, None, None, 1e-12, 100).expect("dual Newton converges");
        let ip = recruit(&l, &DMatrix::zeros(m, 0), &c, Criterion::Cubic).expect("clarabel solves");
        assert!((&l * &dual.activity - &c).amax() < 1e-10);
        // Interior-point accuracy in x is about the square root of its 1e-9 gap tolerance.
        let diff = (&dual.activity - &ip.activity).amax();
        assert!(diff < 1e-4, "{m}×{n}: max |Δa| = {diff}");
        let obj = |a: &DVector<f64>| a.iter().map(|v| v.powi(3)).sum::<f64>();
        assert!(obj(&dual.activity) <= obj(&ip.activity) + 1e-9, "dual is not worse than the interior point");
    }
}
