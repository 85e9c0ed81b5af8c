//! Frictionless node-to-surface contact geometry: which master triangle a slave meets, and the signed distance
//! from the master surface with its exact first and second derivatives (the penalty's force and tangent).
//!
//! The master surface is smoothed as ABAQUS/Standard smooths node-to-surface masters: each triangle is a Nagata
//! patch (Nagata 2005, "Simple local interpolation of surfaces using normal vectors", CAGD 22:327), the
//! quadratic surface through the triangle's corners with the surface's averaged normals there. Neighbouring
//! patches share their edge curves, so a slave moving from one triangle to the next keeps its gap, and the patch
//! held through an increment follows the surface's curvature past its edges instead of its flat plane.

use crate::fe::ad::{Hd, Real};
use crate::fe::cavity;

/// A master triangle's corner normals in the triangle's own frame (edge a→b, in-plane normal to it, facet
/// normal), so that they turn with the triangle within an increment.
pub type CornerNormals = [[f64; 3]; 3];

/// Angle (degrees) between a triangle's normal and the averaged normal at a corner beyond which the corner is a
/// crease: the triangle keeps its own normal there (a box edge is not rounded).
const CREASE_DEG: f64 = 40.0;

/// The corner normals of every triangle of a master surface at positions `x`: at each node the area-weighted
/// mean of its triangles' normals, or the triangle's own normal at a crease.
pub fn corner_normals(x: &[[f64; 3]], master: &[[usize; 3]]) -> Vec<CornerNormals> {
    let mut mean: std::collections::HashMap<usize, [f64; 3]> = std::collections::HashMap::new();
    let normal = |[a, b, c]: [usize; 3]| cavity::cross(&tri_sub(&x[b], &x[a]), &tri_sub(&x[c], &x[a]));
    for &t in master {
        let m = normal(t);
        for n in t {
            let e = mean.entry(n).or_default();
            (0..3).for_each(|k| e[k] += m[k]);
        }
    }
    let cos_crease = CREASE_DEG.to_radians().cos();
    master
        .iter()
        .map(|&t| {
            let [a, b, _] = t;
            let m = normal(t);
            let (Some(n), Some(t1)) = (unit(&m), unit(&tri_sub(&x[b], &x[a]))) else {
                return [[0.0, 0.0, 1.0]; 3];
            };
            let t2 = cavity::cross(&n, &t1);
            t.map(|v| {
                let avg = unit(&mean[&v]).filter(|q| cavity::dot(q, &n) >= cos_crease).unwrap_or(n);
                [cavity::dot(&avg, &t1), cavity::dot(&avg, &t2), cavity::dot(&avg, &n)]
            })
        })
        .collect()
}

fn unit(v: &[f64; 3]) -> Option<[f64; 3]> {
    let l = cavity::dot(v, v).sqrt();
    (l > 0.0).then(|| v.map(|c| c / l))
}

