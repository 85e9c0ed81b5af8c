//! `kdfem check`: deck validation, kinematics replay, material stability and the reduced solve (issues 5, 6).

use crate::error::{Error, Result};
use crate::Location;
use std::path::PathBuf;

/// Arguments of `kdfem check` (DESIGN.md command-line contract).
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// The deck to check.
    pub deck: PathBuf,
    /// Also solve the reduced nonlinear FE model.
    #[arg(long)]
    pub solve: bool,
    /// JSON report path.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Dialect the deck is meant for: abaqus or calculix.
    #[arg(long, default_value = "abaqus")]
    pub dialect: String,
    /// MSD output text to compare the replayed kinematics with.
    #[arg(long)]
    pub vks: Option<PathBuf>,
}

/// Run `kdfem check`.
pub fn run(args: &CheckArgs) -> Result<super::Report> {
    Err(Error::invalid(
        Location::new(&args.deck, 0, 0),
        "`kdfem check` is not available yet; `kdfem replay` composes the deck's RP motions back into VKS",
    ))
}
