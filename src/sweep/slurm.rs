//! The SLURM engine: `DIR/sweep.sbatch`, a job array with one task per unfinished case, submitted with `sbatch`.

use super::{Plan, SweepOptions};
use crate::commands::Report;
use crate::error::{Error, Result};
use crate::fsio;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The job script in a study folder.
pub const SCRIPT_FILE: &str = "sweep.sbatch";

/// The resources of one array task: the command line's over the study's `[slurm]` table.
fn merged(plan: &Plan, opts: &SweepOptions) -> crate::sweep::study::SlurmOptions {
    let (a, b) = (&opts.slurm, &plan.study.slurm);
    crate::sweep::study::SlurmOptions {
        cpus: a.cpus.or(b.cpus),
        mem: a.mem.clone().or_else(|| b.mem.clone()),
        time: a.time.clone().or_else(|| b.time.clone()),
        partition: a.partition.clone().or_else(|| b.partition.clone()),
        max_parallel: a.max_parallel.or(b.max_parallel),
    }
}

/// A value written into a shell script between single quotes.
fn quoted(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The job script: `--array=0-K%M` over `ids`, each task running `<binary> sweep run-case DIR ID`.
pub fn script(dir: &Path, plan: &Plan, ids: &[String], binary: &Path, opts: &SweepOptions) -> String {
    let r = merged(plan, opts);
    let mut s = String::from("#!/bin/bash\n");
    let name: String = plan
        .study
        .name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' })
        .collect();
    let _ = writeln!(s, "#SBATCH --job-name=kdfem-sweep-{name}");
    let max = r.max_parallel.map(|m| format!("%{}", m.max(1))).unwrap_or_default();
    let _ = writeln!(s, "#SBATCH --array=0-{}{max}", ids.len().saturating_sub(1));
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", r.cpus.unwrap_or(1).max(1));
    if let Some(m) = &r.mem {
        let _ = writeln!(s, "#SBATCH --mem={m}");
    }
    if let Some(t) = &r.time {
        let _ = writeln!(s, "#SBATCH --time={t}");
    }
    if let Some(p) = &r.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    let _ = writeln!(s, "#SBATCH --output={}/slurm/%A_%a.out", dir.display());
    let _ = writeln!(
        s,
        "# Written by kdfem {} for study `{}` ({} of {} cases unfinished).",
        env!("CARGO_PKG_VERSION"),
        plan.study.name,
        ids.len(),
        plan.ids.len()
    );
    let _ = writeln!(
        s,
        "# kdfem binary: {} (version {}); it must be on a file system every node sees.",
        binary.display(),
        env!("CARGO_PKG_VERSION")
    );
    s.push_str("set -euo pipefail\n");
    let _ = writeln!(s, "KDFEM={}", quoted(&binary.display().to_string()));
    let _ = writeln!(s, "DIR={}", quoted(&dir.display().to_string()));
    s.push_str("CASES=(\n");
    for id in ids {
        let _ = writeln!(s, "  {id}");
    }
    s.push_str(")\n");
    s.push_str("exec \"$KDFEM\" sweep run-case \"$DIR\" \"${CASES[$SLURM_ARRAY_TASK_ID]}\"\n");
    s
}

/// `--engine slurm`: write the script for the unfinished cases `todo` and, unless `--dry-run`, submit it; with
/// `--wait`, wait for the array, rebuild the manifest and collect (exit 3 when a case failed).
pub fn submit(dir: &Path, plan: &Plan, todo: &[String], opts: &SweepOptions, head: &str) -> Result<Report> {
    if todo.is_empty() {
        let rows = super::refresh_manifest(dir, plan)?;
        return Ok(super::summary(dir, plan, &rows, 0, &format!("{head}nothing to submit\n")));
    }
    let dir = std::path::absolute(dir).map_err(|e| Error::io(dir, e))?;
    let binary = match &opts.binary {
        Some(b) => b.clone(),
        None => std::env::current_exe().map_err(|e| Error::io("kdfem executable", e))?,
    };
    let binary = std::path::absolute(&binary).unwrap_or(binary);
    let path = dir.join(SCRIPT_FILE);
    fsio::write_atomic(&path, script(&dir, plan, todo, &binary, opts).as_bytes())?;
    let logs = dir.join("slurm");
    std::fs::create_dir_all(&logs).map_err(|e| Error::io(&logs, e))?;
    if opts.dry_run {
        return Ok(Report {
            text: format!(
                "{head}wrote {} ({} array tasks); submit it with `sbatch {}`",
                path.display(),
                todo.len(),
                path.display()
            ),
            exit: 0,
        });
    }
    let sbatch = find("sbatch").ok_or_else(|| {
        Error::usage("--engine slurm needs `sbatch` on the PATH (Debian: apt-get install slurm-client); --dry-run only writes the script")
    })?;
    let mut cmd = std::process::Command::new(&sbatch);
    cmd.arg("--parsable");
    if opts.wait {
        cmd.arg("--wait");
    }
    let out = cmd.arg(&path).current_dir(&dir).output().map_err(|e| Error::io(&sbatch, e))?;
    let stdout = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let job = stdout.lines().next().unwrap_or("").split(';').next().unwrap_or("").to_string();
    if job.is_empty() {
        return Err(Error::failed(format!(
            "sbatch {} did not submit: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    if !opts.wait {
        return Ok(Report {
            text: format!(
                "{head}submitted job array {job} ({} tasks, {}); `kdfem sweep collect {}` when it has ended",
                todo.len(),
                path.display(),
                dir.display()
            ),
            exit: 0,
        });
    }
    // `sbatch --wait` exits non-zero when a task failed; the status files say which.
    let rows = super::refresh_manifest(&dir, plan)?;
    let mut r = super::summary(&dir, plan, &rows, todo.len(), &format!("{head}job array {job} ended\n"));
    if let Ok(c) = super::collect::collect(&dir) {
        let _ = write!(r.text, "\n{}", c.text);
    }
    Ok(r)
}

/// An executable on the PATH.
pub fn find(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH")?.to_str()?.split(':').map(|d| Path::new(d).join(name)).find(|p| p.is_file())
}
