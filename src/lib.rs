//! kdfem: musculoskeletal kinematics of the lumbar spine turned into ABAQUS / CalculiX decks.
//!
//! Data flows one way (see DESIGN.md): MSD readers → [`kinematics::VksHistory`] →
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
pub mod numfmt;
pub mod spine;
pub mod stl;
pub mod tissue;
pub mod translate;

pub use error::{Error, Location};
