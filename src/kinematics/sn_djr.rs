//! SN-DJR relations (SPEC §3.3): joint rotations → surface-node VKS with the subject's offsets.

use crate::anatomy::geometry::SubjectGeometry;
use crate::anatomy::Unit;
use crate::kinematics::VksHistory;
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// Map joint rotation vectors (rad, per unit and frame) to a surface-node VKS history.
///
/// Units absent from `joint_rotations` are held at their standing configuration.
pub fn joint_angles_to_vks(
    times: &[f64],
    joint_rotations: &BTreeMap<Unit, Vec<Vector3<f64>>>,
    geometry: &SubjectGeometry,
) -> VksHistory {
    let _ = (times, joint_rotations, geometry);
    todo!("filled in by the anatomy work")
}
