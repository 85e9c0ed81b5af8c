//! Readers and writers of MSD output text (AnyBody `AnyOutputFile`, OpenSim storage, our CSV).
//!
//! Every reader produces a [`VksHistory`]. Columns are found by suffix, never by study prefix:
//!
//! - surface-node VKS: `…<Unit>.T[0..2]` (m), `…<Unit>.R[0..2]` (rad), optional `.FE[0..2]` (N),
//!   `.ME[0..2]` (N·m), `.Pressure` (Pa), and the thorax-pelvis angle `…ThoraxPelvis` (degrees);
//! - joint angles (no translations): AnyBody `…<Unit>[0..2]` (AnyMocap `JointAngleOutputs`),
//!   `…<Unit>Jnt.Pos[0..2]` / `…<Unit>.Pos[0..2]`, scalar `…<Unit>Jnt.Pos`; OpenSim
//!   per-level coordinates `L5_S1_…` … `T12_L1_…`/`L1_T12_…` with the suffixes of docs/reference/msd-inputs.md
//!   (`_FE`, `_Flex_Ext`, `_LB`, `_Lat_Bending`, `_AR`, `_axial_rotation`, …, any case),
//!   `flex_extension`/`lat_bending`/`axial_rotation` (the L5-S1 coordinates);
//! - the lumped OpenSim lumbar joint `lumbar_extension`/`_bending`/`_rotation`: θ_TP, split over the
//!   levels by the rhythm of Jaradat 2022, table 2.1 ([`crate::kinematics::djr::djr_joint_rotations_3d`]);
//! - any other column through a user [`ColumnMap`] (`--columns MAP.json`).
//!
//! Every used column is checked against physiological bounds ([`MAX_LEVEL_ROTATION`] …, sources in
//! docs/reference/msd-inputs.md) so a file in the wrong units or with a corrupt sample is refused with its cause;
//! [`ReadOptions`] overrides the file's angle and length units.
//!
//! The time column is the first column whatever its name. Our CSV ([`write_csv`]) is a header line
//! `t,ThoraxPelvis,<Unit>.T[0],…,<Unit>.Pressure` (the MSD output text's column names without the
//! study prefix) and one comma-separated row per frame; it carries no initial poses, meta or notes.
//!
//! Every reader validates the whole file (numbers finite, rows complete, time strictly increasing,
//! columns known and complete) before anything is mapped, and reports the first problem as
//! [`Error::Syntax`] or [`Error::Invalid`] at `file:line:column`, naming what was expected.
//! [`parse_str`] stops there (fuzz entry point); [`read_str`] then maps joint angles.
//!
//! **Joint-angle interpretation (a \[choice\]).** AnyBody `Pos[0..2]` of a lumbar spherical joint and the
//! AnyMocap `<Unit>[0..2]` columns are read as rotation-vector components (x, y, z) in rad, in the
//! order they have in the file: the AnyMocap "rotvec-trunk" files are rotation vectors by
//! construction (docs/reference/msd-inputs.md, AnyBody, variant C), and the AMMR lumbar rhythm drives
//! flexion through measure index 2 = z of every joint (`MeasureOrganizer = {2, 5, 8, …}`, §1.3),
//! consistent with x, y, z order and docs/theory/esn.md, frames and names (flexion about z). (The FDK example in §1.1 names
//! `Pos[0]` flexion; a file following that convention must be reordered by the user.) A scalar
//! `…Jnt.Pos` is a single rotation about z. OpenSim coordinates (models of reference §2.2) are
//! taken as sequential body-fixed rotations FE about z, then LB about x, then AR about y (docs/theory/esn.md, frames and names
//! axes; the reference gives no axis order, so we use the order of the coordinate names), composed
//! and converted to a rotation vector; `inDegrees=yes` is honoured. `L5_S1_Flex_Ext`-style names
//! (a public mapping quoted in §2.2) are read as `_FE`.
//! Joint rotations are mapped to surface-node VKS by
//! [`crate::anatomy::sn_djr::joint_angles_to_vks`] (docs/theory/esn.md, ESN) with the default subject's
//! offsets, and a note in [`VksHistory::notes`] says so.

mod anybody;
mod colmap;
mod columns;
mod csv;
mod opensim;
mod options;
mod text;
mod write;

