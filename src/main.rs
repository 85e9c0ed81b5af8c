//! The `kdfem` command line: argument parsing, calls into the library, exit codes.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "kdfem", version, about = "Lumbar spine kinematics → ABAQUS / CalculiX decks")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Placeholder until the translator lands.
    Version,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Version => {
            println!("kdfem {}", env!("CARGO_PKG_VERSION"));
            ExitCode::SUCCESS
        }
    }
}
