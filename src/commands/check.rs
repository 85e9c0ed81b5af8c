//! `kdfem check`: deck validation, kinematics replay, material stability (issue 5); the reduced
//! solve (`--solve`) is issue 6.

use crate::check::{self, Options};
use crate::error::{Error, Result};
use crate::inp::Dialect;
use crate::msd_io::{self, Format};
use crate::{fsio, Location};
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

/// Run `kdfem check`: exit 3 when errors are found (or `--solve`, not available yet).
pub fn run(args: &CheckArgs) -> Result<super::Report> {
    let dialect: Dialect =
        args.dialect.parse().map_err(|e: String| Error::invalid(Location::new("<command line>", 0, 0), e))?;
    let mut r = check::check_file(&args.deck, &Options { dialect });
    if let Some(p) = &args.vks {
        let h = msd_io::read_path(p, Format::Auto)?;
        r.compare_with(&h, p);
    }
    if let Some(p) = &args.report {
        let text = serde_json::to_string_pretty(&r.to_json())
            .map_err(|e| Error::invalid(Location::new(p, 0, 0), format!("cannot encode the report: {e}")))?;
        fsio::write_atomic(p, text.as_bytes())?;
    }
    let mut text = r.text();
    let mut exit = if r.has_errors() { 3 } else { 0 };
    if args.solve {
        text.push_str("\n--solve: the reduced FE solver is not available yet (issue 6); nothing was solved");
        exit = 3;
    }
    Ok(super::Report { text, exit })
}
