//! Column recognition (by suffix, never by study prefix) and assembly of a parsed table into
//! surface-node VKS or joint rotations.

use super::options::{check_column, AngleUnit, Bound, LengthUnit, ReadOptions, UnitOrigin};
use super::text::{shown, Table};
use super::{JointAngles, Kinematics};
use crate::anatomy::Unit;
use crate::error::{Error, Location, Result};
use crate::kinematics::{matrix_to_rotvec, UnitSeries, Vks, VksHistory};
use nalgebra::{Rotation3, Vector3};
use std::collections::BTreeMap;
use std::path::Path;
use std::str::FromStr;

/// The column patterns we recognise, quoted in the "no kinematic column" error.
pub(crate) const EXPECTED_PATTERNS: &str = "surface-node columns ending in `<Unit>.T[0..2]` and `<Unit>.R[0..2]` \
(optionally `.FE[0..2]`, `.ME[0..2]`, `.Pressure`), AnyBody joint columns `<Unit>[0..2]`, `<Unit>.Pos[0..2]`, \
`<Unit>Jnt.Pos[0..2]` or `<Unit>Jnt.Pos`, OpenSim per-level coordinates (`L4_L5_FE`, `L5_S1_…` … `L1_T12_…`/`T12_L1_…`) ending in \
`_FE`/`_Flex_Ext`/`_extension`/`_flexion`, `_LB`/`_Lat_Bending`/`_lateral_bending`, `_AR`/`_axial_rotation`/\
`_Axial_Rot` (any case) or `flex_extension`/`lat_bending`/`axial_rotation` (L5-S1), the lumped OpenSim lumbar \
joint `lumbar_extension`/`lumbar_bending`/`lumbar_rotation`, or a `…ThoraxPelvis` angle (degrees); <Unit> one of \
SacrumPelvis, L5Sacrum, L4L5, L3L4, L2L3, L1L2, T12L1; any other layout: `--columns MAP.json` (docs/reference/msd-inputs.md)";

/// Surface-node quantities per unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Qty {
    T,
    R,
    Fe,
    Me,
    Pressure,
}

/// Rotation axis of an OpenSim coordinate (docs/theory/esn.md, frames and names: x anterior, y superior, z lateral).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Axis {
    X,
    Y,
    Z,
}

/// How a joint column contributes to a unit's joint rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum JointComp {
    /// Rotation-vector component `i` (AnyMocap `<Unit>[i]`, AnyBody `…Jnt.Pos[i]`).
    Vec(usize),
    /// A single joint angle about z (scalar `…Jnt.Pos`).
    ScalarZ,
    /// An OpenSim coordinate about one axis.
    Osim(Axis),
}

/// What a column is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Class {
    Angle,
    Sn(Unit, Qty, usize),
    Joint(Unit, JointComp),
    /// A lumped pelvis-to-thorax angle about one axis (OpenSim `lumbar_extension`, …).
    Lumped(Axis),
    UnknownUnit(String),
    UnknownQty,
    Ignored,
}

/// True for names that look like a lumbar or lumbosacral level (an `L` followed by a digit, or
/// `sacrum`), so a typo such as `L6L5` is reported instead of silently ignored, while other
/// joints (hip, cervical `C2C1`, `PelvisRotVec`) are skipped.
fn looks_lumbar(s: &str) -> bool {
    let lower = s.to_ascii_lowercase();
    let b = lower.as_bytes();
    lower.contains("sacrum") || b.windows(2).any(|w| w[0] == b'l' && w[1].is_ascii_digit())
}

/// `base[idx]` → (base, idx) for small indices.
fn bracket(s: &str) -> Option<(&str, usize)> {
    let inner = s.strip_suffix(']')?;
    let open = inner.rfind('[')?;
    let digits = &inner[open + 1..];
    if digits.is_empty() || digits.len() > 3 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((&inner[..open], digits.parse().ok()?))
}

