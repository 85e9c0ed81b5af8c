//! Sparse linear algebra: assembly patterns, direct factorisations (faer's supernodal LDLᵀ and pivoting LU),
//! GMRES preconditioned with an earlier factorisation, and fill-reducing orderings (METIS, geometric nested
//! dissection).
//!
//! A layer-1 module: it knows nothing of the FE model. [`Pattern`] is what the solver uses, one per sparsity
//! pattern: it holds the symbolic analyses, decides per solve between GMRES on the last factor, a new LDLᵀ and
//! the LU, and eliminates the multipliers of a bordered system [K B; Bᵀ 0] through their Schur complement. The
//! factorisations behind it implement [`LinearSolver`]. Tolerances are arguments of each solve
//! ([`SolveParams`]), so no call leaves a setting behind for the next.

mod error;
mod factor;
mod gmres;
mod ordering;
mod pattern;
#[cfg(feature = "tree-split")]
mod tree_factor;
#[cfg(feature = "tree-split")]
mod tree_solve;

pub use error::LinalgError;
pub use factor::{Ldlt, LdltAnalysis, Lu};
pub use ordering::{metis_order, nested_dissection};
pub use pattern::{Pattern, SolveStats};

use faer::sparse::SymbolicSparseColMatRef;

/// A sparse direct solver on one sparsity pattern: the symbolic analysis once, then a numeric factorisation per
/// matrix and any number of solves with the last one.
pub(crate) trait LinearSolver: Sized {
    /// What the analysis needs besides the pattern (candidate orderings, threads).
    type Analysis;

    /// The symbolic analysis of a square CSC pattern with sorted rows (a symmetric solver reads the lower
    /// triangle).
    fn analyse(pattern: SymbolicSparseColMatRef<'_, usize>, how: &Self::Analysis) -> Result<Self, LinalgError>;

    /// The numeric factorisation of the matrix with `values` on the analysed pattern.
    fn factorise(&mut self, values: &[f64]) -> Result<(), LinalgError>;

    /// rhs ← A⁻¹ rhs with the last factorisation.
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinalgError>;
}

/// Relative residual ‖A x − b‖ / ‖b‖ a direct solution is accepted at (a larger one means an unstable pivot of
/// the unpivoted LDLᵀ; a Newton correction needs no more), and the tightest an iterative one is solved to.
pub(crate) const DIRECT_TOL: f64 = 1e-6;

/// Loosest relative residual an iterative solution may be accepted at.
pub(crate) const LOOSEST_TOL: f64 = 0.1;

/// How one solve may be done and how accurately.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveParams {
    /// The matrix is symmetric: the LDLᵀ route (and GMRES on its factor) is allowed; otherwise LU.
    pub symmetric: bool,
    /// Relative residual ‖A x − b‖ / ‖b‖ a GMRES solution is accepted at, clamped to
    /// [[`DIRECT_TOL`], [`LOOSEST_TOL`]]: an inexact Newton method needs less far from convergence.
    pub rel_tol: f64,
}

impl SolveParams {
    /// A solve as accurate as a direct one.
    pub fn exact(symmetric: bool) -> Self {
        Self { symmetric, rel_tol: DIRECT_TOL }
    }

    /// A solve whose iterative solutions are accepted at `rel_tol` (clamped; non-finite: as a direct one).
    pub fn inexact(symmetric: bool, rel_tol: f64) -> Self {
        Self { symmetric, rel_tol }
    }

    /// The accepted relative residual, clamped.
    pub fn tol(&self) -> f64 {
        if self.rel_tol.is_finite() {
            self.rel_tol.clamp(DIRECT_TOL, LOOSEST_TOL)
        } else {
            DIRECT_TOL
        }
    }
}

/// Threads of faer's dense kernels outside a [`Pattern`] (the element tangents' products, the LU): 1 = sequential.
pub(crate) fn set_global_threads(threads: usize) {
    faer::set_global_parallelism(factor::par(threads));
}
