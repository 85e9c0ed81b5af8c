//! Concentrated loads on nodes (a constant force in the residual; no tangent). Loads on free rigid directions
//! enter through the rigid-direction residuals (`System::rigid_residuals`).

use super::{At, Contribution, Coupler};
use crate::fe::error::FeError;
use crate::fe::model::{FeModel, LoadTarget};
use crate::fe::solver::{Assembled, Prepared};

/// The nodal concentrated loads of the step.
pub(super) struct NodeLoads;

impl Contribution for NodeLoads {
    fn couple(&self, _prep: &Prepared, _c: &mut Coupler) -> Result<(), FeError> {
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        for &(g, f) in &at.st.load_node {
            a.r[g] -= f;
        }
        Ok(0.0)
    }

    fn reaches(&self, model: &FeModel, nodes: &mut Vec<usize>) {
        for s in &model.steps {
            nodes.extend(s.loads.iter().filter_map(|l| match l.target {
                LoadTarget::Node { node, .. } => Some(node),
                LoadTarget::Rigid { .. } => None,
            }));
        }
    }
}
