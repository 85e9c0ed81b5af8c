//! Per-increment results of a solve (their writers are in `crate::output`).

/// Pressure and volume of one cavity.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CavityResult {
    /// Cavity name.
    pub name: String,
    /// Pressure (MPa).
    pub pressure: f64,
    /// Volume (mm³).
    pub volume: f64,
}

/// Reaction wrench of a rigid body about its current reference point.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RigidReaction {
    /// Body name.
    pub name: String,
    /// Force (N).
    pub force: [f64; 3],
    /// Moment (N·mm).
    pub moment: [f64; 3],
}

/// Largest principal logarithmic strain over an element set (element-mean C).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SetStrain {
    /// Set name.
    pub name: String,
    /// max over elements of ½ ln λ²_max.
    pub max_principal_log_strain: f64,
}

/// Results of one converged increment.
#[derive(Clone, Debug, serde::Serialize)]
pub struct IncrementResult {
    /// 1-based step.
    pub step: usize,
    /// Step name.
    pub step_name: String,
    /// 1-based increment within the step.
    pub increment: usize,
    /// Step time.
    pub time: f64,
    /// Total time.
    pub total_time: f64,
    /// Newton iterations used.
    pub iterations: usize,
    /// Cavities.
    pub cavities: Vec<CavityResult>,
    /// Rigid-body reactions.
    pub reactions: Vec<RigidReaction>,
    /// Strain extrema per element set.
    pub strains: Vec<SetStrain>,
}

/// Everything a solve produced.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Solution {
    /// One entry per converged increment.
    pub increments: Vec<IncrementResult>,
    /// Final nodal displacements.
    pub displacements: Vec<[f64; 3]>,
    /// Displacements per converged increment (only with `SolverOptions::keep_fields`).
    #[serde(skip)]
    pub fields: Vec<Vec<[f64; 3]>>,
    /// Per converged increment, each element's max principal log strain (only with `keep_fields`).
    #[serde(skip)]
    pub element_strains: Vec<Vec<f64>>,
    /// Per step, the factorisation counters of its sparse system (ordering used, fill, time).
    #[serde(skip)]
    pub linear: Vec<crate::fe::linear::SolveStats>,
    /// Nodal temperatures per converged increment (only with `keep_fields`).
    #[serde(skip)]
    pub temperatures: Vec<Vec<f64>>,
}
