//! `kdfem sweep collect DIR`: every finished case's results in one long table (`results.csv`, `results.json`) and
//! summary charts.

use super::case::{self, CCX_FILE, FE_FILE, MSD_FILE};
use super::study::{CaseParams, AXES};
use crate::commands::Report;
use crate::error::{Error, Result};
use crate::fsio;
use crate::output::svg::{line_chart, Series};
use std::collections::BTreeMap;
use std::path::Path;

/// The columns of `results.csv` after the case id and the axes.
pub const VALUE_COLUMNS: [&str; 8] = [
    "frame",
    "angle_deg",
    "unit",
    "pressure_mpa",
    "compression_n",
    "shear_n",
    "fe_nucleus_pressure_mpa",
    "ccx_nucleus_pressure_mpa",
];

/// The chart of the ESN L4L5 pressure against the thorax-pelvis angle.
pub const PRESSURE_SVG: &str = "l4l5_pressure.svg";
/// The chart of the FE (and ccx) nucleus pressure against the angle, when a case solved one.
pub const FE_SVG: &str = "fe_nucleus_pressure.svg";

/// One row of the results table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    /// Case id.
    pub case: String,
    /// Axis values, as in the manifest.
    pub axes: BTreeMap<String, String>,
    /// 0-based frame of the case's MSD output.
    pub frame: usize,
    /// Thorax-pelvis angle (deg).
    pub angle_deg: f64,
    /// Spinal unit.
    pub unit: String,
    /// ESN disc pressure (MPa).
    pub pressure_mpa: Option<f64>,
    /// Disc compression F_E[1] (N).
    pub compression_n: Option<f64>,
    /// Disc shear F_E[0] (N).
    pub shear_n: Option<f64>,
    /// Our FE nucleus pressure at the frame (MPa; L4L5 rows of solved cases only).
    pub fe_nucleus_pressure_mpa: Option<f64>,
    /// CalculiX's nucleus pressure at the frame (MPa).
    pub ccx_nucleus_pressure_mpa: Option<f64>,
}

/// A `frame,angle_deg,pressure_mpa` file as frame → pressure.
fn frame_table(path: &Path) -> BTreeMap<usize, f64> {
    let Ok(text) = std::fs::read_to_string(path) else { return BTreeMap::new() };
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            Some((v.first()?.parse().ok()?, v.get(2)?.parse().ok()?))
        })
        .collect()
}

/// The rows of one finished case.
fn case_rows(cdir: &Path, id: &str, p: &CaseParams, units: &[String]) -> Result<Vec<Row>> {
    let h = crate::msd_io::read_path(&cdir.join(MSD_FILE), crate::msd_io::Format::Auto)?;
    let fe = frame_table(&cdir.join(FE_FILE));
    let ccx = frame_table(&cdir.join(CCX_FILE));
    let axes: BTreeMap<String, String> = AXES.iter().map(|a| a.to_string()).zip(p.axis_values()).collect();
    let angles = h.input_angle_deg.clone().unwrap_or_default();
    let mut rows = Vec::new();
    for k in 0..h.len() {
        for name in units {
            let Ok(u) = name.parse::<crate::spine::Unit>() else { continue };
            let Some(s) = h.units.get(&u) else { continue };
            let force = s.force.as_ref().and_then(|f| f.get(k));
            let l4l5 = u == crate::spine::Unit::L4L5;
            rows.push(Row {
                case: id.to_string(),
                axes: axes.clone(),
                frame: k,
                angle_deg: angles.get(k).copied().unwrap_or(f64::NAN),
                unit: u.name().to_string(),
                pressure_mpa: s.pressure.as_ref().and_then(|p| p.get(k)).map(|p| p * 1e-6),
                compression_n: force.map(|f| f.y),
                shear_n: force.map(|f| f.x),
                fe_nucleus_pressure_mpa: fe.get(&k).copied().filter(|_| l4l5),
                ccx_nucleus_pressure_mpa: ccx.get(&k).copied().filter(|_| l4l5),
            });
        }
    }
    Ok(rows)
}

