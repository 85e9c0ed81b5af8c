//! Static implicit Newton solver (total Lagrangian) with line search and automatic cutbacks.
//!
//! The pieces, in the order a solve meets them: [`prepare`] (fixed data of the model), `state` (the step's
//! drivers and their imposition), `system` (equation numbering and sparsity), `assemble` (the residual and
//! tangent from the `terms`, one file per term), `predict` (the start of an increment), `newton` (Newton
//! iterations and the line search) and `increments` (increment control and cutbacks, the recorded results).
//! The types they share are defined here.

mod assemble;
mod increments;
mod newton;
mod predict;
mod prepare;
mod state;
mod system;
mod terms;

use crate::fe::element::Precomputed;
use crate::fe::element::MAX_NODES;
use crate::fe::error::FeError;
use crate::fe::model::{ConcentratedLoad, Dof, Element, FeModel, Prescribed, Temperature};
use crate::fe::results::Solution;
use crate::linalg::Pattern;
use std::collections::BTreeMap;
use std::sync::Mutex;

use assemble::assemble as assemble_system;
use increments::{run_step, Clock};
use prepare::prepare;
use state::{drivers, positions};
use system::system;

/// Tuning of the nonlinear solution.
#[derive(Clone, Debug)]
pub struct SolverOptions {
    /// Newton iterations per increment before a cutback.
    pub max_iterations: usize,
    /// Relative force tolerance (residual norm / reference force norm).
    pub force_tol: f64,
    /// Relative cavity volume tolerance (|V − V_target| / V_reference).
    pub volume_tol: f64,
    /// Cutback factor on a failed increment.
    pub cutback: f64,
    /// Backtracking line search.
    pub line_search: bool,
    /// Keep the displacement field of every converged increment in the solution.
    pub keep_fields: bool,
    /// Tie penalty stiffness (N/mm); 0 chooses 1000 × (largest shear modulus) × (mean element size).
    pub tie_penalty: f64,
    /// Modified Newton: reuse the last factorisation while it contracts the error at least 4× per iteration
    /// (refactorise otherwise); the convergence test is unchanged. Off by default: on near-incompressible solids the
    /// stale tangent contracts too slowly to pay for the factorisations it saves (docs/dev/benchmarking.md).
    pub reuse_factorisation: bool,
    /// Threads for the element loop; 0 = min(2, available cores).
    pub threads: usize,
    /// Threads for the sparse factorisation (faer/rayon); 1 = sequential; 0 = auto: sequential below 20,000 free
    /// DOFs (rayon's workers spin when the cores are busy, which costs more than a small factor gains), two above.
    pub factor_threads: usize,
    /// Fill-reducing ordering of the sparse LDLᵀ.
    pub ordering: Ordering,
    /// Free DOFs from which a Newton correction is first solved by GMRES preconditioned with the last LDLᵀ
    /// factorisation (of an earlier tangent) to the same residual as a direct solve, refactorising only when it
    /// does not converge within about one factorisation's time; 0 = always factorise.
    pub krylov_min_dofs: usize,
    /// Eliminate C3D8I's incompatible modes inside each element (static condensation, [`crate::fe::condense`])
    /// instead of carrying them as global unknowns; the Newton iterates are the same.
    pub condense_modes: bool,
    /// Solve Newton corrections by GMRES only as accurately as the nonlinear convergence needs (inexact Newton).
    pub inexact_newton: bool,
    /// Solve a Newton correction again with the open contact slaves it would press into their facets linearised
    /// as closed (an active-set prediction; see `relinearise_closures`).
    pub contact_active_set: bool,
    /// Start an increment that moves no prescribed displacement from the last two converged increments'
    /// displacements extrapolated linearly (when that lowers the starting residual).
    pub extrapolate: bool,
}

/// Fill-reducing ordering of the stiffness factorisation (the solution is the same to round-off).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ordering {
    /// From 500 elements on, METIS, geometric nested dissection or AMD, whichever fills the factor least; AMD below.
    #[default]
    Auto,
    /// Approximate minimum degree (faer's).
    Amd,
    /// Geometric nested dissection of the mesh nodes ([`crate::linalg::nested_dissection`]).
    NestedDissection,
    /// METIS's multilevel nested dissection of the mesh's node graph ([`crate::linalg::metis_order`]).
    Metis,
}

