//! The command line: exit codes, error messages with file:line:column, and no partial output.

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

/// Each bad input: (file name, content, what the message must contain).
const BAD: &[(&str, &str, &[&str])] = &[
    ("empty.txt", "", &["empty.txt"]),
    (
        "nan.csv",
        "t,L4L5.T[0],L4L5.T[1],L4L5.T[2],L4L5.R[0],L4L5.R[1],L4L5.R[2]\n0,0,0.008,0,0,0,NaN\n",
        &["nan.csv:2:"],
    ),
    (
        "ragged.csv",
        "t,L4L5.T[0],L4L5.T[1],L4L5.T[2],L4L5.R[0],L4L5.R[1],L4L5.R[2]\n0,0,0.008,0,0,0,0\n1,0,0.008,0\n",
        &["ragged.csv:3:"],
    ),
    (
        "time.csv",
        "t,L4L5.T[0],L4L5.T[1],L4L5.T[2],L4L5.R[0],L4L5.R[1],L4L5.R[2]\n1,0,0.008,0,0,0,0\n1,0,0.008,0,0,0,0\n",
        &["time.csv:3:"],
    ),
    (
        "words.csv",
        "t,L4L5.T[0],L4L5.T[1],L4L5.T[2],L4L5.R[0],L4L5.R[1],L4L5.R[2]\n0,0,abc,0,0,0,0\n",
        &["words.csv:2:", "abc"],
    ),
    (
        "unit.csv",
        "t,L9L5.T[0],L9L5.T[1],L9L5.T[2],L9L5.R[0],L9L5.R[1],L9L5.R[2]\n0,0,0.008,0,0,0,0\n",
        &["unit.csv", "L9L5"],
    ),
    ("nocol.csv", "t,foo,bar\n0,1,2\n", &["nocol.csv", "foo"]),
    (
        "missing.csv",
        "t,L4L5.T[0],L4L5.T[1],L4L5.R[0],L4L5.R[1],L4L5.R[2]\n0,0,0.008,0,0,0\n",
        &["missing.csv", "L4L5.T[2]"],
    ),
];

#[test]
fn bad_msd_inputs_fail_with_a_located_message_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text, wants) in BAD {
        std::fs::write(dir.path().join(name), text).unwrap();
        let (code, _, err) = kdfem(&["translate", name, "-o", "deck.inp"], dir.path());
        assert_eq!(code, 1, "{name}: exit code; stderr: {err}");
        for w in *wants {
            assert!(err.contains(w), "{name}: `{err}` lacks `{w}`");
        }
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(!dir.path().join("deck.inp").exists(), "{name}: partial output");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

#[test]
fn a_mesh_deck_with_an_undefined_rigid_body_set_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::write(dir.path().join("prelim.inp"), "*NODE\n1,0,0,0\n2,1,0,0\n3,0,1,0\n4,0,0,1\n*ELEMENT, TYPE=C3D4, ELSET=L4\n1,1,2,3,4\n*RIGID BODY, REF NODE=1, ELSET=NOWHERE\n").unwrap();
    let sample = root.join("fixtures/sample_flexion_djr.txt");
    let (code, _, err) =
        kdfem(&["translate", sample.to_str().unwrap(), "--mesh", "prelim.inp", "-o", "deck.inp"], dir.path());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("prelim.inp:8:26") && err.contains("NOWHERE"), "{err}");
    assert!(!dir.path().join("deck.inp").exists());
}

#[test]
fn usage_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, _) = kdfem(&["translate"], dir.path());
    assert_eq!(code, 2);
    let (code, _, err) =
        kdfem(&["translate", "x.txt", "--tissue", "canal", "--dialect", "calculix", "-o", "d.inp"], dir.path());
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = kdfem(&["translate", "x.txt", "--tissue", "canal", "--grade", "3", "-o", "d.inp"], dir.path());
    assert_eq!(code, 2, "{err}");
}

#[test]
fn translate_then_replay_round_trips_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt");
    let (code, out, err) =
        kdfem(&["translate", sample.to_str().unwrap(), "--dialect", "calculix", "-o", "d.inp"], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("rigid bodies: 7; amplitudes: 36"), "{out}");
    let (code, out, err) = kdfem(&["replay", "d.inp", "--vks", sample.to_str().unwrap()], dir.path());
    assert_eq!(code, 0, "{err}");
    // Every unit's largest difference is printed in scientific notation and is below 1e-9.
    let worst = out
        .lines()
        .skip(2)
        .flat_map(|l| l.split_whitespace().skip(1).map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>())
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-9, "{out}");
}

#[test]
fn exit_codes_follow_the_readme_input_usage_failure() {
    use kdfem::{Error, Location};
    assert_eq!(Error::invalid(Location::new("a.txt", 3, 1), "bad").exit_code(), 1);
    assert_eq!(Error::usage("refused").exit_code(), 2);
    assert_eq!(Error::failed("no equilibrium").exit_code(), 3);
    // A contradictory command line is a usage error, before anything is read or written.
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt");
    let (code, _, err) = kdfem(&["translate", sample.to_str().unwrap(), "--ccx-calibrate", "-o", "d.inp"], dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--ccx-calibrate needs --tissue l4l5-disc --dialect calculix"), "{err}");
    assert!(!dir.path().join("d.inp").exists());
}
