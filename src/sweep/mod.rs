//! `kdfem sweep`: parameter studies. A study file's axes are crossed into cases, each case runs in its own folder
//! `DIR/cases/<id>/` (in process on N local workers, or as a task of a SLURM job array), and `collect` merges
//! their results into one long table.
//!
//! The state of a study lives in files only (`DIR/study.json`, each case's `case.json` and `status.json`), so a
//! second run, an array task on another node and `collect` all see the same thing; `DIR/manifest.csv` is rebuilt
//! from the status files, never written by two processes at once.

pub mod case;
pub mod collect;
pub mod slurm;
pub mod study;

use crate::commands::Report;
use crate::error::{Error, Result};
use crate::fsio;
use case::{CaseFile, Status};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use study::{CaseParams, Study, AXES};

/// Where the cases run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// In this process, on `jobs` worker threads.
    #[default]
    Local,
    /// As a SLURM job array, one task per unfinished case.
    Slurm,
}

/// Options of `kdfem sweep STUDY -o DIR`.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Concurrent local workers (`None`: the available cores).
    pub jobs: Option<usize>,
    /// Where the cases run.
    pub engine: Engine,
    /// Overrides of the study's `[slurm]` table (`--max-parallel`, `--cpus`, `--mem`, `--time`, `--partition`).
    pub slurm: study::SlurmOptions,
    /// Write `sweep.sbatch` and stop (slurm engine).
    pub dry_run: bool,
    /// Wait for the array to end, then collect (slurm engine).
    pub wait: bool,
    /// The kdfem binary the array tasks run (`None`: this executable).
    pub binary: Option<PathBuf>,
}

/// `DIR/study.json`: the expanded study, what `run-case` and `collect` read.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plan {
    /// The expanded study.
    pub study: Study,
    /// The case ids, in the study's order.
    pub ids: Vec<String>,
    /// The kdfem version that expanded it.
    pub kdfem_version: String,
}

/// The file of the expanded study in a study folder.
pub const PLAN_FILE: &str = "study.json";
/// The manifest in a study folder.
pub const MANIFEST_FILE: &str = "manifest.csv";

/// The folder of case `id`.
pub fn case_dir(dir: &Path, id: &str) -> PathBuf {
    dir.join("cases").join(id)
}

/// Read the study file and lay out `dir`: `study.json`, a copy of the study, and every case's `case.json` (rewritten
/// only when it changed, so a resumed study keeps its folders).
pub fn prepare(study_path: &Path, dir: &Path) -> Result<Plan> {
    let study = study::read(study_path)?;
    fsio::check_output_folder(dir)?;
    let mut ids = Vec::new();
    for p in &study.cases {
        let id = p.id();
        let subject = study.subject_path(p);
        let subject_abs = subject.as_ref().map(|s| std::path::absolute(s).unwrap_or_else(|_| s.clone()));
        let c = CaseFile {
            id: id.clone(),
            params: p.clone(),
            fingerprint: case::fingerprint(p, subject.as_deref(), &study.run),
            subject_path: subject_abs,
            run: study.run.clone(),
        };
        let path = case_dir(dir, &id).join(case::CASE_FILE);
        if case::read_json::<CaseFile>(&path).ok().as_ref() != Some(&c) {
            case::write_json(&path, &c)?;
        }
        ids.push(id);
    }
    let plan = Plan { study, ids, kdfem_version: env!("CARGO_PKG_VERSION").into() };
    case::write_json(&dir.join(PLAN_FILE), &plan)?;
    if let Ok(text) = std::fs::read(study_path) {
        let copy = dir.join("study.toml");
        if fsio::check_output(&copy, &[study_path]).is_ok() {
            fsio::write_atomic(&copy, &text)?;
        }
    }
    Ok(plan)
}

/// Read `dir/study.json`.
pub fn read_plan(dir: &Path) -> Result<Plan> {
    let path = dir.join(PLAN_FILE);
    if !path.is_file() {
        return Err(Error::usage(format!(
            "{}: not a study folder (no {PLAN_FILE}); run `kdfem sweep STUDY.toml -o {}` first",
            dir.display(),
            dir.display()
        )));
    }
    case::read_json(&path)
}