/// What the solver reports after each increment attempt (see [`solve_with`]).
#[derive(Clone, Debug)]
pub struct Progress<'a> {
    /// 1-based step.
    pub step: usize,
    /// Number of steps.
    pub steps: usize,
    /// Step name.
    pub step_name: &'a str,
    /// Converged increments so far in this step.
    pub increment: usize,
    /// Step time reached.
    pub time: f64,
    /// Step duration.
    pub duration: f64,
    /// Total time reached.
    pub total_time: f64,
    /// Sum of all step durations.
    pub total_duration: f64,
    /// Newton iterations of this attempt.
    pub iterations: usize,
    /// The attempt failed and the increment is being cut back.
    pub cutback: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iterations: 20,
            force_tol: 1e-5,
            volume_tol: 1e-9,
            cutback: 0.25,
            line_search: true,
            keep_fields: false,
            tie_penalty: 0.0,
            reuse_factorisation: false,
            threads: 0,
            factor_threads: 0,
            ordering: Ordering::Auto,
            krylov_min_dofs: 10_000,
            condense_modes: true,
            inexact_newton: true,
            contact_active_set: true,
            extrapolate: true,
        }
    }
}

const NONE: usize = usize::MAX;

/// Free DOFs from which `factor_threads: 0` factorises on two threads.
const AUTO_FACTOR_THREADS_DOFS: usize = 20_000;

/// Fixed data of a model prepared for solving.
struct Prepared<'a> {
    model: &'a FeModel,
    pre: Vec<Precomputed>,
    rigid_of: Vec<usize>,
    tie_k: f64,
    /// Reference cavity volumes.
    v_ref: Vec<f64>,
    /// Floor of the force tolerance (N).
    f_floor: f64,
    /// Element tangents are not symmetric (CalculiX's thermal rule on an expanding material).
    unsymmetric: bool,
    /// Per contact pair and slave: the master triangles within reach of it (searched in the reference state).
    contact_near: Vec<Vec<Vec<usize>>>,
    /// Per contact pair and master triangle: which of its edges another master triangle shares (the rest are
    /// the surface's rim).
    contact_shared: Vec<Vec<[bool; 3]>>,
    /// Per node: its share of the elements' reference volume (the unit-density lumped mass the viscous
    /// stabilisation scales with).
    node_volume: Vec<f64>,
    /// Condensed C3D8I elements before each element (length elements + 1): element e is condensed when
    /// `cond_prefix[e + 1] > cond_prefix[e]`, and its recovery data sits at ordinal `cond_prefix[e]`.
    cond_prefix: Vec<usize>,
    /// The DOFs of condensed incompatible modes (not global unknowns; their residual still counts).
    mode_dofs: Vec<usize>,
    /// Rigid translations freed by a concentrated load somewhere in the analysis: (body, global unit direction).
    free_dirs: Vec<(usize, [f64; 3])>,
    /// Per rigid body: its indices into `free_dirs`.
    body_dirs: Vec<Vec<usize>>,
}

impl Prepared<'_> {
    /// Ordinal of element `e` among the condensed ones, if it is condensed.
    fn condensed(&self, e: usize) -> Option<usize> {
        (self.cond_prefix[e + 1] > self.cond_prefix[e]).then_some(self.cond_prefix[e])
    }
}

/// Mutable solution state.
#[derive(Clone, Default)]
struct State {
    u: Vec<f64>,
    p: Vec<f64>,
    rp: Vec<[f64; 6]>,
    temp: Vec<f64>,
    /// Magnitude of each of the step's pressure loads at the current time.
    pressure: Vec<f64>,
    /// Translation of each free rigid direction (`Prepared::free_dirs`), on top of the prescribed one.
    rig: Vec<f64>,
    /// Applied force along each free rigid direction at the current time.
    load_rig: Vec<f64>,
    /// Applied nodal forces at the current time: (global DOF, value).
    load_node: Vec<(usize, f64)>,
}

/// What a concentrated load is keyed by between steps: a node DOF or a free rigid direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum LoadKey {
    Node(usize),
    Rigid(usize),
}

