//! Hyperelastic materials, each split into an isochoric part W̄(C) and a volumetric part U(J).
//!
//! The split lets the hexahedron integrate U on the element's mean dilatation (Bonet & Wood §8.6.5) while W̄ is
//! integrated at the Gauss points. Strains are passed as C in Voigt order `[C11, C22, C33, C12, C23, C13]`;
//! the stress returned is S (same order) and the tangent ∂S/∂E with engineering shears, i.e. the matrix that
//! pairs with the usual nonlinear B matrix.

pub mod annulus;
pub mod closed;
pub mod invariants;
pub mod ogden;
pub mod yeoh;

use crate::fe::ad::{Hd6, Real};
pub use yeoh::FibreLaw;

/// A material of the reduced solver.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Material {
    /// Compressible neo-Hooke μ/2(Ī1 − 3) + K/2 (J − 1)²; [`Material::linear_elastic`] maps (E, ν) onto it.
    NeoHooke {
        /// Shear modulus μ (MPa).
        mu: f64,
        /// Bulk modulus K (MPa); Abaqus D1 = 2/K.
        kappa: f64,
    },
    /// Yeoh Σ C_i0 (Ī1 − 3)^i + (1/D1)(J − 1)², optionally with the two-family fibre term.
    Yeoh {
        /// [C10, C20, C30] (MPa).
        c: [f64; 3],
        /// D1 (1/MPa).
        d1: f64,
        /// The fibre law; the element supplies the directions.
        fibre: Option<FibreLaw>,
    },
    /// Ogden (Abaqus form) Σ 2μ_i/α_i² (Σ λ̄^α_i − 3) + Σ (1/D_i)(J − 1)^(2i).
    Ogden {
        /// μ_i (MPa).
        mu: Vec<f64>,
        /// α_i.
        alpha: Vec<f64>,
        /// D_i (1/MPa); 0 means that term is absent.
        d: Vec<f64>,
    },
}

/// Isochoric response at one point.
#[derive(Clone, Copy, Debug)]
pub struct IsoResponse {
    /// Energy per reference volume.
    pub w: f64,
    /// Second Piola-Kirchhoff stress (Voigt).
    pub s: [f64; 6],
    /// ∂S/∂E (engineering shears).
    pub d: [[f64; 6]; 6],
}

impl Material {
    /// The neo-Hooke material with the small-strain moduli of (E, ν): μ = E/2(1+ν), K = E/3(1−2ν).
    pub fn linear_elastic(e: f64, nu: f64) -> Self {
        Material::NeoHooke { mu: e / (2.0 * (1.0 + nu)), kappa: e / (3.0 * (1.0 - 2.0 * nu)) }
    }

    /// Small-strain shear modulus (used for penalty scaling and diagnostics).
    pub fn shear_modulus(&self) -> f64 {
        match self {
            Material::NeoHooke { mu, .. } => *mu,
            Material::Yeoh { c, .. } => 2.0 * c[0],
            Material::Ogden { mu, alpha, .. } => 0.5 * mu.iter().zip(alpha).map(|(m, a)| m * a).sum::<f64>(),
        }
    }

    /// Small-strain bulk modulus (infinite when the material is declared incompressible).
    pub fn bulk_modulus(&self) -> f64 {
        let (_, _, u2) = self.vol(1.0);
        u2
    }

    /// Isochoric energy, stress and tangent at C (fibre directions `dirs` in the reference configuration).
    ///
    /// Neo-Hooke and Yeoh use the closed-form derivatives of [`closed`], Ogden the spectral tangent of [`ogden`];
    /// [`Material::iso_ad`] is the same response by automatic differentiation of the one energy definition in
    /// [`yeoh`] (Ogden: a central difference of the spectral stress).
    pub fn iso(&self, c: &[f64; 6], dirs: &[[f64; 3]]) -> IsoResponse {
        match self {
            Material::NeoHooke { mu, .. } => closed::yeoh_fibre(c, &[0.5 * mu, 0.0, 0.0], None, dirs),
            Material::Yeoh { c: k, fibre, .. } => closed::yeoh_fibre(c, k, fibre.as_ref(), dirs),
            Material::Ogden { mu, alpha, .. } => {
                let (w, s, d) = ogden::ogden_iso(c, mu, alpha);
                IsoResponse { w, s, d }
            }
        }
    }

    /// [`Material::iso`] through the hyper-dual numbers of [`crate::fe::ad`] (Ogden: difference quotient).
    pub fn iso_ad(&self, c: &[f64; 6], dirs: &[[f64; 3]]) -> IsoResponse {
        match self {
            Material::NeoHooke { mu, .. } => from_hd(yeoh::neo_hooke_iso(&seed(c), *mu)),
            Material::Yeoh { c: k, fibre, .. } => from_hd(yeoh::yeoh_fibre_iso(&seed(c), k, fibre.as_ref(), dirs)),
            Material::Ogden { mu, alpha, .. } => {
                let (w, s) = ogden::ogden_iso_stress(c, mu, alpha);
                let h = 1e-6;
                let mut d = [[0.0; 6]; 6];
                for j in 0..6 {
                    let step = if j < 3 { 2.0 * h } else { h };
                    let (mut cp, mut cm) = (*c, *c);
                    cp[j] += step;
                    cm[j] -= step;
                    let (_, sp) = ogden::ogden_iso_stress(&cp, mu, alpha);
                    let (_, sm) = ogden::ogden_iso_stress(&cm, mu, alpha);
                    for i in 0..6 {
                        d[i][j] = (sp[i] - sm[i]) / (2.0 * h);
                    }
                }
                // Symmetrise: the exact tangent is symmetric, the difference quotient only to O(h²).
                for i in 0..6 {
                    for j in 0..i {
                        let m = 0.5 * (d[i][j] + d[j][i]);
                        d[i][j] = m;
                        d[j][i] = m;
                    }
                }
                IsoResponse { w, s, d }
            }
        }
    }

    /// Volumetric energy U(J) and its first two derivatives.
    pub fn vol(&self, j: f64) -> (f64, f64, f64) {
        let x = j - 1.0;
        match self {
            Material::NeoHooke { kappa, .. } => (0.5 * kappa * x * x, kappa * x, *kappa),
            Material::Yeoh { d1, .. } => {
                let k = if *d1 > 0.0 { 1.0 / d1 } else { 0.0 };
                (k * x * x, 2.0 * k * x, 2.0 * k)
            }
            Material::Ogden { d, .. } => {
                let mut u = (0.0, 0.0, 0.0);
                for (i, di) in d.iter().enumerate() {
                    if *di <= 0.0 {
                        continue;
                    }
                    let n = 2 * (i + 1) as i32;
                    let k = 1.0 / di;
                    u.0 += k * x.powi(n);
                    u.1 += k * n as f64 * x.powi(n - 1);
                    u.2 += k * (n * (n - 1)) as f64 * x.powi(n - 2);
                }
                u
            }
        }
    }
}

/// Seed C = I + 2E with E the six AD variables (engineering shears, so off-diagonals take dC = dγ).
fn seed(c: &[f64; 6]) -> [Hd6; 6] {
    std::array::from_fn(|i| Hd6::var(i, c[i], if i < 3 { 2.0 } else { 1.0 }))
}

fn from_hd(w: Hd6) -> IsoResponse {
    IsoResponse { w: w.val(), s: w.g, d: w.h }
}
