//! ESN and DJR musculoskeletal solvers (docs/theory/esn.md, DJR-§4): muscles, recruitment (clarabel), joint reactions,
//! disc stiffness, force-dependent kinematics, IVD pressure; output as a [`VksHistory`] plus a report.
//!
//! See docs/guide/esn.md for the model, every [choice], and what the reduced model leaves out.

pub mod activity;
pub mod cubic;
pub mod error;
pub mod model;
pub mod recruit;
pub mod report;
pub mod solve;
pub mod stiffness;

pub use activity::{Activity, Frame};
pub use error::EsnError;
pub use model::MsModel;
pub use report::{EsnReport, FrameReport, UnitFrame};
pub use solve::solve;

use crate::kinematics::VksHistory;
use serde::Serialize;
use std::str::FromStr;

/// Which musculoskeletal model to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Model {
    /// Elastic surface nodes: all 6 DOFs of the six discs from force-dependent kinematics (docs/theory/esn.md, ESN).
    Esn,
    /// Default joints and rhythm: spherical joints, prescribed rotations (docs/theory/esn.md, DJR).
    Djr,
}

impl FromStr for Model {
    type Err = String;
    /// `esn` or `djr` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "esn" => Ok(Model::Esn),
            "djr" => Ok(Model::Djr),
            _ => Err(format!("unknown model `{s}`; expected esn or djr")),
        }
    }
}

/// Muscle recruitment criterion (docs/theory/esn.md, ESN).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Criterion {
    /// Σ (f/N)³ (AnyBody's default polynomial criterion).
    Cubic,
    /// Σ (f/N)².
    Quadratic,
    /// max f/N.
    MinMax,
}

impl FromStr for Criterion {
    type Err = String;
    /// `cubic`, `quadratic` or `minmax` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "cubic" => Ok(Criterion::Cubic),
            "quadratic" => Ok(Criterion::Quadratic),
            "minmax" | "min/max" => Ok(Criterion::MinMax),
            _ => Err(format!("unknown criterion `{s}`; expected cubic, quadratic or minmax")),
        }
    }
}

/// Where the ESN discs carry no load (docs/theory/esn.md, ESN).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub enum ZeroLoad {
    /// Parallel endplates at height h0 (the dissertation's model): both surface nodes at the endplate
    /// centres with endplate frames, so every disc is pre-bent by its standing wedge.
    #[default]
    ParallelEndplates,
    /// "Physiological neutral" (not the dissertation's model): the upper node is placed h0 above the lower
    /// node with the lower node's axes at standing, so the standing skeleton carries no disc load.
    StandingSkeleton,
}

impl FromStr for ZeroLoad {
    type Err = String;
    /// `parallel` or `standing` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "parallel" | "parallel-endplates" => Ok(ZeroLoad::ParallelEndplates),
            "standing" | "standing-skeleton" | "physiological-neutral" => Ok(ZeroLoad::StandingSkeleton),
            _ => Err(format!("unknown zero-load state `{s}`; expected parallel or standing")),
        }
    }
}

/// Solver options.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveOptions {
    /// Convergence tolerance on every equilibrium residual (N and N·m) and on the driver (rad).
    pub tolerance: f64,
    /// Newton iteration limit per frame (ESN).
    pub max_iterations: usize,
    /// Gravity on (false: the zero-gravity checks).
    pub gravity: bool,
    /// Replace the left fascicles by mirror images of the right ones (the shipped set is slightly asymmetric).
    pub mirror_muscles: bool,
    /// Zero-load state of the discs.
    pub zero_load: ZeroLoad,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tolerance: 1e-6,
            max_iterations: 100,
            gravity: true,
            mirror_muscles: false,
            zero_load: ZeroLoad::ParallelEndplates,
        }
    }
}

/// What [`solve`] returns: the kinematic history (with F_E, M_E, pressure filled) and the report.
#[derive(Debug, Clone)]
pub struct EsnResult {
    /// VKS per unit and frame; force/moment in the lower node frame (N, N·m); pressure (Pa).
    pub history: VksHistory,
    /// Per frame and unit figures, muscle totals, iterations.
    pub report: EsnReport,
}
