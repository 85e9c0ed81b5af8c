//! OpenSim storage files `.sto`/`.mot` (docs/reference/msd-inputs.md, OpenSim): legacy `Storage`
//! headers (`version=1`, `nRows`, `nColumns`, `inDegrees`) and OpenSim 4 `TimeSeriesTable` headers
//! (`DataType`, `version=2|3`), tab or whitespace separated.

use super::columns::{assemble, AngleUnits};
use super::text::{self, shown, Sep, Table};
use super::{Kinematics, ReadOptions};
use crate::error::{Error, Location, Result};
use std::path::Path;

/// Tab-separated when the line has a tab (OpenSim's writers), else whitespace (hand-made files).
fn sep_of(line: &str) -> Sep {
    if line.contains('\t') {
        Sep::Char('\t')
    } else {
        Sep::Whitespace
    }
}

/// Parse an OpenSim storage file.
pub(crate) fn parse(text: &str, file: &Path, opts: &ReadOptions) -> Result<Kinematics> {
    let ls = text::lines(text);
    if ls.iter().all(|l| l.is_blank()) {
        return Err(Error::syntax(
            Location::new(file, 1, 1),
            "empty file; expected an OpenSim storage file (header, `endheader`, column labels, data rows)",
        ));
    }
    let Some(end) = ls.iter().position(|l| l.text.trim() == "endheader") else {
        return Err(Error::syntax(
            Location::new(file, ls.len(), 1),
            "end of file before `endheader`; expected an OpenSim header closed by a line `endheader`",
        ));
    };
    let mut in_degrees: Option<bool> = None;
    let mut n_rows: Option<(usize, usize)> = None;
    let mut n_cols: Option<(usize, usize)> = None;
    for l in &ls[..end] {
        let Some((k, v)) = l.text.split_once('=') else { continue };
        let (k, v) = (k.trim(), v.trim());
        let value_col = l.text.find('=').map_or(1, |e| l.text[..e].chars().count() + 2);
        let at = Location::new(file, l.no, value_col);
        match k {
            "inDegrees" => {
                in_degrees = Some(match v.to_ascii_lowercase().as_str() {
                    "yes" => true,
                    "no" => false,
                    _ => return Err(Error::invalid(at, format!("inDegrees={}; expected `yes` or `no`", shown(v)))),
                })
            }
            "nRows" | "nColumns" | "datarows" | "datacolumns" => {
                let n = v.parse::<usize>().map_err(|_| {
                    Error::syntax(at.clone(), format!("{k}={}; expected a non-negative integer", shown(v)))
                })?;
                if k == "nRows" || k == "datarows" {
                    n_rows = Some((n, l.no));
                } else {
                    n_cols = Some((n, l.no));
                }
            }
            "DataType" if v != "double" => {
                return Err(Error::invalid(
                    at,
                    format!("DataType={}; expected `double` (one number per column)", shown(v)),
                ))
            }
            _ => {}
        }
    }
    let Some(label_line) = ls[end + 1..].iter().find(|l| !l.is_blank()).copied() else {
        return Err(Error::syntax(
            Location::new(file, ls.len(), 1),
            "no column labels after `endheader`; expected `time` and the coordinate labels",
        ));
    };
    let names = text::names(&label_line, sep_of(label_line.text), file)?;
    if let Some((n, line)) = n_cols {
        if n != names.len() {
            return Err(Error::invalid(
                Location::new(file, line, 1),
                format!(
                    "nColumns={n} but line {} has {} labels; expected them to agree (nColumns counts time)",
                    label_line.no,
                    names.len()
                ),
            ));
        }
    }
    let data_from = label_line.no; // index of the line after the labels
    let rows = text::rows(&ls[data_from..], &names, label_line.no, &sep_of, file)?;
    if let Some((n, line)) = n_rows {
        if n != rows.len() {
            return Err(Error::invalid(
                Location::new(file, line, 1),
                format!(
                    "nRows={n} but the file has {} data rows; expected them to agree (truncated file?)",
                    rows.len()
                ),
            ));
        }
    }
    let table = Table { names, header_line: label_line.no, rows, last_line: ls.len() };
    let units = match in_degrees {
        Some(true) => AngleUnits::Degrees,
        Some(false) => AngleUnits::Radians,
        None => AngleUnits::Radians,
    };
    let origin = match in_degrees {
        Some(_) => "the header says radians (inDegrees=no)",
        None => "the header has no inDegrees line, which OpenSim reads as radians",
    };
    let mut k = assemble(&table, file, units, opts, origin)?;
    if in_degrees.is_none() && opts.angles.is_none() {
        let note = "OpenSim header has no inDegrees; angles taken as radians".to_string();
        match &mut k {
            Kinematics::SurfaceNodes(h) => h.notes.push(note),
            Kinematics::JointAngles(j) => j.notes.push(note),
        }
    }
    Ok(k)
}