/// A unit from a level name: kdfem's (`L4L5`, `L5Sacrum`), OpenSim's (`L4_L5`, `L5_S1`) and the top level
/// written from either end (`T12_L1`, `L1_T12`), any case.
pub(crate) fn level_unit(s: &str) -> Option<Unit> {
    let k: String = s.chars().filter(|c| c.is_ascii_alphanumeric()).collect::<String>().to_ascii_uppercase();
    if k.is_empty() {
        return None;
    }
    if k == "L1T12" {
        return Some(Unit::T12L1);
    }
    Unit::from_str(&k).ok()
}

/// OpenSim per-level coordinate suffixes (lower case, longest first), their axis and sign: a `_flexion`
/// coordinate counts flexion positive, kdfem's θz counts it negative.
const OSIM_SUFFIXES: &[(&str, Axis, f64)] = &[
    ("_flexion_extension", Axis::Z, 1.0),
    ("_flex_extension", Axis::Z, 1.0),
    ("_flex_ext", Axis::Z, 1.0),
    ("_extension", Axis::Z, 1.0),
    ("_flexion", Axis::Z, -1.0),
    ("_fe", Axis::Z, 1.0),
    ("_lateral_bending", Axis::X, 1.0),
    ("_lat_bending", Axis::X, 1.0),
    ("_lat_bend", Axis::X, 1.0),
    ("_lb", Axis::X, 1.0),
    ("_axial_rotation", Axis::Y, 1.0),
    ("_axial_rot", Axis::Y, 1.0),
    ("_ar", Axis::Y, 1.0),
];

/// Resolve a unit name, or say it is unknown when it looks like a lumbar level.
fn unit_or(s: &str, f: impl FnOnce(Unit) -> Class) -> Class {
    match level_unit(s) {
        Some(u) => f(u),
        _ if looks_lumbar(s) => Class::UnknownUnit(s.to_string()),
        _ => Class::Ignored,
    }
}

/// Classify a column name, with the sign that turns its values into kdfem's convention.
fn classify_signed(name: &str) -> (Class, f64) {
    let c = classify(name);
    let lower = name.to_ascii_lowercase();
    let flexion_positive = matches!(c, Class::Joint(_, JointComp::Osim(Axis::Z)))
        && !name.contains('.')
        && OSIM_SUFFIXES.iter().find(|(s, ..)| lower.ends_with(s)).is_some_and(|(.., sign)| *sign < 0.0);
    (c, if flexion_positive { -1.0 } else { 1.0 })
}

/// Classify a column name by its last one or two dot-separated parts.
fn classify(name: &str) -> Class {
    let mut parts = name.rsplit('.');
    let last = parts.next().unwrap_or("");
    let prev = parts.next();
    if last.ends_with("ThoraxPelvis") {
        return Class::Angle;
    }
    let prev_is_unit = prev.is_some_and(|p| Unit::from_str(p).is_ok());
    if let Some((base, idx)) = bracket(last) {
        let q = match base {
            "T" => Some(Qty::T),
            "R" => Some(Qty::R),
            "FE" => Some(Qty::Fe),
            "ME" => Some(Qty::Me),
            _ => None,
        };
        if let Some(q) = q {
            return match prev {
                Some(p) => unit_or(p, |u| if idx < 3 { Class::Sn(u, q, idx) } else { Class::UnknownQty }),
                None => Class::Ignored,
            };
        }
        if base == "Pos" {
            return match prev {
                Some(p) => unit_or(p.strip_suffix("Jnt").unwrap_or(p), |u| {
                    if idx < 3 {
                        Class::Joint(u, JointComp::Vec(idx))
                    } else {
                        Class::UnknownQty
                    }
                }),
                None => Class::Ignored,
            };
        }
        return match unit_or(base, |u| if idx < 3 { Class::Joint(u, JointComp::Vec(idx)) } else { Class::UnknownQty }) {
            Class::Ignored if prev_is_unit => Class::UnknownQty,
            c => c,
        };
    }
    if last == "Pressure" {
        if let Some(p) = prev {
            return unit_or(p, |u| Class::Sn(u, Qty::Pressure, 0));
        }
    }
    if last == "Pos" {
        if let Some(p) = prev {
            return unit_or(p.strip_suffix("Jnt").unwrap_or(p), |u| Class::Joint(u, JointComp::ScalarZ));
        }
    }
    if prev.is_none() {
        let lower = last.to_ascii_lowercase();
        match lower.as_str() {
            "flex_extension" => return Class::Joint(Unit::L5Sacrum, JointComp::Osim(Axis::Z)),
            "lat_bending" => return Class::Joint(Unit::L5Sacrum, JointComp::Osim(Axis::X)),
            "axial_rotation" => return Class::Joint(Unit::L5Sacrum, JointComp::Osim(Axis::Y)),
            "lumbar_extension" => return Class::Lumped(Axis::Z),
            "lumbar_bending" => return Class::Lumped(Axis::X),
            "lumbar_rotation" => return Class::Lumped(Axis::Y),
            _ => {}
        }
        for &(suffix, axis, _) in OSIM_SUFFIXES {
            if let Some(stem) = lower.strip_suffix(suffix) {
                return unit_or(&last[..stem.len()], |u| Class::Joint(u, JointComp::Osim(axis)));
            }
        }
    }
    if prev_is_unit {
        return Class::UnknownQty;
    }
    Class::Ignored
}

