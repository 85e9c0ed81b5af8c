//! The reduced nonlinear FE solver behind `kdfem check --solve` (docs/reference/fe-solve.md).
//!
//! A static implicit, total-Lagrangian Newton solver on its own [`FeModel`]: C3D8 (mean dilatation), C3D4 and C3D10
//! solids; neo-Hooke (the NLGEOM stand-in for linear elasticity), Yeoh + two-family fibres and Ogden N=3
//! materials; prescribed displacements; rigid bodies driven by reference-point motions (rotation vectors);
//! penalty ties; frictionless penalty contact; follower pressure loads; thermal expansion (multiplicative, or
//! CalculiX's rule); fluid cavities with the pressure as a Lagrange
//! multiplier. Linear systems are solved by [`crate::linalg`]. See docs/theory/fe.md.

// Tensor algebra reads best with explicit component indices.
#![allow(clippy::needless_range_loop)]

pub mod ad;
pub mod cavity;
pub mod condense;
pub mod contact;
pub mod element;
pub mod error;
pub mod material;
pub mod mesh;
pub mod model;
pub mod results;
pub mod solver;

pub use element::ElementKind;
pub use error::FeError;
pub use material::{FibreLaw, Material};
pub use model::{
    Amplitude, Cavity, CavityControl, CavityMode, ConcentratedLoad, ContactPair, Dof, Element, ElementSet, FeModel,
    LoadTarget, Prescribed, PressureLoad, Prestress, RigidBody, Step, Temperature, ThermalRule, Tie,
};
pub use results::{CavityResult, ContactResult, IncrementResult, RigidReaction, SetStrain, Solution};
pub use solver::{solve, solve_partial, solve_with, Ordering, Progress, SolverOptions};
