//! `kdfem pipeline`: ESN → MSD output text → translate with tissue → check (issue 4).

use crate::error::{Error, Result};
use crate::Location;
use std::path::PathBuf;

/// Arguments of `kdfem pipeline` (DESIGN.md command-line contract).
#[derive(Debug, Clone, clap::Args)]
pub struct PipelineArgs {
    /// Subject JSON file (default: the embedded default subject).
    #[arg(long)]
    pub subject: Option<PathBuf>,
    /// Activity: flexion, standing, chest, extended, squat.
    #[arg(long, default_value = "flexion")]
    pub activity: String,
    /// Soft-tissue model: none, l4l5-disc or canal.
    #[arg(long, default_value = "l4l5-disc")]
    pub tissue: String,
    /// Output folder.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Run `kdfem pipeline`.
pub fn run(_args: &PipelineArgs) -> Result<super::Report> {
    Err(Error::invalid(
        Location::new("kdfem pipeline", 0, 0),
        "the pipeline needs the ESN solver and the disc model, not available yet",
    ))
}