/// Per-step drivers.
struct Drivers {
    /// (dof, start value, prescription).
    prescribed: Vec<(Dof, f64, Prescribed)>,
    /// Per cavity: Some((V_start, V_end)) if volume-controlled, else None.
    vol_ctrl: Vec<Option<(f64, f64)>>,
    /// Per cavity: (p_start, p_end) when pressure-controlled.
    p_ctrl: Vec<Option<(f64, f64)>>,
    /// (node, step-start temperature, prescription) of the temperatures this step prescribes.
    temps: Vec<(usize, f64, Temperature)>,
    /// (key, step-start value, load) of every concentrated load acting in this step.
    loads: Vec<(LoadKey, f64, ConcentratedLoad)>,
}

/// Equation numbering and sparsity for one step.
struct System {
    eq: Vec<usize>,
    /// Equation index of each cavity's multiplier (NONE if pressure-controlled).
    p_eq: Vec<usize>,
    pattern: Pattern,
    /// Per element: slot in the value array of each local (row, col), NONE if either DOF is not free.
    slots: Vec<Vec<usize>>,
    /// Threads of the element loop.
    threads: usize,
    /// Spare value / residual buffers (large: reused rather than reallocated every assembly).
    pool: Mutex<Vec<Vec<f64>>>,
    /// Assemblies of this step and their wall time (logged to target `kdfem::profile` at debug level).
    assembly: Mutex<(usize, f64)>,
    /// Per contact pair and slave: the master triangle it holds through the increment (see
    /// `terms::contact::hold_facets`); empty until the first increment sets them.
    contact_facets: Vec<Vec<Option<usize>>>,
    /// Per contact pair and master triangle: its corner normals at the start of the increment (the smoothed
    /// master surface); empty until the first increment sets them.
    contact_normals: Vec<Vec<crate::fe::contact::CornerNormals>>,
    /// The step's viscous stabilisation, once calibrated (`terms::damping`).
    damping: terms::damping::Damping,
    /// Free rigid directions of this step: (index into `Prepared::free_dirs`, equation).
    rig_eq: Vec<(usize, usize)>,
    /// Per node DOF of a body with a free direction: the (equation, coefficient) of each free direction it
    /// follows, u_g = … + Σ c s; empty when no direction is free.
    rig_map: Vec<Vec<(usize, f64)>>,
    /// Per entry of `rig_eq`: the node DOFs that follow it and their coefficients.
    rig_slaves: Vec<Vec<(usize, f64)>>,
    /// Per element (empty when no direction is free): the tangent entries that reach a free rigid direction,
    /// (local row, local column, coefficient, value slot).
    extra: Vec<Vec<(u32, u32, f64, usize)>>,
}

impl System {
    /// Calls `f(equation, coefficient)` for each unknown node DOF `g` moves with: its own equation, or the
    /// free rigid directions of its body.
    fn targets(&self, g: usize, f: impl FnMut(usize, f64)) {
        targets_of(&self.eq, &self.rig_map, g, f)
    }

    /// Adds `v` at node DOFs (gr, gc) of the tangent, through the free rigid directions where they lead.
    fn add(&self, values: &mut [f64], gr: usize, gc: usize, v: f64) {
        let (er, ec) = (self.eq[gr], self.eq[gc]);
        if er != NONE && ec != NONE {
            if let Some(sl) = self.pattern.slot(er, ec) {
                values[sl] += v;
            }
            return;
        }
        if self.rig_map.is_empty() {
            return;
        }
        self.targets(gr, |r, cr| {
            self.targets(gc, |c, cc| {
                if let Some(sl) = self.pattern.slot(r, c) {
                    values[sl] += cr * cc * v;
                }
            })
        });
    }

    /// Residuals of the free rigid directions, Σ c (r_g + rs_g) − F, from the node residual `r`.
    fn rigid_residuals(&self, r: &[f64], a: &Assembled) -> Vec<f64> {
        self.rig_slaves
            .iter()
            .zip(&a.rig_load)
            .map(|(list, f)| {
                list.iter().map(|&(g, c)| c * (r[g] + a.rs.get(g).copied().unwrap_or(0.0))).sum::<f64>() - f
            })
            .collect()
    }

    /// A zeroed buffer of length `n`.
    fn take(&self, n: usize) -> Vec<f64> {
        let mut v = self.pool.lock().ok().and_then(|mut p| p.pop()).unwrap_or_default();
        v.clear();
        v.resize(n, 0.0);
        v
    }

    fn give(&self, v: Vec<f64>) {
        if let Ok(mut p) = self.pool.lock() {
            if p.len() < 8 {
                p.push(v);
            }
        }
    }

