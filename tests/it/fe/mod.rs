//! The reduced FE solver against closed forms and ccx.

mod cavity;
mod ccx_crosscheck;
mod contact;
mod hex8i;
mod loads;
mod material;
mod perf_paths;
mod solve;
mod stabilise;
mod stress;
mod tet10;
mod thermal;
mod vtu;
