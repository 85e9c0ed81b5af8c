//! Enclosed volume of a surface of element faces and its first and second derivatives, and the follower
//! pressure on a face.
//!
//! V = (1/3) ∮ x·n da over the faces as the elements interpolate them: flat triangles, bilinear quadrilaterals
//! (2×2 Gauss, exact: the integrand is biquadratic) and quadratic triangles. Its gradient is ∮ N_a n da, the nodal
//! force of a unit follower pressure, and its Hessian that force's derivative ([`face_load`]). For a closed
//! surface V does not depend on the origin; an open surface whose missing faces lie on planes through the origin
//! (symmetry planes) gives the exact volume too, because those faces contribute x·n = 0. A quadrilateral is not
//! split into triangles: a split along one diagonal measures the faces' warp as a volume change at first order,
//! which the elements do not see, so a pressure would drive that warp on a soft wall.

/// Volume enclosed by `faces` (3, 4 or 6 node indices each, normals pointing out of the fluid) at positions `x`.
pub fn volume(x: &[[f64; 3]], faces: &[Vec<usize>]) -> f64 {
    let mut v = 0.0;
    for face in faces {
        let Some((pts, shape)) = rule(face.len()) else { continue };
        for (q, w) in pts {
            let (nn, dn) = shape(q);
            let (mut p, mut t1, mut t2) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            for (b, &node) in face.iter().enumerate() {
                for i in 0..3 {
                    p[i] += nn[b] * x[node][i];
                    t1[i] += dn[b][0] * x[node][i];
                    t2[i] += dn[b][1] * x[node][i];
                }
            }
            v += w * dot(&p, &cross(&t1, &t2)) / 3.0;
        }
    }
    v
}

/// One 3×3 block (a, b, ∂²V/∂x_a∂x_b) of the Hessian.
pub type Block = (usize, usize, [[f64; 3]; 3]);

/// ∂V/∂x per node (3 per node, all nodes of `x`): the nodal force of a unit follower pressure.
pub fn gradient(x: &[[f64; 3]], faces: &[Vec<usize>]) -> Vec<f64> {
    derivatives(x, faces, false).0
}

/// ∂²V/∂x_a∂x_b as (a, b, 3×3 block) entries; duplicates are meant to be summed. Symmetric summed over a closed
/// surface.
pub fn hessian(x: &[[f64; 3]], faces: &[Vec<usize>]) -> Vec<Block> {
    derivatives(x, faces, true).1
}

/// [`gradient`] and, when `with_hessian`, [`hessian`] from one pass over the faces (the solver needs both at
/// every assembly).
pub fn derivatives(x: &[[f64; 3]], faces: &[Vec<usize>], with_hessian: bool) -> (Vec<f64>, Vec<Block>) {
    let mut g = vec![0.0; 3 * x.len()];
    let mut h = Vec::new();
    for face in faces {
        let Some(load) = face_load(x, face, 1.0, with_hessian) else { continue };
        for (a, &na) in face.iter().enumerate() {
            for i in 0..3 {
                g[3 * na + i] += load.forces[a][i];
            }
            if with_hessian {
                h.extend(face.iter().enumerate().map(|(b, &nb)| (na, nb, load.stiffness[a][b])));
            }
        }
    }
    (g, h)
}

/// Reverse a face's orientation (3, 4 or 6 nodes: corners, then the quadratic triangle's mid-sides 1-2, 2-3, 3-1).
pub fn reversed(face: &[usize]) -> Vec<usize> {
    match face.len() {
        6 => vec![face[0], face[2], face[1], face[5], face[4], face[3]],
        _ => {
            let mut f = face.to_vec();
            f[1..].reverse();
            f
        }
    }
}

/// Shape functions of a face at a parametric point: their values and parametric
/// derivatives.
type Shape = fn([f64; 2]) -> (Vec<f64>, Vec<[f64; 2]>);

/// A face's quadrature points with their weights, and its shape functions.
type Rule = (Vec<([f64; 2], f64)>, Shape);

