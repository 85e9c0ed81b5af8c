//! The command line and the pipeline, end to end.

mod cli;
mod esn;
mod help;
mod no_destroy;
mod pipeline_activities;
mod pipeline_canal;
mod pipeline_ccx;
mod pipeline_solve;
