//! One case, in process: the musculoskeletal solve `kdfem esn` does, then (with a disc and `solve`) the deck and
//! the FE solve `kdfem pipeline` does, or CalculiX on the calculix deck; its state in `cases/<id>/status.json`.

use super::study::{CaseParams, RunOptions, Solver};
use crate::anatomy::subject::Subject;
use crate::error::{Error, Result};
use crate::inp::Dialect;
use crate::msd::{Activity, Criterion, Model, SolveOptions};
use crate::tissue::disc::{mesh::MeshOptions, DiscOptions};
use crate::translate::{translate_with_tissue, Tissue, TranslateOptions};
use crate::{commands, fsio};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The MSD output text of a case (AnyBody layout, as `kdfem esn -o` writes it).
pub const MSD_FILE: &str = "msd.txt";
/// Our FE nucleus pressure per frame: `frame,angle_deg,pressure_mpa`.
pub const FE_FILE: &str = "fe_frames.csv";
/// CalculiX's nucleus pressure per frame: `frame,angle_deg,pressure_mpa`.
pub const CCX_FILE: &str = "ccx_frames.csv";
/// What a case was asked to do, written when the study is expanded.
pub const CASE_FILE: &str = "case.json";
/// How the last run of a case ended.
pub const STATUS_FILE: &str = "status.json";
/// Every run's log, appended.
pub const LOG_FILE: &str = "log.txt";

/// `cases/<id>/case.json`: everything `run-case` needs, so an array task reads no study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseFile {
    /// The case id (hash of `params`).
    pub id: String,
    /// The axis values.
    pub params: CaseParams,
    /// The subject file resolved against the study's folder.
    pub subject_path: Option<PathBuf>,
    /// The study's run options.
    pub run: RunOptions,
    /// Hash of everything the outputs depend on: see [`fingerprint`].
    pub fingerprint: String,
}

/// `cases/<id>/status.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// `running`, `done` or `failed`.
    pub status: String,
    /// Wall time of the last run (s).
    pub seconds: f64,
    /// Why the last run failed (empty when done).
    pub error: String,
    /// How many times the case has run in this folder.
    pub runs: u32,
    /// The fingerprint the last run had.
    pub fingerprint: String,
    /// `SLURM_ARRAY_JOB_ID` of the run, when an array task ran it.
    pub slurm_array_job_id: Option<String>,
    /// `SLURM_ARRAY_TASK_ID` of the run, when an array task ran it.
    pub slurm_array_task_id: Option<String>,
}

/// The input fingerprint: FNV-1a of the case's canonical text, the run options, the subject file's bytes and
/// the kdfem version, so a changed subject file or a new kdfem re-runs the case.
pub fn fingerprint(p: &CaseParams, subject: Option<&Path>, run: &RunOptions) -> String {
    let mut bytes = p.canonical().into_bytes();
    bytes.extend(format!("solve={}\nfrom={}\nto={}\nstep={}\n", run.solve.name(), run.from, run.to, run.step).bytes());
    bytes.extend(format!("kdfem={}\n", env!("CARGO_PKG_VERSION")).bytes());
    if let Some(s) = subject {
        match std::fs::read(s) {
            Ok(b) => bytes.extend(b),
            Err(e) => bytes.extend(format!("unreadable subject: {e}").bytes()),
        }
    }
    format!("{:016x}", super::study::fnv1a64(&bytes))
}

/// The files a finished case must have for it to count as done.
pub fn outputs(c: &CaseFile) -> Vec<&'static str> {
    let mut v = vec![MSD_FILE];
    match (c.run.solve, c.params.tissue.as_str()) {
        (Solver::Kdfem, "l4l5-disc") => v.push(FE_FILE),
        (Solver::Ccx, "l4l5-disc") => v.push(CCX_FILE),
        _ => {}
    }
    v
}

/// Read a JSON file of a case folder.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::syntax(crate::Location::new(path, e.line(), e.column()), format!("{e}")))
}

/// Write a JSON file atomically.
pub fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text =
        serde_json::to_string_pretty(v).map_err(|e| Error::failed(format!("cannot encode {}: {e}", path.display())))?;
    fsio::write_atomic(path, text.as_bytes())
}

