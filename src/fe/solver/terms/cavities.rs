//! Fluid cavities: the pressure's work −p V(x) on the cavity's closed surface, and for a volume-controlled
//! cavity the volume constraint with the pressure as its Lagrange multiplier.

use super::{At, Contribution, Coupler};
use crate::fe::cavity;
use crate::fe::error::FeError;
use crate::fe::model::FeModel;
use crate::fe::solver::{Assembled, Prepared, NONE};

/// The model's fluid cavities.
pub(super) struct Cavities;

impl Contribution for Cavities {
    fn couple(&self, prep: &Prepared, c: &mut Coupler) -> Result<(), FeError> {
        for (ci, cav) in prep.model.cavities.iter().enumerate() {
            for f in &cav.faces {
                c.nodes(f);
            }
            let pe = c.p_eq[ci];
            if pe != NONE {
                let mut rs = Vec::new();
                for &a in cav.faces.iter().flatten() {
                    for i in 0..3 {
                        c.targets_of(3 * a + i, &mut rs);
                    }
                }
                for r in rs {
                    c.cols[pe].push(r);
                    c.cols[r].push(pe);
                }
                // Explicit zero on the diagonal keeps the pattern square for the symbolic LU.
                c.cols[pe].push(pe);
            }
        }
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        let (sys, x) = (at.sys, at.x);
        let mut f_sq: f64 = 0.0;
        for (ci, c) in at.prep.model.cavities.iter().enumerate() {
            // The Hessian only fills tangent values, which a residual-only assembly does not form.
            let (g, hess) = cavity::derivatives(x, &c.faces, at.tangent);
            let p = at.st.p[ci];
            let mut pg = 0.0;
            for (k, gk) in g.iter().enumerate() {
                a.r[k] -= p * gk;
                pg += (p * gk) * (p * gk);
            }
            f_sq = f_sq.max(pg);
            for (n1, n2, h) in hess {
                for i in 0..3 {
                    for j in 0..3 {
                        sys.add(&mut a.values, 3 * n1 + i, 3 * n2 + j, -p * h[i][j]);
                    }
                }
            }
            let pe = sys.p_eq[ci];
            if pe != NONE {
                a.rv[ci] = -(cavity::volume(x, &c.faces) - at.v_target[ci]);
                for (k, gk) in g.iter().enumerate() {
                    sys.targets(k, |e, ce| {
                        if let Some(sl) = sys.pattern.slot(e, pe) {
                            a.values[sl] -= ce * gk;
                        }
                        if let Some(sl) = sys.pattern.slot(pe, e) {
                            a.values[sl] -= ce * gk;
                        }
                    });
                }
            }
        }
        Ok(f_sq)
    }

    fn reaches(&self, model: &FeModel, nodes: &mut Vec<usize>) {
        for c in &model.cavities {
            nodes.extend(c.faces.iter().flatten());
        }
    }
}