    fn recycle(&self, a: Assembled) {
        self.give(a.r);
        self.give(a.values);
        self.give(a.rs);
        self.give(a.recovery);
    }
}

struct Assembled {
    r: Vec<f64>,
    /// Condensation's correction of the corner residuals, −K_ci K_ii⁻¹ r_i (empty without condensed elements).
    rs: Vec<f64>,
    /// Per condensed element: [`condense::RECOVERY`] values to recover its modes from a corner increment.
    recovery: Vec<f64>,
    rv: Vec<f64>,
    values: Vec<f64>,
    /// `values` hold the elements' tangent (false: an [`Assembly::Residual`]).
    tangent: bool,
    f_ref: f64,
    c_mean: Vec<[f64; 6]>,
    /// Applied force of each free rigid direction of the step (`System::rig_eq` order).
    rig_load: Vec<f64>,
}

/// What an assembly computes besides the residual.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Assembly {
    /// The tangent values too.
    Full,
    /// The residual only: a line-search trial or a comparison state (most are never factorised, and the element
    /// tangent is two thirds of an element's cost); condensed elements still form their tangent, which their
    /// residual needs.
    Residual,
}

/// Calls `f(equation, coefficient)` for each unknown node DOF `g` moves with under the numbering `eq` and the
/// free rigid directions `rig_map` (see [`System::targets`]).
fn targets_of(eq: &[usize], rig_map: &[Vec<(usize, f64)>], g: usize, mut f: impl FnMut(usize, f64)) {
    if eq[g] != NONE {
        f(eq[g], 1.0);
    } else if let Some(list) = rig_map.get(g) {
        list.iter().for_each(|&(e, c)| f(e, c));
    }
}

/// Solve every step of `model`.
pub fn solve(model: &FeModel, opts: &SolverOptions) -> Result<Solution, FeError> {
    solve_with(model, opts, &mut |_| {})
}

