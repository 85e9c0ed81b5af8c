//! `kdfem sweep`: the study file, a local study end to end, and a study on a real one-node SLURM cluster.

mod ccx;
mod local;
mod slurm;
mod study;

use std::path::Path;
use std::process::Command;

/// Run the kdfem binary in `cwd`: (exit code, stdout, stderr).
pub fn kdfem(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(cwd).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A CSV file as header → column index and rows of cells.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(str::to_string).collect()).collect();
    (head, rows)
}

/// The value of `col` in `row`.
pub fn cell<'a>(head: &[String], row: &'a [String], col: &str) -> &'a str {
    &row[head.iter().position(|h| h == col).unwrap_or_else(|| panic!("no column {col} in {head:?}"))]
}

/// The 2 activities × 2 criteria study (tissue none) over a short flexion (0°, −2°, −4°).
pub const STUDY: &str = r#"[study]
name = "activities-criteria"
[axes]
activity = ["flexion", "chest"]
criterion = ["cubic", "quadratic"]
tissue = ["none"]
[run]
solve = "none"
from = 0
to = -4
step = 2
"#;

/// Every ESN value of `results.csv` in `dir` against a `kdfem esn` run of the same case, from its MSD output.
pub fn results_equal_single_esn_runs(dir: &Path, scratch: &Path) {
    let (head, rows) = read_csv(&dir.join("results.csv"));
    assert!(!rows.is_empty());
    let mut cases: Vec<(String, String, String)> = rows
        .iter()
        .map(|r| (cell(&head, r, "case").into(), cell(&head, r, "activity").into(), cell(&head, r, "criterion").into()))
        .collect();
    cases.dedup();
    for (id, act, crit) in &cases {
        let out = scratch.join(format!("esn_{id}.txt"));
        let (code, _, err) = kdfem(
            &[
                "esn",
                "--activity",
                act,
                "--criterion",
                crit,
                "--from",
                "0",
                "--to",
                "-4",
                "--step",
                "2",
                "-o",
                out.to_str().unwrap(),
            ],
            scratch,
        );
        assert_eq!(code, 0, "{err}");
        let h = kdfem::msd_io::read_path(&out, kdfem::msd_io::Format::Auto).unwrap();
        let mine: Vec<&Vec<String>> = rows.iter().filter(|r| cell(&head, r, "case") == id).collect();
        assert_eq!(mine.len(), h.len() * 6, "case {id}: one row per frame and disc");
        for r in mine {
            let k: usize = cell(&head, r, "frame").parse().unwrap();
            let u: kdfem::anatomy::Unit = cell(&head, r, "unit").parse().unwrap();
            let s = &h.units[&u];
            let f = s.force.as_ref().unwrap()[k];
            let num = |c: &str| cell(&head, r, c).parse::<f64>().unwrap();
            let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
            assert!(same(num("pressure_mpa"), s.pressure.as_ref().unwrap()[k] * 1e-6), "{id} {u} frame {k}");
            assert!(same(num("compression_n"), f.y), "{id} {u} frame {k}");
            assert!(same(num("shear_n"), f.x), "{id} {u} frame {k}");
            assert!(same(num("angle_deg"), h.input_angle_deg.as_ref().unwrap()[k]), "{id} frame {k}");
            assert_eq!(cell(&head, r, "fe_nucleus_pressure_mpa"), "", "no FE solve ran");
        }
    }
}
