//! [`VksHistory`]: per spinal unit the time series of (T, R) of the upper surface node in the lower
//! node's frame (docs/theory/esn.md, frames and names), with the initial global pose of every surface node.

use super::rotation::{matrix_to_rotvec, rotvec_to_matrix};
use crate::spine::Unit;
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

/// A rigid displacement `x ↦ rot·x + t` (global frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    /// Rotation.
    pub rot: Matrix3<f64>,
    /// Translation (m).
    pub t: Vector3<f64>,
}

impl Rigid {
    /// No displacement.
    pub fn identity() -> Self {
        Rigid { rot: Matrix3::identity(), t: Vector3::zeros() }
    }
    /// This displacement after `o` (apply `o` first).
    pub fn then(&self, o: &Rigid) -> Rigid {
        Rigid { rot: self.rot * o.rot, t: self.rot * o.t + self.t }
    }
    /// Image of a point.
    pub fn point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.t
    }
    /// Image of a pose.
    pub fn pose(&self, p: &Pose) -> Pose {
        Pose { r: self.point(&p.r), axes: self.rot * p.axes }
    }
    /// The displacement taking pose `from` onto pose `to`.
    pub fn between(from: &Pose, to: &Pose) -> Rigid {
        let rot = to.axes * from.axes.transpose();
        Rigid { rot, t: to.r - rot * from.r }
    }
    /// Rotation by `angle` (rad) about `axis` through the point `c`.
    pub fn about(c: &Vector3<f64>, axis: &Vector3<f64>, angle: f64) -> Rigid {
        let rot = rotvec_to_matrix(&(axis.normalize() * angle));
        Rigid { rot, t: c - rot * c }
    }
}

/// Meta key naming the standing frame of a history (θ_TP = 0, no load), the FE models' reference.
pub const STANDING_FRAME_KEY: &str = "standing_frame";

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
    /// Statements a user must read (e.g. "translations derived from joint angles via docs/theory/esn.md, ESN").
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
    /// Index of the standing frame: the `standing_frame` meta entry when it names a frame, else the first frame
    /// whose thorax-pelvis angle is 0 (θ_TP = 0 is standing, docs/theory/esn.md, DJR).
    pub fn standing_frame(&self) -> Option<usize> {
        let named = self.meta.get(STANDING_FRAME_KEY).and_then(|v| v.trim().parse::<usize>().ok());
        let by_angle = || self.input_angle_deg.as_ref().and_then(|a| a.iter().position(|x| x.abs() < 1e-9));
        named.or_else(by_angle).filter(|&k| k < self.len())
    }
    /// The VKS of `unit` between its initial (anatomical standing) surface-node poses.
    pub fn initial_vks(&self, unit: Unit) -> Option<Vks> {
        self.initial.get(&unit).map(|p| p.lower.relative(&p.upper))
    }
    /// The VKS of `unit` at the standing posture: the standing frame's when the history has one, else the
    /// initial poses' (the frames are then taken as absolute VKS on the initial geometry).
    pub fn standing_vks(&self, unit: Unit) -> Option<Vks> {
        match self.standing_frame() {
            Some(k) => self.vks(unit, k).copied(),
            None => self.initial_vks(unit),
        }
    }
    /// The VKS an FE deck prescribes for `unit` at `frame`: the frame's change from the standing VKS, applied
    /// to the initial (anatomical) geometry, A ∘ S⁻¹ ∘ V (docs/theory/esn.md, standing alignment: the FE disc is the anatomical disc,
    /// loaded by what the MSD model moved). It is the frame's own VKS when the standing VKS is the initial one.
    pub fn deck_vks(&self, unit: Unit, frame: usize) -> Option<Vks> {
        let v = *self.vks(unit, frame)?;
        let Some(k) = self.standing_frame() else { return Some(v) };
        let (Some(a), Some(s)) = (self.initial_vks(unit), self.vks(unit, k).copied()) else { return Some(v) };
        let id = Pose::identity();
        let change = id.then(&s).relative(&id.then(&v));
        Some(id.relative(&id.then(&a).then(&change)))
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
                return Err(format!("unit {u} has a non-finite vertebral kinematics (VKS) value"));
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
    fn deck_vks_applies_the_change_from_standing_to_the_initial_geometry() {
        // Sagittal case by hand: rotations about z add, the translation change turns with A's and S⁻¹'s rotations.
        use crate::spine::Unit;
        let (wa, ws, wv) = (0.15f64, 0.10f64, 0.02f64);
        let lower = Pose { r: Vector3::new(0.01, 0.5, 0.0), axes: rot_z(0.3) };
        let upper = lower.then(&Vks { t: Vector3::new(0.0, 0.0095, 0.0), r: Vector3::new(0.0, 0.0, wa) });
        let s = Vks { t: Vector3::new(0.0004, 0.0068, 0.0), r: Vector3::new(0.0, 0.0, ws) };
        let v = Vks { t: Vector3::new(0.0010, 0.0062, 0.0), r: Vector3::new(0.0, 0.0, wv) };
        let mut h = VksHistory { times: vec![0.0, 1.0], ..Default::default() };
        h.units.insert(Unit::L4L5, UnitSeries { vks: vec![s, v], ..Default::default() });
        h.initial.insert(Unit::L4L5, NodePair { upper, lower });
        h.meta.insert(STANDING_FRAME_KEY.into(), "0".into());
        let d0 = h.deck_vks(Unit::L4L5, 0).unwrap();
        assert!((d0.t - Vector3::new(0.0, 0.0095, 0.0)).norm() < 1e-15 && (d0.r.z - wa).abs() < 1e-15);
        let d1 = h.deck_vks(Unit::L4L5, 1).unwrap();
        assert!((d1.r.z - (wa - ws + wv)).abs() < 1e-15);
        let t = Vector3::new(0.0, 0.0095, 0.0) + rot_z(wa) * rot_z(-ws) * (v.t - s.t);
        assert!((d1.t - t).norm() < 1e-15, "{:?} vs {t:?}", d1.t);
        // Without a standing frame the frames are absolute VKS on the initial geometry.
        h.meta.clear();
        assert_eq!(h.deck_vks(Unit::L4L5, 1).unwrap(), v);
    }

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
