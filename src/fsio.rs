//! Atomic output: every file is written to a temporary name in its folder, then renamed; an output never
//! replaces an input or anything but a regular file.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where `p` leads: the path made absolute, with every existing part resolved (links followed) and `.` / `..`
/// applied, so two names of one file (or of one file to be created) compare equal.
fn resolved(p: &Path) -> PathBuf {
    use std::path::Component;
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(p)).unwrap_or_else(|_| p.to_path_buf())
    };
    let mut cur = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                cur.pop();
            }
            other => {
                cur.push(other);
                if let Ok(real) = std::fs::canonicalize(&cur) {
                    cur = real;
                }
            }
        }
    }
    cur
}

/// Refuse (a usage error, exit 2) an output path that leads to one of `inputs`, or to something that exists
/// and is not a regular file (a folder, a device such as /dev/null, a FIFO). Call it before any work.
pub fn check_output(output: &Path, inputs: &[&Path]) -> Result<()> {
    if let Ok(m) = std::fs::metadata(output) {
        if !m.is_file() {
            let what = if m.is_dir() { "a folder" } else { "not a regular file (a device, FIFO or socket)" };
            return Err(Error::usage(format!(
                "{}: the output exists and is {what}; kdfem only writes new or regular files — name another output",
                output.display()
            )));
        }
    }
    let out = resolved(output);
    if let Some(i) = inputs.iter().find(|i| resolved(i) == out) {
        return Err(Error::usage(format!(
            "{}: the output is the input {} — writing it would destroy the input; name another output",
            output.display(),
            i.display()
        )));
    }
    Ok(())
}

/// Refuse (exit 2) an output folder that exists as a file or device.
pub fn check_output_folder(dir: &Path) -> Result<()> {
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => Err(Error::usage(format!(
            "{}: the output folder exists and is not a folder; name a new or existing folder",
            dir.display()
        ))),
        _ => Ok(()),
    }
}

/// [`check_output`] for each output against every input and against the other outputs (two outputs on one
/// path would overwrite each other).
pub fn check_outputs(outputs: &[&Path], inputs: &[&Path]) -> Result<()> {
    for (k, o) in outputs.iter().enumerate() {
        check_output(o, inputs)?;
        if let Some(other) = outputs[..k].iter().find(|p| resolved(p) == resolved(o)) {
            return Err(Error::usage(format!(
                "{} and {} are the same file; name different outputs",
                other.display(),
                o.display()
            )));
        }
    }
    Ok(())
}

/// Write `bytes` to `path` atomically (temp file in the same folder + rename), creating the folder. An
/// existing path that is not a regular file is refused; a link to a regular file is written through.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    check_output(path, &[])?;
    let target;
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            target = resolved(path);
            target.as_path()
        }
        _ => path,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}
