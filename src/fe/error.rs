//! Typed errors of the solver: a bad model, or a solve that could not be completed.

/// Why a solve ended without a result.
#[derive(Debug, thiserror::Error)]
pub enum FeError {
    /// The model is inconsistent (bad index, inverted reference element, unsupported feature...).
    #[error("FE model: {0}")]
    Model(String),
    /// Newton did not converge even at the smallest allowed increment.
    #[error(
        "no convergence in step {step} '{step_name}', increment {increment} (step time {time:.6}, increment \
         {dt:.3e}): {reason}{}; largest residual at node {worst_node}{}",
        if residual.is_finite() { format!("; residual {residual:.3e} (tolerance {tolerance:.3e})") } else { String::new() },
        worst_element.map(|e| format!(", element {e}")).unwrap_or_default()
    )]
    Diverged {
        /// 1-based step number.
        step: usize,
        /// Step name.
        step_name: String,
        /// 1-based increment number within the step.
        increment: usize,
        /// Step time reached before the failing increment.
        time: f64,
        /// Size of the last increment tried.
        dt: f64,
        /// What went wrong in the last attempt.
        reason: String,
        /// Residual norm of the last iterate.
        residual: f64,
        /// Convergence tolerance on that norm.
        tolerance: f64,
        /// Label of the node with the largest residual.
        worst_node: u64,
        /// Label of the element that inverted, if one did.
        worst_element: Option<u64>,
    },
    /// The linear algebra failed outside a Newton iteration (a pattern or ordering it cannot use).
    #[error("linear algebra: {0}")]
    Linalg(#[from] crate::linalg::LinalgError),
}

impl From<FeError> for crate::Error {
    /// A solve that did not converge is a failed job (exit 3); a model the solver cannot take is an input error.
    fn from(e: FeError) -> Self {
        match e {
            FeError::Diverged { .. } => crate::Error::failed_by(e),
            FeError::Model(_) | FeError::Linalg(_) => crate::Error::model_by(e),
        }
    }
}
