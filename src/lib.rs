//! kdfem: musculoskeletal kinematics of the lumbar spine turned into ABAQUS / CalculiX decks.
//!
//! Data flows one way (docs/dev/architecture.md): MSD readers → [`kinematics::VksHistory`] →
//! [`translate`] → [`inp::Deck`] → [`inp::write`]; the checker reads decks back.

pub mod anatomy;
pub mod ccx;
pub mod check;
pub mod commands;
pub mod error;
pub mod fe;
pub mod fe_adapter;
pub mod fsio;
pub mod inp;
pub mod kinematics;
pub mod linalg;
pub mod msd;
pub mod msd_io;
pub mod output;
pub mod spine;
pub mod stl;
pub mod sweep;
pub mod tissue;
pub mod translate;

pub use error::{Error, Location};

/// Prints the library's diagnostics on stderr as `KDFEM_LOG` asks (env_logger filter syntax, e.g.
/// `KDFEM_LOG=kdfem::fe=debug` for the Newton iterations, `kdfem::profile=debug` for the FE solver's time split,
/// `kdfem::msd=trace` for the ESN iterations); silent without it. Calling it twice is harmless.
pub fn init_logging() {
    let _ = env_logger::Builder::from_env(env_logger::Env::new().filter("KDFEM_LOG")).format_timestamp(None).try_init();
}