fn rule(n: usize) -> Option<Rule> {
    Some(match n {
        4 => {
            let g = 1.0 / 3f64.sqrt();
            (vec![([-g, -g], 1.0), ([g, -g], 1.0), ([g, g], 1.0), ([-g, g], 1.0)], |q| {
                let s = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
                let n = s.iter().map(|c| 0.25 * (1.0 + c[0] * q[0]) * (1.0 + c[1] * q[1])).collect();
                let d =
                    s.iter().map(|c| [0.25 * c[0] * (1.0 + c[1] * q[1]), 0.25 * c[1] * (1.0 + c[0] * q[0])]).collect();
                (n, d)
            })
        }
        3 => (vec![([1.0 / 3.0, 1.0 / 3.0], 0.5)], |q| {
            (vec![1.0 - q[0] - q[1], q[0], q[1]], vec![[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
        }),
        // Quadratic triangle (C3D10 face: corners, then mid-sides 1-2, 2-3, 3-1), degree-2 rule: exact for flat
        // faces, where N_a (t1 × t2) is quadratic.
        6 => {
            let pts = [[1.0 / 6.0, 1.0 / 6.0], [2.0 / 3.0, 1.0 / 6.0], [1.0 / 6.0, 2.0 / 3.0]];
            (pts.iter().map(|&p| (p, 1.0 / 6.0)).collect(), |q| {
                let l = [1.0 - q[0] - q[1], q[0], q[1]];
                let dl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
                let mut n: Vec<f64> = l.iter().map(|&li| li * (2.0 * li - 1.0)).collect();
                let mut d: Vec<[f64; 2]> = (0..3).map(|i| dl[i].map(|g| (4.0 * l[i] - 1.0) * g)).collect();
                for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                    n.push(4.0 * l[i] * l[j]);
                    d.push(std::array::from_fn(|k| 4.0 * (l[j] * dl[i][k] + l[i] * dl[j][k])));
                }
                (n, d)
            })
        }
        _ => return None,
    })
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

/// A follower pressure's nodal forces on one face (in the face's node order), and their derivatives.
pub struct FaceLoad {
    /// p ∫ N_a n da per node a.
    pub forces: Vec<[f64; 3]>,
    /// ∂f_a/∂x_b blocks, [a][b] (empty unless asked for).
    pub stiffness: Vec<Vec<[[f64; 3]; 3]>>,
}

/// Nodal forces p ∫ N_a n da of a follower pressure on a flat triangle, a quadratic triangle or a bilinear
/// quadrilateral (2×2 Gauss), with their derivatives when `with_stiffness`; None for another face.
pub fn face_load(x: &[[f64; 3]], face: &[usize], p: f64, with_stiffness: bool) -> Option<FaceLoad> {
    let (pts, shape) = rule(face.len())?;
    let n = face.len();
    let mut f = vec![[0.0; 3]; n];
    let mut k = if with_stiffness { vec![vec![[[0.0; 3]; 3]; n]; n] } else { Vec::new() };
    for (q, w) in pts {
        let (nn, dn) = shape(q);
        let mut t1 = [0.0; 3];
        let mut t2 = [0.0; 3];
        for (b, &node) in face.iter().enumerate() {
            for i in 0..3 {
                t1[i] += dn[b][0] * x[node][i];
                t2[i] += dn[b][1] * x[node][i];
            }
        }
        let nrm = cross(&t1, &t2);
        let (s1, s2) = (skew(&t1), skew(&t2));
        for a in 0..n {
            for i in 0..3 {
                f[a][i] += p * w * nn[a] * nrm[i];
                if !with_stiffness {
                    continue;
                }
                for b in 0..n {
                    for j in 0..3 {
                        k[a][b][i][j] += p * w * nn[a] * (-dn[b][0] * s2[i][j] + dn[b][1] * s1[i][j]);
                    }
                }
            }
        }
    }
    Some(FaceLoad { forces: f, stiffness: k })
}
