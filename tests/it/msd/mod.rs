//! The ESN and DJR solvers and the cubic recruitment.

mod cubic;
mod errors;
mod esn_solver;
