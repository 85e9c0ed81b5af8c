//! Yeoh matrix plus the two-family exponential fibre term (tension only), the annulus material of docs/theory/disc.md.
//!
//! The energy itself is written once, in [`super::annulus`], shared with the UANISOHYPER template check.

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
pub(crate) fn yeoh_fibre_iso<T: Real>(cg: &[T; 6], c: &[f64; 3], fibre: Option<&FibreLaw>, dirs: &[[f64; 3]]) -> T {
    let jm23 = i3(cg).powf(-1.0 / 3.0);
    let i1bar = i1(cg) * jm23;
    let n = if fibre.is_some() { dirs.len() } else { 0 };
    // A stack buffer for the usual two families keeps the Gauss-point loop free of allocations.
    let mut buf = [T::cst(0.0); 4];
    if n <= buf.len() {
        for (b, a) in buf.iter_mut().zip(dirs) {
            *b = i4(cg, a) * jm23;
        }
        super::annulus::yeoh_fibre_energy(i1bar, &buf[..n], c, fibre)
    } else {
        let i4bar: Vec<T> = dirs.iter().map(|a| i4(cg, a) * jm23).collect();
        super::annulus::yeoh_fibre_energy(i1bar, &i4bar, c, fibre)
    }
}

/// Isochoric compressible neo-Hooke energy μ/2 (Ī1 − 3).
pub(crate) fn neo_hooke_iso<T: Real>(cg: &[T; 6], mu: f64) -> T {
    (i1(cg) * i3(cg).powf(-1.0 / 3.0)).shift(-3.0).scale(0.5 * mu)
}