/// Signed distance of slave `p[0]` from the Nagata patch of triangle (`p[1]`, `p[2]`, `p[3]`) with corner normals
/// `corners` (positive on the side the triangle's normal points to), generic so that [`Hd`] gives its exact
/// derivatives.
///
/// The foot point is the patch point at the slave's projection on the flat triangle, and the distance is taken
/// along the patch's normal there: one smooth function of the positions, defined for a slave beyond the
/// triangle's edges too (the held facet of an increment continued along the surface's curvature). A Newton
/// search for the closest patch point instead converged, for slaves a millimetre deep, to a point from which
/// the slave looked outside.
fn patch_gap<R: Real>(p: &[[R; 3]; 4], corners: &CornerNormals) -> R {
    let sub = |a: &[R; 3], b: &[R; 3]| -> [R; 3] { std::array::from_fn(|i| a[i] - b[i]) };
    let dot = |a: &[R; 3], b: &[R; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: &[R; 3], b: &[R; 3]| -> [R; 3] {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    };
    let scaled = |a: &[R; 3], k: R| -> [R; 3] { a.map(|c| c * k) };
    let [s, a, b, c] = p;
    let (e1, e2) = (sub(b, a), sub(c, a));
    let m = cross(&e1, &e2);
    let n = scaled(&m, R::cst(1.0) / dot(&m, &m).sqrt());
    let t1 = scaled(&e1, R::cst(1.0) / dot(&e1, &e1).sqrt());
    let t2 = cross(&n, &t1);
    let normal = |k: usize| -> [R; 3] {
        let [u, v, w] = corners[k];
        std::array::from_fn(|i| t1[i].scale(u) + t2[i].scale(v) + n[i].scale(w))
    };
    let (na, nb, nc) = (normal(0), normal(1), normal(2));
    // The edge curve x(t) = (1 − t) x0 + t x1 − c t (1 − t) bulges along the mean normal v by as much as the
    // normals turn along the chord (Nagata's coefficient without its term along n0 − n1, which divides by
    // 1 − n0·n1 and blows up for nearly parallel normals not quite normal to the chord).
    let coefficient = |d: [R; 3], n0: &[R; 3], n1: &[R; 3]| -> [R; 3] {
        let v: [R; 3] = std::array::from_fn(|i| (n0[i] + n1[i]).scale(0.5));
        let dv: [R; 3] = std::array::from_fn(|i| (n0[i] - n1[i]).scale(0.5));
        // Normals far from normal to the chord: a crease, kept straight.
        if dot(&d, &v).val().abs() > 0.5 * dot(&d, &d).sqrt().val() {
            return [R::cst(0.0); 3];
        }
        let alpha = dot(&d, &dv) / (R::cst(1.0) - dot(n0, &dv));
        v.map(|q| q * alpha)
    };
    let cab = coefficient(sub(b, a), &na, &nb);
    let cbc = coefficient(sub(c, b), &nb, &nc);
    let cca = coefficient(sub(a, c), &nc, &na);
    // The flat triangle's projection, in barycentric weights (w, u, v) of (a, b, c).
    let (u, v) = projection(&sub(s, a), &e1, &e2);
    let w = R::cst(1.0) - u - v;
    let x: [R; 3] =
        std::array::from_fn(|i| a[i] * w + b[i] * u + c[i] * v - cab[i] * w * u - cbc[i] * u * v - cca[i] * v * w);
    let xu: [R; 3] = std::array::from_fn(|i| e1[i] - cab[i] * (w - u) - cbc[i] * v + cca[i] * v);
    let xv: [R; 3] = std::array::from_fn(|i| e2[i] + cab[i] * u - cbc[i] * u - cca[i] * (w - v));
    let nr = cross(&xu, &xv);
    dot(&sub(s, &x), &nr) / dot(&nr, &nr).sqrt()
}

/// Barycentric weights (u, v) of b and c of the projection of r = x − a on the plane of a triangle with edges
/// e1 = b − a and e2 = c − a (NaN or infinite for a degenerate triangle).
fn projection<R: Real>(r: &[R; 3], e1: &[R; 3], e2: &[R; 3]) -> (R, R) {
    let dot = |a: &[R; 3], b: &[R; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (d11, d12, d22) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
    let (r1, r2) = (dot(r, e1), dot(r, e2));
    let det = d11 * d22 - d12 * d12;
    ((d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det)
}

/// [`patch_gap`] of slave `s` on triangle `tri` at positions `x`, with its gradient and Hessian in
/// (x_s, x_a, x_b, x_c).
pub fn patch_gap_hd(x: &[[f64; 3]], s: usize, tri: [usize; 3], corners: &CornerNormals) -> Hd<12> {
    let [a, b, c] = tri;
    let v: [[Hd<12>; 3]; 4] =
        std::array::from_fn(|p| std::array::from_fn(|i| Hd::var(3 * p + i, x[[s, a, b, c][p]][i], 1.0)));
    patch_gap(&v, corners)
}

/// [`patch_gap`]'s value alone.
pub(crate) fn patch_gap_value(x: &[[f64; 3]], s: usize, [a, b, c]: [usize; 3], corners: &CornerNormals) -> f64 {
    patch_gap(&[x[s], x[a], x[b], x[c]], corners)
}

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

/// The master triangle (index into `master`) slave `s` meets among `tris` (the only one when there is one, as
/// for the facet held through an increment): the nearest in distance; among triangles as near as that (a slave
/// on a master node or edge is as near every triangle round it), one the slave projects onto, with the nearest
/// plane.
///
/// A triangle the slave does not project onto extends its plane under the slave, where the true surface has
/// turned away: its gap is wrong by the turn times the distance beyond the edge.
pub(crate) fn nearest(x: &[[f64; 3]], s: usize, master: &[[usize; 3]], tris: &[usize]) -> Option<usize> {
    if let [t] = tris {
        return Some(*t);
    }
    let p = &x[s];
    let dist: Vec<(usize, f64)> = tris
        .iter()
        .map(|&t| {
            let [a, b, c] = master[t];
            (t, closest_on_triangle(p, &x[a], &x[b], &x[c]).1)
        })
        .collect();
    let &(t0, d0) = dist.iter().min_by(|a, b| a.1.total_cmp(&b.1))?;
    let [a, b, c] = master[t0];
    let size =
        [(a, b), (b, c), (c, a)].iter().map(|&(i, j)| norm_sq(&tri_sub(&x[i], &x[j]))).fold(0.0, f64::max).sqrt();
    let tie = d0 + 1e-6 * size;
    let on_plane = dist
        .iter()
        .filter(|&&(t, d)| d <= tie && outside_by(x, s, master[t]) <= ON_EDGE)
        .filter_map(|&(t, _)| plane_distance(x, s, master[t]).map(|g| (t, g.abs())))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    Some(on_plane.map_or(t0, |(t, _)| t))
}

fn norm_sq(v: &[f64; 3]) -> f64 {
    cavity::dot(v, v)
}

/// Barycentric slack under which a slave counts as projecting onto a triangle: a slave on an edge of the mesh
/// (a node of the slave's own mesh level with the master's) projects onto it only to round-off.
pub(crate) const ON_EDGE: f64 = 1e-9;

/// How far slave `s` projects outside triangle (a, b, c), in barycentric weight: the most negative weight of its
/// projection on the triangle's plane, negated (0 inside; infinite for a degenerate triangle).
pub(crate) fn outside_by(x: &[[f64; 3]], s: usize, [a, b, c]: [usize; 3]) -> f64 {
    let (v, w) = projection(&tri_sub(&x[s], &x[a]), &tri_sub(&x[b], &x[a]), &tri_sub(&x[c], &x[a]));
    if !(v.is_finite() && w.is_finite()) {
        return f64::INFINITY;
    }
    (-v).max(-w).max(v + w - 1.0).max(0.0)
}

/// How far slave `s` projects outside triangle (a, b, c) across the edges flagged in `shared` (edge (b, c),
/// (a, c), (a, b): those another triangle of the surface continues), in barycentric weight; 0 when it is outside
/// only across the surface's rim, where no other triangle could take it.
pub(crate) fn outside_across(x: &[[f64; 3]], s: usize, [a, b, c]: [usize; 3], shared: [bool; 3]) -> f64 {
    let (v, w) = projection(&tri_sub(&x[s], &x[a]), &tri_sub(&x[b], &x[a]), &tri_sub(&x[c], &x[a]));
    if !(v.is_finite() && w.is_finite()) {
        return f64::INFINITY;
    }
    let beyond = [v + w - 1.0, -v, -w];
    (0..3).filter(|&i| shared[i]).map(|i| beyond[i]).fold(0.0, f64::max)
}

/// Per triangle of a surface, which of its edges (b, c), (a, c), (a, b) another triangle shares.
pub(crate) fn shared_edges(tris: &[[usize; 3]]) -> Vec<[bool; 3]> {
    let key = |p: usize, q: usize| (p.min(q), p.max(q));
    let edges = |[a, b, c]: [usize; 3]| [key(b, c), key(a, c), key(a, b)];
    let mut count: std::collections::HashMap<(usize, usize), usize> = std::collections::HashMap::new();
    for &t in tris {
        for e in edges(t) {
            *count.entry(e).or_default() += 1;
        }
    }
    tris.iter().map(|&t| edges(t).map(|e| count[&e] > 1)).collect()
}

/// Signed distance of slave `s` from the plane of triangle (a, b, c); None if it is degenerate.
pub(crate) fn plane_distance(x: &[[f64; 3]], s: usize, [a, b, c]: [usize; 3]) -> Option<f64> {
    let e1 = tri_sub(&x[b], &x[a]);
    let e2 = tri_sub(&x[c], &x[a]);
    let nr = cavity::cross(&e1, &e2);
    let len = cavity::dot(&nr, &nr).sqrt();
    (len > 0.0).then(|| cavity::dot(&tri_sub(&x[s], &x[a]), &nr) / len)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles of the unit square, (0, 1, 2) and (0, 2, 3), share only the diagonal 0-2.
    const SQUARE: [[usize; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

    fn square_with(slave: [f64; 3]) -> Vec<[f64; 3]> {
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], slave]
    }

    #[test]
    fn only_the_diagonal_is_shared() {
        // Edges in (b, c), (a, c), (a, b) order: triangle (0, 1, 2) has 1-2, 0-2, 0-1; the diagonal 0-2 is second.
        assert_eq!(shared_edges(&SQUARE), vec![[false, true, false], [false, false, true]]);
    }

    #[test]
    fn a_slide_counts_across_shared_edges_only() {
        let shared = shared_edges(&SQUARE);
        // (0.5, −0.3) lies 0.3 beyond the rim edge 0-1 of triangle (0, 1, 2): its weight on vertex 2 is −0.3.
        let x = square_with([0.5, -0.3, 0.0]);
        assert!((outside_by(&x, 4, SQUARE[0]) - 0.3).abs() < 1e-12);
        assert_eq!(outside_across(&x, 4, SQUARE[0], shared[0]), 0.0);
        // (0.2, 0.5) lies across the diagonal, inside triangle (0, 2, 3): on (0, 1, 2) its weights are
        // (0.8, −0.3, 0.5), so it is 0.3 beyond the shared edge.
        let x = square_with([0.2, 0.5, 0.0]);
        assert!((outside_across(&x, 4, SQUARE[0], shared[0]) - 0.3).abs() < 1e-12);
        assert!(outside_across(&x, 4, SQUARE[1], shared[1]).abs() < 1e-12);
    }
}
