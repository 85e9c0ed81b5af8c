//! Static condensation of C3D8I's incompatible modes inside the element.
//!
//! The three internal nodes of a C3D8I couple only with their own element, so their 9 unknowns are eliminated
//! element by element before assembly: with the element tangent split into corner (c) and mode (i) blocks,
//! the global system sees K* = K_cc − K_ci K_ii⁻¹ K_ic and the residual r* = r_c − K_ci K_ii⁻¹ r_i, and after
//! each global solve the modes follow from Δα = −K_ii⁻¹ (r_i + K_ic Δu_c). This is exact Gaussian elimination
//! of the full Newton system, so the iterates are those of the uncondensed solve, with a third of the
//! unknowns (88k → 30k on the refine-4 disc) and a sparsity pattern 2.4× smaller.

use crate::fe::element::ElementResponse;
use nalgebra::{SMatrix, SVector};

/// Corner unknowns of a C3D8I (8 nodes × 3).
pub const CORNERS: usize = 24;
/// Incompatible-mode unknowns of a C3D8I (3 internal nodes × 3).
pub const MODES: usize = 9;
/// Length of one element's recovery data: K_ii⁻¹ K_ic (9 × 24, row-major), then K_ii⁻¹ r_i (9).
pub const RECOVERY: usize = MODES * CORNERS + MODES;

/// Condenses the modes out of a C3D8I response: the corner block of `out.k` becomes K*, `recovery` receives
/// K_ii⁻¹ K_ic and K_ii⁻¹ r_i, and the returned vector is the residual correction −K_ci K_ii⁻¹ r_i to add to
/// the corner forces. `None` if K_ii is singular (a collapsed element).
pub fn condense(out: &mut ElementResponse, recovery: &mut [f64]) -> Option<[f64; CORNERS]> {
    let kii = SMatrix::<f64, MODES, MODES>::from_fn(|a, b| out.k[CORNERS + a][CORNERS + b]);
    let lu = kii.lu();
    let kic = SMatrix::<f64, MODES, CORNERS>::from_fn(|a, b| out.k[CORNERS + a][b]);
    let ri = SVector::<f64, MODES>::from_fn(|a, _| out.f[CORNERS + a]);
    let h = lu.solve(&kic)?;
    let g = lu.solve(&ri)?;
    if !h.iter().chain(g.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let mut dr = [0.0; CORNERS];
    for a in 0..CORNERS {
        let kci: [f64; MODES] = std::array::from_fn(|m| out.k[a][CORNERS + m]);
        dr[a] = -(0..MODES).map(|m| kci[m] * g[m]).sum::<f64>();
        for b in 0..CORNERS {
            out.k[a][b] -= (0..MODES).map(|m| kci[m] * h[(m, b)]).sum::<f64>();
        }
    }
    for m in 0..MODES {
        for b in 0..CORNERS {
            recovery[m * CORNERS + b] = h[(m, b)];
        }
        recovery[MODES * CORNERS + m] = g[m];
    }
    Some(dr)
}

/// The modes' increment Δα = −s K_ii⁻¹ r_i − K_ii⁻¹ K_ic Δu_c for a corner increment `du_c` (s scales the
/// residual term: a line-search step of length s along the Newton direction).
pub fn recover(recovery: &[f64], du_c: &[f64; CORNERS], s: f64) -> [f64; MODES] {
    std::array::from_fn(|m| {
        let row = &recovery[m * CORNERS..(m + 1) * CORNERS];
        -s * recovery[MODES * CORNERS + m] - row.iter().zip(du_c).map(|(h, d)| h * d).sum::<f64>()
    })
}
