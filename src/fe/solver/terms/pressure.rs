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
                let Some(fl) = cavity::face_load(at.x, face, p, at.tangent) else { continue };
                for (ai, &na) in face.iter().enumerate() {
                    for i in 0..3 {
                        a.r[3 * na + i] += fl.forces[ai][i];
                        if !at.tangent {
                            continue;
                        }
                        for (bi, &nb) in face.iter().enumerate() {
                            for j in 0..3 {
                                sys.add(&mut a.values, 3 * na + i, 3 * nb + j, fl.stiffness[ai][bi][i][j]);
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
