//! Yeoh matrix plus the two-family exponential fibre term (tension only), the annulus material of SPEC §6.2.
//!
//! This is the one place the energy is written; `src/tissue/disc/energy.rs::af_energy` (UANISOHYPER template
//! check) should call [`yeoh_fibre_iso`] rather than keep a second copy (see docs/fe.md).

use super::invariants::{i1, i3, i4};
use crate::fe::ad::Real;

/// Fibre family constants: W_f = (k1/k2)·(exp(k2 (Ī4 − 1)²) − 1) per family, active only while Ī4 > 1.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FibreLaw {
    /// k1 (the dissertation's a3), MPa.
    pub k1: f64,
    /// k2 (the dissertation's b3), dimensionless.
    pub k2: f64,
}

/// Isochoric energy of the Yeoh matrix (`c` = [C10, C20, C30]) plus fibres along `dirs` (reference unit vectors).
///
/// Uses the isochoric invariants Ī1 = J^(−2/3) I1 and Ī4 = J^(−2/3) I4 so that the volumetric response comes
/// only from the separate (1/D1)(J − 1)² term (needed by the mean-dilatation hexahedron).
pub fn yeoh_fibre_iso<T: Real>(cg: &[T; 6], c: &[f64; 3], fibre: Option<&FibreLaw>, dirs: &[[f64; 3]]) -> T {
    let jm23 = i3(cg).powf(-1.0 / 3.0);
    let x = (i1(cg) * jm23).shift(-3.0);
    // Horner: C10 x + C20 x² + C30 x³.
    let mut w = ((x.scale(c[2]).shift(c[1])) * x).shift(c[0]) * x;
    if let Some(f) = fibre {
        for a in dirs {
            let e = (i4(cg, a) * jm23).shift(-1.0);
            // Tension only: a compressed fibre carries nothing (e ≤ 0 also keeps W smooth at e = 0).
            if e.val() > 0.0 {
                w = w + ((e * e).scale(f.k2).exp().shift(-1.0)).scale(f.k1 / f.k2);
            }
        }
    }
    w
}

/// Isochoric compressible neo-Hooke energy μ/2 (Ī1 − 3).
pub fn neo_hooke_iso<T: Real>(cg: &[T; 6], mu: f64) -> T {
    (i1(cg) * i3(cg).powf(-1.0 / 3.0)).shift(-3.0).scale(0.5 * mu)
}