/// True when the case in `cdir` finished with this fingerprint and its outputs are all there.
pub fn is_done(cdir: &Path, c: &CaseFile) -> bool {
    match read_json::<Status>(&cdir.join(STATUS_FILE)) {
        Ok(s) => {
            s.status == "done" && s.fingerprint == c.fingerprint && outputs(c).iter().all(|f| cdir.join(f).is_file())
        }
        Err(_) => false,
    }
}

/// What one run of a case gave.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The case id.
    pub id: String,
    /// The status written.
    pub status: Status,
}

/// Run the case in `cdir` (its `case.json`), record the status and the log; a failure or a panic of the case is
/// its status, not an Err (an Err is a case folder that cannot be read or written). `array_task`: the run is a
/// SLURM array task, whose ids are recorded (a local study inside a SLURM allocation is not one).
pub fn run(cdir: &Path, threads: usize, array_task: bool) -> Result<Outcome> {
    let c: CaseFile = read_json(&cdir.join(CASE_FILE))?;
    let prev: Status = read_json(&cdir.join(STATUS_FILE)).unwrap_or_default();
    let slurm = |k: &str| std::env::var(k).ok().filter(|v| array_task && !v.is_empty());
    let mut status = Status {
        status: "running".into(),
        runs: prev.runs + 1,
        fingerprint: c.fingerprint.clone(),
        slurm_array_job_id: slurm("SLURM_ARRAY_JOB_ID"),
        slurm_array_task_id: slurm("SLURM_ARRAY_TASK_ID"),
        ..Default::default()
    };
    write_json(&cdir.join(STATUS_FILE), &status)?;
    // Outputs of an earlier run must not pass for this one's.
    for f in [MSD_FILE, FE_FILE, CCX_FILE] {
        let _ = std::fs::remove_file(cdir.join(f));
    }
    let mut log = format!(
        "kdfem {} sweep run-case {}: {}\n",
        env!("CARGO_PKG_VERSION"),
        c.id,
        c.params.canonical().lines().skip(1).collect::<Vec<_>>().join(" ")
    );
    match (&status.slurm_array_job_id, &status.slurm_array_task_id) {
        (Some(j), Some(t)) => {
            _ = writeln!(log, "SLURM array job {j}, array task {t} (SLURM_ARRAY_JOB_ID={j} SLURM_ARRAY_TASK_ID={t})")
        }
        _ => _ = writeln!(log, "local run (no SLURM array task)"),
    }
    let t = Instant::now();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(&c, cdir, threads, &mut log)));
    status.seconds = t.elapsed().as_secs_f64();
    let err = match r {
        Ok(Ok(())) => None,
        Ok(Err(e)) => Some(e.to_string()),
        Err(p) => Some(format!(
            "the case panicked: {}",
            p.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default()
        )),
    };
    match err {
        None => status.status = "done".into(),
        Some(e) => {
            status.status = "failed".into();
            status.error = e.replace('\n', " ");
        }
    }
    let _ = writeln!(
        log,
        "{} in {:.3} s{}",
        status.status,
        status.seconds,
        if status.error.is_empty() { String::new() } else { format!(": {}", status.error) }
    );
    let path = cdir.join(LOG_FILE);
    let mut all = std::fs::read_to_string(&path).unwrap_or_default();
    all.push_str(&log);
    fsio::write_atomic(&path, all.as_bytes())?;
    write_json(&cdir.join(STATUS_FILE), &status)?;
    Ok(Outcome { id: c.id, status })
}

/// The ESN activity a case names, as `kdfem esn --activity` builds it.
fn activity(name: &str, run: &RunOptions) -> Result<Activity> {
    Activity::named(name, run.from, run.to, run.step).ok_or_else(|| Error::failed(format!("unknown activity `{name}`")))
}