pub use colmap::ColumnMap;
pub use options::{
    AngleUnit, LengthUnit, ReadOptions, MAX_HEIGHT, MAX_LEVEL_ROTATION, MAX_LUMPED_ROTATION, MAX_SHEAR,
    MAX_SURFACE_ROTATION,
};
pub use write::{write_anybody, write_anybody_file, write_csv};

use crate::anatomy::Unit;
use crate::error::{Error, Location, Result};
use crate::kinematics::VksHistory;
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::Path;
use std::str::FromStr;

/// Input format of an MSD output file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Decide from the content and the file name ([`detect`]).
    Auto,
    /// AnyBody `AnyOutputFile` text (variants A, B, C) and our MSD output text.
    AnyBody,
    /// OpenSim storage `.sto` / `.mot`.
    OpenSim,
    /// Our CSV.
    Csv,
}

impl FromStr for Format {
    type Err = String;
    /// `auto`, `anybody`, `opensim` or `csv` (case-insensitive).
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Format::Auto),
            "anybody" => Ok(Format::AnyBody),
            "opensim" => Ok(Format::OpenSim),
            "csv" => Ok(Format::Csv),
            _ => Err(format!(
                "unknown musculoskeletal-model (MSD) output format `{s}`; expected one of auto, anybody, opensim, csv"
            )),
        }
    }
}

/// Joint rotations parsed from a joint-angle input, before the SN-DJR mapping.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointAngles {
    /// Frame times (s), strictly increasing.
    pub times: Vec<f64>,
    /// Joint rotation vector (rad) per unit and frame.
    pub rotations: BTreeMap<Unit, Vec<Vector3<f64>>>,
    /// The file's columns the rotations came from.
    pub source_columns: Vec<String>,
    /// Thorax-pelvis angle (degrees), when the file has a `…ThoraxPelvis` column.
    pub input_angle_deg: Option<Vec<f64>>,
    /// Provenance constants from an AnyBody header.
    pub meta: BTreeMap<String, String>,
    /// Statements about the read (ignored columns, absent coordinates, …).
    pub notes: Vec<String>,
}

/// What a file holds once fully parsed and validated, before any joint-to-surface-node mapping.
#[derive(Debug, Clone, PartialEq)]
pub enum Kinematics {
    /// Surface-node VKS, ready to use.
    SurfaceNodes(VksHistory),
    /// Joint rotations, to be mapped through docs/theory/esn.md, ESN.
    JointAngles(JointAngles),
}

/// Guess the format from the content (header markers first) and then the file extension.
pub fn detect(text: &str, name: &Path) -> Format {
    let ext = name.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    for l in text.lines().take(2000) {
        let t = l.trim();
        if t.contains("AnyBody Output File")
            || t.starts_with("Constants (Name = Value):")
            || t.starts_with("Variables (Column# Name):")
        {
            return Format::AnyBody;
        }
        if t == "endheader" {
            return Format::OpenSim;
        }
    }
    if ext == "sto" || ext == "mot" {
        return Format::OpenSim;
    }
    let first = text.trim_start_matches('\u{feff}').lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let first_field = first.split([',', ' ', '\t', ';']).find(|f| !f.is_empty()).unwrap_or("");
    if first_field.trim_matches('"').starts_with("Main.") {
        return Format::AnyBody;
    }
    if ext == "csv" || first.contains(',') {
        return Format::Csv;
    }
    Format::AnyBody
}

/// Parse and validate `text` fully, stopping before the joint-angle mapping (fuzz entry point).
pub fn parse_str(text: &str, name: &Path, format: Format) -> Result<Kinematics> {
    parse_str_with(text, name, format, &ReadOptions::default())
}

/// [`parse_str`] with unit overrides and a column map.
pub fn parse_str_with(text: &str, name: &Path, format: Format, opts: &ReadOptions) -> Result<Kinematics> {
    let format = if format == Format::Auto { detect(text, name) } else { format };
    match format {
        Format::AnyBody | Format::Auto => anybody::parse(text, name, opts),
        Format::OpenSim => opensim::parse(text, name, opts),
        Format::Csv => csv::parse(text, name, opts),
    }
}