/// One manifest row: the case's status (`pending` when it has none or its inputs changed since).
fn row_of(dir: &Path, id: &str) -> (CaseParams, Status) {
    let cdir = case_dir(dir, id);
    let c: Option<CaseFile> = case::read_json(&cdir.join(case::CASE_FILE)).ok();
    let mut s: Status = case::read_json(&cdir.join(case::STATUS_FILE)).unwrap_or_default();
    let params = c.as_ref().map(|c| c.params.clone()).unwrap_or_default();
    match &c {
        Some(c) if s.status == "done" && !case::is_done(&cdir, c) => s.status = "pending".into(),
        Some(c) if s.fingerprint != c.fingerprint => s.status = "pending".into(),
        _ if s.status.is_empty() => s.status = "pending".into(),
        _ => {}
    }
    (params, s)
}

/// Write `dir/manifest.csv` from `rows` (id → parameters and status): `case,status,seconds,error`, one column
/// per axis, then `runs,slurm_array_job_id,slurm_array_task_id`.
fn write_manifest(dir: &Path, ids: &[String], rows: &BTreeMap<String, (CaseParams, Status)>) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head: Vec<&str> = vec!["case", "status", "seconds", "error"];
    head.extend(AXES);
    head.extend(["runs", "slurm_array_job_id", "slurm_array_task_id"]);
    let path = dir.join(MANIFEST_FILE);
    let io = |e: csv::Error| Error::failed(format!("{}: {e}", path.display()));
    w.write_record(&head).map_err(io)?;
    for id in ids {
        let Some((p, s)) = rows.get(id) else { continue };
        let mut rec = vec![id.clone(), s.status.clone(), format!("{:.3}", s.seconds), s.error.clone()];
        rec.extend(p.axis_values());
        rec.extend([
            s.runs.to_string(),
            s.slurm_array_job_id.clone().unwrap_or_default(),
            s.slurm_array_task_id.clone().unwrap_or_default(),
        ]);
        w.write_record(&rec).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::failed(format!("{}: {e}", path.display())))?;
    fsio::write_atomic(&path, &bytes)
}

/// Rebuild `dir/manifest.csv` from the case folders; returns the rows.
pub fn refresh_manifest(dir: &Path, plan: &Plan) -> Result<BTreeMap<String, (CaseParams, Status)>> {
    let rows: BTreeMap<_, _> = plan.ids.iter().map(|id| (id.clone(), row_of(dir, id))).collect();
    write_manifest(dir, &plan.ids, &rows)?;
    Ok(rows)
}

/// One line naming a case and its parameters.
fn describe(id: &str, p: &CaseParams) -> String {
    let v = p.axis_values();
    let parts: Vec<String> =
        AXES.iter().zip(v.iter()).filter(|(_, v)| !v.is_empty()).map(|(a, v)| format!("{a}={v}")).collect();
    format!("{id} ({})", parts.join(" "))
}

/// The summary and exit code of a finished study (3 when a case failed, with the list).
fn summary(dir: &Path, plan: &Plan, rows: &BTreeMap<String, (CaseParams, Status)>, ran: usize, head: &str) -> Report {
    let count = |st: &str| rows.values().filter(|(_, s)| s.status == st).count();
    let (done, failed, pending) = (count("done"), count("failed"), count("pending") + count("running"));
    let mut t = format!(
        "{head}study `{}`: {} cases, {ran} run now, {done} done, {failed} failed, {pending} pending; manifest {}\n",
        plan.study.name,
        plan.ids.len(),
        dir.join(MANIFEST_FILE).display()
    );
    if failed > 0 {
        let _ = writeln!(t, "failed cases (logs in {}/cases/<id>/{}):", dir.display(), case::LOG_FILE);
        for id in &plan.ids {
            if let Some((p, s)) = rows.get(id).filter(|(_, s)| s.status == "failed") {
                let _ = writeln!(t, "  {}: {}", describe(id, p), s.error);
            }
        }
    }
    Report { text: t.trim_end().to_string(), exit: if failed > 0 || pending > 0 { 3 } else { 0 } }
}

/// The study bar on stderr when it is a terminal (indicatif), silent otherwise.
struct StudyBar(Option<indicatif::ProgressBar>);

