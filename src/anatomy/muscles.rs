//! The 210 MyoTorso lumbar fascicles (`fixtures/subject/lumbar_muscles.csv`, Apache-2.0): via-point paths
//! in the local frames of the MyoTorso bodies, and the standard strengths.

use crate::anatomy::Segment;
use crate::error::{Error, Location, Result};
use nalgebra::Vector3;
use std::path::Path;

/// The embedded muscle table.
pub(crate) const MUSCLES_CSV: &str = include_str!("../../fixtures/subject/lumbar_muscles.csv");

/// One via point of a fascicle path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ViaPoint {
    /// The MyoTorso body the point is fixed in (`sacrum`, `lumbar5`, …, `torso`, `Abdomen`).
    pub body: String,
    /// The model segment that carries it (`Abdomen` is taken as fixed on L5: its slides are ignored).
    pub segment: Segment,
    /// Position in the body's local frame (m).
    pub local: Vector3<f64>,
}

/// One fascicle: a path of straight segments between via points; each segment pulls on the bodies it joins.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fascicle {
    /// Fascicle name (`Ps_L1_VB_r`, …).
    pub name: String,
    /// Muscle group (`Ps`, `IL`, `LTpT`, `LTpL`, `QL`, `MF`, `rect_abd`, `EO`, `IO`).
    pub group: String,
    /// Side, `l` or `r`.
    pub side: String,
    /// Strength of the standard model (N).
    pub strength: f64,
    /// Via points, origin to insertion.
    pub points: Vec<ViaPoint>,
}

/// The segment a MyoTorso body belongs to.
pub(crate) fn segment_of_body(body: &str) -> Option<Segment> {
    Some(match body {
        "sacrum" => Segment::Sacrum,
        "lumbar5" | "Abdomen" => Segment::L5,
        "lumbar4" => Segment::L4,
        "lumbar3" => Segment::L3,
        "lumbar2" => Segment::L2,
        "lumbar1" => Segment::L1,
        "torso" => Segment::Thorax,
        _ => return None,
    })
}

/// Parse the embedded muscle table.
pub(crate) fn default_fascicles() -> Result<Vec<Fascicle>> {
    parse_fascicles(MUSCLES_CSV, Path::new("fixtures/subject/lumbar_muscles.csv"))
}

/// Parse a muscle table in the layout of `shared/data/lumbar_muscles.csv` (one row per via point).
pub(crate) fn parse_fascicles(text: &str, file: &Path) -> Result<Vec<Fascicle>> {
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| Error::syntax(Location::new(file, 1, 0), e.to_string()))?.clone();
    let names = ["muscle", "group", "side", "max_isometric_force_N", "point_index", "body", "x_m", "y_m", "z_m"];
    let mut idx = [0usize; 9];
    for (k, n) in names.iter().enumerate() {
        idx[k] = headers
            .iter()
            .position(|h| h == *n)
            .ok_or_else(|| Error::syntax(Location::new(file, 1, 0), format!("missing column `{n}`")))?;
    }
    let mut out: Vec<Fascicle> = Vec::new();
    let mut last_index: Vec<i64> = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| Error::syntax(Location::new(file, line, 0), e.to_string()))?;
        let get = |k: usize| rec.get(idx[k]).unwrap_or("").trim().to_string();
        let num = |k: usize| -> Result<f64> {
            let s = get(k);
            s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                Error::syntax(Location::new(file, line, 0), format!("`{}` = `{s}` is not a number", names[k]))
            })
        };
        let body = get(5);
        let segment = segment_of_body(&body).ok_or_else(|| {
            Error::invalid(
                Location::new(file, line, 0),
                format!("unknown body `{body}` (expected sacrum, lumbar1-5, torso, Abdomen)"),
            )
        })?;
        let strength = num(3)?;
        if strength <= 0.0 {
            return Err(Error::invalid(Location::new(file, line, 0), "max_isometric_force_N must be positive"));
        }
        let point_index = num(4)? as i64;
        let p = ViaPoint { body, segment, local: Vector3::new(num(6)?, num(7)?, num(8)?) };
        let name = get(0);
        match out.last_mut() {
            Some(f) if f.name == name => {
                if last_index.last().is_some_and(|&l| point_index != l + 1) {
                    return Err(Error::invalid(
                        Location::new(file, line, 0),
                        "via points of a fascicle must be listed in order",
                    ));
                }
                f.points.push(p);
                if let Some(l) = last_index.last_mut() {
                    *l = point_index;
                }
            }
            _ => {
                out.push(Fascicle { name, group: get(1), side: get(2), strength, points: vec![p] });
                last_index.push(point_index);
            }
        }
    }
    if let Some(f) = out.iter().find(|f| f.points.len() < 2) {
        return Err(Error::invalid(
            Location::new(file, 0, 0),
            format!("fascicle `{}` has fewer than two via points", f.name),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_table_has_210_fascicles_and_588_points() {
        let f = default_fascicles().unwrap();
        assert_eq!(f.len(), 210);
        assert_eq!(f.iter().map(|f| f.points.len()).sum::<usize>(), 588);
        assert_eq!(f.iter().filter(|f| f.group == "MF").count(), 50);
    }
}