/// Units handed to [`assemble`] besides the table: how angles are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AngleUnits {
    /// AnyBody and our CSV: rotations in rad, the thorax-pelvis angle in degrees.
    Native,
    /// OpenSim `inDegrees=yes`: every angle in degrees.
    Degrees,
    /// OpenSim `inDegrees=no`: every angle in rad.
    Radians,
}

/// Per-unit column indices of the surface-node quantities.
#[derive(Default)]
struct SnCols {
    t: [Option<usize>; 3],
    r: [Option<usize>; 3],
    fe: [Option<usize>; 3],
    me: [Option<usize>; 3],
    p: Option<usize>,
}

/// Per-unit joint column indices; `kind` fixes the first style seen for the unit.
struct JointCols {
    kind: JointComp,
    cols: [Option<usize>; 3],
}

/// Error at the header line.
fn at_header(t: &Table, file: &Path, col: usize) -> Location {
    Location::new(file, t.header_line, col)
}

/// Turn a parsed table into surface-node VKS or joint rotations, validating everything first.
///
/// `angle_origin` says why the file's rotations are in radians (for the hint when they look like degrees).
pub(crate) fn assemble(
    t: &Table,
    file: &Path,
    units: AngleUnits,
    opts: &ReadOptions,
    angle_origin: &str,
) -> Result<Kinematics> {
    let names = &t.names;
    let map = opts.columns.as_ref();
    if let Some(m) = map {
        if let Some(e) = m.entries.iter().find(|e| !names.iter().skip(1).any(|n| n.text == e.column)) {
            let found: Vec<String> = names.iter().skip(1).take(30).map(|n| format!("`{}`", shown(&n.text))).collect();
            return Err(Error::invalid(
                e.at.clone(),
                format!(
                    "column `{}` is not in {} (the first column, time, takes no role); expected one of its columns {}",
                    shown(&e.column),
                    file.display(),
                    found.join(", ")
                ),
            ));
        }
    }
    let mut classes = Vec::with_capacity(names.len());
    let mut signs = vec![1.0; names.len()];
    let mut unknown_units: Vec<(String, usize)> = Vec::new();
    let mut unknown_cols: Vec<(String, usize)> = Vec::new();
    for (k, n) in names.iter().enumerate().skip(1) {
        let (c, sign) = match map.and_then(|m| m.entries.iter().find(|e| e.column == n.text)) {
            Some(e) => (e.class.clone(), e.sign),
            None => classify_signed(&n.text),
        };
        signs[k] = sign;
        match &c {
            Class::UnknownUnit(u) => unknown_units.push((u.clone(), n.col)),
            Class::UnknownQty => unknown_cols.push((n.text.clone(), n.col)),
            _ => {}
        }
        classes.push(c);
    }
    if let Some((_, col)) = unknown_units.first() {
        let list: Vec<String> = unknown_units.iter().map(|(u, _)| format!("`{}`", shown(u))).collect();
        return Err(Error::invalid(
            at_header(t, file, *col),
            format!(
                "unknown unit name(s) {}; expected one of SacrumPelvis, L5Sacrum, L4L5, L3L4, L2L3, L1L2, T12L1",
                list.join(", ")
            ),
        ));
    }
    if let Some((_, col)) = unknown_cols.first() {
        let list: Vec<String> = unknown_cols.iter().map(|(u, _)| format!("`{}`", shown(u))).collect();
        return Err(Error::invalid(
            at_header(t, file, *col),
            format!(
                "unknown column(s) {}; expected per unit `.T[0..2]`, `.R[0..2]`, `.FE[0..2]`, `.ME[0..2]`, `.Pressure` \
                 or joint `.Pos[0..2]`",
                list.join(", ")
            ),
        ));
    }

    let mut angle: Option<usize> = None;
    let mut lumped: [Option<usize>; 3] = [None; 3];
    let mut sn: BTreeMap<Unit, SnCols> = BTreeMap::new();
    let mut joints: BTreeMap<Unit, JointCols> = BTreeMap::new();
    let mut ignored: Vec<String> = Vec::new();
    let dup = |i: usize, first: usize| {
        Error::invalid(
            at_header(t, file, names[i].col),
            format!(
                "duplicate column `{}` (same quantity as `{}`); expected each quantity once",
                shown(&names[i].text),
                shown(&names[first].text)
            ),
        )
    };
    for (k, c) in classes.iter().enumerate() {
        let i = k + 1;
        match *c {
            Class::Angle => match angle {
                Some(f) => return Err(dup(i, f)),
                None => angle = Some(i),
            },
            Class::Lumped(a) => {
                let slot = &mut lumped[axis_slot(a)];
                if let Some(f) = *slot {
                    return Err(dup(i, f));
                }
                *slot = Some(i);
            }
            Class::Sn(u, q, idx) => {
                let e = sn.entry(u).or_default();
                let slot = match q {
                    Qty::T => &mut e.t[idx],
                    Qty::R => &mut e.r[idx],
                    Qty::Fe => &mut e.fe[idx],
                    Qty::Me => &mut e.me[idx],
                    Qty::Pressure => &mut e.p,
                };
                if let Some(f) = *slot {
                    return Err(dup(i, f));
                }
                *slot = Some(i);
            }
            Class::Joint(u, comp) => {
                let key = match comp {
                    JointComp::Vec(_) => JointComp::Vec(0),
                    other => other,
                };
                let slot_ix = match comp {
                    JointComp::Vec(ix) => ix,
                    JointComp::ScalarZ | JointComp::Osim(Axis::Z) => 2,
                    JointComp::Osim(Axis::X) => 0,
                    JointComp::Osim(Axis::Y) => 1,
                };
                let style = |c: JointComp| match c {
                    JointComp::Osim(_) => 2,
                    JointComp::ScalarZ => 1,
                    JointComp::Vec(_) => 0,
                };
                let e = joints.entry(u).or_insert(JointCols { kind: key, cols: [None; 3] });
                if style(e.kind) != style(key) {
                    let f = e.cols.iter().flatten().next().copied().unwrap_or(i);
                    return Err(Error::invalid(
                        at_header(t, file, names[i].col),
                        format!(
                            "unit {u} is given twice, by `{}` and `{}`; expected one joint-angle style per unit",
                            shown(&names[f].text),
                            shown(&names[i].text)
                        ),
                    ));
                }
                if let Some(f) = e.cols[slot_ix] {
                    return Err(dup(i, f));
                }
                e.cols[slot_ix] = Some(i);
            }
            Class::Ignored => ignored.push(names[i].text.clone()),
            Class::UnknownUnit(_) | Class::UnknownQty => {}
        }
    }

    let has_lumped = lumped.iter().any(Option::is_some);
    if sn.is_empty() && joints.is_empty() && !has_lumped && angle.is_none() {
        let found: Vec<String> = names.iter().take(30).map(|n| format!("`{}`", shown(&n.text))).collect();
        let more = if names.len() > 30 { format!(" and {} more", names.len() - 30) } else { String::new() };
        return Err(Error::invalid(
            at_header(t, file, 1),
            format!("no kinematic column among {}{more}; expected {EXPECTED_PATTERNS}", found.join(", ")),
        ));
    }

    // Completeness: every component of each vector that is present (joint columns only matter
    // when there is no surface-node column, since those are used first).
    let mut missing = Vec::new();
    if !sn.is_empty() {
        for (u, c) in &sn {
            for (label, arr, required) in
                [("T", &c.t, true), ("R", &c.r, true), ("FE", &c.fe, false), ("ME", &c.me, false)]
            {
                if required || arr.iter().any(|x| x.is_some()) {
                    for (ix, s) in arr.iter().enumerate() {
                        if s.is_none() {
                            missing.push(format!("`{u}.{label}[{ix}]`"));
                        }
                    }
                }
            }
        }
    } else {
        for (u, j) in &joints {
            if j.kind == JointComp::Vec(0) {
                for (ix, s) in j.cols.iter().enumerate() {
                    if s.is_none() {
                        missing.push(format!("`{u}[{ix}]` (or `{u}Jnt.Pos[{ix}]`)"));
                    }
                }
            }
        }
    }
    if !missing.is_empty() {
        return Err(Error::invalid(
            at_header(t, file, 1),
            format!(
                "missing column(s) {}; expected every component of each vector that is present",
                missing.join(", ")
            ),
        ));
    }

    // Rows: at least one, time strictly increasing.
    if t.rows.is_empty() {
        return Err(Error::syntax(
            Location::new(file, t.last_line.max(t.header_line), 1),
            format!(
                "no data row; expected at least one row of {} numbers after the column names on line {}",
                names.len(),
                t.header_line
            ),
        ));
    }
    for w in t.rows.windows(2) {
        let (a, b) = (w[0].values[0], w[1].values[0]);
        if b <= a {
            return Err(Error::invalid(
                Location::new(file, w[1].line, w[1].cols[0]),
                format!(
                    "time {b} is not greater than the previous row's {a} (line {}); expected strictly increasing time",
                    w[0].line
                ),
            ));
        }
    }

    let times: Vec<f64> = t.rows.iter().map(|r| r.values[0]).collect();
    let deg = std::f64::consts::PI / 180.0;
    let given_rad = "`--angles rad` was given".to_string();
    // rad per file unit of the rotation columns, degrees per file unit of a `…ThoraxPelvis` column, and why
    // rotations are taken as radians.
    let (rot_scale, tp_deg, rad_because) = match (opts.angles, units) {
        (Some(AngleUnit::Deg), _) => (deg, 1.0, None),
        (Some(AngleUnit::Rad), AngleUnits::Native) => (1.0, 1.0, Some(given_rad)),
        (Some(AngleUnit::Rad), _) => (1.0, 1.0 / deg, Some(given_rad)),
        (None, AngleUnits::Native) => (1.0, 1.0, Some(angle_origin.to_string())),
        (None, AngleUnits::Degrees) => (deg, 1.0, None),
        (None, AngleUnits::Radians) => (1.0, 1.0 / deg, Some(angle_origin.to_string())),
    };
    let (len_scale, m_because) = match opts.lengths {
        Some(LengthUnit::Mm) => (1e-3, None),
        Some(LengthUnit::M) => (1.0, Some("`--lengths m` was given".to_string())),
        None => (1.0, Some("musculoskeletal-model (MSD) files hold translations in metres".to_string())),
    };
    let origin = UnitOrigin { angles_rad_because: rad_because.clone(), lengths_m_because: m_because };
    let tp_origin =
        UnitOrigin { angles_rad_because: if tp_deg == 1.0 { None } else { rad_because }, lengths_m_because: None };
    let input_angle_deg: Option<Vec<f64>> =
        angle.map(|i| t.rows.iter().map(|r| r.values[i] * signs[i] * tp_deg).collect());
    let col = |i: usize| -> Vec<f64> { t.rows.iter().map(|r| r.values[i] * signs[i]).collect() };
    let vec3 = |c: &[Option<usize>; 3], s: f64| -> Vec<Vector3<f64>> {
        t.rows
            .iter()
            .map(|r| {
                let g = |k: usize| c[k].map_or(0.0, |i| r.values[i] * signs[i] * s);
                Vector3::new(g(0), g(1), g(2))
            })
            .collect()
    };
    let mut notes = Vec::new();
    let negated: Vec<String> =
        (1..names.len()).filter(|&i| signs[i] < 0.0).map(|i| format!("`{}`", shown(&names[i].text))).collect();
    if !negated.is_empty() {
        notes.push(format!(
            "column(s) {} negated (flexion positive there, negative in kdfem, or a `-` role in the column map)",
            negated.join(", ")
        ));
    }
    if let Some(m) = map {
        notes.push(format!("{} column role(s) taken from the column map {}", m.len(), m.path.display()));
    }
    if !ignored.is_empty() {
        let list: Vec<String> = ignored.iter().take(12).map(|n| format!("`{}`", shown(n))).collect();
        let more = if ignored.len() > 12 { format!(" and {} more", ignored.len() - 12) } else { String::new() };
        notes.push(format!(
            "ignored {} column(s) that are not lumbar kinematics: {}{more}",
            ignored.len(),
            list.join(", ")
        ));
    }

    if !sn.is_empty() {
        let mut checks: Vec<(usize, f64, Bound)> = Vec::new();
        for c in sn.values() {
            for (k, i) in c.t.iter().enumerate() {
                let b = if k == 1 { Bound::HEIGHT } else { Bound::SHEAR };
                checks.extend(i.map(|i| (i, len_scale, b)));
            }
            checks.extend(c.r.iter().flatten().map(|&i| (i, rot_scale, Bound::SURFACE)));
        }
        checks.sort_unstable_by_key(|c| c.0);
        for (i, scale, b) in &checks {
            check_column(t, file, *i, *scale, b, &origin)?;
        }
        if !joints.is_empty() || has_lumped {
            notes.push("joint-angle columns ignored: the file also has surface-node columns, which were used".into());
        }
        let mut h = VksHistory { times, input_angle_deg, notes, ..Default::default() };
        for (u, c) in &sn {
            let tv = vec3(&c.t, len_scale);
            let rv = vec3(&c.r, rot_scale);
            let vks = tv.into_iter().zip(rv).map(|(t, r)| Vks { t, r }).collect();
            let has = |a: &[Option<usize>; 3]| a.iter().all(|x| x.is_some());
            let series = UnitSeries {
                vks,
                force: has(&c.fe).then(|| vec3(&c.fe, 1.0)),
                moment: has(&c.me).then(|| vec3(&c.me, 1.0)),
                pressure: c.p.map(col),
            };
            h.units.insert(*u, series);
        }
        return Ok(Kinematics::SurfaceNodes(h));
    }

    if joints.is_empty() {
        return Ok(Kinematics::JointAngles(lumped_angles(
            t,
            file,
            lumped,
            angle,
            (rot_scale, tp_deg),
            &signs,
            &origin,
            &tp_origin,
            input_angle_deg,
            notes,
        )?));
    }
    if has_lumped {
        notes.push(
            "lumped pelvis-to-thorax columns ignored: the file also has per-level joint angles, which were used".into(),
        );
    }
    let mut in_file_order: Vec<usize> = joints.values().flat_map(|j| j.cols.iter().flatten().copied()).collect();
    in_file_order.sort_unstable();
    for &i in &in_file_order {
        check_column(t, file, i, rot_scale, &Bound::LEVEL, &origin)?;
    }
    let mut rotations = BTreeMap::new();
    let mut source_columns = Vec::new();
    for (u, j) in &joints {
        source_columns.extend(j.cols.iter().flatten().map(|&i| names[i].text.clone()));
        let rot: Vec<Vector3<f64>> = match j.kind {
            // Rotation-vector components and single z angles are already rotation vectors.
            JointComp::Vec(_) | JointComp::ScalarZ => vec3(&j.cols, rot_scale),
            // OpenSim coordinates are sequential body-fixed rotations: FE (z), then LB (x), then AR (y).
            JointComp::Osim(_) => {
                let missing: Vec<&str> = ["LB", "AR", "FE"]
                    .iter()
                    .zip(j.cols.iter())
                    .filter(|(_, c)| c.is_none())
                    .map(|(l, _)| *l)
                    .collect();
                if !missing.is_empty() {
                    notes.push(format!("{u}: coordinate(s) {} absent from the file, taken as 0", missing.join(", ")));
                }
                vec3(&j.cols, rot_scale).iter().map(osim_rotvec).collect()
            }
        };
        rotations.insert(*u, rot);
    }
    Ok(Kinematics::JointAngles(JointAngles {
        times,
        rotations,
        source_columns,
        input_angle_deg,
        meta: BTreeMap::new(),
        notes,
    }))
}

