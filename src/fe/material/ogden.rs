//! Ogden (Abaqus form) isochoric energy Σ 2μ_i/α_i² (λ̄1^α_i + λ̄2^α_i + λ̄3^α_i − 3) through the spectral
//! decomposition of C; the tangent is a central difference of the exact stress (the spectral stress formula
//! stays valid at repeated stretches, its analytic derivative does not).

use nalgebra::{Matrix3, SymmetricEigen};

/// Second Piola-Kirchhoff stress (Voigt [S11,S22,S33,S12,S23,S13]) of the isochoric Ogden energy and W itself.
pub fn ogden_iso_stress(c: &[f64; 6], mu: &[f64], alpha: &[f64]) -> (f64, [f64; 6]) {
    let m = Matrix3::new(c[0], c[3], c[5], c[3], c[1], c[4], c[5], c[4], c[2]);
    let eig = SymmetricEigen::new(m);
    let lam2 = eig.eigenvalues;
    let j23 = (lam2[0] * lam2[1] * lam2[2]).powf(1.0 / 3.0);
    let mut w = 0.0;
    let mut dw = [0.0; 3];
    for (&mu_i, &a) in mu.iter().zip(alpha) {
        let beta: [f64; 3] = std::array::from_fn(|k| (lam2[k] / j23).powf(0.5 * a));
        let mean = (beta[0] + beta[1] + beta[2]) / 3.0;
        w += 2.0 * mu_i / (a * a) * (beta[0] + beta[1] + beta[2] - 3.0);
        for k in 0..3 {
            dw[k] += mu_i / a * (beta[k] - mean) / lam2[k];
        }
    }
    let mut s = Matrix3::zeros();
    for k in 0..3 {
        let n = eig.eigenvectors.column(k);
        s += (n * n.transpose()) * (2.0 * dw[k]);
    }
    (w, [s[(0, 0)], s[(1, 1)], s[(2, 2)], s[(0, 1)], s[(1, 2)], s[(0, 2)]])
}
