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

/// The closed part of one contact pair: the slaves pressed into the master surface.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ContactResult {
    /// Pair name (slave/master surface names in decks).
    pub name: String,
    /// Sum of the closed slaves' normal force magnitudes k·A·|g| (N).
    pub normal_force: f64,
    /// Sum of the closed slaves' tributary areas (mm²).
    pub area: f64,
    /// Number of closed slaves.
    pub closed: usize,
}

/// Largest principal logarithmic strain over an element set (element-mean C).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SetStrain {
    /// Set name.
    pub name: String,
    /// max over elements of ½ ln λ²_max.
    pub max_principal_log_strain: f64,
    /// max over elements of the largest absolute principal log strain, max_i |½ ln λ²_i| (compression counts).
    pub max_abs_principal_log_strain: f64,
    /// 99th percentile (nearest rank) over the set's elements of the largest absolute principal log strain.
    pub p99_abs_principal_log_strain: f64,
}

impl SetStrain {
    /// The strain measures of a set whose elements have largest principal log strains `max` and largest
    /// absolute principal log strains `abs` (same order).
    pub fn of(name: &str, max: &[f64], abs: &[f64]) -> SetStrain {
        let mut sorted = abs.to_vec();
        sorted.sort_by(f64::total_cmp);
        SetStrain {
            name: name.to_string(),
            max_principal_log_strain: max.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            max_abs_principal_log_strain: sorted.last().copied().unwrap_or(f64::NEG_INFINITY),
            p99_abs_principal_log_strain: nearest_rank(&sorted, 0.99),
        }
    }
}

/// The `q` quantile (0 < q ≤ 1) of ascending `sorted` values by nearest rank: the value of rank ⌈q n⌉; −∞ when
/// empty.
pub fn nearest_rank(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NEG_INFINITY;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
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
    /// Closed slaves, force and area per contact pair.
    pub contacts: Vec<ContactResult>,
}

/// A step solved with viscous stabilisation (`*STATIC, STABILIZE`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct StabilisedStep {
    /// 1-based step.
    pub step: usize,
    /// The damping factor c (1/time) calibrated on the first increment.
    pub factor: f64,
    /// Energy the dashpots dissipated over the step (N·mm).
    pub dissipated: f64,
    /// Change of the elements' strain energy over the step (N·mm).
    pub strain_energy: f64,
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
    pub linear: Vec<crate::linalg::SolveStats>,
    /// Nodal temperatures per converged increment (only with `keep_fields`).
    #[serde(skip)]
    pub temperatures: Vec<Vec<f64>>,
    /// The steps solved with viscous stabilisation, with the energy their damping dissipated.
    pub stabilised: Vec<StabilisedStep>,
}
