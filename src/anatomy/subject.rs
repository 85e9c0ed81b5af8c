//! The subject (docs/theory/esn.md, subject): anthropometrics from a JSON file, scaling factors (eq. 2.17), strength factor.
//!
//! Scaling used by the solver (all [choice]s, documented in docs/theory/esn.md):
//! - mass scale = mass / standard mass; length scale = height / standard height (table 2.4's landmarks are
//!   not separately modelled: the MyoTorso skeleton keeps its own lengths, node positions are not scaled);
//! - eq. 2.17 depth/width factor sqrt(mass scale / length scale) for the sacrum's muscle attachments; the lumbar
//!   vertebrae and the thorax use the radiograph factors `lumbar_depth_scale` / `lumbar_width_scale`;
//! - muscle strength × (mass scale / length scale) · (1 − 0.5 − fat)/(1 − 0.5 − standard fat)
//!   (AnyBody's length-mass-fat law, Frankenfield 2001 as AnyBody uses it).

use crate::error::{Error, Location, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Shoulder position in the thorax's standing frame from the T12L1 upper surface node (m): de Leva 1996
/// male upper trunk 0.17 m + the suprasternale–T12 offset.
pub const SHOULDER: [f64; 3] = [0.0, 0.25, 0.0];
/// Distance shoulder → arms' centre of mass along a straight arm (m): de Leva segment lengths and CM ratios.
pub const ARM_COM_DISTANCE: f64 = 0.30;

/// The default subject's JSON, embedded.
pub const DEFAULT_SUBJECT_JSON: &str = include_str!("../../fixtures/subject/default_subject.json");

/// Anthropometrics of one subject (SI units); every field is required in the JSON file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Subject {
    /// Free-form description.
    pub name: String,
    /// Age (years).
    pub age_years: f64,
    /// `male` or `female` (informational; the de Leva percentages given are the male ones).
    pub sex: String,
    /// Body mass (kg).
    pub mass_kg: f64,
    /// Body height (m).
    pub height_m: f64,
    /// Body fat (%).
    pub fat_percent: f64,
    /// Transverse mid cross-section area of the L4L5 disc (m²).
    pub l4l5_disc_area_m2: f64,
    /// Lumbar (and thorax) anterior-posterior scale factor.
    pub lumbar_depth_scale: f64,
    /// Lumbar (and thorax) lateral scale factor.
    pub lumbar_width_scale: f64,
    /// Mass of the standard model the muscle set belongs to (kg).
    pub standard_mass_kg: f64,
    /// Height of the standard model (m).
    pub standard_height_m: f64,
    /// Fat of the standard model (%).
    pub standard_fat_percent: f64,
    /// Head + neck mass (% body mass, de Leva 1996).
    pub head_neck_mass_percent: f64,
    /// Upper trunk (suprasternale → xiphoid) mass (% body mass).
    pub upper_trunk_mass_percent: f64,
    /// Middle trunk (xiphoid → omphalion) mass (% body mass).
    pub middle_trunk_mass_percent: f64,
    /// One arm (upper arm + forearm + hand) mass (% body mass).
    pub arm_mass_percent: f64,
}

/// Line and column (1-based) of the first occurrence of `"key"` in `text`, or (0, 0).
fn locate(text: &str, key: &str) -> (usize, usize) {
    let pat = format!("\"{key}\"");
    for (i, l) in text.lines().enumerate() {
        if let Some(c) = l.find(&pat) {
            return (i + 1, c + 1);
        }
    }
    (0, 0)
}

impl Subject {
    /// The embedded default subject (docs/theory/esn.md, subject).
    pub fn default_subject() -> Subject {
        // Compiled-in data, checked by the tests: a failure is a packaging bug.
        Subject::from_json(DEFAULT_SUBJECT_JSON, Path::new("fixtures/subject/default_subject.json"))
            .expect("embedded default subject is valid")
    }

