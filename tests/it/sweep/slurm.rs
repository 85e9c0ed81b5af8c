//! A 4-case study on a real one-node SLURM cluster (slurmctld, slurmd, munged started for the test), beside the
//! same study run locally. In CI a missing SLURM is a failure: `make test` (as root) installs it.

use super::{cell, kdfem, read_csv, results_equal_single_esn_runs, STUDY};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The folder with `start-local-slurm.sh` and `stop-local-slurm.sh`: `KDFEM_SLURM_TOOLS`, else the shared
/// tools beside the repository, else the copy in `tests/slurm/`.
fn tools() -> PathBuf {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let candidates = std::env::var_os("KDFEM_SLURM_TOOLS")
        .map(PathBuf::from)
        .into_iter()
        .chain([repo.join("../shared/tools"), repo.join("tests/slurm")]);
    for d in candidates {
        if d.join("start-local-slurm.sh").is_file() && d.join("stop-local-slurm.sh").is_file() {
            return d;
        }
    }
    panic!("no start-local-slurm.sh: tests/slurm/ is missing from the checkout")
}

/// The running cluster; dropping it stops the daemons, also when the test fails.
struct Cluster {
    tools: PathBuf,
    state: String,
}

impl Cluster {
    fn start() -> Cluster {
        let root = Command::new("id")
            .arg("-u")
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
            .unwrap_or(false);
        let have = |b: &str| {
            Command::new("sh").args(["-c", &format!("command -v {b}")]).output().is_ok_and(|o| o.status.success())
        };
        let missing: Vec<&str> = ["slurmctld", "slurmd", "munged", "sbatch"].into_iter().filter(|b| !have(b)).collect();
        assert!(
            root && missing.is_empty(),
            "the SLURM test needs root and the Debian packages slurmctld slurmd slurm-client munge \
             (missing: {missing:?}; root: {root}): run `make test` as root (its `deps` target installs them) \
             or `apt-get install slurmctld slurmd slurm-client munge`"
        );
        let tools = tools();
        let out = Command::new("bash").arg(tools.join("start-local-slurm.sh")).output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let state = stdout.lines().last().unwrap_or("").trim().to_string();
        let cluster = Cluster { tools, state };
        assert!(
            out.status.success() && Path::new(&cluster.state).is_dir(),
            "start-local-slurm.sh failed: {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        cluster
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if !self.state.is_empty() {
            let _ = Command::new("bash").arg(self.tools.join("stop-local-slurm.sh")).arg(&self.state).status();
        }
    }
}

#[test]
fn a_study_runs_as_a_slurm_job_array_and_collects_what_the_local_run_gives() {
    let t = std::time::Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("study.toml"), STUDY).unwrap();
    let local = d.join("local");
    let (code, out, err) = kdfem(&["sweep", "study.toml", "-o", local.to_str().unwrap(), "--jobs", "2"], d);
    assert_eq!(code, 0, "{out}\n{err}");

    let cluster = Cluster::start();
    let started = t.elapsed().as_secs_f64();
    let remote = d.join("slurm");
    let (code, out, err) = kdfem(
        &["sweep", "study.toml", "-o", remote.to_str().unwrap(), "--engine", "slurm", "--max-parallel", "2", "--wait"],
        d,
    );
    let logs = std::fs::read_dir(remote.join("slurm"))
        .map(|r| r.filter_map(|e| std::fs::read_to_string(e.ok()?.path()).ok()).collect::<Vec<_>>().join("\n"))
        .unwrap_or_default();
    assert_eq!(code, 0, "{out}\n{err}\nslurm task output:\n{logs}");
    let script = std::fs::read_to_string(remote.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3%2"), "{script}");

    // Every case ran through the array: the manifest says done, and each case's log names its task.
    let (head, rows) = read_csv(&remote.join("manifest.csv"));
    assert_eq!(rows.len(), 4);
    let mut tasks = Vec::new();
    for r in &rows {
        let id = cell(&head, r, "case");
        assert_eq!(cell(&head, r, "status"), "done", "{id}");
        let task = cell(&head, r, "slurm_array_task_id").to_string();
        assert!(!cell(&head, r, "slurm_array_job_id").is_empty(), "{id}");
        let log = std::fs::read_to_string(remote.join("cases").join(id).join("log.txt")).unwrap();
        assert!(log.contains(&format!("SLURM_ARRAY_TASK_ID={task}")), "{id}: {log}");
        tasks.push(task);
    }
    tasks.sort();
    assert_eq!(tasks, ["0", "1", "2", "3"]);
    drop(cluster);
    let total = t.elapsed().as_secs_f64();
    eprintln!(
        "slurm test: {total:.1} s ({started:.1} s local run and cluster start, {:.1} s array, collect and stop)",
        total - started
    );

    // The same table as the local run, value for value; and the values of single `kdfem esn` runs.
    let (h1, mut a) = read_csv(&local.join("results.csv"));
    let (h2, mut b) = read_csv(&remote.join("results.csv"));
    assert_eq!(h1, h2);
    a.sort();
    b.sort();
    assert_eq!(a, b);
    results_equal_single_esn_runs(&remote, d);
}
