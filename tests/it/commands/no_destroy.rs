//! No command destroys a file: an output that leads to an input (directly or through a link), or to
//! anything but a regular file or a new path, is refused with exit 2 before any work, and nothing changes.

use std::path::Path;
use std::process::Command;

fn kdfem(args: &[&str], cwd: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(cwd).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The folder's files and their contents, to compare before and after a refused command.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap_or_default()))
        .collect();
    v.sort();
    v
}

fn refused(args: &[&str], dir: &Path, says: &str) {
    let before = snapshot(dir);
    let (code, err) = kdfem(args, dir);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(err.contains(says), "{args:?}: {err}");
    assert_eq!(snapshot(dir), before, "{args:?} changed the folder");
}

fn sample(dir: &Path) {
    std::fs::write(dir.join("a.txt"), kdfem::commands::SAMPLE_MSD).unwrap();
}

#[test]
fn translate_never_writes_over_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sample(d);
    refused(&["translate", "a.txt", "-o", "a.txt"], d, "destroy the input");
    refused(&["translate", "a.txt", "-o", "./sub/../a.txt"], d, "destroy the input");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(d.join("a.txt"), d.join("link.inp")).unwrap();
        refused(&["translate", "a.txt", "-o", "link.inp"], d, "destroy the input");
    }
    // The disc's Fortran file is an output too: `<stem>_uanisohyper_inv.f` next to the deck.
    std::fs::write(d.join("x_uanisohyper_inv.f"), "input").unwrap();
    refused(
        &["translate", "x_uanisohyper_inv.f", "--format", "anybody", "--tissue", "l4l5-disc", "-o", "x.inp"],
        d,
        "destroy the input",
    );
}

#[test]
fn outputs_that_are_not_regular_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sample(d);
    std::fs::create_dir(d.join("folder.inp")).unwrap();
    let before = snapshot(d);
    refused(&["translate", "a.txt", "-o", "folder.inp"], d, "a folder");
    refused(&["kinematics", "-o", "folder.inp"], d, "a folder");
    refused(&["esn", "--activity", "standing", "-o", "folder.inp"], d, "a folder");
    assert_eq!(snapshot(d), before);
    // A device: refused before anything is written (checked on the path only, so the test cannot harm it).
    if std::fs::metadata("/dev/null").is_ok_and(|m| !m.is_file()) {
        let e = kdfem::fsio::check_output(Path::new("/dev/null"), &[]).unwrap_err();
        assert!(matches!(e, kdfem::Error::Usage { .. }) && e.to_string().contains("not a regular file"), "{e}");
        let (code, err) = kdfem(&["translate", "a.txt", "-o", "/dev/null"], d);
        assert_eq!(code, 2, "{err}");
        assert!(std::fs::metadata("/dev/null").is_ok_and(|m| !m.is_file()));
    }
    // A pipeline or demo folder that is a file.
    refused(&["pipeline", "-o", "a.txt"], d, "not a folder");
    refused(&["demo", "-o", "a.txt"], d, "not a folder");
}

#[test]
fn check_never_replaces_its_deck_or_its_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sample(d);
    let (code, err) = kdfem(&["translate", "a.txt", "-o", "b.inp"], d);
    assert_eq!(code, 0, "{err}");
    refused(&["check", "b.inp", "--report", "b.inp"], d, "destroy the input");
    refused(&["check", "b.inp", "--vks", "a.txt", "--report", "a.txt"], d, "destroy the input");
    // --solve writes <stem>.solve.json etc. beside the report: one of them may not be an input either.
    std::fs::copy(d.join("a.txt"), d.join("r.solve.json")).unwrap();
    refused(&["check", "r.solve.json", "--solve", "--report", "r.json"], d, "destroy the input");
    // A regular, existing report is replaced (that is what an output is for).
    std::fs::write(d.join("old.json"), "{}").unwrap();
    let (code, err) = kdfem(&["check", "b.inp", "--report", "old.json"], d);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(d.join("old.json")).unwrap().contains("diagnostics"));
}

#[test]
fn a_link_to_a_regular_output_is_written_through() {
    #[cfg(unix)]
    {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("target.txt"), "old").unwrap();
        std::os::unix::fs::symlink(d.join("target.txt"), d.join("link.txt")).unwrap();
        kdfem::fsio::write_atomic(&d.join("link.txt"), b"new").unwrap();
        assert!(std::fs::symlink_metadata(d.join("link.txt")).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(d.join("target.txt")).unwrap(), "new");
    }
}
