//! The annulus strain energy of docs/theory/disc.md in invariant form, written once for every caller: the solver's
//! Yeoh + fibre material ([`super::yeoh::yeoh_fibre_iso`]) and the `UANISOHYPER_INV` template check
//! (`tissue::disc::energy::af_energy`, which differentiates it with [`crate::fe::ad::Hd6`]).
//!
//! W = C10 x + C20 x² + C30 x³ + Σ_f (k1/k2)(exp(k2 e_f²) − 1), x = Ī1 − 3, e_f = Ī4f − 1, fibres in tension
//! only. The fibre prefactor follows docs/theory/disc.md (a3/b3, so k1 = a3, k2 = b3), not the a/(2b) of the HGO form
//! quoted by the thick-sphere anchor of docs/dev/verification.md; ccx's ELASTIC_FIBER (k/(2k2)) maps onto it with k1 = k/2 (docs/theory/fe.md).

use super::yeoh::FibreLaw;
use crate::fe::ad::Real;

/// Isochoric annulus energy from the isochoric invariants Ī1 and Ī4 of each fibre family.
pub(crate) fn yeoh_fibre_energy<T: Real>(i1bar: T, i4bar: &[T], c: &[f64; 3], fibre: Option<&FibreLaw>) -> T {
    let x = i1bar.shift(-3.0);
    // Horner: C10 x + C20 x² + C30 x³.
    let mut w = ((x.scale(c[2]).shift(c[1])) * x).shift(c[0]) * x;
    if let Some(f) = fibre {
        for &i4 in i4bar {
            let e = i4.shift(-1.0);
            // Collagen fibres buckle instead of carrying compression (e ≤ 0 also keeps W smooth at e = 0).
            if e.val() > 0.0 {
                w = w + ((e * e).scale(f.k2).exp().shift(-1.0)).scale(f.k1 / f.k2);
            }
        }
    }
    w
}
