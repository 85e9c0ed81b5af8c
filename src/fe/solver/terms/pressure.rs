//! Follower pressure on element faces: p ∫ N_a n da on the current surface, with its (non-symmetric) tangent.

use super::{At, Contribution, Coupler};
use crate::fe::cavity;
use crate::fe::error::FeError;
use crate::fe::model::{FeModel, Step};
use crate::fe::solver::{Assembled, Prepared};

/// The step's pressure loads.
pub(super) struct Pressures;

impl Contribution for Pressures {
    fn couple(&self, prep: &Prepared, c: &mut Coupler) -> Result<(), FeError> {
        let nn = prep.model.nodes.len();
        for s in &prep.model.steps {
            for f in s.pressures.iter().flat_map(|p| p.faces.iter()) {
                if f.iter().any(|&a| a >= nn) {
                    return Err(FeError::Model("pressure load: node index out of range".into()));
                }
                c.nodes(f);
            }
        }
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        let sys = at.sys;
        for (load, &p) in at.step.pressures.iter().zip(&at.st.pressure) {
            for face in &load.faces {
                for (nodes, f, k) in face_load(at.x, face, p) {
                    for (ai, &na) in nodes.iter().enumerate() {
                        for i in 0..3 {
                            a.r[3 * na + i] += f[ai][i];
                            for (bi, &nb) in nodes.iter().enumerate() {
                                for j in 0..3 {
                                    sys.add(&mut a.values, 3 * na + i, 3 * nb + j, k[ai][bi][i][j]);
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(0.0)
    }

    fn reaches(&self, model: &FeModel, nodes: &mut Vec<usize>) {
        for s in &model.steps {
            nodes.extend(s.pressures.iter().flat_map(|p| p.faces.iter().flatten()));
        }
    }

    fn symmetric(&self, step: &Step) -> bool {
        step.pressures.is_empty()
    }
}

/// Nodal forces p ∫ N_a n da of a follower pressure on a flat triangle, a quadratic triangle or a bilinear
/// quadrilateral (2×2 Gauss),
/// with their derivatives: returns (nodes, force per node, ∂f_a/∂x_b blocks).
#[allow(clippy::type_complexity)]
fn face_load(x: &[[f64; 3]], face: &[usize], p: f64) -> Vec<(Vec<usize>, Vec<[f64; 3]>, Vec<Vec<[[f64; 3]; 3]>>)> {
    let (pts, shape): (Vec<([f64; 2], f64)>, fn([f64; 2]) -> (Vec<f64>, Vec<[f64; 2]>)) = match face.len() {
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
        _ => return Vec::new(),
    };
    let n = face.len();
    let mut f = vec![[0.0; 3]; n];
    let mut k = vec![vec![[[0.0; 3]; 3]; n]; n];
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
        let nrm = cavity::cross(&t1, &t2);
        let (s1, s2) = (skew(&t1), skew(&t2));
        for a in 0..n {
            for i in 0..3 {
                f[a][i] += p * w * nn[a] * nrm[i];
                for b in 0..n {
                    for j in 0..3 {
                        k[a][b][i][j] += p * w * nn[a] * (-dn[b][0] * s2[i][j] + dn[b][1] * s1[i][j]);
                    }
                }
            }
        }
    }
    vec![(face.to_vec(), f, k)]
}

fn skew(v: &[f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]
}
