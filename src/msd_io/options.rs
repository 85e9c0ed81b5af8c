//! Reading options (unit overrides, a user column map) and the physiological bounds every read value
//! is checked against (docs/reference/msd-inputs.md gives the sources of each bound).

use super::colmap::ColumnMap;
use super::text::{shown, Table};
use crate::error::{Error, Location, Result};
use std::path::Path;

/// Unit of the angle columns, overriding what the file says (`--angles`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngleUnit {
    /// Degrees.
    Deg,
    /// Radians.
    Rad,
}

/// Unit of the translation columns, overriding the formats' metres (`--lengths`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    /// Metres (what AnyBody, OpenSim and kdfem write).
    M,
    /// Millimetres.
    Mm,
}

/// How to read an MSD file beyond its format: unit overrides and a column map.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// Unit of every rotation column, instead of the file's (`inDegrees`, or radians for AnyBody and CSV).
    pub angles: Option<AngleUnit>,
    /// Unit of the surface-node translations, instead of metres.
    pub lengths: Option<LengthUnit>,
    /// Roles given to columns by the user (`--columns MAP.json`).
    pub columns: Option<ColumnMap>,
}

/// Largest rotation of one lumbar level from standing or the model's neutral, any component (rad, 30°).
pub const MAX_LEVEL_ROTATION: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// Largest surface-node rotation R of a level, any component, lordotic wedge included (rad, 45°).
pub const MAX_SURFACE_ROTATION: f64 = 45.0 * std::f64::consts::PI / 180.0;
/// Largest lumped pelvis-to-thorax rotation, any component (rad, 90°).
pub const MAX_LUMPED_ROTATION: f64 = 90.0 * std::f64::consts::PI / 180.0;
/// Largest anterior-posterior or lateral translation of a level's upper surface node (m, 15 mm).
pub const MAX_SHEAR: f64 = 15e-3;
/// Largest axial translation (disc height) of a level's upper surface node (m, 30 mm).
pub const MAX_HEIGHT: f64 = 30e-3;

/// What a checked column holds, with its bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bound {
    /// Largest |value| (rad or m).
    pub max: f64,
    /// Largest change between two consecutive frames (rad or m).
    pub step: f64,
    /// Angle (rad) or length (m).
    pub angle: bool,
    /// What the bound is, for the message ("rotation of one lumbar level").
    pub what: &'static str,
}

impl Bound {
    /// A per-level joint rotation component.
    pub const LEVEL: Bound =
        Bound { max: MAX_LEVEL_ROTATION, step: MAX_LEVEL_ROTATION, angle: true, what: "rotation of one lumbar level" };
    /// A surface-node rotation-vector component.
    pub const SURFACE: Bound = Bound {
        max: MAX_SURFACE_ROTATION,
        step: MAX_LEVEL_ROTATION,
        angle: true,
        what: "endplate rotation of one level (wedge included)",
    };
    /// A lumped pelvis-to-thorax rotation component.
    pub const LUMPED: Bound =
        Bound { max: MAX_LUMPED_ROTATION, step: MAX_LUMPED_ROTATION, angle: true, what: "pelvis-to-thorax rotation" };
    /// A shear (x or z) translation of a surface node.
    pub const SHEAR: Bound =
        Bound { max: MAX_SHEAR, step: MAX_SHEAR, angle: false, what: "shear translation of one level" };
    /// The axial (y) translation of a surface node.
    pub const HEIGHT: Bound = Bound { max: MAX_HEIGHT, step: MAX_SHEAR, angle: false, what: "disc height" };
}

/// Where the unit a column was read in came from, for the hint of a bound violation.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct UnitOrigin {
    /// Why angles were read in radians (None when they were read in degrees).
    pub angles_rad_because: Option<String>,
    /// Why lengths were read in metres (None when they were read in mm).
    pub lengths_m_because: Option<String>,
}

fn show_value(v: f64, angle: bool) -> String {
    if angle {
        format!("{} rad ({:.1}°)", fmt_num(v), v.to_degrees())
    } else {
        format!("{} m ({:.1} mm)", fmt_num(v), v * 1e3)
    }
}

fn fmt_num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Check column `i` of `t`, whose values times `scale` are in rad or m, against `b`; the first violation
/// is an error at its row and field naming the column, the frame and the likely cause.
pub(crate) fn check_column(t: &Table, file: &Path, i: usize, scale: f64, b: &Bound, origin: &UnitOrigin) -> Result<()> {
    let name = shown(&t.names[i].text);
    let vals: Vec<f64> = t.rows.iter().map(|r| r.values[i] * scale).collect();
    let n = vals.len();
    let at = |k: usize| Location::new(file, t.rows[k].line, t.rows[k].cols[i]);
    let limit = show_value(b.max, b.angle);
    let out = |v: f64| v.abs() > b.max;
    let spike = |k: usize| {
        let nbs: Vec<usize> = [k.checked_sub(1), (k + 1 < n).then_some(k + 1)].into_iter().flatten().collect();
        !nbs.is_empty() && nbs.iter().all(|&j| !out(vals[j]) && (vals[k] - vals[j]).abs() > b.step)
    };
    if let Some(k) = vals.iter().position(|v| out(*v)) {
        let v = vals[k];
        let head = format!(
            "column `{name}`, frame {} of {n}: {} is beyond ±{limit}, the largest {} (docs/reference/msd-inputs.md)",
            k + 1,
            show_value(v, b.angle),
            b.what
        );
        if spike(k) {
            return Err(Error::invalid(
                at(k),
                format!(
                    "{head}, while the frames around it are not: one frame jumps {}: a corrupt sample? expected a \
                     smooth motion within ±{limit}",
                    show_value(v, b.angle)
                ),
            ));
        }
        let fits = |f: f64| vals.iter().all(|x| (x * f).abs() <= b.max);
        if b.angle {
            if let Some(why) = origin.angles_rad_because.as_ref().filter(|_| fits(std::f64::consts::PI / 180.0)) {
                return Err(Error::invalid(
                    at(k),
                    format!("{head}: values look like degrees but {why}: pass `--angles deg`"),
                ));
            }
        } else if let Some(why) = origin.lengths_m_because.as_ref().filter(|_| fits(1e-3)) {
            return Err(Error::invalid(
                at(k),
                format!("{head}: values look like millimetres but {why}: pass `--lengths mm`"),
            ));
        }
        return Err(Error::invalid(
            at(k),
            format!(
                "{head}: a column of another quantity, a wrong unit (`--angles`, `--lengths`) or a corrupt file? \
                 expected values within ±{limit}"
            ),
        ));
    }
    for k in 1..n {
        let d = vals[k] - vals[k - 1];
        if d.abs() <= b.step {
            continue;
        }
        let step = show_value(b.step, b.angle);
        let returns =
            k + 1 < n && (vals[k] - vals[k + 1]).abs() > b.step && (vals[k + 1] - vals[k - 1]).abs() <= b.step;
        let cause = if returns {
            format!("one frame jumps {} and comes back: a corrupt sample?", show_value(d.abs(), b.angle))
        } else {
            "frames missing, or two recordings joined?".to_string()
        };
        return Err(Error::invalid(
            at(k),
            format!(
                "column `{name}` changes by {} from frame {k} (line {}) to frame {} of {n}, more than {step}, the \
                 largest change of {} between two frames (docs/reference/msd-inputs.md): {cause}",
                show_value(d, b.angle),
                t.rows[k - 1].line,
                k + 1,
                b.what
            ),
        ));
    }
    Ok(())
}
