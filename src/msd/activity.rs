//! Activities (docs/guide/esn.md, activities): per frame the thorax-pelvis angle, the load held in the hands and the arms' pose.
//!
//! Positions are in the thorax's standing frame (x anterior, y superior, z right; trunk upright at θ_TP = 0)
//! relative to the T12L1 upper surface node. Defaults ([choice]s, docs/guide/esn.md): shoulders at (0, 0.25, 0) m
//! (de Leva 1996 male upper trunk 0.17 m + the suprasternale–T12 offset); hanging arms along gravity with the
//! arms' centre of mass 0.30 m and the hands 0.62 m from the shoulder (de Leva segment lengths and CM ratios:
//! (2.71·0.163 + 1.62·0.405 + 0.61·0.619)/4.94 = 0.299 m); 20 kg at the chest at (0.35, 0.15, 0) with the arms'
//! CM at (0.15, 0.10, 0); arms extended forward at shoulder height: hands (0.62, 0.25, 0), arms CM (0.30, 0.25, 0);
//! squat lift: θ_TP = −30° with the arms hanging (hands below the shoulders along gravity).

use crate::error::{Error, Location, Result};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use crate::anatomy::subject::{ARM_COM_DISTANCE, SHOULDER};
/// Distance shoulder → hands along a straight arm (m).
pub(crate) const HAND_DISTANCE: f64 = 0.62;

/// A point mass fixed on the thorax (position in the thorax standing frame, from the T12L1 upper node).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BodyPoint {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Position (m).
    pub position: Vector3<f64>,
}

/// One frame of an activity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    /// Thorax-pelvis angle (degrees, flexion negative).
    pub angle_deg: f64,
    /// Mass held in the hands (kg).
    #[serde(default)]
    pub hand_load_kg: f64,
    /// Hand position (m, thorax frame); absent = hanging along gravity.
    #[serde(default)]
    pub hands_m: Option<[f64; 3]>,
    /// Arms' centre of mass (m, thorax frame); absent = hanging along gravity.
    #[serde(default)]
    pub arms_com_m: Option<[f64; 3]>,
}

/// An activity: a name and its frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Activity {
    /// Name (`flexion`, `standing`, `chest`, …).
    pub name: String,
    /// Frames in time order (one per second of output time).
    pub frames: Vec<Frame>,
}

fn hanging(angle_deg: f64, distance: f64) -> Vector3<f64> {
    // Gravity in the thorax frame when the thorax is turned by θ_TP about z (the pelvis is ground).
    let a = -angle_deg.to_radians();
    Vector3::from(SHOULDER) + Vector3::new(a.sin(), -a.cos(), 0.0) * distance
}

impl Frame {
    fn plain(angle_deg: f64) -> Frame {
        Frame { angle_deg, hand_load_kg: 0.0, hands_m: None, arms_com_m: None }
    }
    /// The hands' position (m, thorax frame).
    pub(crate) fn hands(&self) -> Vector3<f64> {
        self.hands_m.map(Vector3::from).unwrap_or_else(|| hanging(self.angle_deg, HAND_DISTANCE))
    }
    /// The arms' centre of mass (m, thorax frame).
    pub(crate) fn arms_com(&self) -> Vector3<f64> {
        self.arms_com_m.map(Vector3::from).unwrap_or_else(|| hanging(self.angle_deg, ARM_COM_DISTANCE))
    }
}

/// The activities known by name (`kdfem esn --activity`, `kdfem pipeline --activity`, a study's `activity`).
pub const NAMED: [&str; 5] = ["flexion", "standing", "chest", "extended", "squat"];

