//! SN-DJR relations (docs/theory/esn.md, ESN): joint rotations → surface-node VKS with the subject's offsets.
//!
//! For a disc unit with joint J (J_upper's standing frame), lower node S_l and upper node S_u, all on
//! the standing skeleton, the constants measured once are the pose of J in S_l's frame
//! (T_{J,Sl}, M_{J,Sl}) and of S_u in J's frame (T_{Su,J}, M_{Su,J}). A joint rotation M_J = R(φ)
//! (φ relative to standing, in J's frame — the convention of [`crate::kinematics::djr`]) gives
//! (eqs. 2.10-2.13, 3D):
//!
//!   T = T_{J,Sl} + M_{J,Sl} · M_J · T_{Su,J},   M = M_{J,Sl} · M_J · M_{Su,J},   R = rotvec(M)
//!
//! i.e. pose(S_u in S_l) = pose(J in S_l) ∘ M_J ∘ pose(S_u in J); at φ = 0 it is the standing pose.

use crate::anatomy::geometry::{default_geometry, joint_upper_standing, SubjectGeometry};
use crate::kinematics::djr;
use crate::kinematics::rotation::{matrix_to_rotvec, rotvec_to_matrix};
use crate::kinematics::{Pose, UnitSeries, Vks, VksHistory};
use crate::spine::Unit;
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

/// The note every SN-driver history carries.
pub(crate) const SN_DJR_NOTE: &str = "translations derived from joint rotations by the joint-and-rhythm model written \
for surface nodes (SN-DJR; Jaradat 2022), with the default subject's joint-to-surface-node offsets";

/// Constant offsets of one unit between its joint and its surface nodes (standing skeleton).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnDjrOffsets {
    /// T_{J,S_lower}: joint position in S_lower's frame (m).
    pub t_j_sl: Vector3<f64>,
    /// M_{J,S_lower}: joint axes in S_lower's frame.
    pub m_j_sl: Matrix3<f64>,
    /// T_{S_upper,J}: S_upper position in the joint frame (m).
    pub t_su_j: Vector3<f64>,
    /// M_{S_upper,J}: S_upper axes in the joint frame.
    pub m_su_j: Matrix3<f64>,
}

impl SnDjrOffsets {
    /// Measure the offsets of `unit` from `geometry`; `None` for units without nodes or joint.
    pub fn measure(geometry: &SubjectGeometry, unit: Unit) -> Option<Self> {
        let nodes = geometry.surface_nodes.get(&unit)?;
        let j: Pose = joint_upper_standing(geometry, unit)?;
        let sl = nodes.lower;
        let su = nodes.upper;
        Some(SnDjrOffsets {
            t_j_sl: sl.axes.transpose() * (j.r - sl.r),
            m_j_sl: sl.axes.transpose() * j.axes,
            t_su_j: j.axes.transpose() * (su.r - j.r),
            m_su_j: j.axes.transpose() * su.axes,
        })
    }
    /// The VKS (S_upper in S_lower) for the joint rotation vector `phi` (rad, relative to standing).
    pub fn vks(&self, phi: &Vector3<f64>) -> Vks {
        let mj = rotvec_to_matrix(phi);
        let a = self.m_j_sl * mj;
        Vks { t: self.t_j_sl + a * self.t_su_j, r: matrix_to_rotvec(&(a * self.m_su_j)) }
    }
}

/// Map joint rotation vectors (rad, per unit and frame) to a surface-node VKS history.
///
/// Rotations are relative to the standing posture, in J_upper's standing frame (see
/// [`crate::kinematics::djr`]). Units absent from `joint_rotations` are held at their standing
/// configuration; a series shorter than `times` holds its last value (zero when empty).
pub fn joint_angles_to_vks(
    times: &[f64],
    joint_rotations: &BTreeMap<Unit, Vec<Vector3<f64>>>,
    geometry: &SubjectGeometry,
) -> VksHistory {
    let mut units = BTreeMap::new();
    for u in Unit::DISCS {
        let Some(off) = SnDjrOffsets::measure(geometry, u) else { continue };
        let series = joint_rotations.get(&u);
        let vks = (0..times.len())
            .map(|i| {
                let phi = series.and_then(|s| s.get(i).or_else(|| s.last())).copied().unwrap_or_else(Vector3::zeros);
                off.vks(&phi)
            })
            .collect();
        units.insert(u, UnitSeries { vks, ..Default::default() });
    }
    let mut meta = BTreeMap::new();
    meta.insert(
        "source".to_string(),
        "kdfem SN-DJR driver: joint-and-rhythm kinematics in surface-node terms (Jaradat 2022)".to_string(),
    );
    VksHistory {
        times: times.to_vec(),
        input_angle_deg: None,
        units,
        initial: geometry.surface_nodes.clone(),
        meta,
        notes: vec![SN_DJR_NOTE.to_string()],
    }
}

/// DJR thorax-pelvis flexion sweep on the default subject: θ_TP from `from_deg` to `to_deg` (degrees)
/// in steps of |`step_deg`|, one frame per step at t = 0, 1, 2 … s; the end value is always included.
///
/// A zero or non-finite step gives the single frame `from_deg`.
pub fn djr_flexion_history(from_deg: f64, to_deg: f64, step_deg: f64) -> VksHistory {
    let angles = djr::sweep_angles(from_deg, to_deg, step_deg);
    let times: Vec<f64> = (0..angles.len()).map(|i| i as f64).collect();
    let tp: Vec<f64> = angles.iter().map(|a| a.to_radians()).collect();
    let mut h = joint_angles_to_vks(&times, &djr::djr_joint_rotations(&tp), &default_geometry());
    h.input_angle_deg = Some(angles);
    h.meta.insert(
        "model".to_string(),
        "DJR kinematics (spinal rhythm and spherical joints, as surface-node motion), no muscles".to_string(),
    );
    h.meta.insert(
        "subject".to_string(),
        "default: MyoTorso skeleton re-posed to a standing adult (fixtures/subject/SOURCE.md)".to_string(),
    );
    h
}
