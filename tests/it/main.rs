//! The integration tests, one binary with one module per area of `src/` (a single link instead of one per file).
//! Tests marked `#[ignore = "full tier: …"]` (CalculiX cross-checks and the longest pipeline runs) run in the
//! full tier, `make test-all`; `make test` runs the rest.

mod common;
mod layers;

mod anatomy;
mod ccx;
mod check;
mod commands;
mod fe;
mod fe_adapter;
mod inp;
mod msd;
mod msd_io;
mod sweep;
mod tissue;
mod translate;
