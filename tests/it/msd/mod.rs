//! The ESN and DJR solvers and the cubic recruitment.

mod cubic;
mod esn_solver;
