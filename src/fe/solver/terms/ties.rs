//! Penalty ties: each slave node held to the weighted sum of its masters, ½ k |u_s − Σ w u_m|².

use super::{At, Contribution, Coupler};
use crate::fe::error::FeError;
use crate::fe::model::FeModel;
use crate::fe::solver::{Assembled, Prepared};

/// The model's ties.
pub(super) struct Ties;

impl Contribution for Ties {
    fn couple(&self, prep: &Prepared, c: &mut Coupler) -> Result<(), FeError> {
        for t in &prep.model.ties {
            let mut nodes = vec![t.slave];
            nodes.extend(t.masters.iter().map(|x| x.0));
            c.nodes(&nodes);
        }
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        let (prep, sys, u) = (at.prep, at.sys, &at.st.u);
        for t in &prep.model.ties {
            let mut terms = vec![(t.slave, 1.0)];
            terms.extend(t.masters.iter().map(|&(n, w)| (n, -w)));
            for i in 0..3 {
                let gap: f64 = terms.iter().map(|&(n, c)| c * u[3 * n + i]).sum();
                for &(p, cp) in &terms {
                    a.r[3 * p + i] += prep.tie_k * cp * gap;
                    for &(q, cq) in &terms {
                        sys.add(&mut a.values, 3 * p + i, 3 * q + i, prep.tie_k * cp * cq);
                    }
                }
            }
        }
        Ok(0.0)
    }

    fn reaches(&self, model: &FeModel, nodes: &mut Vec<usize>) {
        for t in &model.ties {
            nodes.push(t.slave);
            nodes.extend(t.masters.iter().map(|m| m.0));
        }
    }
}