    /// Read a subject JSON file.
    pub(crate) fn from_file(path: &Path) -> Result<Subject> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Subject::from_json(&text, path)
    }

    /// Parse and validate a subject from JSON text (`file` names it in errors).
    pub fn from_json(text: &str, file: &Path) -> Result<Subject> {
        let s: Subject = serde_json::from_str(text).map_err(|e| {
            Error::syntax(
                Location::new(file, e.line(), e.column()),
                format!("{e}; expected a subject object with every field of fixtures/subject/default_subject.json"),
            )
        })?;
        s.validate(text, file)?;
        Ok(s)
    }

    /// Check every field is physical; the error points at the field in `text`.
    fn validate(&self, text: &str, file: &Path) -> Result<()> {
        let checks: [(&str, f64, f64, f64); 14] = [
            ("age_years", self.age_years, 1.0, 120.0),
            ("mass_kg", self.mass_kg, 20.0, 250.0),
            ("height_m", self.height_m, 1.0, 2.5),
            ("fat_percent", self.fat_percent, 2.0, 49.0),
            ("l4l5_disc_area_m2", self.l4l5_disc_area_m2, 3e-4, 6e-3),
            ("lumbar_depth_scale", self.lumbar_depth_scale, 0.5, 2.0),
            ("lumbar_width_scale", self.lumbar_width_scale, 0.5, 2.0),
            ("standard_mass_kg", self.standard_mass_kg, 20.0, 250.0),
            ("standard_height_m", self.standard_height_m, 1.0, 2.5),
            ("standard_fat_percent", self.standard_fat_percent, 2.0, 49.0),
            ("head_neck_mass_percent", self.head_neck_mass_percent, 0.0, 20.0),
            ("upper_trunk_mass_percent", self.upper_trunk_mass_percent, 0.0, 40.0),
            ("middle_trunk_mass_percent", self.middle_trunk_mass_percent, 0.0, 40.0),
            ("arm_mass_percent", self.arm_mass_percent, 0.0, 15.0),
        ];
        for (key, v, lo, hi) in checks {
            if !(v.is_finite() && v >= lo && v <= hi) {
                let (l, c) = locate(text, key);
                return Err(Error::invalid(
                    Location::new(file, l, c),
                    format!("`{key}` = {v} is not physical; expected a value in [{lo}, {hi}]"),
                ));
            }
        }
        Ok(())
    }

    /// Mass scale factor: subject mass / standard mass.
    pub(crate) fn mass_scale(&self) -> f64 {
        self.mass_kg / self.standard_mass_kg
    }
    /// Length scale factor: subject height / standard height.
    pub(crate) fn length_scale(&self) -> f64 {
        self.height_m / self.standard_height_m
    }
    /// Eq. 2.17: depth and width factor of segments without a measured factor.
    pub(crate) fn depth_width_scale(&self) -> f64 {
        (self.mass_scale() / self.length_scale()).sqrt()
    }
    /// Muscle strength factor (AnyBody's ScalingLengthMassFat law with Frankenfield et al. 2001 fat): (mass/length scale) × fat factor.
    pub(crate) fn strength_factor(&self) -> f64 {
        let fat = (1.0 - 0.5 - self.fat_percent / 100.0) / (1.0 - 0.5 - self.standard_fat_percent / 100.0);
        self.mass_scale() / self.length_scale() * fat
    }
    /// Mass lumped on the thorax above T12 apart from the arms (kg): head + neck + upper + middle trunk.
    /// The lumbar slices inside the middle trunk are subtracted by the caller (they are modelled bodies).
    pub(crate) fn head_trunk_mass(&self) -> f64 {
        self.mass_kg * (self.head_neck_mass_percent + self.upper_trunk_mass_percent + self.middle_trunk_mass_percent)
            / 100.0
    }
    /// Mass of both arms (kg).
    pub(crate) fn arms_mass(&self) -> f64 {
        self.mass_kg * 2.0 * self.arm_mass_percent / 100.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_subject_factors_by_hand() {
        let s = Subject::default_subject();
        // 70/75 = 0.933333; 1.739/1.75 = 0.993714; fat (0.5-0.1181)/(0.5-0.2209) = 0.3819/0.2791 = 1.368327.
        assert!((s.mass_scale() - 0.933_333_333).abs() < 1e-9);
        assert!((s.length_scale() - 0.993_714_286).abs() < 1e-9);
        assert!((s.strength_factor() - 0.933_333_333 / 0.993_714_286 * 1.368_326_765).abs() < 1e-6);
        assert!((s.depth_width_scale() - (0.933_333_333f64 / 0.993_714_286).sqrt()).abs() < 1e-9);
    }
}