/// Column slot of an axis in (x, y, z) order.
fn axis_slot(a: Axis) -> usize {
    match a {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    }
}

/// OpenSim coordinates (x = LB, y = AR, z = FE, rad) as sequential body-fixed rotations FE about z, then LB
/// about x, then AR about y, as one rotation vector.
fn osim_rotvec(a: &Vector3<f64>) -> Vector3<f64> {
    let m = Rotation3::from_axis_angle(&Vector3::z_axis(), a.z)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), a.x)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), a.y);
    matrix_to_rotvec(m.matrix())
}

/// The note saying how a lumped pelvis-to-thorax angle was distributed over the levels.
pub(crate) fn rhythm_note(columns: &str) -> String {
    use crate::kinematics::djr::rhythm_share;
    let pct = |f: &dyn Fn(Vector3<f64>) -> f64| -> String {
        Unit::ALL
            .iter()
            .rev()
            .map(|&u| format!("{u} {:.1} %", 100.0 * f(rhythm_share(u))))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "pelvis-to-thorax angle ({columns}) taken as the thorax-pelvis input θ_TP (0 = standing) and distributed over \
         the levels by the lumbar rhythm of Jaradat 2022 (table 2.1 over its column sums, per rotation-vector component): \
         flexion-extension and lateral bending {}; axial rotation {}; the SacrumPelvis share moves the sacrum on the \
         pelvis and is not in the deck",
        pct(&|s| s.z),
        pct(&|s| s.y)
    )
}