impl StudyBar {
    fn new(n: usize) -> Self {
        use std::io::IsTerminal;
        if !std::io::stderr().is_terminal() {
            return StudyBar(None);
        }
        let bar = indicatif::ProgressBar::new(n as u64);
        let style = indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} cases · {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        StudyBar(Some(bar))
    }
    fn done(&self, o: &case::Outcome, failed: usize) {
        if let Some(b) = &self.0 {
            b.inc(1);
            b.set_message(format!("{} {} ({:.1} s) · {failed} failed", o.id, o.status.status, o.status.seconds));
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

/// Run `f` on a rayon pool of `threads` threads, so N concurrent FE solves share the cores instead of each
/// taking them all (the solver's parallel kernels join through rayon's current pool).
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

/// The worker count for `jobs` (default: the available cores).
fn workers(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)).max(1)
}

/// Run `ids` on `jobs` worker threads; each finished case updates `rows` and the manifest. A case's failure is its
/// status; the Err of a case folder that cannot be written is recorded as its failure too, so the others go on.
fn run_local(
    dir: &Path,
    plan: &Plan,
    ids: &[String],
    jobs: usize,
    rows: &mut BTreeMap<String, (CaseParams, Status)>,
) -> Result<()> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    crate::commands::progress::silence_solve_bars();
    let next = AtomicUsize::new(0);
    let bar = StudyBar::new(ids.len());
    // Cores shared among the workers: what a ccx case may use.
    let threads = (workers(None) / jobs).max(1);
    let (tx, rx) = std::sync::mpsc::channel::<case::Outcome>();
    let mut failed = 0;
    std::thread::scope(|s| -> Result<()> {
        for _ in 0..jobs.min(ids.len()) {
            let tx = tx.clone();
            let next = &next;
            s.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(id) = ids.get(k) else { break };
                let o = in_pool(threads, || case::run(&case_dir(dir, id), threads, false)).unwrap_or_else(|e| {
                    case::Outcome {
                        id: id.clone(),
                        status: Status { status: "failed".into(), error: e.to_string(), ..Default::default() },
                    }
                });
                if tx.send(o).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for o in rx {
            if o.status.status != "done" {
                failed += 1;
            }
            bar.done(&o, failed);
            if let Some(r) = rows.get_mut(&o.id) {
                r.1 = o.status;
            }
            write_manifest(dir, &plan.ids, rows)?;
        }
        Ok(())
    })?;
    bar.finish();
    Ok(())
}

/// `kdfem sweep STUDY -o DIR`: expand, run every case not yet done with these inputs (locally or as a SLURM
/// array), write the manifest; exit 3 when a case failed.
pub fn sweep(study_path: &Path, dir: &Path, opts: &SweepOptions) -> Result<Report> {
    if opts.jobs == Some(0) {
        return Err(Error::usage("--jobs must be at least 1"));
    }
    let plan = prepare(study_path, dir)?;
    let mut rows = refresh_manifest(dir, &plan)?;
    let todo: Vec<String> =
        plan.ids.iter().filter(|id| rows.get(*id).is_none_or(|(_, s)| s.status != "done")).cloned().collect();
    let skipped = plan.ids.len() - todo.len();
    let head = if skipped > 0 {
        format!("{skipped} case(s) already done with the same inputs, skipped\n")
    } else {
        String::new()
    };
    match opts.engine {
        Engine::Local => {
            run_local(dir, &plan, &todo, workers(opts.jobs), &mut rows)?;
            let rows = refresh_manifest(dir, &plan)?;
            let mut r = summary(dir, &plan, &rows, todo.len(), &head);
            if let Ok(c) = collect::collect(dir) {
                let _ = write!(r.text, "\n{}", c.text);
            }
            Ok(r)
        }
        Engine::Slurm => slurm::submit(dir, &plan, &todo, opts, &head),
    }
}

/// `kdfem sweep run-case DIR ID`: run one case (what each array task runs); exit 3 when it failed.
pub fn run_case(dir: &Path, id: &str) -> Result<Report> {
    let plan = read_plan(dir)?;
    if !plan.ids.iter().any(|i| i == id) {
        return Err(Error::usage(format!(
            "{}: the study has no case `{id}` (see {})",
            dir.display(),
            dir.join(MANIFEST_FILE).display()
        )));
    }
    let threads = std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
    let o = in_pool(threads, || case::run(&case_dir(dir, id), threads, true))?;
    let text = format!(
        "case {}: {} in {:.3} s{}",
        o.id,
        o.status.status,
        o.status.seconds,
        if o.status.error.is_empty() { String::new() } else { format!(": {}", o.status.error) }
    );
    Ok(Report { text, exit: if o.status.status == "done" { 0 } else { 3 } })
}
