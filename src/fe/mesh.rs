//! Structured meshes for tests and benchmarks: a brick of hexahedra or (linear or quadratic) tetrahedra and a
//! thick-sphere octant.

use crate::fe::cavity::{cross, dot};
use crate::fe::element::{precompute, ElementKind};
use std::collections::HashMap;

/// Nodes and connectivity of a generated mesh.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Node positions.
    pub nodes: Vec<[f64; 3]>,
    /// Element connectivity (Abaqus order, positive volume).
    pub elements: Vec<Vec<usize>>,
    /// Element kind of all elements.
    pub kind: Option<ElementKind>,
    /// Inner-surface triangles (sphere only), normals pointing away from the centre.
    pub inner: Vec<[usize; 3]>,
}

/// A brick [0,lx]×[0,ly]×[0,lz] of nx×ny×nz hexahedra (or 6 tetrahedra per cell when `tets`).
pub fn brick(n: [usize; 3], l: [f64; 3], tets: bool) -> Mesh {
    let [nx, ny, nz] = n;
    let id = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut m = Mesh::default();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                m.nodes.push([l[0] * i as f64 / nx as f64, l[1] * j as f64 / ny as f64, l[2] * k as f64 / nz as f64]);
            }
        }
    }
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let h = [
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ];
                if tets {
                    // Kuhn split along the 0-6 diagonal: conforming between neighbouring cells.
                    let corner = |b: [usize; 3]| id(i + b[0], j + b[1], k + b[2]);
                    for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
                        let mut b = [0usize; 3];
                        let mut t = vec![corner(b)];
                        for &ax in &perm {
                            b[ax] = 1;
                            t.push(corner(b));
                        }
                        m.elements.push(orient(&m.nodes, t, ElementKind::Tet4));
                    }
                } else {
                    m.elements.push(h.to_vec());
                }
            }
        }
    }
    m.kind = Some(if tets { ElementKind::Tet4 } else { ElementKind::Hex8 });
    m
}

/// Swap nodes so that the element has a positive Jacobian.
fn orient(nodes: &[[f64; 3]], mut e: Vec<usize>, kind: ElementKind) -> Vec<usize> {
    let x: Vec<[f64; 3]> = e.iter().map(|&n| nodes[n]).collect();
    if precompute(kind, &x).is_none() {
        match kind {
            ElementKind::Tet4 => e.swap(1, 2),
            ElementKind::Tet10 => {
                // Swapping corners 2 and 3 swaps edges 1-2 ↔ 1-3 and 2-4 ↔ 3-4, and reverses edge 2-3.
                e.swap(1, 2);
                e.swap(4, 6);
                e.swap(8, 9);
            }
            ElementKind::Hex8 | ElementKind::Hex8I => {
                let (a, b) = e.split_at_mut(4);
                a.swap_with_slice(b);
            }
        }
    }
    e
}

/// Octant (x, y, z ≥ 0) of a thick sphere, inner radius `a`, outer `b`: three cube-sphere patches of n×n
/// cells, `layers` hexahedra through the wall, spaced as (k/layers)^grading (grading > 1 refines the inside).
pub fn sphere_octant(a: f64, b: f64, n: usize, layers: usize, grading: f64) -> Mesh {
    let mut m = Mesh { kind: Some(ElementKind::Hex8), ..Mesh::default() };
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut node = |p: [f64; 3], m: &mut Mesh| {
        let key = p.map(|v| (v * 1e8).round() as i64);
        *index.entry(key).or_insert_with(|| {
            m.nodes.push(p);
            m.nodes.len() - 1
        })
    };
    let at = |patch: usize, s: usize, t: usize, k: usize| {
        let u = (std::f64::consts::FRAC_PI_4 * s as f64 / n as f64).tan();
        let v = (std::f64::consts::FRAC_PI_4 * t as f64 / n as f64).tan();
        let c = match patch {
            0 => [1.0, u, v],
            1 => [v, 1.0, u],
            _ => [u, v, 1.0],
        };
        let len = dot(&c, &c).sqrt();
        let r = a + (b - a) * (k as f64 / layers as f64).powf(grading);
        c.map(|x| r * x / len)
    };
    for patch in 0..3 {
        for k in 0..layers {
            for t in 0..n {
                for s in 0..n {
                    let mut q = |kk: usize, m: &mut Mesh| {
                        [(s, t), (s + 1, t), (s + 1, t + 1), (s, t + 1)].map(|(ss, tt)| node(at(patch, ss, tt, kk), m))
                    };
                    let lo = q(k, &mut m);
                    let hi = q(k + 1, &mut m);
                    let e: Vec<usize> = lo.iter().chain(hi.iter()).copied().collect();
                    let e = orient(&m.nodes, e, ElementKind::Hex8);
                    m.elements.push(e);
                    if k == 0 {
                        for tri in [[lo[0], lo[1], lo[2]], [lo[0], lo[2], lo[3]]] {
                            let x = tri.map(|i| m.nodes[i]);
                            let e1: [f64; 3] = std::array::from_fn(|i| x[1][i] - x[0][i]);
                            let e2: [f64; 3] = std::array::from_fn(|i| x[2][i] - x[0][i]);
                            let outward = dot(&cross(&e1, &e2), &x[0]) > 0.0;
                            m.inner.push(if outward { tri } else { [tri[0], tri[2], tri[1]] });
                        }
                    }
                }
            }
        }
    }
    m
}

/// The C3D10 mesh of a C3D4 mesh: one mid-side node per edge (straight edges, shared between elements).
pub fn to_tet10(m: &Mesh) -> Mesh {
    let mut out =
        Mesh { nodes: m.nodes.clone(), kind: Some(ElementKind::Tet10), inner: m.inner.clone(), ..Mesh::default() };
    let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
    for e in &m.elements {
        let mut t = e.clone();
        for (i, j) in crate::fe::element::TET10_EDGES {
            let (a, b) = (e[i].min(e[j]), e[i].max(e[j]));
            let k = *mid.entry((a, b)).or_insert_with(|| {
                let (p, q) = (out.nodes[a], out.nodes[b]);
                out.nodes.push(std::array::from_fn(|d| 0.5 * (p[d] + q[d])));
                out.nodes.len() - 1
            });
            t.push(k);
        }
        out.elements.push(t);
    }
    out
}
