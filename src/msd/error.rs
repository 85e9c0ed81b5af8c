//! Typed errors of the musculoskeletal solves: why an ESN or DJR solve ended without a result.

use super::recruit::RecruitError;

/// Why an ESN or DJR solve ended without a result; the command line reports it with exit 3 (options: exit 2).
#[derive(Debug, Clone, thiserror::Error)]
pub enum EsnError {
    /// No equilibrium at a frame: Newton did not converge, the disc stiffness left its range, or its matrix
    /// was singular.
    #[error("kdfem esn: frame {frame} (θ_TP = {angle_deg}°): {reason}")]
    NoEquilibrium {
        /// 0-based frame of the activity.
        frame: usize,
        /// Its thorax-pelvis angle (degrees).
        angle_deg: f64,
        /// What stopped the solve, and what to try.
        reason: String,
    },
    /// The muscles cannot balance the load at a frame.
    #[error("kdfem esn: frame {frame}: {cause}")]
    Recruitment {
        /// 0-based frame of the activity.
        frame: usize,
        /// Why the recruitment had no solution.
        cause: RecruitError,
    },
    /// Solver options the solve refuses.
    #[error("kdfem esn: {0}")]
    Options(String),
}

impl From<EsnError> for crate::Error {
    /// Bad options are a refused command line (exit 2); every other failure is a failed job (exit 3).
    fn from(e: EsnError) -> Self {
        match e {
            EsnError::Options(m) => crate::Error::usage(format!("kdfem esn: {m}")),
            e => crate::Error::failed_by(e),
        }
    }
}