impl Activity {
    /// The activity called `name` (one of [`NAMED`]): the flexion from `from_deg` to `to_deg` by `step_deg`,
    /// standing, or a 20 kg load posture (the squat at `to_deg`); `None` for any other name.
    pub fn named(name: &str, from_deg: f64, to_deg: f64, step_deg: f64) -> Option<Activity> {
        match name {
            "flexion" => Some(Activity::flexion(from_deg, to_deg, step_deg)),
            "standing" => Some(Activity::standing()),
            _ => Activity::load_posture(name, to_deg),
        }
    }
    /// Flexion-extension sweep from `from_deg` to `to_deg` by |`step_deg`| (end included), arms hanging.
    pub fn flexion(from_deg: f64, to_deg: f64, step_deg: f64) -> Activity {
        let angles = crate::kinematics::djr::sweep_angles(from_deg, to_deg, step_deg);
        Activity { name: "flexion".into(), frames: angles.into_iter().map(Frame::plain).collect() }
    }
    /// Standing (θ_TP = 0), one frame.
    pub fn standing() -> Activity {
        Activity { name: "standing".into(), frames: vec![Frame::plain(0.0)] }
    }
    /// A 20 kg load posture: standing, then the posture (`chest`, `extended` or `squat`; squat at `squat_deg`).
    pub fn load_posture(kind: &str, squat_deg: f64) -> Option<Activity> {
        let posture = match kind {
            "chest" => Frame {
                angle_deg: 0.0,
                hand_load_kg: 20.0,
                hands_m: Some([0.35, 0.15, 0.0]),
                arms_com_m: Some([0.15, 0.10, 0.0]),
            },
            "extended" => Frame {
                angle_deg: 0.0,
                hand_load_kg: 20.0,
                hands_m: Some([HAND_DISTANCE, SHOULDER[1], 0.0]),
                arms_com_m: Some([ARM_COM_DISTANCE, SHOULDER[1], 0.0]),
            },
            "squat" => Frame { angle_deg: squat_deg, hand_load_kg: 20.0, hands_m: None, arms_com_m: None },
            _ => return None,
        };
        Some(Activity { name: kind.into(), frames: vec![Frame::plain(0.0), posture] })
    }
    /// Read an activity JSON file (layout: this struct; see docs/guide/esn.md) and check it.
    pub(crate) fn from_file(path: &Path) -> Result<Activity> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Activity::from_json(&text, path)
    }
    /// Parse and check an activity from JSON text.
    pub fn from_json(text: &str, file: &Path) -> Result<Activity> {
        let a: Activity = serde_json::from_str(text).map_err(|e| {
            Error::syntax(
                Location::new(file, e.line(), e.column()),
                format!("{e}; expected {{\"name\": …, \"frames\": [{{\"angle_deg\": …, \"hand_load_kg\": …}}]}}"),
            )
        })?;
        a.check(file)?;
        Ok(a)
    }
    /// Non-physical values are refused (angle within ±60°, load 0-100 kg, positions within 1.5 m).
    pub fn check(&self, file: &Path) -> Result<()> {
        if self.frames.is_empty() {
            return Err(Error::invalid(Location::new(file, 0, 0), "the activity has no frame; expected at least one"));
        }
        for (i, f) in self.frames.iter().enumerate() {
            let at = Location::new(file, 0, 0);
            if !(f.angle_deg.is_finite() && f.angle_deg.abs() <= 60.0) {
                return Err(Error::invalid(at, format!("frame {i}: angle_deg = {} is outside ±60°", f.angle_deg)));
            }
            if !(f.hand_load_kg.is_finite() && (0.0..=100.0).contains(&f.hand_load_kg)) {
                return Err(Error::invalid(
                    at,
                    format!("frame {i}: hand_load_kg = {} is not in [0, 100] kg", f.hand_load_kg),
                ));
            }
            for p in [f.hands_m, f.arms_com_m].iter().flatten() {
                if p.iter().any(|v| !v.is_finite() || v.abs() > 1.5) {
                    return Err(Error::invalid(at, format!("frame {i}: position {p:?} is not within 1.5 m of T12")));
                }
            }
        }
        Ok(())
    }
}
