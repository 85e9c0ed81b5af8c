//! The default subject's skeleton geometry at the standing posture (placeholder; see issue 2 helper).

use crate::anatomy::{Segment, Unit};
use crate::kinematics::{NodePair, Pose};
use std::collections::BTreeMap;

/// Endplate outline of a vertebra, for the parametric vertebral bodies of a kinematics-only deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertebraShape {
    /// Lateral width of the endplates (m).
    pub width: f64,
    /// Anterior-posterior depth of the endplates (m).
    pub depth: f64,
}

/// Skeleton geometry of a subject at the standing posture (θ_TP = 0), global frame, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct SubjectGeometry {
    /// Both surface nodes of every disc unit.
    pub surface_nodes: BTreeMap<Unit, NodePair>,
    /// DJR joint node of every unit (J_lower; J_upper coincides at standing).
    pub joints: BTreeMap<Unit, Pose>,
    /// Endplate outline per vertebra.
    pub shapes: BTreeMap<Segment, VertebraShape>,
}

/// The default subject's geometry (SPEC §5).
pub fn default_geometry() -> SubjectGeometry {
    todo!("filled in by the anatomy work")
}