fn cell(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// The label of a case in the charts: the axes that vary over the study.
fn label(p: &CaseParams, varying: &[usize]) -> String {
    let v = p.axis_values();
    let parts: Vec<String> =
        varying.iter().map(|&k| if v[k].is_empty() { "default".into() } else { v[k].clone() }).collect();
    if parts.is_empty() {
        "case".into()
    } else {
        parts.join(" / ")
    }
}

/// Merge the finished cases of `dir` into `results.csv`, `results.json` and the charts.
pub fn collect(dir: &Path) -> Result<Report> {
    let plan = super::read_plan(dir)?;
    let rows_status = super::refresh_manifest(dir, &plan)?;
    let mut rows = Vec::new();
    let mut cases: Vec<(String, CaseParams)> = Vec::new();
    let mut skipped = Vec::new();
    for id in &plan.ids {
        let Some((p, s)) = rows_status.get(id) else { continue };
        if s.status != "done" {
            skipped.push(format!("{id} ({})", s.status));
            continue;
        }
        rows.extend(case_rows(&super::case_dir(dir, id), id, p, &plan.study.units)?);
        cases.push((id.clone(), p.clone()));
    }
    let path = dir.join("results.csv");
    let io = |e: csv::Error| Error::failed(format!("{}: {e}", path.display()));
    let mut w = csv::Writer::from_writer(Vec::new());
    let head: Vec<&str> = std::iter::once("case").chain(AXES).chain(VALUE_COLUMNS).collect();
    w.write_record(&head).map_err(io)?;
    for r in &rows {
        let mut rec = vec![r.case.clone()];
        rec.extend(AXES.iter().map(|a| r.axes.get(*a).cloned().unwrap_or_default()));
        rec.extend([
            r.frame.to_string(),
            r.angle_deg.to_string(),
            r.unit.clone(),
            cell(r.pressure_mpa),
            cell(r.compression_n),
            cell(r.shear_n),
            cell(r.fe_nucleus_pressure_mpa),
            cell(r.ccx_nucleus_pressure_mpa),
        ]);
        w.write_record(&rec).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::failed(format!("{}: {e}", path.display())))?;
    fsio::write_atomic(&path, &bytes)?;
    let json = serde_json::json!({ "study": plan.study.name, "columns": head, "rows": rows });
    case::write_json(&dir.join("results.json"), &json)?;
    let all: Vec<CaseParams> = cases.iter().map(|c| c.1.clone()).collect();
    let varying: Vec<usize> =
        (0..AXES.len()).filter(|&k| all.iter().any(|p| p.axis_values()[k] != all[0].axis_values()[k])).collect();
    let series = |pick: &dyn Fn(&Row) -> Option<f64>, suffix: &str| -> Vec<Series> {
        cases
            .iter()
            .filter_map(|(id, p)| {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|r| &r.case == id && r.unit == "L4L5")
                    .filter_map(|r| pick(r).map(|v| (r.angle_deg, v)))
                    .collect();
                (!pts.is_empty()).then(|| Series { label: format!("{}{suffix}", label(p, &varying)), points: pts })
            })
            .collect()
    };
    let mut charts = Vec::new();
    let esn = series(&|r| r.pressure_mpa, "");
    if !esn.is_empty() {
        let svg = line_chart(
            "L4L5 disc pressure (ESN), one line per case",
            "thorax-pelvis angle (deg)",
            "pressure (MPa)",
            &esn,
        );
        fsio::write_atomic(&dir.join(PRESSURE_SVG), svg.as_bytes())?;
        charts.push(PRESSURE_SVG);
    }
    let mut fe = series(&|r| r.fe_nucleus_pressure_mpa, " (kdfem FE)");
    fe.extend(series(&|r| r.ccx_nucleus_pressure_mpa, " (ccx)"));
    if !fe.is_empty() {
        let svg = line_chart(
            "L4L5 nucleus pressure (FE), one line per case",
            "thorax-pelvis angle (deg)",
            "pressure (MPa)",
            &fe,
        );
        fsio::write_atomic(&dir.join(FE_SVG), svg.as_bytes())?;
        charts.push(FE_SVG);
    }
    let mut text = format!(
        "collected {} case(s), {} rows: {} and results.json; charts: {}",
        cases.len(),
        rows.len(),
        path.display(),
        if charts.is_empty() { "none".into() } else { charts.join(", ") }
    );
    if !skipped.is_empty() {
        text.push_str(&format!("\n  not collected (not done): {}", skipped.join(", ")));
    }
    Ok(Report { text, exit: 0 })
}
