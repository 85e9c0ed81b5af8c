//! Running CalculiX (`ccx`) on a deck and reading its `.dat` tables, for cross-checks.
//!
//! ccx keeps going past cards it cannot read, so a run is judged by its log as well as its exit
//! code (the KD-C rules of docs/reference/check-codes.md): "cannot be interpreted" and "parameter not recognized"
//! lines are collected as problems.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The outcome of one ccx run.
#[derive(Debug, Clone)]
pub struct CcxRun {
    /// Exit code (201 = fatal input error).
    pub status: i32,
    /// Everything ccx printed.
    pub log: String,
    /// The `.dat` file's text (empty when ccx wrote none).
    pub dat: String,
    /// Log lines saying a card or parameter was ignored.
    pub ignored: Vec<String>,
    /// Log lines with `*ERROR`.
    pub errors: Vec<String>,
}

/// One table of the `.dat` file: e.g. displacements of a node set at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct DatTable {
    /// What is tabulated (`displacements`, `forces`, …).
    pub quantity: String,
    /// The node or element set.
    pub set: String,
    /// Total time of the increment.
    pub time: f64,
    /// Rows: node (or element) number and values.
    pub rows: Vec<(u64, Vec<f64>)>,
}

/// The `ccx` executable on the PATH, if any.
pub fn find() -> Option<PathBuf> {
    std::env::var_os("PATH")?.to_str()?.split(':').map(|d| Path::new(d).join("ccx")).find(|p| p.is_file())
}

/// Run ccx on `deck` (a `.inp` path) single-threaded, in the deck's folder.
pub fn run(ccx: &Path, deck: &Path) -> Result<CcxRun> {
    run_threads(ccx, deck, 1)
}

/// [`run`] on `threads` threads (OpenMP and ccx's equation solver), as a cluster task's CPUs allow.
pub fn run_threads(ccx: &Path, deck: &Path, threads: usize) -> Result<CcxRun> {
    let threads = threads.max(1).to_string();
    let dir = deck.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = deck.file_stem().and_then(|s| s.to_str()).unwrap_or("deck").to_string();
    let out = Command::new(ccx)
        .arg("-i")
        .arg(&stem)
        .current_dir(dir)
        .env("OMP_NUM_THREADS", &threads)
        .env("CCX_NPROC_EQUATION_SOLVER", &threads)
        .output()
        .map_err(|e| Error::io(ccx, e))?;
    let log = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let dat = std::fs::read_to_string(dir.join(format!("{stem}.dat"))).unwrap_or_default();
    let ignored = log
        .lines()
        .filter(|l| l.contains("cannot be interpreted") || l.contains("parameter not recognized"))
        .map(str::to_string)
        .collect();
    let errors = log.lines().filter(|l| l.contains("*ERROR")).map(str::to_string).collect();
    Ok(CcxRun { status: out.status.code().unwrap_or(-1), log, dat, ignored, errors })
}

/// Parse the tables of a `.dat` file (`<quantity> (…) for set <SET> and time <t>` then rows).
pub fn parse_dat(text: &str) -> Vec<DatTable> {
    let mut tables = Vec::new();
    let mut current: Option<DatTable> = None;
    for line in text.lines() {
        let t = line.trim();
        if let Some((head, time)) = t.split_once(" and time ") {
            if let Some(c) = current.take() {
                tables.push(c);
            }
            let quantity = head.split_whitespace().next().unwrap_or("").to_string();
            let set = head.rsplit_once("for set ").map(|(_, s)| s.trim().to_string()).unwrap_or_default();
            current = Some(DatTable { quantity, set, time: time.trim().parse().unwrap_or(f64::NAN), rows: Vec::new() });
            continue;
        }
        let mut it = t.split_whitespace();
        if let (Some(c), Some(first)) = (current.as_mut(), it.next()) {
            if let Ok(id) = first.parse::<u64>() {
                let vals: Vec<f64> = it.filter_map(|v| v.parse().ok()).collect();
                c.rows.push((id, vals));
            }
        }
    }
    tables.extend(current);
    tables
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_displacement_table() {
        let dat = "\n displacements (vx,vy,vz) for set ROT_NODES and time  0.3100000E+02\n\n     90013 -2.326342E-03 -2.457033E-03 -3.026401E-02\n";
        let t = parse_dat(dat);
        assert_eq!(t.len(), 1);
        assert_eq!(t[0].set, "ROT_NODES");
        assert_eq!(t[0].time, 31.0);
        assert_eq!(t[0].rows[0], (90013, vec![-2.326342e-3, -2.457033e-3, -3.026401e-2]));
    }
}