/// [`solve`], calling `progress` after every increment attempt (a progress bar, a log).
pub fn solve_with(
    model: &FeModel,
    opts: &SolverOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Solution, FeError> {
    match solve_partial(model, opts, progress) {
        (sol, None) => Ok(sol),
        (_, Some(e)) => Err(e),
    }
}

/// [`solve_with`] that keeps what converged: the solution up to the last converged increment (its
/// displacements those of that increment), and the error that stopped the solve, if one did.
pub fn solve_partial(
    model: &FeModel,
    opts: &SolverOptions,
    progress: &mut dyn FnMut(&Progress),
) -> (Solution, Option<FeError>) {
    let mut sol = Solution::default();
    let mut st = State::default();
    let err = solve_into(model, opts, progress, &mut sol, &mut st).err();
    sol.displacements = st.u.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    (sol, err)
}

/// The solve, filling `sol` increment by increment and leaving `st` at the last converged state.
fn solve_into(
    model: &FeModel,
    opts: &SolverOptions,
    progress: &mut dyn FnMut(&Progress),
    sol: &mut Solution,
    st: &mut State,
) -> Result<(), FeError> {
    let threads = if opts.threads > 0 {
        opts.threads
    } else {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(2)
    };
    let ft = opts.factor_threads;
    crate::linalg::set_global_threads(ft);
    let prep = prepare(model, opts)?;
    let nn = model.nodes.len();
    *st = State {
        u: vec![0.0; 3 * nn],
        p: vec![0.0; model.cavities.len()],
        rp: vec![[0.0; 6]; model.rigid_bodies.len()],
        temp: if model.initial_temperatures.len() == nn { model.initial_temperatures.clone() } else { vec![0.0; nn] },
        pressure: Vec::new(),
        rig: vec![0.0; prep.free_dirs.len()],
        load_rig: vec![0.0; prep.free_dirs.len()],
        load_node: Vec::new(),
    };
    let mut active: BTreeMap<Dof, Prescribed> = BTreeMap::new();
    let mut active_loads: BTreeMap<LoadKey, ConcentratedLoad> = BTreeMap::new();
    let mut total_time = 0.0;
    let total_duration: f64 = model.steps.iter().map(|s| s.duration).sum();
    let mut previous: Option<Pattern> = None;
    for (si, step) in model.steps.iter().enumerate() {
        let held_by: Vec<[f64; 3]> =
            sol.increments.last().map(|i| i.reactions.iter().map(|r| r.force).collect()).unwrap_or_default();
        let drivers = drivers(&prep, step, st, &mut active, &mut active_loads, &held_by)?;
        let mut sys = system(&prep, &drivers, &active, threads, opts)?;
        if let Some(old) = previous.take() {
            sys.pattern.adopt(old);
        }
        let clock = Clock { total0: total_time, total_duration, steps: model.steps.len() };
        let sys = run_step(&prep, opts, si, step, &drivers, sys, st, sol, &clock, progress)?;
        if log::log_enabled!(target: "kdfem::profile", log::Level::Debug) {
            let a = sys.assembly.lock().map(|g| *g).unwrap_or((0, 0.0));
            log::debug!(
                target: "kdfem::profile",
                "step {}: {} DOFs, nnz {}, {} threads; {} assemblies {:.2} s; {:?}",
                si + 1,
                sys.pattern.dim(),
                sys.pattern.nnz(),
                threads,
                a.0,
                a.1,
                sys.pattern.stats
            );
        }
        sol.linear.push(sys.pattern.stats);
        previous = Some(sys.pattern);
        total_time += step.duration;
    }
    Ok(())
}

/// Element `e`'s reference geometry (shape derivatives, weights, volume), to evaluate it at many states.
pub(crate) fn precompute_element(model: &FeModel, e: usize) -> Option<crate::fe::element::Precomputed> {
    let el = model.elements.get(e)?;
    let x0: Vec<[f64; 3]> = el.nodes.iter().map(|&n| model.nodes[n]).collect();
    crate::fe::element::precompute(el.kind, &x0)
}

/// Element `e`'s response (no tangent) at nodal displacements `u` and temperatures `temp` into `out`, with its
/// reference geometry `pre` ([`precompute_element`]); `None` for an element that cannot be evaluated (unknown
/// material, inverted).
pub(crate) fn respond_at(
    model: &FeModel,
    (e, pre): (usize, &crate::fe::element::Precomputed),
    (u, temp): (&[[f64; 3]], &[f64]),
    out: &mut crate::fe::element::ElementResponse,
) -> Option<()> {
    use crate::fe::element;
    let el = model.elements.get(e)?;
    let mat = model.materials.get(el.material)?;
    let x: Vec<[f64; 3]> = el
        .nodes
        .iter()
        .map(|&n| {
            let d = u.get(n).copied().unwrap_or([0.0; 3]);
            [model.nodes[n][0] + d[0], model.nodes[n][1] + d[1], model.nodes[n][2] + d[2]]
        })
        .collect();
    let mut eps = [0.0; element::MAX_NODES];
    let k = thermal_strains(model, el, temp, &mut eps);
    let th = element::Thermal { strain: &eps[..k], rule: model.thermal_rule };
    element::respond_into(pre, &x, mat, &el.directions, th, false, out)
}

/// Nodal thermal strains α(T − T₀) of element `e` into `out`; returns how many were written (0: no expansion).
pub(crate) fn thermal_strains(m: &FeModel, e: &Element, temp: &[f64], out: &mut [f64; MAX_NODES]) -> usize {
    let alpha = m.expansion.get(e.material).copied().unwrap_or(0.0);
    if alpha == 0.0 || temp.len() != m.nodes.len() {
        return 0;
    }
    for (k, &g) in e.nodes.iter().enumerate() {
        let t0 = m.initial_temperatures.get(g).copied().unwrap_or(0.0);
        out[k] = alpha * (temp[g] - t0);
    }
    e.nodes.len()
}

/// Largest principal logarithmic strain ½ ln(λ²_max) of a (mean) right Cauchy-Green tensor.
pub fn max_log_strain(c: &[f64; 6]) -> f64 {
    log_strain_extremes(c).0
}

/// Largest principal logarithmic strain ½ ln(λ²_max) and largest absolute one max_i |½ ln λ²_i| of a (mean)
/// right Cauchy-Green tensor, from one eigen-decomposition.
pub(crate) fn log_strain_extremes(c: &[f64; 6]) -> (f64, f64) {
    let m = nalgebra::Matrix3::new(c[0], c[3], c[5], c[3], c[1], c[4], c[5], c[4], c[2]);
    let e = m.symmetric_eigenvalues();
    let eps = |l: f64| 0.5 * l.max(1e-300).ln();
    (eps(e.max()), eps(e.max()).abs().max(eps(e.min()).abs()))
}