fn execute(c: &CaseFile, cdir: &Path, threads: usize, log: &mut String) -> Result<()> {
    let p = &c.params;
    if p.tissue == "canal" {
        return Err(Error::failed(
            "tissue `canal` is not available yet in `kdfem sweep` (`kdfem translate --tissue canal` writes its decks); use none or l4l5-disc",
        ));
    }
    let subject = match &c.subject_path {
        Some(s) => Subject::from_file(s)?,
        None => Subject::default_subject(),
    };
    let model: Model = p.model.parse().map_err(Error::failed)?;
    let criterion: Criterion = p.criterion.parse().map_err(Error::failed)?;
    let act = activity(&p.activity, &c.run)?;
    let res = crate::msd::solve(&subject, &act, model, criterion, &SolveOptions::default())?;
    let msd = cdir.join(MSD_FILE);
    crate::msd_io::write_anybody_file(&res.history, &msd)?;
    let _ = writeln!(
        log,
        "{} model, {} criterion, {} frames: {}",
        p.model,
        p.criterion,
        res.report.frames.len(),
        msd.display()
    );
    if c.run.solve == Solver::None || p.tissue != "l4l5-disc" {
        return Ok(());
    }
    // The decks are built from the text just written, as `kdfem pipeline` does.
    let mut h = crate::msd_io::read_path(&msd, crate::msd_io::Format::Auto)?;
    commands::fill_initial_poses(&mut h);
    if act.frames.len() == 2 && p.activity != "flexion" {
        // Standing → posture as a quasi-static ramp, the pipeline's timing.
        h.times = vec![0.0, crate::translate::deck::QUASI_STATIC_PERIOD];
    }
    let disc =
        DiscOptions { mesh: MeshOptions { refine: p.refine as usize, ..Default::default() }, ..Default::default() };
    let tissue = Tissue::L4L5Disc(disc);
    let dialect = if c.run.solve == Solver::Ccx { Dialect::Calculix } else { Dialect::Abaqus };
    let stem = if dialect == Dialect::Abaqus { "disc_abaqus" } else { "disc_calculix" };
    let deck_path = cdir.join(format!("{stem}.inp"));
    let opts = TranslateOptions {
        dialect,
        source: msd.clone(),
        endplates: commands::default_endplates(),
        ..Default::default()
    };
    let (deck, model) = translate_with_tissue(&h, &opts, &commands::tissue_for(&tissue, dialect))?;
    commands::write_deck(&deck, dialect, &deck_path)?;
    if let (Some(m), Dialect::Abaqus) = (&model, dialect) {
        let f = commands::fortran_path(&deck_path);
        fsio::write_atomic(&f, crate::tissue::disc::fortran::uanisohyper_source(&m.af).as_bytes())?;
    }
    let report = crate::check::check_file(&deck_path, &crate::check::Options { dialect });
    let errors = report.count(crate::check::Severity::Error);
    if errors > 0 {
        return Err(Error::failed(format!("`kdfem check` found {errors} error(s) in {}", deck_path.display())));
    }
    let frames = if dialect == Dialect::Abaqus {
        let o = commands::check::solve_to_files(
            &deck_path,
            Some(&h),
            cdir,
            stem,
            "Nucleus pressure (kdfem sweep)",
            false,
            &crate::fe_adapter::DeckOptions::default(),
            crate::fe::SolverOptions::default().force_tol,
            false,
        )?;
        log.push_str(&o.text);
        let reached = o.exit == 0 && (o.time - o.duration).abs() <= 1e-9 * o.duration.max(1.0);
        if !reached {
            return Err(Error::failed(format!(
                "the FE solve did not reach the end (exit {}): {}",
                o.exit,
                o.text.lines().last().unwrap_or("")
            )));
        }
        commands::pipeline::frame_pressures(&o, &h)
    } else {
        let ccx = crate::ccx::find()
            .ok_or_else(|| Error::failed("solve = \"ccx\" needs ccx on the PATH (Debian package calculix-ccx)"))?;
        let run = crate::ccx::run_threads(&ccx, &deck_path, threads)?;
        let rows =
            crate::tissue::disc::pressure::write_pressure_csv(&run.dat, &cdir.join(format!("{stem}.np_pressure.csv")))?;
        fsio::write_atomic(&cdir.join(format!("{stem}.ccx.log")), run.log.as_bytes())?;
        let _ = writeln!(
            log,
            "ccx on {threads} thread(s): exit {}, {} errors, {} rows",
            run.status,
            run.errors.len(),
            rows.len()
        );
        if run.status != 0 || !run.errors.is_empty() {
            return Err(Error::failed(format!(
                "ccx exit {}: {}",
                run.status,
                run.errors.first().map_or("", String::as_str)
            )));
        }
        commands::pipeline::ccx_frame_pressures(&rows, &h)
    };
    let mut csv = String::from("frame,angle_deg,pressure_mpa\n");
    for (k, (a, pr)) in frames.iter().enumerate() {
        let _ = writeln!(csv, "{k},{a},{pr}");
    }
    fsio::write_atomic(&cdir.join(if dialect == Dialect::Abaqus { FE_FILE } else { CCX_FILE }), csv.as_bytes())
}
