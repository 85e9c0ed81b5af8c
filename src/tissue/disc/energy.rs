//! The annulus strain energy of Jaradat 2022, table 3.2 in the ABAQUS `UANISOHYPER_INV` invariant form.
//!
//! W = C10(Ī1−3) + C20(Ī1−3)² + C30(Ī1−3)³ + Σ_f (a3/b3)(exp(b3(Ī4f−1)²) − 1) + (J−1)²/D1,
//! the fibre terms only in tension (Ī4f > 1) and the volumetric term only when D1 > 0 (with
//! `TYPE=INCOMPRESSIBLE` ABAQUS ignores every J derivative, so the deck writes D1 = 0).
//!
//! Invariant order (the ABAQUS manual, UANISOHYPER_INV, two fibre families, nInv = 9):
//! `[Ī1, Ī2, J, Ī4(11), Ī5(11), Ī4(12), Ī5(12), Ī4(22), Ī5(22)]`, so the dissertation's I4 is
//! index 3 (Fortran 4) and its I6 index 7 (Fortran 8). Second derivatives use ABAQUS's packed
//! upper-triangle storage `indx(i, j) = min + max(max−1)/2` (1-based).

use crate::fe::ad::Hd6;
use crate::fe::material::annulus::yeoh_fibre_energy;
use crate::fe::material::FibreLaw;

/// Number of invariants with two fibre families.
pub const N_INV: usize = 9;
/// Packed length of the symmetric second-derivative table.
pub const N_PACKED: usize = N_INV * (N_INV + 1) / 2;
/// 0-based invariant index of Ī4(11), the first family's fibre stretch squared.
pub const I4_11: usize = 3;
/// 0-based invariant index of Ī4(22), the second family's (the dissertation's I6).
pub const I4_22: usize = 7;

/// Constants of the annulus material (MPa; b3 dimensionless; D1 in MPa⁻¹, 0 = incompressible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AfParams {
    /// Yeoh C10.
    pub c10: f64,
    /// Yeoh C20.
    pub c20: f64,
    /// Yeoh C30.
    pub c30: f64,
    /// Fibre stiffness a3.
    pub a3: f64,
    /// Fibre exponent b3.
    pub b3: f64,
    /// Volumetric compliance D1 (0 = incompressible, no volumetric term).
    pub d1: f64,
}

impl Default for AfParams {
    /// Jaradat 2022, table 3.2.
    fn default() -> Self {
        AfParams { c10: 0.0146, c20: -0.0189, c30: 0.041, a3: 0.03, b3: 120.0, d1: 0.0 }
    }
}

impl AfParams {
    /// The values in `PROPS` order: C10, C20, C30, a3, b3, D1.
    pub fn props(&self) -> [f64; 6] {
        [self.c10, self.c20, self.c30, self.a3, self.b3, self.d1]
    }
}

/// Energy and derivatives at one invariant set, in `UANISOHYPER_INV` layout (0-based arrays).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AfEnergy {
    /// U, the strain energy density (MPa).
    pub u: f64,
    /// ∂U/∂I_i.
    pub ui1: [f64; N_INV],
    /// ∂²U/∂I_i∂I_j, packed (see [`packed`]).
    pub ui2: [f64; N_PACKED],
}

/// 0-based position of (i, j) (0-based invariants) in the packed table: ABAQUS's 1-based
/// `indx(i, j) = min + max(max−1)/2`, minus one.
pub fn packed(i: usize, j: usize) -> usize {
    let (lo, hi) = if i <= j { (i + 1, j + 1) } else { (j + 1, i + 1) };
    lo + hi * (hi - 1) / 2 - 1
}

/// Energy, first and second invariant derivatives of the annulus material at `inv`.
///
/// The isochoric part is the solver's own energy ([`crate::fe::material::annulus::yeoh_fibre_energy`]),
/// differentiated with respect to (Ī1, Ī4(11), Ī4(22)) by forward-mode AD, so the template check and the
/// solver cannot drift apart.
pub fn af_energy(inv: &[f64; N_INV], p: &AfParams) -> AfEnergy {
    let mut e = AfEnergy { u: 0.0, ui1: [0.0; N_INV], ui2: [0.0; N_PACKED] };
    let vars = [0, I4_11, I4_22];
    let i1 = Hd6::var(0, inv[0], 1.0);
    let i4 = [Hd6::var(1, inv[I4_11], 1.0), Hd6::var(2, inv[I4_22], 1.0)];
    let fibre = FibreLaw { k1: p.a3, k2: p.b3 };
    let w = yeoh_fibre_energy(i1, &i4, &[p.c10, p.c20, p.c30], Some(&fibre));
    e.u = w.v;
    for (a, &ia) in vars.iter().enumerate() {
        e.ui1[ia] = w.g[a];
        for (b, &ib) in vars.iter().enumerate().skip(a) {
            e.ui2[packed(ia, ib)] = w.h[a][b];
        }
    }
    if p.d1 > 0.0 {
        let dj = inv[2] - 1.0;
        e.u += dj * dj / p.d1;
        e.ui1[2] += 2.0 * dj / p.d1;
        e.ui2[packed(2, 2)] += 2.0 / p.d1;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_index_follows_abaqus_indx() {
        // indx(1,1)=1, indx(1,2)=2, indx(2,2)=3, indx(1,3)=4, indx(9,9)=45 (1-based).
        assert_eq!(packed(0, 0), 0);
        assert_eq!(packed(0, 1), 1);
        assert_eq!(packed(1, 0), 1);
        assert_eq!(packed(1, 1), 2);
        assert_eq!(packed(0, 2), 3);
        assert_eq!(packed(8, 8), N_PACKED - 1);
    }

    #[test]
    fn reference_state_has_zero_energy_and_yeoh_slope() {
        let e = af_energy(&[3.0, 3.0, 1.0, 1.0, 1.0, 0.75, 1.0, 1.0, 1.0], &AfParams::default());
        assert_eq!(e.u, 0.0);
        assert_eq!(e.ui1[0], 0.0146);
        assert_eq!(e.ui1[I4_11], 0.0);
    }
}
