//! [`VksHistory`]: per spinal unit the time series of (T, R) of the upper surface node in the lower
//! node's frame (SPEC §1), with the initial global pose of every surface node.

use super::rotation::{matrix_to_rotvec, rotvec_to_matrix};
use crate::anatomy::Unit;
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

/// A position and a frame in global coordinates (AnyBody convention: `v_global = axes · v_local`,
/// so the columns of `axes` are the frame's x, y, z axes). Metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin (m).
    pub r: Vector3<f64>,
    /// Orthonormal axes as columns.
    pub axes: Matrix3<f64>,
}

impl Pose {
    /// The identity pose at the global origin.
    pub fn identity() -> Self {
        Pose { r: Vector3::zeros(), axes: Matrix3::identity() }
    }
    /// The pose reached from `self` by the relative motion `vks` expressed in `self`'s frame.
    pub fn then(&self, vks: &Vks) -> Pose {
        Pose { r: self.r + self.axes * vks.t, axes: self.axes * rotvec_to_matrix(&vks.r) }
    }
    /// The motion of `other` relative to `self`, in `self`'s frame (the VKS of `other` on `self`).
    pub fn relative(&self, other: &Pose) -> Vks {
        let m = self.axes.transpose() * other.axes;
        Vks { t: self.axes.transpose() * (other.r - self.r), r: matrix_to_rotvec(&m) }
    }
    /// Apply the rigid motion (rotation `rot` about the global origin, then translation `shift`).
    pub fn moved(&self, rot: &Matrix3<f64>, shift: &Vector3<f64>) -> Pose {
        Pose { r: rot * self.r + shift, axes: rot * self.axes }
    }
    /// Largest deviation of `axes` from an orthonormal right-handed frame.
    pub fn orthonormality_error(&self) -> f64 {
        let e = (self.axes.transpose() * self.axes - Matrix3::identity()).abs().max();
        e.max((self.axes.determinant() - 1.0).abs())
    }
}

/// The vertebral kinematic state of one unit at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vks {
    /// Translation of the upper node from the lower, in the lower node's frame (m).
    pub t: Vector3<f64>,
    /// Rotation vector of the upper frame relative to the lower (rad).
    pub r: Vector3<f64>,
}

/// The initial (standing) global poses of a unit's two surface nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodePair {
    /// S_upper, on the inferior endplate of the upper vertebra.
    pub upper: Pose,
    /// S_lower, on the superior endplate of the lower vertebra.
    pub lower: Pose,
}

/// Time series of one unit: the VKS and, when the source carries them, loads and pressure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnitSeries {
    /// VKS per frame.
    pub vks: Vec<Vks>,
    /// Elastic force F_E in the lower node's frame (N), per frame.
    pub force: Option<Vec<Vector3<f64>>>,
    /// Elastic moment M_E in the lower node's frame (N·m), per frame.
    pub moment: Option<Vec<Vector3<f64>>>,
    /// Intervertebral disc pressure (Pa), per frame.
    pub pressure: Option<Vec<f64>>,
}

/// The central kinematic type: frames, the activity input, per unit the VKS series, initial poses.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VksHistory {
    /// Frame times (s), strictly increasing.
    pub times: Vec<f64>,
    /// Thorax-pelvis angle per frame (degrees), when the source has it.
    pub input_angle_deg: Option<Vec<f64>>,
    /// Series per unit (disc units; SacrumPelvis when the source gives it).
    pub units: BTreeMap<Unit, UnitSeries>,
    /// Initial global pose of both surface nodes of each unit.
    pub initial: BTreeMap<Unit, NodePair>,
    /// Free-form provenance (subject, model, criterion, source format…), written as constants.
    pub meta: BTreeMap<String, String>,
    /// Statements a user must read (e.g. "translations derived from joint angles via SPEC §3.3").
    pub notes: Vec<String>,
}

impl VksHistory {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.times.len()
    }
    /// True when there is no frame.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
    /// The VKS of `unit` at `frame`, if present.
    pub fn vks(&self, unit: Unit, frame: usize) -> Option<&Vks> {
        self.units.get(&unit).and_then(|s| s.vks.get(frame))
    }
    /// Check the invariants every consumer relies on; returns a sentence naming the first violation.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.times.len();
        if n == 0 {
            return Err("the history has no frame".into());
        }
        for (i, w) in self.times.windows(2).enumerate() {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(format!("time is not strictly increasing at frame {} ({} then {})", i + 1, w[0], w[1]));
            }
        }
        if let Some(t) = self.times.iter().find(|t| !t.is_finite()) {
            return Err(format!("time value {t} is not finite"));
        }
        if let Some(a) = &self.input_angle_deg {
            if a.len() != n {
                return Err(format!("input angle has {} values for {n} frames", a.len()));
            }
        }
        for (u, s) in &self.units {
            if s.vks.len() != n {
                return Err(format!("unit {u} has {} frames, expected {n}", s.vks.len()));
            }
            let finite = s.vks.iter().all(|v| v.t.iter().chain(v.r.iter()).all(|x| x.is_finite()));
            if !finite {
                return Err(format!("unit {u} has a non-finite VKS value"));
            }
            let lens =
                [s.force.as_ref().map(Vec::len), s.moment.as_ref().map(Vec::len), s.pressure.as_ref().map(Vec::len)];
            if lens.iter().flatten().any(|&l| l != n) {
                return Err(format!("unit {u} has load or pressure series of the wrong length"));
            }
        }
        for (u, p) in &self.initial {
            for (which, pose) in [("upper", &p.upper), ("lower", &p.lower)] {
                if pose.orthonormality_error() > 1e-6 {
                    return Err(format!("initial axes of {u}.{which} are not orthonormal"));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rotation::rot_z;

    #[test]
    fn relative_inverts_then() {
        let base = Pose {
            r: Vector3::new(0.1, 0.9, -0.02),
            axes: rot_z(0.3) * rotvec_to_matrix(&Vector3::new(0.1, 0.0, 0.05)),
        };
        let v = Vks { t: Vector3::new(0.001, 0.0074, -0.0002), r: Vector3::new(0.01, -0.02, -0.08) };
        let back = base.relative(&base.then(&v));
        assert!((back.t - v.t).norm() < 1e-15 && (back.r - v.r).norm() < 1e-15);
    }

    #[test]
    fn validate_names_non_monotonic_time() {
        let h = VksHistory { times: vec![0.0, 1.0, 1.0], ..Default::default() };
        assert!(h.validate().unwrap_err().contains("frame 2"));
    }
}
