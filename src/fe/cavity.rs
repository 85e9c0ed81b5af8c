//! Enclosed volume of a triangulated surface and its first and second derivatives (V = Σ x_a·(x_b × x_c)/6 over the closed surface).
//!
//! V = Σ_t (1/6) x_a·(x_b × x_c). For a closed surface it does not depend on the origin; an open surface whose
//! missing faces lie on planes through the origin (symmetry planes) gives the exact volume too, because those
//! faces contribute x·n = 0.

/// Volume enclosed by `tris` (node indices, normals pointing out of the fluid) at positions `x`.
pub fn volume(x: &[[f64; 3]], tris: &[[usize; 3]]) -> f64 {
    tris.iter().map(|t| dot(&x[t[0]], &cross(&x[t[1]], &x[t[2]]))).sum::<f64>() / 6.0
}

/// ∂V/∂x per node (3 per node, all nodes of `x`).
pub fn gradient(x: &[[f64; 3]], tris: &[[usize; 3]]) -> Vec<f64> {
    let mut g = vec![0.0; 3 * x.len()];
    for t in tris {
        for k in 0..3 {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let v = cross(&x[b], &x[c]);
            for i in 0..3 {
                g[3 * a + i] += v[i] / 6.0;
            }
        }
    }
    g
}

/// ∂²V/∂x_a∂x_b as (a, b, 3×3 block) entries; duplicates are meant to be summed.
pub fn hessian(x: &[[f64; 3]], tris: &[[usize; 3]]) -> Vec<(usize, usize, [[f64; 3]; 3])> {
    let mut h = Vec::with_capacity(6 * tris.len());
    for t in tris {
        for k in 0..3 {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            // ∂(x_b × x_c)/∂x_b = −[x_c]×, and its transpose for (b, a).
            let s = skew(&x[c]);
            let m: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| -s[i][j] / 6.0));
            let mt: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[j][i]));
            h.push((a, b, m));
            h.push((b, a, mt));
        }
    }
    h
}

/// Cross product.
pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Dot product.
pub fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn skew(v: &[f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]
}

/// Split faces (triangles or quads, node indices) into triangles with the same orientation.
pub fn triangulate(faces: &[Vec<usize>]) -> Vec<[usize; 3]> {
    let mut t = Vec::new();
    for f in faces {
        for k in 1..f.len().saturating_sub(1) {
            t.push([f[0], f[k], f[k + 1]]);
        }
    }
    t
}