/// Joint rotations from a lumped pelvis-to-thorax angle (columns `lumped`, or the `…ThoraxPelvis` column
/// `angle` in degrees) through the lumbar rhythm.
#[allow(clippy::too_many_arguments)]
fn lumped_angles(
    t: &Table,
    file: &Path,
    lumped: [Option<usize>; 3],
    angle: Option<usize>,
    (rot_scale, tp_deg): (f64, f64),
    signs: &[f64],
    origin: &UnitOrigin,
    tp_origin: &UnitOrigin,
    input_angle_deg: Option<Vec<f64>>,
    mut notes: Vec<String>,
) -> Result<JointAngles> {
    let deg = std::f64::consts::PI / 180.0;
    // Without lumped columns the thorax-pelvis angle itself is the flexion-extension input.
    let (cols, scale, o) = if lumped.iter().any(Option::is_some) {
        (lumped, rot_scale, origin)
    } else {
        ([None, None, angle], tp_deg * deg, tp_origin)
    };
    let mut in_file_order: Vec<usize> = cols.iter().flatten().copied().collect();
    in_file_order.sort_unstable();
    for &i in &in_file_order {
        check_column(t, file, i, scale, &Bound::LUMPED, o)?;
    }
    let coords: Vec<Vector3<f64>> = t
        .rows
        .iter()
        .map(|r| {
            let g = |k: usize| cols[k].map_or(0.0, |i| r.values[i] * signs[i] * scale);
            Vector3::new(g(0), g(1), g(2))
        })
        .collect();
    let r_tp: Vec<Vector3<f64>> = coords.iter().map(osim_rotvec).collect();
    if cols != [None, None, angle] {
        let absent: Vec<&str> = ["lumbar_bending", "lumbar_rotation", "lumbar_extension"]
            .iter()
            .zip(cols)
            .filter(|(_, c)| c.is_none())
            .map(|(n, _)| *n)
            .collect();
        if !absent.is_empty() {
            notes
                .push(format!("pelvis-to-thorax coordinate(s) {} absent from the file, taken as 0", absent.join(", ")));
        }
    }
    let source_columns: Vec<String> = in_file_order.iter().map(|&i| t.names[i].text.clone()).collect();
    let listed: Vec<String> = source_columns.iter().map(|c| format!("`{}`", shown(c))).collect();
    notes.push(rhythm_note(&listed.join(", ")));
    let input_angle_deg = input_angle_deg.or_else(|| Some(coords.iter().map(|c| c.z.to_degrees()).collect()));
    Ok(JointAngles {
        times: t.rows.iter().map(|r| r.values[0]).collect(),
        rotations: crate::kinematics::djr::djr_joint_rotations_3d(&r_tp),
        source_columns,
        input_angle_deg,
        meta: BTreeMap::new(),
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classifies_by_suffix() {
        assert_eq!(classify("Main.Model.Study.Output.L4L5.T[1]"), Class::Sn(Unit::L4L5, Qty::T, 1));
        assert_eq!(classify("L5Sacrum.Pressure"), Class::Sn(Unit::L5Sacrum, Qty::Pressure, 0));
        assert_eq!(classify("X.Output.ThoraxPelvis"), Class::Angle);
        assert_eq!(classify("A.B.L3L4[2]"), Class::Joint(Unit::L3L4, JointComp::Vec(2)));
        assert_eq!(classify("A.JointsLumbar.T12L1Jnt.Pos[0]"), Class::Joint(Unit::T12L1, JointComp::Vec(0)));
        assert_eq!(classify("A.L4L5Jnt.Pos"), Class::Joint(Unit::L4L5, JointComp::ScalarZ));
        assert_eq!(classify("L4_L5_LB"), Class::Joint(Unit::L4L5, JointComp::Osim(Axis::X)));
        assert_eq!(classify("L4_L5_Flex_Ext"), Class::Joint(Unit::L4L5, JointComp::Osim(Axis::Z)));
        assert_eq!(classify("flex_extension"), Class::Joint(Unit::L5Sacrum, JointComp::Osim(Axis::Z)));
        assert_eq!(classify("A.C2C1[0]"), Class::Ignored);
        assert_eq!(classify("A.PelvisRotVec[1]"), Class::Ignored);
        assert_eq!(classify("A.HipJnt.Pos[0]"), Class::Ignored);
        assert_eq!(classify("A.L6L5.T[0]"), Class::UnknownUnit("L6L5".into()));
        assert_eq!(classify("A.L4L5.X[0]"), Class::UnknownQty);
        assert_eq!(classify("A.L4L5.T[3]"), Class::UnknownQty);
        assert_eq!(classify("lumbar_extension"), Class::Lumped(Axis::Z));
        assert_eq!(classify("Lumbar_Rotation"), Class::Lumped(Axis::Y));
        assert_eq!(classify("L5_S1_Lat_Bending"), Class::Joint(Unit::L5Sacrum, JointComp::Osim(Axis::X)));
        assert_eq!(classify("l5_s1_axial_rotation"), Class::Joint(Unit::L5Sacrum, JointComp::Osim(Axis::Y)));
        assert_eq!(classify("L1_T12_Flex_Ext"), Class::Joint(Unit::T12L1, JointComp::Osim(Axis::Z)));
        assert_eq!(classify("T12_L1_Axial_Rot"), Class::Joint(Unit::T12L1, JointComp::Osim(Axis::Y)));
        assert_eq!(classify("L2_L3_lateral_bending"), Class::Joint(Unit::L2L3, JointComp::Osim(Axis::X)));
        assert_eq!(classify("L3_L4_flex_extension"), Class::Joint(Unit::L3L4, JointComp::Osim(Axis::Z)));
        assert_eq!(classify_signed("L4_L5_flexion").1, -1.0);
        assert_eq!(classify_signed("L4_L5_extension").1, 1.0);
        assert_eq!(classify("knee_flexion"), Class::Ignored);
        assert_eq!(classify("hip_flexion_r"), Class::Ignored);
    }
}
