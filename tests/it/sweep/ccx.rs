//! `solve = "ccx"`: CalculiX solves each case's calculix deck, and its nucleus pressure is collected beside
//! ours: the same case solved by our FE solver gives the same pressures within a few per cent.

use super::{cell, kdfem, read_csv};

const STUDY: &str = r#"[axes]
tissue = ["l4l5-disc"]
refine = [1]
[run]
solve = "SOLVER"
from = 0
to = -4
step = 2
"#;

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
fn ccx_cases_collect_the_nucleus_pressure_beside_ours() {
    if crate::common::ccx_or_skip().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut tables = Vec::new();
    for (solver, column) in [("kdfem", "fe_nucleus_pressure_mpa"), ("ccx", "ccx_nucleus_pressure_mpa")] {
        std::fs::write(d.join(format!("{solver}.toml")), STUDY.replace("SOLVER", solver)).unwrap();
        let (code, out, err) = kdfem(&["sweep", &format!("{solver}.toml"), "-o", solver, "--jobs", "1"], d);
        assert_eq!(code, 0, "{out}\n{err}");
        let (head, rows) = read_csv(&d.join(solver).join("results.csv"));
        let p: Vec<f64> = rows
            .iter()
            .filter(|r| cell(&head, r, "unit") == "L4L5")
            .map(|r| cell(&head, r, column).parse::<f64>().unwrap_or_else(|_| panic!("{solver}: no {column}")))
            .collect();
        assert_eq!(p.len(), 3, "{solver}: one value per frame");
        tables.push(p);
    }
    let log =
        std::fs::read_dir(d.join("ccx/cases")).unwrap().map(|e| e.unwrap().path().join("log.txt")).next().unwrap();
    assert!(std::fs::read_to_string(log).unwrap().contains("ccx on "), "the log names ccx's threads");
    for (ours, theirs) in tables[0].iter().zip(&tables[1]) {
        assert!((ours - theirs).abs() <= 0.05 * ours, "ours {ours} MPa, ccx {theirs} MPa");
    }
}
