//! The elements' internal forces and tangents: the element loop, on two threads for large meshes, with the
//! C3D8I modes condensed inside their element.

use super::{At, Contribution, Coupler};
use crate::fe::condense::{self, CORNERS, RECOVERY};
use crate::fe::element::{self, MAX_NODES};
use crate::fe::error::FeError;
use crate::fe::solver::{thermal_strains, Assembled, Prepared, System, NONE};

/// Every element of the model.
pub(super) struct Elements;

impl Contribution for Elements {
    fn couple(&self, prep: &Prepared, c: &mut Coupler) -> Result<(), FeError> {
        for e in &prep.model.elements {
            c.nodes(&e.nodes);
        }
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        let (prep, sys) = (at.prep, at.sys);
        let ne = prep.model.elements.len();
        let temp = &at.st.temp;
        if sys.threads > 1 && ne > 1 {
            // Element halves on two threads, each into its own residual and value arrays, summed afterwards.
            let mid = ne / 2;
            let (c0, c1) = a.c_mean.split_at_mut(mid);
            let (q0, q1) = a.recovery.split_at_mut(prep.cond_prefix[mid] * RECOVERY);
            let mut r1 = sys.take(a.r.len());
            let mut v1 = sys.take(a.values.len());
            let mut rs1 = sys.take(a.rs.len());
            let (r, rs, values) = (&mut a.r, &mut a.rs, &mut a.values);
            let (a0, a1) = std::thread::scope(|sc| {
                let h = sc.spawn(|| {
                    let out = Pass { r: &mut r1, rs: &mut rs1, values: &mut v1, c_mean: c1, recovery: q1 };
                    element_pass(prep, sys, at.x, temp, mid..ne, at.tangent, out)
                });
                let out = Pass { r, rs, values, c_mean: c0, recovery: q0 };
                let a0 = element_pass(prep, sys, at.x, temp, 0..mid, at.tangent, out);
                (a0, h.join().unwrap_or(Err(mid)))
            });
            let (f0, f1) = (a0?, a1?);
            for (x, y) in a.r.iter_mut().zip(&r1) {
                *x += y;
            }
            for (x, y) in a.rs.iter_mut().zip(&rs1) {
                *x += y;
            }
            for (x, y) in a.values.iter_mut().zip(&v1) {
                *x += y;
            }
            sys.give(r1);
            sys.give(v1);
            sys.give(rs1);
            Ok(f0 + f1)
        } else {
            let out = Pass {
                r: &mut a.r,
                rs: &mut a.rs,
                values: &mut a.values,
                c_mean: &mut a.c_mean,
                recovery: &mut a.recovery,
            };
            element_pass(prep, sys, at.x, temp, 0..ne, at.tangent, out)
        }
    }
}

/// What evaluating one element at a time reuses.
pub(in crate::fe::solver) struct Scratch {
    xe: [[f64; 3]; MAX_NODES],
    eps: [f64; MAX_NODES],
    /// The last evaluated element's response.
    pub out: element::ElementResponse,
}

impl Scratch {
    /// Fresh scratch.
    pub fn new() -> Self {
        Scratch { xe: [[0.0; 3]; MAX_NODES], eps: [0.0; MAX_NODES], out: element::ElementResponse::zero() }
    }
}

/// Evaluates element `ei` at positions `x` and nodal temperatures `temp` (its tangent too if `want_k`) into
/// `s.out`; None if it inverts.
pub(in crate::fe::solver) fn respond(
    prep: &Prepared,
    x: &[[f64; 3]],
    temp: &[f64],
    ei: usize,
    want_k: bool,
    s: &mut Scratch,
) -> Option<()> {
    let m = prep.model;
    let e = &m.elements[ei];
    let n = e.nodes.len();
    for (a, &g) in e.nodes.iter().enumerate() {
        s.xe[a] = x[g];
    }
    let k = thermal_strains(m, e, temp, &mut s.eps);
    let th = element::Thermal { strain: &s.eps[..k], rule: m.thermal_rule };
    element::respond_into(&prep.pre[ei], &s.xe[..n], &m.materials[e.material], &e.directions, th, want_k, &mut s.out)
}

/// Where one element pass writes (a thread's share of the element loop).
struct Pass<'a> {
    /// Residual, all DOFs.
    r: &'a mut [f64],
    /// Condensation's corner-residual corrections (empty without condensed elements).
    rs: &'a mut [f64],
    /// Tangent values of the sparsity pattern.
    values: &'a mut [f64],
    /// Per element of the range: mean right Cauchy-Green tensor.
    c_mean: &'a mut [[f64; 6]],
    /// Recovery data of the range's condensed elements.
    recovery: &'a mut [f64],
}

/// Internal forces and tangents of the elements in `range` added into `out`; returns Σ|f_e|² or
/// Err(first inverted element).
fn element_pass(
    prep: &Prepared,
    sys: &System,
    x: &[[f64; 3]],
    temp: &[f64],
    range: std::ops::Range<usize>,
    tangent: bool,
    out_to: Pass,
) -> Result<f64, usize> {
    let Pass { r, rs, values, c_mean, recovery } = out_to;
    let cond0 = prep.cond_prefix[range.start];
    let m = prep.model;
    let mut f_sq = 0.0;
    let mut scratch = Scratch::new();
    let first = range.start;
    for ei in range {
        let e = &m.elements[ei];
        let n = e.nodes.len();
        let want_k = tangent || prep.condensed(ei).is_some();
        respond(prep, x, temp, ei, want_k, &mut scratch).ok_or(ei)?;
        let out = &mut scratch.out;
        c_mean[ei - first] = out.c_mean;
        let slots = &sys.slots[ei];
        let nd = 3 * n;
        for (a, &g) in e.nodes.iter().enumerate() {
            for i in 0..3 {
                let fi = out.f[3 * a + i];
                r[3 * g + i] += fi;
                f_sq += fi * fi;
            }
        }
        // The condensed tangent replaces the corner block; the modes' rows and columns have no slots and are
        // not scattered.
        let mut scattered = nd;
        if let Some(c) = prep.condensed(ei) {
            scattered = CORNERS;
            let q = &mut recovery[(c - cond0) * RECOVERY..(c - cond0 + 1) * RECOVERY];
            let dr = condense::condense(out, q).ok_or(ei)?;
            for (a, &g) in e.nodes[..CORNERS / 3].iter().enumerate() {
                for i in 0..3 {
                    rs[3 * g + i] += dr[3 * a + i];
                }
            }
        }
        if !tangent {
            continue;
        }
        for i in 0..scattered {
            let row = &out.k[i];
            for (j, &sl) in slots[i * nd..i * nd + scattered].iter().enumerate() {
                if sl != NONE {
                    values[sl] += row[j];
                }
            }
        }
        if let Some(extra) = sys.extra.get(ei) {
            for &(i, j, c, sl) in extra {
                let (i, j) = (i as usize, j as usize);
                if i < scattered && j < scattered {
                    values[sl] += c * out.k[i][j];
                }
            }
        }
    }
    Ok(f_sq)
}
