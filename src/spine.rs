//! The spine's named levels: spinal units (discs or joints) and rigid segments (docs/theory/esn.md, frames and names).

use std::fmt;
use std::str::FromStr;

/// A spinal unit: the joint (DJR) or disc (ESN) between two segments, caudal to cranial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Unit {
    /// Sacrum on pelvis (no disc; kept as DJR kinematics in the ESN model).
    SacrumPelvis,
    /// L5 on the sacrum.
    L5Sacrum,
    /// L4 on L5.
    L4L5,
    /// L3 on L4.
    L3L4,
    /// L2 on L3.
    L2L3,
    /// L1 on L2.
    L1L2,
    /// T12 (thorax) on L1.
    T12L1,
}

impl Unit {
    /// All units, caudal to cranial.
    pub const ALL: [Unit; 7] =
        [Unit::SacrumPelvis, Unit::L5Sacrum, Unit::L4L5, Unit::L3L4, Unit::L2L3, Unit::L1L2, Unit::T12L1];
    /// The six disc units (those with surface nodes), caudal to cranial.
    pub const DISCS: [Unit; 6] = [Unit::L5Sacrum, Unit::L4L5, Unit::L3L4, Unit::L2L3, Unit::L1L2, Unit::T12L1];

    /// The unit's name as it appears in output columns (`L4L5`, `L5Sacrum`, …).
    pub fn name(self) -> &'static str {
        match self {
            Unit::SacrumPelvis => "SacrumPelvis",
            Unit::L5Sacrum => "L5Sacrum",
            Unit::L4L5 => "L4L5",
            Unit::L3L4 => "L3L4",
            Unit::L2L3 => "L2L3",
            Unit::L1L2 => "L1L2",
            Unit::T12L1 => "T12L1",
        }
    }
    /// The segment above the unit.
    pub fn upper(self) -> Segment {
        match self {
            Unit::SacrumPelvis => Segment::Sacrum,
            Unit::L5Sacrum => Segment::L5,
            Unit::L4L5 => Segment::L4,
            Unit::L3L4 => Segment::L3,
            Unit::L2L3 => Segment::L2,
            Unit::L1L2 => Segment::L1,
            Unit::T12L1 => Segment::Thorax,
        }
    }
    /// The segment below the unit.
    pub fn lower(self) -> Segment {
        match self {
            Unit::SacrumPelvis => Segment::Pelvis,
            Unit::L5Sacrum => Segment::Sacrum,
            Unit::L4L5 => Segment::L5,
            Unit::L3L4 => Segment::L4,
            Unit::L2L3 => Segment::L3,
            Unit::L1L2 => Segment::L2,
            Unit::T12L1 => Segment::L1,
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Unit {
    type Err = String;
    /// Accepts our names case-insensitively, plus common aliases (`L5S1`, `L4_L5`, `T12_L1`).
    fn from_str(s: &str) -> Result<Self, String> {
        let k: String = s.chars().filter(|c| c.is_ascii_alphanumeric()).collect::<String>().to_ascii_uppercase();
        let u = match k.as_str() {
            "SACRUMPELVIS" => Unit::SacrumPelvis,
            "L5SACRUM" | "L5S1" | "L5S" => Unit::L5Sacrum,
            "L4L5" => Unit::L4L5,
            "L3L4" => Unit::L3L4,
            "L2L3" => Unit::L2L3,
            "L1L2" => Unit::L1L2,
            "T12L1" => Unit::T12L1,
            _ => {
                return Err(format!(
                    "unknown spinal unit `{s}` (expected one of SacrumPelvis, L5Sacrum, L4L5, L3L4, L2L3, L1L2, T12L1)"
                ))
            }
        };
        Ok(u)
    }
}

/// A rigid segment of the lumbar model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Segment {
    /// The pelvis (ground).
    Pelvis,
    /// The sacrum (fixed base of the FE decks).
    Sacrum,
    /// Fifth lumbar vertebra.
    L5,
    /// Fourth lumbar vertebra.
    L4,
    /// Third lumbar vertebra.
    L3,
    /// Second lumbar vertebra.
    L2,
    /// First lumbar vertebra.
    L1,
    /// T12 and everything above it, lumped.
    Thorax,
}

impl Segment {
    /// The segment's short name used in deck labels (`SACRUM`, `L5`, …, `T12`).
    pub fn label(self) -> &'static str {
        match self {
            Segment::Pelvis => "PELVIS",
            Segment::Sacrum => "SACRUM",
            Segment::L5 => "L5",
            Segment::L4 => "L4",
            Segment::L3 => "L3",
            Segment::L2 => "L2",
            Segment::L1 => "L1",
            Segment::Thorax => "T12",
        }
    }
}

impl serde::Serialize for Unit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}
