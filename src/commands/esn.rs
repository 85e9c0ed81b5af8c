//! `kdfem esn`: the ESN (or DJR) musculoskeletal solve writing MSD output text (issue 3).

use crate::error::{Error, Result};
use crate::Location;
use std::path::PathBuf;

/// Arguments of `kdfem esn` (DESIGN.md command-line contract).
#[derive(Debug, Clone, clap::Args)]
pub struct EsnArgs {
    /// Subject JSON file (default: the embedded default subject).
    #[arg(long)]
    pub subject: Option<PathBuf>,
    /// Model: esn or djr.
    #[arg(long, default_value = "esn")]
    pub model: String,
    /// Activity: flexion, standing, chest, extended, squat (or an activity JSON file).
    #[arg(long, default_value = "flexion")]
    pub activity: String,
    /// First thorax-pelvis angle (deg; flexion negative).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub from: f64,
    /// Last thorax-pelvis angle (deg).
    #[arg(long, default_value_t = -30.0, allow_hyphen_values = true)]
    pub to: f64,
    /// Angle step (deg).
    #[arg(long, default_value_t = 1.0)]
    pub step: f64,
    /// Recruitment criterion: cubic, quadratic or minmax.
    #[arg(long, default_value = "cubic")]
    pub criterion: String,
    /// Output MSD text.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Run `kdfem esn`.
pub fn run(_args: &EsnArgs) -> Result<super::Report> {
    Err(Error::invalid(Location::new("kdfem esn", 0, 0), "the ESN/DJR musculoskeletal solver is not available yet; `kdfem kinematics` writes the DJR kinematics without muscles"))
}
