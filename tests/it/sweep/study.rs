//! A bad study file: each mistake names file:line:column and what was expected; exit 1.

use kdfem::sweep::study::parse;
use std::path::Path;

fn err(text: &str) -> String {
    parse(text, Path::new("s.toml")).map(|_| ()).unwrap_err().to_string()
}

#[test]
fn each_mistake_names_its_place_and_what_was_expected() {
    let cases: &[(&str, &[&str])] = &[
        ("[axes]\ncolour = [\"red\"]\n", &["s.toml:2:1", "unknown field `colour`", "`activity`"]),
        ("[axes]\nactivity = [\"flexion\", \"jump\"]\n", &["s.toml:2:24", "unknown activity `jump`", "squat"]),
        ("[axes]\nmodel = [\"esn\", \"abc\"]\n", &["s.toml:2:17", "expected esn or djr"]),
        ("[axes]\ncriterion = []\n", &["s.toml:2:13", "axis `criterion` is empty"]),
        ("[axes]\nrefine = [\"x\"]\n", &["s.toml:2:11", "expected i64"]),
        ("[axes]\nrefine = [0]\n", &["s.toml:2:11", "expected an integer from 1 to 8"]),
        ("[axes]\ntissue = [\"none\"]\ngrade = [1.0]\n", &["s.toml:3:9", "applies to tissue `canal` only"]),
        ("[axes]\ntissue = [\"canal\"]\ngrade = [0.5]\n", &["s.toml:3:10", "expected 0, 1 or 2"]),
        ("[run]\nsolve = \"abaqus\"\n", &["s.toml:2:9", "expected none, kdfem or ccx"]),
        ("[run]\nstep = -1.0\n", &["s.toml:2:8", "> 0"]),
        ("[[case]]\nactivity = \"swim\"\n", &["s.toml:2:12", "unknown activity `swim`"]),
        ("[collect]\nunits = [\"L9L5\"]\n", &["s.toml:2:10", "unknown unit `L9L5`"]),
        ("[axes\n", &["s.toml:1:"]),
        ("[axes]\nactivity = \"flexion\"\n", &["s.toml:2:12", "expected a sequence"]),
    ];
    for (text, want) in cases {
        let e = err(text);
        for w in *want {
            assert!(e.contains(w), "{text:?}: `{e}` lacks `{w}`");
        }
    }
}

#[test]
fn axes_cross_and_extra_cases_follow() {
    let s = parse(
        "[axes]\nactivity = [\"flexion\", \"chest\"]\nmodel = [\"esn\", \"DJR\"]\n[[case]]\nactivity = \"squat\"\n[[case]]\nactivity = \"flexion\"\n",
        Path::new("s.toml"),
    )
    .unwrap();
    // 2 × 2 product, then the squat; the repeated flexion/esn case is not run twice.
    assert_eq!(s.cases.len(), 5);
    assert_eq!(s.cases[4].activity, "squat");
    assert!(s.cases.iter().any(|c| c.model == "djr"), "names are taken as the commands take them");
    // No axes: one case with every default.
    let one = parse("[run]\nsolve = \"none\"\n", Path::new("s.toml")).unwrap();
    assert_eq!(one.cases.len(), 1);
}

#[test]
fn a_bad_study_is_exit_1_and_bad_options_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), "[axes]\nactivity = [\"jump\"]\n").unwrap();
    let (code, _, e) = super::kdfem(&["sweep", "s.toml", "-o", "out"], tmp.path());
    assert_eq!(code, 1, "{e}");
    assert!(e.contains("s.toml:2:13"), "{e}");
    let (code, _, e) = super::kdfem(&["sweep", "s.toml", "-o", "out", "--jobs", "0"], tmp.path());
    assert_eq!(code, 2, "{e}");
    let (code, _, e) = super::kdfem(&["sweep", "s.toml", "-o", "out", "--wait"], tmp.path());
    assert_eq!(code, 2, "--wait needs --engine slurm: {e}");
    let (code, _, e) = super::kdfem(&["sweep", "collect", "nowhere"], tmp.path());
    assert_eq!(code, 2, "{e}");
}

#[test]
fn a_dry_run_writes_the_array_script_for_the_unfinished_cases() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), format!("{}\n[slurm]\ncpus = 2\nmem = \"1G\"\n", super::STUDY)).unwrap();
    let (code, out, e) = super::kdfem(
        &["sweep", "s.toml", "-o", "out", "--engine", "slurm", "--max-parallel", "3", "--dry-run", "--mem", "2G"],
        tmp.path(),
    );
    assert_eq!(code, 0, "{out}{e}");
    let script = std::fs::read_to_string(tmp.path().join("out/sweep.sbatch")).unwrap();
    for want in [
        "#SBATCH --array=0-3%3",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --mem=2G",
        "sweep run-case",
        "SLURM_ARRAY_TASK_ID",
        env!("CARGO_BIN_EXE_kdfem"),
        "version 0.1.0",
    ] {
        assert!(script.contains(want), "sweep.sbatch lacks `{want}`:\n{script}");
    }
    let ids: Vec<String> = std::fs::read_dir(tmp.path().join("out/cases"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(ids.len(), 4);
    assert!(ids.iter().all(|id| script.contains(&format!("  {id}\n"))));
}
