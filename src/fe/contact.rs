//! Frictionless node-to-facet contact geometry: which master triangle a slave meets, and the signed distance
//! from the triangle's plane with its exact first and second derivatives (the penalty's force and tangent).

use crate::fe::ad::{Hd, Real};
use crate::fe::cavity;

/// Signed distance g = (x_s − x_a)·n of slave `s` from the plane of master triangle (a, b, c), n = (b − a) ×
/// (c − a) / |…|, with its gradient and Hessian in (x_s, x_a, x_b, x_c).
pub fn plane_gap(x: &[[f64; 3]], s: usize, [a, b, c]: [usize; 3]) -> Hd<12> {
    let v: [[Hd<12>; 3]; 4] =
        std::array::from_fn(|p| std::array::from_fn(|i| Hd::var(3 * p + i, x[[s, a, b, c][p]][i], 1.0)));
    let d = |p: usize, q: usize| -> [Hd<12>; 3] { std::array::from_fn(|i| v[p][i] - v[q][i]) };
    let (r, e1, e2) = (d(0, 1), d(2, 1), d(3, 1));
    let m = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
    (r[0] * m[0] + r[1] * m[1] + r[2] * m[2]) / len
}

/// The master triangle (index into `master`) nearest to slave `s` among `tris` (the only one when there is one,
/// as for the facet held through an increment).
pub(crate) fn nearest(x: &[[f64; 3]], s: usize, master: &[[usize; 3]], tris: &[usize]) -> Option<usize> {
    if let [t] = tris {
        return Some(*t);
    }
    let p = &x[s];
    let dist = |t: usize| {
        let [a, b, c] = master[t];
        closest_on_triangle(p, &x[a], &x[b], &x[c]).1
    };
    tris.iter()
        .map(|&t| (t, dist(t)))
        .fold(None, |best: Option<(usize, f64)>, (t, d)| match best {
            Some((_, bd)) if bd <= d => best,
            _ => Some((t, d)),
        })
        .map(|(t, _)| t)
}

/// The master triangle slave `s` meets among `tris` (indices into `master`; the nearest) and the signed
/// distance from its plane (negative: closed); None if there is none or it is degenerate.
///
/// The assembly passes the one triangle that was nearest at the start of the increment: on a faceted master
/// the normal jumps from one triangle to the next, and a slave that crossed an edge between two Newton
/// iterates made the contact force jump with it, which stalled Newton on the finer disc meshes (the residual
/// halving at every iteration around one master node). Across increments the slave moves on to the nearest
/// facet. (Interpolated nodal normals also remove the jump but, without their derivatives in the tangent,
/// doubled the iterations per increment of the refine-1 disc deck.) The energy ½ k A g² uses the held
/// facet's [`plane_gap`], whose Hessian enters the tangent: without it (the n ⊗ n tangent alone) Newton
/// converged only linearly in the motion step.
pub(crate) fn contact_point(
    x: &[[f64; 3]],
    s: usize,
    master: &[[usize; 3]],
    tris: &[usize],
) -> Option<([usize; 3], f64)> {
    let p = &x[s];
    let t = nearest(x, s, master, tris)?;
    let [a, b, c] = master[t];
    let e1: [f64; 3] = std::array::from_fn(|k| x[b][k] - x[a][k]);
    let e2: [f64; 3] = std::array::from_fn(|k| x[c][k] - x[a][k]);
    let nr = cavity::cross(&e1, &e2);
    let len = cavity::dot(&nr, &nr).sqrt();
    if len <= 0.0 {
        return None;
    }
    Some((master[t], (0..3).map(|k| (p[k] - x[a][k]) * nr[k] / len).sum()))
}

/// Closest point of triangle (a, b, c) to p: barycentric weights and distance (Ericson, Real-Time Collision
/// Detection §5.1.5).
pub fn closest_on_triangle(p: &[f64; 3], a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> ([f64; 3], f64) {
    let ab = tri_sub(b, a);
    let ac = tri_sub(c, a);
    let ap = tri_sub(p, a);
    let d1 = cavity::dot(&ab, &ap);
    let d2 = cavity::dot(&ac, &ap);
    let w = if d1 <= 0.0 && d2 <= 0.0 {
        [1.0, 0.0, 0.0]
    } else {
        let bp = tri_sub(p, b);
        let d3 = cavity::dot(&ab, &bp);
        let d4 = cavity::dot(&ac, &bp);
        let cp = tri_sub(p, c);
        let d5 = cavity::dot(&ab, &cp);
        let d6 = cavity::dot(&ac, &cp);
        let vc = d1 * d4 - d3 * d2;
        let vb = d5 * d2 - d1 * d6;
        let va = d3 * d6 - d5 * d4;
        if d3 >= 0.0 && d4 <= d3 {
            [0.0, 1.0, 0.0]
        } else if d6 >= 0.0 && d5 <= d6 {
            [0.0, 0.0, 1.0]
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            let v = d1 / (d1 - d3);
            [1.0 - v, v, 0.0]
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            let v = d2 / (d2 - d6);
            [1.0 - v, 0.0, v]
        } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            let v = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            [0.0, 1.0 - v, v]
        } else {
            let den = 1.0 / (va + vb + vc);
            let (v, u) = (vb * den, vc * den);
            [1.0 - v - u, v, u]
        }
    };
    let q: [f64; 3] = std::array::from_fn(|m| w[0] * a[m] + w[1] * b[m] + w[2] * c[m]);
    let d = tri_sub(p, &q);
    (w, cavity::dot(&d, &d).sqrt())
}

fn tri_sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
