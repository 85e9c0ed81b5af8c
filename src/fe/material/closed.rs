//! Closed-form stress and tangent of the invariant-based energies (neo-Hooke, Yeoh, two-family fibres).
//!
//! Same energies as [`super::yeoh`], differentiated by hand through the chain rule over the invariants
//! (I1, I3, I4): W = Ŵ(I1, I3, I4…) ⇒ S = Σ Ŵ_k ∂I_k/∂E and D = Ŵ_3 ∂²I3/∂E² + Σ Ŵ_kl ∂I_k/∂E ⊗ ∂I_l/∂E
//! (I1 and I4 are linear in C). This costs a few 6×6 outer products per Gauss point instead of the ~40
//! hyper-dual multiplications of the [`crate::fe::ad::Hd6`] path, which the tests keep as the reference.

use super::yeoh::FibreLaw;
use super::IsoResponse;

/// dC_q/dE_q with engineering shears (E variables), in Voigt order [11, 22, 33, 12, 23, 13].
const SEED: [f64; 6] = [2.0, 2.0, 2.0, 1.0, 1.0, 1.0];

/// Gradient and Hessian of I3 = det C with respect to the E variables.
fn i3_derivatives(c: &[f64; 6]) -> (f64, [f64; 6], [[f64; 6]; 6]) {
    let [c11, c22, c33, c12, c23, c13] = *c;
    let i3 = c11 * c22 * c33 + 2.0 * c12 * c23 * c13 - c11 * c23 * c23 - c22 * c13 * c13 - c33 * c12 * c12;
    let dc = [
        c22 * c33 - c23 * c23,
        c11 * c33 - c13 * c13,
        c11 * c22 - c12 * c12,
        2.0 * (c23 * c13 - c33 * c12),
        2.0 * (c12 * c13 - c11 * c23),
        2.0 * (c12 * c23 - c22 * c13),
    ];
    let mut h = [[0.0; 6]; 6];
    let mut set = |i: usize, j: usize, v: f64| {
        h[i][j] = v * SEED[i] * SEED[j];
        h[j][i] = h[i][j];
    };
    set(0, 1, c33);
    set(0, 2, c22);
    set(1, 2, c11);
    set(0, 4, -2.0 * c23);
    set(1, 5, -2.0 * c13);
    set(2, 3, -2.0 * c12);
    set(3, 3, -2.0 * c33);
    set(4, 4, -2.0 * c11);
    set(5, 5, -2.0 * c22);
    set(3, 4, 2.0 * c13);
    set(3, 5, 2.0 * c23);
    set(4, 5, 2.0 * c12);
    (i3, std::array::from_fn(|q| dc[q] * SEED[q]), h)
}

/// Derivatives of an isochoric invariant Ī = I·I3^(−1/3) with respect to (I, I3): (Ī, Ī_I, Ī_3, Ī_I3, Ī_33).
fn isochoric(i: f64, i3: f64, p: f64) -> (f64, f64, f64, f64, f64) {
    let bar = i * p;
    (bar, p, -bar / (3.0 * i3), -p / (3.0 * i3), 4.0 * bar / (9.0 * i3 * i3))
}

/// Yeoh (`c` = [C10, C20, C30]; neo-Hooke is [μ/2, 0, 0]) plus the fibre term along `dirs` (tension only).
pub(crate) fn yeoh_fibre(cv: &[f64; 6], c: &[f64; 3], fibre: Option<&FibreLaw>, dirs: &[[f64; 3]]) -> IsoResponse {
    let (i3, g3, h3) = i3_derivatives(cv);
    let p = i3.powf(-1.0 / 3.0);
    let i1 = cv[0] + cv[1] + cv[2];
    let g1 = [2.0, 2.0, 2.0, 0.0, 0.0, 0.0];
    let (b1, b1_1, b1_3, b1_13, b1_33) = isochoric(i1, i3, p);
    let x = b1 - 3.0;
    let w = x * (c[0] + x * (c[1] + x * c[2]));
    let w1 = c[0] + x * (2.0 * c[1] + 3.0 * c[2] * x);
    let w2 = 2.0 * c[1] + 6.0 * c[2] * x;
    // Partials of Ŵ over (I1, I3), then the fibres add their (I4, I3) blocks.
    let mut wt = w;
    let (w_1, mut w_3) = (w1 * b1_1, w1 * b1_3);
    let w_11 = w2 * b1_1 * b1_1;
    let w_13 = w2 * b1_1 * b1_3 + w1 * b1_13;
    let mut w_33 = w2 * b1_3 * b1_3 + w1 * b1_33;
    let mut s: [f64; 6] = std::array::from_fn(|q| w_1 * g1[q]);
    let mut d = [[0.0; 6]; 6];
    if let Some(f) = fibre {
        for a in dirs {
            let coef = [a[0] * a[0], a[1] * a[1], a[2] * a[2], 2.0 * a[0] * a[1], 2.0 * a[1] * a[2], 2.0 * a[0] * a[2]];
            let i4: f64 = (0..6).map(|q| coef[q] * cv[q]).sum();
            let (b4, b4_4, b4_3, b4_43, b4_33) = isochoric(i4, i3, p);
            let e = b4 - 1.0;
            if e <= 0.0 {
                continue;
            }
            let ex = (f.k2 * e * e).exp();
            wt += f.k1 / f.k2 * (ex - 1.0);
            let f1 = 2.0 * f.k1 * e * ex;
            let f2 = 2.0 * f.k1 * ex * (1.0 + 2.0 * f.k2 * e * e);
            let g4: [f64; 6] = std::array::from_fn(|q| coef[q] * SEED[q]);
            let w_4 = f1 * b4_4;
            w_3 += f1 * b4_3;
            w_33 += f2 * b4_3 * b4_3 + f1 * b4_33;
            let w_44 = f2 * b4_4 * b4_4;
            let w_43 = f2 * b4_4 * b4_3 + f1 * b4_43;
            for q in 0..6 {
                s[q] += w_4 * g4[q];
            }
            for i in 0..6 {
                for j in 0..6 {
                    d[i][j] += w_44 * g4[i] * g4[j] + w_43 * (g4[i] * g3[j] + g3[i] * g4[j]);
                }
            }
        }
    }
    for q in 0..6 {
        s[q] += w_3 * g3[q];
    }
    for i in 0..6 {
        for j in 0..6 {
            d[i][j] +=
                w_3 * h3[i][j] + w_11 * g1[i] * g1[j] + w_13 * (g1[i] * g3[j] + g3[i] * g1[j]) + w_33 * g3[i] * g3[j];
        }
    }
    IsoResponse { w: wt, s, d }
}
