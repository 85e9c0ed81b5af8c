//! Invariants of the right Cauchy-Green tensor stored as `[C11, C22, C33, C12, C23, C13]`.

use crate::fe::ad::Real;

/// I1 = tr C.
pub fn i1<T: Real>(c: &[T; 6]) -> T {
    c[0] + c[1] + c[2]
}

/// I3 = det C = J².
pub(crate) fn i3<T: Real>(c: &[T; 6]) -> T {
    let [c11, c22, c33, c12, c23, c13] = *c;
    c11 * c22 * c33 + (c12 * c23 * c13).scale(2.0) - c11 * c23 * c23 - c22 * c13 * c13 - c33 * c12 * c12
}

/// I4 = a·C a for a reference direction `a` (unit vector).
pub fn i4<T: Real>(c: &[T; 6], a: &[f64; 3]) -> T {
    let [c11, c22, c33, c12, c23, c13] = *c;
    c11.scale(a[0] * a[0])
        + c22.scale(a[1] * a[1])
        + c33.scale(a[2] * a[2])
        + c12.scale(2.0 * a[0] * a[1])
        + c23.scale(2.0 * a[1] * a[2])
        + c13.scale(2.0 * a[0] * a[2])
}
