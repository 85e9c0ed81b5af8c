//! Ogden (Abaqus form) isochoric energy Σ 2μ_i/α_i² (λ̄1^α_i + λ̄2^α_i + λ̄3^α_i − 3) through the spectral
//! decomposition of C. The tangent is the spectral formula in the eigenvalues μ_a = λ_a² of C,
//! ℂ = Σ_ab D_ab N_a⊗N_a⊗N_b⊗N_b + Σ_a≠b γ_ab (N_a⊗N_b⊗N_a⊗N_b + N_a⊗N_b⊗N_b⊗N_a), D_ab = 2 ∂S_a/∂μ_b,
//! γ_ab = (S_b − S_a)/(μ_b − μ_a); at (nearly) repeated eigenvalues γ_ab takes its limit, the mean of
//! (D_bb − D_ba)/2 and (D_aa − D_ab)/2, so the formula holds at C = I and on the uniaxial and biaxial paths.

use nalgebra::{Matrix3, SymmetricEigen};

/// Relative eigenvalue gap below which γ_ab takes its repeated-eigenvalue limit: the difference quotient
/// loses about 1e-16/gap of its digits, the limit is off by O(gap²).
const REPEATED: f64 = 1e-5;

/// Voigt index pairs [11, 22, 33, 12, 23, 13].
const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)];

/// Spectral data of the isochoric Ogden energy at C: W, the eigen decomposition, ∂W/∂t_a and ∂²W/∂t_a∂t_b in
/// the log eigenvalues t_a = ln μ_a (with t̄ their mean, μ̄_a^β = e^{β (t_a − t̄)}).
struct Spectral {
    w: f64,
    eig: SymmetricEigen<f64, nalgebra::U3>,
    w1: [f64; 3],
    w2: [[f64; 3]; 3],
}

fn spectral(c: &[f64; 6], mu: &[f64], alpha: &[f64]) -> Spectral {
    let m = Matrix3::new(c[0], c[3], c[5], c[3], c[1], c[4], c[5], c[4], c[2]);
    let eig = SymmetricEigen::new(m);
    let t: [f64; 3] = std::array::from_fn(|k| eig.eigenvalues[k].ln());
    let t_mean = (t[0] + t[1] + t[2]) / 3.0;
    let (mut w, mut w1, mut w2) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
    for (&mu_i, &a) in mu.iter().zip(alpha) {
        let e: [f64; 3] = std::array::from_fn(|k| (0.5 * a * (t[k] - t_mean)).exp());
        let mean = (e[0] + e[1] + e[2]) / 3.0;
        w += 2.0 * mu_i / (a * a) * (e[0] + e[1] + e[2] - 3.0);
        for b in 0..3 {
            w1[b] += mu_i / a * (e[b] - mean);
            for cc in 0..3 {
                let diag = if b == cc { e[b] } else { 0.0 };
                w2[b][cc] += 0.5 * mu_i * (diag - (e[b] + e[cc]) / 3.0 + mean / 3.0);
            }
        }
    }
    Spectral { w, eig, w1, w2 }
}

/// Σ_a coef_a N_a⊗N_a in Voigt order.
fn voigt_of(eig: &SymmetricEigen<f64, nalgebra::U3>, coef: &[f64; 3]) -> [f64; 6] {
    let n = &eig.eigenvectors;
    std::array::from_fn(|v| {
        let (i, j) = VOIGT[v];
        (0..3).map(|a| coef[a] * n[(i, a)] * n[(j, a)]).sum()
    })
}

/// Second Piola-Kirchhoff stress (Voigt [S11,S22,S33,S12,S23,S13]) of the isochoric Ogden energy and W itself.
pub(crate) fn ogden_iso_stress(c: &[f64; 6], mu: &[f64], alpha: &[f64]) -> (f64, [f64; 6]) {
    let sp = spectral(c, mu, alpha);
    let s: [f64; 3] = std::array::from_fn(|a| 2.0 * sp.w1[a] / sp.eig.eigenvalues[a]);
    (sp.w, voigt_of(&sp.eig, &s))
}

/// Energy, stress and tangent ℂ = 2 ∂S/∂C (Voigt, engineering shears) of the isochoric Ogden energy.
pub(crate) fn ogden_iso(c: &[f64; 6], mu: &[f64], alpha: &[f64]) -> (f64, [f64; 6], [[f64; 6]; 6]) {
    let sp = spectral(c, mu, alpha);
    let lam = sp.eig.eigenvalues;
    let s: [f64; 3] = std::array::from_fn(|a| 2.0 * sp.w1[a] / lam[a]);
    // S_a = 2 w_a / μ_a ⇒ D_ab = 2 ∂S_a/∂μ_b = 4 (w_ab − δ_ab w_a) / (μ_a μ_b).
    let d: [[f64; 3]; 3] = std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            let diag = if a == b { sp.w1[a] } else { 0.0 };
            4.0 * (sp.w2[a][b] - diag) / (lam[a] * lam[b])
        })
    });
    let mut gamma = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            if a != b {
                let gap = lam[b] - lam[a];
                gamma[a][b] = if gap.abs() > REPEATED * lam[a].abs().max(lam[b].abs()) {
                    (s[b] - s[a]) / gap
                } else {
                    0.25 * (d[b][b] - d[b][a] + d[a][a] - d[a][b])
                };
            }
        }
    }
    let n = &sp.eig.eigenvectors;
    let mut out = [[0.0; 6]; 6];
    for (p, &(i, j)) in VOIGT.iter().enumerate() {
        for (q, &(k, l)) in VOIGT.iter().enumerate().skip(p) {
            let mut v = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    v += d[a][b] * n[(i, a)] * n[(j, a)] * n[(k, b)] * n[(l, b)];
                    if a != b {
                        v += gamma[a][b] * n[(i, a)] * n[(j, b)] * (n[(k, a)] * n[(l, b)] + n[(k, b)] * n[(l, a)]);
                    }
                }
            }
            out[p][q] = v;
            out[q][p] = v;
        }
    }
    (sp.w, voigt_of(&sp.eig, &s), out)
}
