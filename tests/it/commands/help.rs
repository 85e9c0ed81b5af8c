//! `--help` teaches: every subcommand has a description, examples and exit codes; one output option name;
//! option values checked by clap (exit 2, nothing written).

use std::path::Path;
use std::process::Command;

fn kdfem(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(cwd).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The subcommands `kdfem --help` lists (without clap's `help`).
fn subcommands(dir: &Path) -> Vec<String> {
    let (code, text, err) = kdfem(&["--help"], dir);
    assert_eq!(code, 0, "{err}");
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter(|l| l.starts_with("  ") && !l.starts_with("    "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn every_subcommand_help_has_examples_exit_codes_and_one_output_name() {
    let dir = tempfile::tempdir().unwrap();
    let subs = subcommands(dir.path());
    for s in ["translate", "kinematics", "replay", "esn", "check", "pipeline", "demo"] {
        assert!(subs.iter().any(|c| c == s), "`{s}` missing from kdfem --help: {subs:?}");
    }
    let (_, top, _) = kdfem(&["--help"], dir.path());
    for want in ["Examples:", "Exit codes:", "Terms"] {
        assert!(top.contains(want), "kdfem --help lacks {want}:\n{top}");
    }
    for s in &subs {
        let (code, text, err) = kdfem(&[s, "--help"], dir.path());
        assert_eq!(code, 0, "{s}: {err}");
        for want in ["Examples:", "Exit codes:", "  0  ", "  2  ", "README"] {
            assert!(text.contains(want), "`kdfem {s} --help` lacks {want:?}:\n{text}");
        }
        assert!(text.lines().filter(|l| l.trim_start().starts_with("kdfem ")).count() >= 2, "{s}: examples");
        // An output option is spelt `-o, --output`; `--out` is a hidden alias, never listed.
        let mentions_output = text.lines().any(|l| {
            let l = l.trim_start();
            l.starts_with("-o") || l.starts_with("--output") || l.starts_with("--out ")
        });
        if mentions_output {
            assert!(text.contains("-o, --output <"), "`kdfem {s} --help`: output not `-o, --output`:\n{text}");
        }
        assert!(!text.lines().any(|l| l.trim_start().starts_with("--out ")), "{s}: `--out` listed:\n{text}");
    }
}

#[test]
fn translate_help_lists_formats_columns_units_and_the_reference_state() {
    let dir = tempfile::tempdir().unwrap();
    let (code, text, _) = kdfem(&["translate", "--help"], dir.path());
    assert_eq!(code, 0);
    for want in [
        "auto:",
        "anybody:",
        "opensim:",
        "csv:",
        "[default: auto]",
        "<Unit>.T[0..2]",
        "(m, see `--lengths`)",
        "(rad, see `--angles`",
        "θ_TP, degrees",
        "MSD output formats read",
        "standing posture",
        "first frame",
        "[default: abaqus]",
        "[default: m]",
        "[default: none]",
        "calculix:",
    ] {
        assert!(text.contains(want), "translate --help lacks {want:?}:\n{text}");
    }
}

#[test]
fn bad_values_exit_2_with_the_values_listed_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt");
    let sample = sample.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["translate", sample, "--dialect", "nastran", "-o", "d.inp"], "abaqus, calculix"),
        (&["translate", sample, "--format", "c3d", "-o", "d.inp"], "auto, anybody, opensim, csv"),
        (&["translate", sample, "--stl-units", "cm", "-o", "d.inp"], "m, mm"),
        (&["check", sample, "--dialect", "nastran"], "abaqus, calculix"),
        (&["esn", "--model", "hill", "-o", "e.txt"], "esn, djr"),
        (&["esn", "--criterion", "linear", "-o", "e.txt"], "cubic, quadratic, minmax"),
        (&["esn", "--zero-load", "upright", "-o", "e.txt"], "parallel, standing"),
        (&["esn", "--activity", "jogging", "-o", "e.txt"], "flexion, standing, chest, extended, squat"),
        (&["pipeline", "--activity", "jogging", "-o", "p"], "flexion, standing, chest, extended, squat"),
        (&["pipeline", "--tissue", "bone", "-o", "p"], "none, l4l5-disc, canal"),
        (&["esn", "--step", "0", "-o", "e.txt"], "positive number of degrees"),
        (&["kinematics", "--step", "-1", "-o", "k.txt"], "positive number of degrees"),
    ];
    for (args, values) in cases {
        let (code, out, err) = kdfem(args, dir.path());
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(err.contains("invalid value") && err.contains(values), "{args:?}: {err}");
        assert!(err.contains("--help"), "{args:?}: {err}");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn values_are_case_insensitive_and_out_is_an_alias_of_output() {
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt");
    let sample = sample.to_str().unwrap();
    let (code, out, err) =
        kdfem(&["translate", sample, "--format", "AnyBody", "--dialect", "CalculiX", "--out", "d.inp"], dir.path());
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("calculix dialect"), "{out}");
    assert!(dir.path().join("d.inp").is_file());
    let (code, out, err) = kdfem(&["check", "d.inp", "--dialect", "CCX", "--out", "solve"], dir.path());
    assert_eq!(code, 0, "{out}{err}");
    let (code, out, err) = kdfem(&["kinematics", "--to", "-10", "--step", "10", "--out", "k.txt"], dir.path());
    assert_eq!(code, 0, "{out}{err}");
    assert!(dir.path().join("k.txt").is_file());
}
