//! `kdfem sweep` on this machine: cases per minute of an ESN-only study and of an l4l5-disc study solved by the
//! reduced FE solver, at one and two workers, and the runner's own time per case (target ≤ 50 ms).
//!
//! The overhead is measured on short cases (standing and load postures, both models): the wall time of the
//! study less the time the cases report for themselves, per case: expansion, fingerprints, the case and status
//! files, the log, the manifest after every case and the final collect.
use kdfem::sweep::{sweep, SweepOptions};
use std::path::Path;
use std::time::Instant;

/// 4 ESN cases: flexion 0° → −30° (31 frames) and the chest posture, two criteria (the ESN finds no equilibrium
/// with minmax on these activities, a limit of the solver, not of the runner).
const ESN: &str = r#"[axes]
activity = ["flexion", "chest"]
criterion = ["cubic", "quadratic"]
[run]
from = 0
to = -30
step = 1
"#;

/// 4 disc cases at refine 1, flexion 0° → −10° in 5° frames and the chest posture, FE solve by kdfem.
const DISC: &str = r#"[axes]
activity = ["flexion", "chest"]
criterion = ["cubic", "quadratic"]
tissue = ["l4l5-disc"]
refine = [1]
[run]
solve = "kdfem"
from = 0
to = -10
step = 5
"#;

/// 16 one- and two-frame cases: four postures × two criteria × two models.
const TINY: &str = r#"[axes]
activity = ["standing", "chest", "extended", "squat"]
criterion = ["cubic", "quadratic"]
model = ["esn", "djr"]
"#;

/// Run `study` into a fresh folder with `jobs` workers: (wall s, Σ case s, cases).
fn run(study: &str, jobs: usize) -> (f64, f64, usize) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("study.toml");
    std::fs::write(&file, study).unwrap();
    let dir = tmp.path().join("out");
    let t = Instant::now();
    let r = sweep(&file, &dir, &SweepOptions { jobs: Some(jobs), ..Default::default() }).unwrap();
    let wall = t.elapsed().as_secs_f64();
    assert_eq!(r.exit, 0, "{}", r.text);
    let (own, n) = case_seconds(&dir);
    (wall, own, n)
}

/// The seconds column of the manifest, summed, and its row count.
fn case_seconds(dir: &Path) -> (f64, usize) {
    let mut r = csv::Reader::from_path(dir.join("manifest.csv")).unwrap();
    let v: Vec<f64> = r.records().map(|x| x.unwrap()[2].parse::<f64>().unwrap()).collect();
    (v.iter().sum(), v.len())
}

fn main() {
    kdfem::init_logging();
    for (name, study) in [("ESN-only (31-frame flexion, chest)", ESN), ("l4l5-disc, solve = kdfem, refine 1", DISC)] {
        for jobs in [1, 2] {
            let (wall, own, n) = run(study, jobs);
            println!(
                "{name}: {n} cases, --jobs {jobs}: {wall:.2} s, {:.1} cases/min ({:.2} s per case in the case itself)",
                n as f64 / wall * 60.0,
                own / n as f64
            );
        }
    }
    let (wall, own, n) = run(TINY, 1);
    println!(
        "runner overhead: {n} short cases at --jobs 1 in {wall:.3} s, {own:.3} s in the cases: {:.1} ms per case",
        (wall - own) / n as f64 * 1e3
    );
}