/// The joint rotations of a joint-angle input; a surface-node file is an error here.
pub fn read_joint_angles(text: &str, name: &Path, format: Format) -> Result<JointAngles> {
    match parse_str(text, name, format)? {
        Kinematics::JointAngles(j) => Ok(j),
        Kinematics::SurfaceNodes(_) => Err(Error::invalid(
            Location::new(name, 1, 1),
            "the file has surface-node columns (`<Unit>.T[i]`, `<Unit>.R[i]`); expected joint-angle columns",
        )),
    }
}

/// Read MSD output text into a [`VksHistory`]; joint-angle inputs go through docs/theory/esn.md, ESN.
pub fn read_str(text: &str, name: &Path, format: Format) -> Result<VksHistory> {
    read_str_with(text, name, format, &ReadOptions::default())
}

/// [`read_str`] with unit overrides and a column map.
pub fn read_str_with(text: &str, name: &Path, format: Format, opts: &ReadOptions) -> Result<VksHistory> {
    match parse_str_with(text, name, format, opts)? {
        Kinematics::SurfaceNodes(h) => Ok(h),
        Kinematics::JointAngles(j) => {
            let h = map_joint_angles(j);
            // The mapping lives elsewhere; hand on nothing that breaks the invariants consumers rely on.
            h.validate().map_err(|e| {
                Error::invalid(
                    Location::new(name, 1, 1),
                    format!("joint angles mapped to surface-node motion (Jaradat 2022, eqs. 2.10-2.16) gave an invalid history: {e}; expected a valid one"),
                )
            })?;
            Ok(h)
        }
    }
}

/// Map validated joint rotations to surface-node VKS with the default subject's offsets.
fn map_joint_angles(j: JointAngles) -> VksHistory {
    let geometry = crate::anatomy::geometry::default_geometry();
    let mut h = crate::anatomy::sn_djr::joint_angles_to_vks(&j.times, &j.rotations, &geometry);
    if h.input_angle_deg.is_none() {
        h.input_angle_deg = j.input_angle_deg;
    }
    h.meta.extend(j.meta);
    // The note below names the columns; the driver's generic note would say the same again.
    h.notes.retain(|n| n != crate::anatomy::sn_djr::SN_DJR_NOTE);
    h.notes.extend(j.notes);
    h.notes.push(format!(
        "translations derived from joint angles (columns {}) by the joint-and-rhythm \
         model written for surface nodes (SN-DJR; Jaradat 2022) with the default subject's joint-to-surface-node \
         offsets; the input has no translations",
        j.source_columns.join(", ")
    ));
    h
}

/// Read an MSD output file; a file that is not UTF-8 is reported at the first bad byte.
pub fn read_path(path: &Path, format: Format) -> Result<VksHistory> {
    read_path_with(path, format, &ReadOptions::default())
}

/// [`read_path`] with unit overrides and a column map.
pub fn read_path_with(path: &Path, format: Format, opts: &ReadOptions) -> Result<VksHistory> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
            let start = good.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
            let col = String::from_utf8_lossy(&good[start..]).chars().count() + 1;
            return Err(Error::syntax(Location::new(path, line, col), "invalid UTF-8; expected a text file"));
        }
    };
    read_str_with(&text, path, format, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_from_str() {
        assert_eq!("AnyBody".parse::<Format>().unwrap(), Format::AnyBody);
        assert_eq!("auto".parse::<Format>().unwrap(), Format::Auto);
        assert_eq!("opensim".parse::<Format>().unwrap(), Format::OpenSim);
        assert_eq!("csv".parse::<Format>().unwrap(), Format::Csv);
        assert!("xls".parse::<Format>().unwrap_err().contains("expected one of auto, anybody, opensim, csv"));
    }

    #[test]
    fn detect_variants() {
        let p = Path::new("a.txt");
        assert_eq!(detect("Main.Studies.M.t,Main.Studies.M.L4L5[0]\n", p), Format::AnyBody);
        assert_eq!(detect("Coordinates\nversion=1\nendheader\ntime\tx\n", p), Format::OpenSim);
        assert_eq!(detect("t,L4L5.T[0]\n", p), Format::Csv);
        assert_eq!(detect("", Path::new("a.mot")), Format::OpenSim);
    }
}
