//! Static implicit Newton solver (total Lagrangian) with line search and automatic cutbacks.

use crate::fe::cavity;
use crate::fe::condense::{self, CORNERS, RECOVERY};
use crate::fe::contact::closest_on_triangle;
use crate::fe::contact::{contact_point, nearest, plane_gap};
use crate::fe::element::{self, ElementKind, Precomputed, MAX_NODES};
use crate::fe::error::FeError;
use crate::fe::model::{
    CavityMode, ConcentratedLoad, Dof, Element, FeModel, LoadTarget, Prescribed, Step, Temperature, ThermalRule,
};
use crate::fe::results::{CavityResult, IncrementResult, RigidReaction, SetStrain, Solution};
use crate::kinematics::rotvec_to_matrix;
use crate::linalg::{LinalgError, Pattern, SolveParams};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::sync::Mutex;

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
    /// (refactorise otherwise); the convergence test is unchanged. Off by default: on the near-incompressible
    /// benchmark block the stale tangent contracted too slowly (3× the iterations for 8 % fewer factorisations).
    pub reuse_factorisation: bool,
    /// Threads for the element loop; 0 = min(2, available cores).
    pub threads: usize,
    /// Threads for the sparse factorisation (faer/rayon); 1 = sequential; 0 = auto: sequential below 20,000 free
    /// DOFs (faster on the shared 2-core machine, rayon's workers spin when the cores are busy), two threads above.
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
#[derive(Clone)]
struct State {
    u: Vec<f64>,
    p: Vec<f64>,
    rp: Vec<[f64; 6]>,
    temp: Vec<f64>,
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
    /// Assemblies of this step and their wall time (reported with `FE_PROFILE=1`).
    assembly: Mutex<(usize, f64)>,
    /// Per contact pair and slave: the master triangle nearest to it at the start of the increment (see
    /// [`contact_point`]); empty until the first increment sets them.
    contact_facets: Vec<Vec<Option<usize>>>,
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
    fn targets(&self, g: usize, mut f: impl FnMut(usize, f64)) {
        let e = self.eq[g];
        if e != NONE {
            f(e, 1.0);
        } else if let Some(list) = self.rig_map.get(g) {
            list.iter().for_each(|&(e, c)| f(e, c));
        }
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
    let threads = if opts.threads > 0 {
        opts.threads
    } else {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(2)
    };
    let ft = opts.factor_threads;
    crate::linalg::set_global_threads(ft);
    let prep = prepare(model, opts)?;
    let nn = model.nodes.len();
    let mut st = State {
        u: vec![0.0; 3 * nn],
        p: vec![0.0; model.cavities.len()],
        rp: vec![[0.0; 6]; model.rigid_bodies.len()],
        temp: if model.initial_temperatures.len() == nn { model.initial_temperatures.clone() } else { vec![0.0; nn] },
        rig: vec![0.0; prep.free_dirs.len()],
        load_rig: vec![0.0; prep.free_dirs.len()],
        load_node: Vec::new(),
    };
    let mut active: BTreeMap<Dof, Prescribed> = BTreeMap::new();
    let mut active_loads: BTreeMap<LoadKey, ConcentratedLoad> = BTreeMap::new();
    let mut sol = Solution::default();
    let mut total_time = 0.0;
    let total_duration: f64 = model.steps.iter().map(|s| s.duration).sum();
    let mut previous: Option<Pattern> = None;
    for (si, step) in model.steps.iter().enumerate() {
        let held_by: Vec<[f64; 3]> =
            sol.increments.last().map(|i| i.reactions.iter().map(|r| r.force).collect()).unwrap_or_default();
        let drivers = drivers(&prep, step, &st, &mut active, &mut active_loads, &held_by)?;
        let mut sys = system(&prep, &drivers, &active, threads, opts)?;
        if let Some(old) = previous.take() {
            sys.pattern.adopt(old);
        }
        let clock = Clock { total0: total_time, total_duration, steps: model.steps.len() };
        let sys = run_step(&prep, opts, si, step, &drivers, sys, &mut st, &mut sol, &clock, progress)?;
        if std::env::var_os("FE_PROFILE").is_some() {
            let a = sys.assembly.lock().map(|g| *g).unwrap_or((0, 0.0));
            eprintln!(
                "FE_PROFILE step {}: {} DOFs, nnz {}, {} threads; {} assemblies {:.2} s; {:?}",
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
    sol.displacements = st.u.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok(sol)
}

fn prepare<'a>(model: &'a FeModel, opts: &SolverOptions) -> Result<Prepared<'a>, FeError> {
    let nn = model.nodes.len();
    let bad = |m: String| FeError::Model(m);
    let mut pre = Vec::with_capacity(model.elements.len());
    let mut size = 0.0;
    for e in &model.elements {
        if e.nodes.len() != e.kind.nodes() {
            return Err(bad(format!(
                "element {}: {:?} needs {} nodes, has {}",
                e.label,
                e.kind,
                e.kind.nodes(),
                e.nodes.len()
            )));
        }
        if e.material >= model.materials.len() {
            return Err(bad(format!("element {}: material index {} out of range", e.label, e.material)));
        }
        let mut x0 = Vec::with_capacity(e.nodes.len());
        for &n in &e.nodes {
            x0.push(
                *model.nodes.get(n).ok_or_else(|| bad(format!("element {}: node index {n} out of range", e.label)))?,
            );
        }
        let p = element::precompute(e.kind, &x0).ok_or_else(|| {
            bad(format!("element {}: inverted or degenerate in the reference configuration", e.label))
        })?;
        size += p.v0.cbrt();
        pre.push(p);
    }
    let mut rigid_of = vec![NONE; nn];
    for (b, body) in model.rigid_bodies.iter().enumerate() {
        for &n in &body.nodes {
            let slot =
                rigid_of.get_mut(n).ok_or_else(|| bad(format!("rigid body {}: node {n} out of range", body.name)))?;
            if *slot != NONE && *slot != b {
                return Err(bad(format!("node {} belongs to two rigid bodies", model.node_label(n))));
            }
            *slot = b;
        }
    }
    for c in &model.cavities {
        if c.triangles.iter().flatten().any(|&n| n >= nn) {
            return Err(bad(format!("cavity {}: node index out of range", c.name)));
        }
    }
    for t in &model.ties {
        if t.slave >= nn || t.masters.iter().any(|m| m.0 >= nn) {
            return Err(bad("tie: node index out of range".into()));
        }
    }
    let mean_size = if model.elements.is_empty() { 1.0 } else { size / model.elements.len() as f64 };
    let mu_max = model.materials.iter().map(|m| m.shear_modulus().abs()).fold(0.0, f64::max).max(1e-12);
    let tie_k = if opts.tie_penalty > 0.0 { opts.tie_penalty } else { 1e3 * mu_max * mean_size };
    let v_ref = model.cavities.iter().map(|c| cavity::volume(&model.nodes, &c.triangles)).collect();
    let f_floor = 1e-12 * mu_max * mean_size * mean_size * (nn.max(1) as f64).sqrt();
    let unsymmetric = model.thermal_rule == ThermalRule::Ccx && model.expansion.iter().any(|a| *a != 0.0);
    let mut contact_near = Vec::with_capacity(model.contacts.len());
    for c in &model.contacts {
        if c.slaves.iter().any(|s| s.0 >= nn) || c.master.iter().flatten().any(|&n| n >= nn) {
            return Err(bad(format!("contact {}: node index out of range", c.name)));
        }
        // A slave can only meet master faces within a few element sizes of where it starts (the motions
        // here are a few mm); the sparsity pattern couples it with those faces' nodes.
        let reach = 3.0 * mean_size;
        let near = c
            .slaves
            .iter()
            .map(|&(s, _)| {
                let p = &model.nodes[s];
                (0..c.master.len())
                    .filter(|&t| {
                        let [a, b, q] = c.master[t];
                        !c.master[t].contains(&s)
                            && closest_on_triangle(p, &model.nodes[a], &model.nodes[b], &model.nodes[q]).1 <= reach
                    })
                    .collect()
            })
            .collect();
        contact_near.push(near);
    }
    let (cond_prefix, mode_dofs) = condensable(model, opts.condense_modes);
    let (free_dirs, body_dirs) = free_directions(model)?;
    Ok(Prepared {
        model,
        pre,
        rigid_of,
        tie_k,
        v_ref,
        f_floor,
        unsymmetric,
        contact_near,
        cond_prefix,
        mode_dofs,
        free_dirs,
        body_dirs,
    })
}

/// The rigid translations some step loads (each distinct body and direction once), and each body's share.
#[allow(clippy::type_complexity)]
fn free_directions(model: &FeModel) -> Result<(Vec<(usize, [f64; 3])>, Vec<Vec<usize>>), FeError> {
    let mut dirs: Vec<(usize, [f64; 3])> = Vec::new();
    for step in &model.steps {
        for l in &step.loads {
            if let LoadTarget::Rigid { body, direction } = l.target {
                if body >= model.rigid_bodies.len() {
                    return Err(FeError::Model(format!("step {}: load on rigid body {body} out of range", step.name)));
                }
                let d = unit(&direction).ok_or_else(|| {
                    FeError::Model(format!("step {}: load on rigid body {body} has no direction", step.name))
                })?;
                if !dirs.iter().any(|(b, e)| *b == body && same_direction(e, &d)) {
                    dirs.push((body, d));
                }
            }
        }
    }
    let mut per_body = vec![Vec::new(); model.rigid_bodies.len()];
    for (k, (b, _)) in dirs.iter().enumerate() {
        per_body[*b].push(k);
    }
    Ok((dirs, per_body))
}

fn unit(v: &[f64; 3]) -> Option<[f64; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n > 0.0 && n.is_finite()).then(|| [v[0] / n, v[1] / n, v[2] / n])
}

fn same_direction(a: &[f64; 3], b: &[f64; 3]) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= 1e-9)
}

/// Index into `Prepared::free_dirs` of a rigid load's direction.
fn free_dir_of(prep: &Prepared, body: usize, direction: &[f64; 3]) -> Option<usize> {
    let d = unit(direction)?;
    prep.body_dirs.get(body)?.iter().copied().find(|&k| same_direction(&prep.free_dirs[k].1, &d))
}

/// Which C3D8I elements have their modes condensed: those whose internal nodes belong to no other element,
/// constraint or load and are never prescribed (always, for the adapter's); returns the prefix counts and the
/// modes' DOFs.
fn condensable(model: &FeModel, enabled: bool) -> (Vec<usize>, Vec<usize>) {
    let ne = model.elements.len();
    let mut uses = vec![0usize; model.nodes.len()];
    for e in &model.elements {
        e.nodes.iter().for_each(|&n| uses[n] += 1);
    }
    // Nodes that prescriptions, rigid bodies, ties, contacts, cavities or pressure loads also reach are not
    // the element's own (prescribed nodes are range-checked later, in `drivers`).
    let mut elsewhere: Vec<usize> = Vec::new();
    for s in &model.steps {
        elsewhere.extend(s.prescribed.iter().filter_map(|p| match p.dof {
            Dof::Node { node, .. } => Some(node),
            Dof::Rigid { .. } => None,
        }));
    }
    for b in &model.rigid_bodies {
        elsewhere.extend(&b.nodes);
    }
    for t in &model.ties {
        elsewhere.push(t.slave);
        elsewhere.extend(t.masters.iter().map(|m| m.0));
    }
    for c in &model.contacts {
        elsewhere.extend(c.slaves.iter().map(|s| s.0));
        elsewhere.extend(c.master.iter().flatten());
    }
    for c in &model.cavities {
        elsewhere.extend(c.triangles.iter().flatten());
    }
    for s in &model.steps {
        elsewhere.extend(s.pressures.iter().flat_map(|p| p.faces.iter().flatten()));
    }
    let mut shared = vec![false; model.nodes.len()];
    for n in elsewhere {
        if let Some(f) = shared.get_mut(n) {
            *f = true;
        }
    }
    let mut prefix = Vec::with_capacity(ne + 1);
    let mut dofs = Vec::new();
    prefix.push(0);
    for e in &model.elements {
        let modes = &e.nodes[e.kind.geometry_nodes().min(e.nodes.len())..];
        let ok = enabled
            && e.kind == ElementKind::Hex8I
            && modes.len() == 3
            && modes.iter().all(|&n| uses[n] == 1 && !shared[n]);
        if ok {
            dofs.extend(modes.iter().flat_map(|&n| (0..3).map(move |i| 3 * n + i)));
        }
        prefix.push(prefix.last().copied().unwrap_or(0) + usize::from(ok));
    }
    (prefix, dofs)
}

fn current_value(st: &State, dof: Dof) -> f64 {
    match dof {
        Dof::Node { node, dir } => st.u[3 * node + dir],
        Dof::Rigid { body, dof } => st.rp[body][dof],
    }
}

fn drivers(
    prep: &Prepared,
    step: &Step,
    st: &State,
    active: &mut BTreeMap<Dof, Prescribed>,
    active_loads: &mut BTreeMap<LoadKey, ConcentratedLoad>,
    held_by: &[[f64; 3]],
) -> Result<Drivers, FeError> {
    let m = prep.model;
    let mut prescribed = Vec::new();
    for p in &step.prescribed {
        let ok = match p.dof {
            Dof::Node { node, dir } => node < m.nodes.len() && dir < 3,
            Dof::Rigid { body, dof } => body < m.rigid_bodies.len() && dof < 6,
        };
        if !ok {
            return Err(FeError::Model(format!("step {}: prescribed {:?} is out of range", step.name, p.dof)));
        }
        active.insert(p.dof, p.clone());
    }
    for (dof, p) in active.iter() {
        let start = current_value(st, *dof);
        // A prescription carried over from an earlier step holds its value (no amplitude, no ramp).
        let carried = !step.prescribed.iter().any(|q| q.dof == *dof);
        let q = if carried { Prescribed { dof: *dof, value: start, amplitude: None } } else { p.clone() };
        prescribed.push((*dof, start, q));
    }
    let v_now: Vec<f64> = (0..m.cavities.len()).map(|c| cavity_volume(prep, st, c)).collect();
    let mut vol_ctrl: Vec<Option<(f64, f64)>> = v_now.iter().map(|&v| Some((v, v))).collect();
    let mut p_ctrl = vec![None; m.cavities.len()];
    for c in &step.cavities {
        let i = c.cavity;
        if i >= m.cavities.len() {
            return Err(FeError::Model(format!("step {}: cavity index {i} out of range", step.name)));
        }
        match c.mode {
            CavityMode::Volume(v) => vol_ctrl[i] = Some((v_now[i], v)),
            CavityMode::VolumeRatio(r) => vol_ctrl[i] = Some((v_now[i], r * prep.v_ref[i])),
            CavityMode::HoldMass => vol_ctrl[i] = Some((v_now[i], v_now[i])),
            CavityMode::Pressure(p) => {
                vol_ctrl[i] = None;
                p_ctrl[i] = Some((st.p[i], p));
            }
        }
    }
    let mut temps = Vec::with_capacity(step.temperatures.len());
    for t in &step.temperatures {
        let start = *st
            .temp
            .get(t.node)
            .ok_or_else(|| FeError::Model(format!("step {}: temperature node out of range", step.name)))?;
        temps.push((t.node, start, t.clone()));
    }
    let nn = m.nodes.len();
    let was_loaded: Vec<LoadKey> = active_loads.keys().copied().collect();
    for l in &step.loads {
        let key = match l.target {
            LoadTarget::Node { node, dir } if node < nn && dir < 3 => {
                if prep.rigid_of[node] != NONE {
                    return Err(FeError::Model(format!(
                        "step {}: load on node {} of a rigid body (load its reference point)",
                        step.name,
                        m.node_label(node)
                    )));
                }
                LoadKey::Node(3 * node + dir)
            }
            LoadTarget::Node { .. } => {
                return Err(FeError::Model(format!("step {}: load on a node out of range", step.name)))
            }
            LoadTarget::Rigid { body, direction } => {
                LoadKey::Rigid(free_dir_of(prep, body, &direction).ok_or_else(|| {
                    FeError::Model(format!("step {}: load on rigid body {body} out of range", step.name))
                })?)
            }
        };
        active_loads.insert(key, l.clone());
    }
    // A rigid direction loaded for the first time was held until now: its load starts from the reaction that held
    // it, as ABAQUS ramps a released reaction down while the new load ramps up.
    let load_now = |key: LoadKey| match key {
        LoadKey::Node(g) => st.load_node.iter().find(|x| x.0 == g).map(|x| x.1).unwrap_or(0.0),
        LoadKey::Rigid(k) if was_loaded.contains(&key) => st.load_rig[k],
        LoadKey::Rigid(k) => {
            let (b, d) = prep.free_dirs[k];
            held_by.get(b).map(|f| (0..3).map(|i| f[i] * d[i]).sum()).unwrap_or(0.0)
        }
    };
    let loads = active_loads
        .iter()
        .map(|(&key, l)| {
            let start = load_now(key);
            // A load carried over from an earlier step holds its value.
            let carried = !step.loads.iter().any(|q| q.target == l.target);
            let l =
                if carried { ConcentratedLoad { target: l.target, value: start, amplitude: None } } else { l.clone() };
            (key, start, l)
        })
        .collect();
    Ok(Drivers { prescribed, vol_ctrl, p_ctrl, temps, loads })
}

fn cavity_volume(prep: &Prepared, st: &State, c: usize) -> f64 {
    let x = positions(prep.model, &st.u);
    cavity::volume(&x, &prep.model.cavities[c].triangles)
}

fn positions(m: &FeModel, u: &[f64]) -> Vec<[f64; 3]> {
    m.nodes.iter().enumerate().map(|(i, x)| [x[0] + u[3 * i], x[1] + u[3 * i + 1], x[2] + u[3 * i + 2]]).collect()
}

fn system(
    prep: &Prepared,
    d: &Drivers,
    _active: &BTreeMap<Dof, Prescribed>,
    threads: usize,
    opts: &SolverOptions,
) -> Result<System, FeError> {
    let (factor_threads, ordering) = (opts.factor_threads, opts.ordering);
    let m = prep.model;
    let nn = m.nodes.len();
    let mut fixed = vec![false; 3 * nn];
    for (n, &b) in prep.rigid_of.iter().enumerate() {
        if b != NONE {
            fixed[3 * n..3 * n + 3].iter_mut().for_each(|f| *f = true);
        }
    }
    for (dof, _, _) in &d.prescribed {
        if let Dof::Node { node, dir } = dof {
            fixed[3 * node + dir] = true;
        }
    }
    // Condensed modes are eliminated inside their element: not global unknowns.
    prep.mode_dofs.iter().for_each(|&g| fixed[g] = true);
    let mut eq = vec![NONE; 3 * nn];
    let mut n_free = 0;
    for (g, f) in fixed.iter().enumerate() {
        if !f {
            eq[g] = n_free;
            n_free += 1;
        }
    }
    // Loaded rigid directions follow the node DOFs: they are stiffness unknowns like them, not multipliers.
    let n_node_free = n_free;
    let mut rig_eq = Vec::new();
    let mut rig_map: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut rig_slaves = Vec::new();
    for (key, _, _) in &d.loads {
        if let LoadKey::Rigid(k) = *key {
            if rig_map.is_empty() {
                rig_map = vec![Vec::new(); 3 * nn];
            }
            let (b, dir) = prep.free_dirs[k];
            let mut list = Vec::new();
            for &node in &m.rigid_bodies[b].nodes {
                for (i, &c) in dir.iter().enumerate().filter(|(_, c)| **c != 0.0) {
                    rig_map[3 * node + i].push((n_free, c));
                    list.push((3 * node + i, c));
                }
            }
            rig_eq.push((k, n_free));
            rig_slaves.push(list);
            n_free += 1;
        }
    }
    let targets_of = |g: usize, out: &mut Vec<usize>| {
        if eq[g] != NONE {
            out.push(eq[g]);
        } else if let Some(l) = rig_map.get(g) {
            out.extend(l.iter().map(|x| x.0));
        }
    };
    let mut p_eq = vec![NONE; m.cavities.len()];
    let mut n = n_free;
    for (c, v) in d.vol_ctrl.iter().enumerate() {
        if v.is_some() {
            p_eq[c] = n;
            n += 1;
        }
    }
    let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut ts = Vec::new();
    let mut couple = |nodes: &[usize], cols: &mut Vec<Vec<usize>>| {
        ts.clear();
        for &a in nodes {
            for i in 0..3 {
                targets_of(3 * a + i, &mut ts);
            }
        }
        for &r in &ts {
            for &c in &ts {
                cols[c].push(r);
            }
        }
    };
    for e in &m.elements {
        couple(&e.nodes, &mut cols);
    }
    for t in &m.ties {
        let mut nodes = vec![t.slave];
        nodes.extend(t.masters.iter().map(|x| x.0));
        couple(&nodes, &mut cols);
    }
    for (c, near) in m.contacts.iter().zip(&prep.contact_near) {
        for (&(s, _), tris) in c.slaves.iter().zip(near) {
            let mut nodes: Vec<usize> = tris.iter().flat_map(|&t| c.master[t]).collect();
            nodes.push(s);
            nodes.sort_unstable();
            nodes.dedup();
            couple(&nodes, &mut cols);
        }
    }
    for (ci, c) in m.cavities.iter().enumerate() {
        for t in &c.triangles {
            couple(t, &mut cols);
        }
        if p_eq[ci] != NONE {
            let mut rs = Vec::new();
            for &a in c.triangles.iter().flatten() {
                for i in 0..3 {
                    targets_of(3 * a + i, &mut rs);
                }
            }
            for r in rs {
                cols[p_eq[ci]].push(r);
                cols[r].push(p_eq[ci]);
            }
            // Explicit zero on the diagonal keeps the pattern square for the symbolic LU.
            cols[p_eq[ci]].push(p_eq[ci]);
        }
    }
    let mut pressure_faces: Vec<&Vec<usize>> = Vec::new();
    for s in &m.steps {
        pressure_faces.extend(s.pressures.iter().flat_map(|p| p.faces.iter()));
    }
    for f in pressure_faces {
        if f.iter().any(|&a| a >= nn) {
            return Err(FeError::Model("pressure load: node index out of range".into()));
        }
        couple(f, &mut cols);
    }
    for (i, c) in cols.iter_mut().enumerate() {
        if c.is_empty() {
            c.push(i);
        }
    }
    // Node graph of K_ff from the pattern itself (elements, ties, contacts, cavity and pressure faces alike):
    // the orderings work on mesh nodes (3× fewer vertices than unknowns) and are expanded to the free DOFs.
    let auto_large = ordering == Ordering::Auto && m.elements.len() >= 500;
    let use_nd = ordering == Ordering::NestedDissection || auto_large;
    let use_metis = ordering == Ordering::Metis || auto_large;
    let adj = if use_nd || use_metis {
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nn];
        let mut node_of = vec![NONE; n_node_free];
        for (g, &e) in eq.iter().enumerate() {
            if e != NONE {
                node_of[e] = g / 3;
            }
        }
        for (c, rows) in cols.iter().enumerate().take(n_node_free) {
            for &r in rows.iter().filter(|&&r| r < n_node_free) {
                let (a, b) = (node_of[r], node_of[c]);
                if a != b {
                    adj[a].push(b);
                    adj[b].push(a);
                }
            }
        }
        for a in adj.iter_mut() {
            a.sort_unstable();
            a.dedup();
        }
        adj
    } else {
        Vec::new()
    };
    let mut pattern = Pattern::new(n, n_free, cols)?;
    // Auto (0): a second factorisation thread pays off only on large factors (refine-4 disc, 30k DOFs: 83 s
    // against 104 s of LDLᵀ on the loaded machine); on small ones rayon's start-up and spinning cost more.
    let cores = std::thread::available_parallelism().map(|c| c.get()).unwrap_or(1);
    let ft = if factor_threads == 0 && n_free >= AUTO_FACTOR_THREADS_DOFS { cores.min(2) } else { factor_threads };
    pattern.set_threads(ft);
    pattern.set_krylov(opts.krylov_min_dofs > 0 && n_free >= opts.krylov_min_dofs);
    // GMRES's back-substitutions are memory bound and a second thread nearly doubles the bandwidth (16.5 against
    // 9.4 GB/s here), whatever the factorisation uses; `factor_threads: 1` keeps everything sequential.
    pattern.set_solve_threads(if factor_threads == 1 { 1 } else { cores.min(2) });
    // The loaded rigid directions couple with whole endplates: ordered last, like dense rows.
    let expand = |order: &[usize]| -> Vec<usize> {
        let mut v: Vec<usize> = order
            .iter()
            .flat_map(|&a| (0..3).map(move |i| 3 * a + i))
            .map(|g| eq[g])
            .filter(|&e| e < n_node_free)
            .collect();
        v.extend(n_node_free..n_free);
        v
    };
    let mut candidates = Vec::new();
    if use_metis {
        // Only the nodes with free DOFs are unknowns; their free DOF count weighs the separators.
        let free: Vec<usize> = (0..nn).filter(|&a| (0..3).any(|i| eq[3 * a + i] != NONE)).collect();
        let mut local = vec![NONE; nn];
        for (k, &a) in free.iter().enumerate() {
            local[a] = k;
        }
        let sub: Vec<Vec<usize>> = free.iter().map(|&a| adj[a].iter().map(|&b| local[b]).collect()).collect();
        let w: Vec<usize> = free.iter().map(|&a| (0..3).filter(|&i| eq[3 * a + i] != NONE).count()).collect();
        match crate::linalg::metis_order(&sub, &w) {
            Ok(order) => candidates.push(("metis", expand(&order.iter().map(|&k| free[k]).collect::<Vec<_>>()))),
            // Auto still has nested dissection and AMD to fall back on.
            Err(e) if ordering == Ordering::Auto => {
                if std::env::var_os("FE_PROFILE").is_some() {
                    eprintln!("FE_PROFILE: METIS ordering skipped: {e}");
                }
            }
            Err(e) => return Err(FeError::Model(format!("METIS ordering: {e}"))),
        }
    }
    if use_nd {
        candidates.push(("nd", expand(&crate::linalg::nested_dissection(&m.nodes, &adj))));
    }
    if !candidates.is_empty() {
        pattern
            .set_orderings(candidates, ordering == Ordering::Auto)
            .map_err(|e| FeError::Model(format!("fill-reducing ordering: {e}")))?;
    }
    let slots = m
        .elements
        .iter()
        .map(|e| {
            let dofs: Vec<usize> = e.nodes.iter().flat_map(|&a| (0..3).map(move |i| 3 * a + i)).collect();
            let mut s = Vec::with_capacity(dofs.len() * dofs.len());
            for &gr in &dofs {
                for &gc in &dofs {
                    let (r, c) = (eq[gr], eq[gc]);
                    s.push(if r == NONE || c == NONE { NONE } else { pattern.slot(r, c).unwrap_or(NONE) });
                }
            }
            s
        })
        .collect();
    let extra = if rig_map.is_empty() {
        Vec::new()
    } else {
        m.elements
            .iter()
            .map(|e| {
                let dofs: Vec<usize> = e.nodes.iter().flat_map(|&a| (0..3).map(move |i| 3 * a + i)).collect();
                let mut out = Vec::new();
                if dofs.iter().all(|&g| rig_map[g].is_empty()) {
                    return out;
                }
                let with = |g: usize| -> Vec<(usize, f64)> {
                    if eq[g] != NONE {
                        vec![(eq[g], 1.0)]
                    } else {
                        rig_map[g].clone()
                    }
                };
                for (i, &gr) in dofs.iter().enumerate() {
                    for (j, &gc) in dofs.iter().enumerate() {
                        if rig_map[gr].is_empty() && rig_map[gc].is_empty() {
                            continue;
                        }
                        for (r, cr) in with(gr) {
                            for (c, cc) in with(gc) {
                                if let Some(sl) = pattern.slot(r, c) {
                                    out.push((i as u32, j as u32, cr * cc, sl));
                                }
                            }
                        }
                    }
                }
                out
            })
            .collect()
    };
    // A second thread only pays off once the element loop outweighs its start-up and the buffer reduction.
    let threads = if m.elements.len() >= 500 { threads } else { 1 };
    Ok(System {
        eq,
        p_eq,
        pattern,
        slots,
        threads,
        pool: Mutex::new(Vec::new()),
        assembly: Mutex::new((0, 0.0)),
        contact_facets: Vec::new(),
        rig_eq,
        rig_map,
        rig_slaves,
        extra,
    })
}

/// Fraction of the step's ramp reached at step time t.
fn ramp(step: &Step, t: f64) -> f64 {
    if step.duration > 0.0 {
        (t / step.duration).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// Impose the prescribed values, rigid motions and temperatures of step time t.
fn impose(prep: &Prepared, step: &Step, d: &Drivers, t: f64, t_total: f64, st: &mut State) {
    let m = prep.model;
    let s = ramp(step, t);
    for (dof, start, p) in &d.prescribed {
        let v = match &p.amplitude {
            Some(a) => p.value * a.at(if a.total_time { t_total } else { t }),
            None => start + s * (p.value - start),
        };
        match *dof {
            Dof::Node { node, dir } => st.u[3 * node + dir] = v,
            Dof::Rigid { body, dof } => st.rp[body][dof] = v,
        }
    }
    st.load_node.clear();
    for (key, start, l) in &d.loads {
        let v = match &l.amplitude {
            Some(a) => l.value * a.at(if a.total_time { t_total } else { t }),
            None => start + s * (l.value - start),
        };
        match *key {
            LoadKey::Node(g) => st.load_node.push((g, v)),
            LoadKey::Rigid(k) => st.load_rig[k] = v,
        }
    }
    for b in 0..m.rigid_bodies.len() {
        place_rigid(prep, st, b);
    }
    for (n, start, tp) in &d.temps {
        st.temp[*n] = match &tp.amplitude {
            Some(a) => tp.value * a.at(if a.total_time { t_total } else { t }),
            None => start + s * (tp.value - start),
        };
    }
    for (c, pc) in d.p_ctrl.iter().enumerate() {
        if let Some((p0, p1)) = pc {
            st.p[c] = p0 + s * (p1 - p0);
        }
    }
}

/// Translation of rigid body `b`'s reference point: the prescribed part and its free directions.
fn rigid_translation(prep: &Prepared, st: &State, b: usize) -> Vector3<f64> {
    let q = st.rp[b];
    let mut t = Vector3::new(q[0], q[1], q[2]);
    for &k in &prep.body_dirs[b] {
        t += Vector3::from(prep.free_dirs[k].1) * st.rig[k];
    }
    t
}

/// Moves rigid body `b`'s nodes with its reference point: x = X_rp + t + R(φ)(X − X_rp).
fn place_rigid(prep: &Prepared, st: &mut State, b: usize) {
    let m = prep.model;
    let body = &m.rigid_bodies[b];
    let q = st.rp[b];
    let r = rotvec_to_matrix(&Vector3::new(q[3], q[4], q[5]));
    let x_rp = Vector3::from(body.ref_point);
    let t = rigid_translation(prep, st, b);
    for &n in &body.nodes {
        let x0 = Vector3::from(m.nodes[n]);
        let x = x_rp + t + r * (x0 - x_rp);
        for i in 0..3 {
            st.u[3 * n + i] = x[i] - x0[i];
        }
    }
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

/// Residual (all DOFs), cavity residuals and, for [`Assembly::Full`], the tangent values at `st`; Err(element
/// index) if an element inverts.
fn assemble(
    prep: &Prepared,
    step: &Step,
    sys: &System,
    st: &State,
    v_target: &[f64],
    s: f64,
    kind: Assembly,
) -> Result<Assembled, usize> {
    let tangent = kind == Assembly::Full;
    let clock = std::time::Instant::now();
    let m = prep.model;
    let x = positions(m, &st.u);
    let mut r = sys.take(3 * m.nodes.len());
    let mut values = sys.take(sys.pattern.nnz());
    let mut c_mean = vec![[0.0; 6]; m.elements.len()];
    let ne = m.elements.len();
    let n_cond = prep.cond_prefix[ne];
    let mut rs = if n_cond > 0 { sys.take(r.len()) } else { Vec::new() };
    let mut recovery = sys.take(n_cond * RECOVERY);
    let mut f_sq;
    if sys.threads > 1 && ne > 1 {
        // Element halves on two threads, each into its own residual and value arrays, summed afterwards.
        let mid = ne / 2;
        let (c0, c1) = c_mean.split_at_mut(mid);
        let (q0, q1) = recovery.split_at_mut(prep.cond_prefix[mid] * RECOVERY);
        let mut r1 = sys.take(r.len());
        let mut v1 = sys.take(values.len());
        let mut rs1 = sys.take(rs.len());
        let (a0, a1) = std::thread::scope(|sc| {
            let h = sc.spawn(|| {
                let out = Pass { r: &mut r1, rs: &mut rs1, values: &mut v1, c_mean: c1, recovery: q1 };
                element_pass(prep, sys, &x, &st.temp, mid..ne, tangent, out)
            });
            let out = Pass { r: &mut r, rs: &mut rs, values: &mut values, c_mean: c0, recovery: q0 };
            let a0 = element_pass(prep, sys, &x, &st.temp, 0..mid, tangent, out);
            (a0, h.join().unwrap_or(Err(mid)))
        });
        let (f0, f1) = (a0?, a1?);
        f_sq = f0 + f1;
        for (a, b) in r.iter_mut().zip(&r1) {
            *a += b;
        }
        for (a, b) in rs.iter_mut().zip(&rs1) {
            *a += b;
        }
        for (a, b) in values.iter_mut().zip(&v1) {
            *a += b;
        }
        sys.give(r1);
        sys.give(v1);
        sys.give(rs1);
    } else {
        let out = Pass { r: &mut r, rs: &mut rs, values: &mut values, c_mean: &mut c_mean, recovery: &mut recovery };
        f_sq = element_pass(prep, sys, &x, &st.temp, 0..ne, tangent, out)?;
    }
    let add = |values: &mut Vec<f64>, gr: usize, gc: usize, v: f64| sys.add(values, gr, gc, v);
    for &(g, f) in &st.load_node {
        r[g] -= f;
    }
    for t in &m.ties {
        let mut terms = vec![(t.slave, 1.0)];
        terms.extend(t.masters.iter().map(|&(n, w)| (n, -w)));
        for i in 0..3 {
            let gap: f64 = terms.iter().map(|&(n, c)| c * st.u[3 * n + i]).sum();
            for &(a, ca) in &terms {
                r[3 * a + i] += prep.tie_k * ca * gap;
                for &(b, cb) in &terms {
                    add(&mut values, 3 * a + i, 3 * b + i, prep.tie_k * ca * cb);
                }
            }
        }
    }
    for (ci, c) in m.contacts.iter().enumerate() {
        for k in 0..c.slaves.len() {
            if let Some((dofs, ka, _)) = contact_term(prep, sys, &x, ci, k).filter(|t| t.2 < 0.0) {
                add_contact(sys, &x, dofs, ka, true, &mut r, &mut values);
            }
        }
    }
    let mut rv = vec![0.0; m.cavities.len()];
    for (ci, c) in m.cavities.iter().enumerate() {
        let g = cavity::gradient(&x, &c.triangles);
        let p = st.p[ci];
        let mut pg = 0.0;
        for (k, gk) in g.iter().enumerate() {
            r[k] -= p * gk;
            pg += (p * gk) * (p * gk);
        }
        f_sq = f_sq.max(pg);
        for (a, b, h) in cavity::hessian(&x, &c.triangles) {
            for i in 0..3 {
                for j in 0..3 {
                    add(&mut values, 3 * a + i, 3 * b + j, -p * h[i][j]);
                }
            }
        }
        let pe = sys.p_eq[ci];
        if pe != NONE {
            rv[ci] = -(cavity::volume(&x, &c.triangles) - v_target[ci]);
            for (k, gk) in g.iter().enumerate() {
                sys.targets(k, |e, ce| {
                    if let Some(sl) = sys.pattern.slot(e, pe) {
                        values[sl] -= ce * gk;
                    }
                    if let Some(sl) = sys.pattern.slot(pe, e) {
                        values[sl] -= ce * gk;
                    }
                });
            }
        }
    }
    for load in &step.pressures {
        let p = match &load.amplitude {
            Some(a) => load.value * a.at(s * step.duration),
            None => load.value * s,
        };
        for face in &load.faces {
            for (nodes, f, k) in face_load(&x, face, p) {
                for (ai, &na) in nodes.iter().enumerate() {
                    for i in 0..3 {
                        r[3 * na + i] += f[ai][i];
                        for (bi, &nb) in nodes.iter().enumerate() {
                            for j in 0..3 {
                                add(&mut values, 3 * na + i, 3 * nb + j, k[ai][bi][i][j]);
                            }
                        }
                    }
                }
            }
        }
    }
    if let Ok(mut g) = sys.assembly.lock() {
        g.0 += 1;
        g.1 += clock.elapsed().as_secs_f64();
    }
    let rig_load = sys.rig_eq.iter().map(|&(k, _)| st.load_rig[k]).collect();
    Ok(Assembled { r, rs, recovery, rv, values, tangent, f_ref: f_sq.sqrt(), c_mean, rig_load })
}

/// Slave `k` of contact pair `ci` at positions `x`: its node and the held facet's nodes, k·A, and the signed
/// distance from the facet's plane (`None` without a facet).
fn contact_term(prep: &Prepared, sys: &System, x: &[[f64; 3]], ci: usize, k: usize) -> Option<([usize; 4], f64, f64)> {
    let c = &prep.model.contacts[ci];
    let (s, area) = c.slaves[k];
    let held = sys.contact_facets.get(ci).and_then(|f| f.get(k).copied().flatten());
    let near = &prep.contact_near[ci][k];
    let tris = held.as_ref().map(std::slice::from_ref).unwrap_or(near);
    let (nodes, g) = contact_point(x, s, &c.master, tris)?;
    Some(([s, nodes[0], nodes[1], nodes[2]], c.stiffness * area, g))
}

/// Adds a closed slave's penalty to the residual and the tangent: energy ½ k A g², g = (x_s − x_a)·n the signed
/// distance to the facet's plane (g < 0 closed), a frictionless normal force −k A g on the slave, and the
/// tangent's k A g ∇²g term (the facet's turning), which keeps Newton quadratic with the decks' soft penalties.
fn add_contact(
    sys: &System,
    x: &[[f64; 3]],
    dofs: [usize; 4],
    ka: f64,
    turning: bool,
    r: &mut [f64],
    values: &mut [f64],
) {
    let gap = plane_gap(x, dofs[0], [dofs[1], dofs[2], dofs[3]]);
    let gh = if turning { gap.v } else { 0.0 };
    for (p, &a) in dofs.iter().enumerate() {
        for i in 0..3 {
            let gi = gap.g[3 * p + i];
            r[3 * a + i] += ka * gap.v * gi;
            if sys.eq[3 * a + i] == NONE && sys.rig_map.is_empty() {
                continue;
            }
            for (q, &b) in dofs.iter().enumerate() {
                for j in 0..3 {
                    let v = ka * (gi * gap.g[3 * q + j] + gh * gap.h[3 * p + i][3 * q + j]);
                    sys.add(values, 3 * a + i, 3 * b + j, v);
                }
            }
        }
    }
}

/// Slaves open at positions `x0` (displacements `u`) that the full Newton correction `dx` would press into their
/// facet hard enough to matter (penalty force above `force`), skipping those in `skip`: the linearisation knew
/// nothing of their contact. Returns each one's pair, slave index, nodes and k·A.
fn predicted_closures(
    prep: &Prepared,
    sys: &System,
    (x0, u): (&[[f64; 3]], &[f64]),
    dx: &[f64],
    force: f64,
    skip: &[(usize, usize)],
) -> Vec<(usize, usize, [usize; 4], f64)> {
    let m = prep.model;
    // The displacements only: condensed modes (not in `eq`) belong to internal nodes, which no contact uses.
    let u1: Vec<f64> = u.iter().zip(&sys.eq).map(|(&ug, &e)| if e == NONE { ug } else { ug + dx[e] }).collect();
    let x1 = positions(m, &u1);
    let mut out = Vec::new();
    for (ci, c) in m.contacts.iter().enumerate() {
        for k in (0..c.slaves.len()).filter(|&k| !skip.contains(&(ci, k))) {
            let (Some((dofs, ka, g0)), Some((_, _, g1))) =
                (contact_term(prep, sys, x0, ci, k), contact_term(prep, sys, &x1, ci, k))
            else {
                continue;
            };
            if g0 >= 0.0 && g1 < 0.0 && ka * -g1 > force {
                out.push((ci, k, dofs, ka));
            }
        }
    }
    out
}

/// Where one element pass writes (a thread's share of the element loop).
struct Pass<'a> {
    /// Residual, all DOFs.
    r: &'a mut [f64],
    /// Condensation's corner-residual corrections (empty without condensed elements).
    rs: &'a mut [f64],
    /// Tangent values of the sparsity pattern.
    values: &'a mut [f64],
    /// Per element of the range: mean right Cauchy-Green tensor.
    c_mean: &'a mut [[f64; 6]],
    /// Recovery data of the range's condensed elements.
    recovery: &'a mut [f64],
}

/// Internal forces and tangents of the elements in `range` added into `out`; returns Σ|f_e|² or
/// Err(first inverted element).
fn element_pass(
    prep: &Prepared,
    sys: &System,
    x: &[[f64; 3]],
    temp: &[f64],
    range: std::ops::Range<usize>,
    tangent: bool,
    out_to: Pass,
) -> Result<f64, usize> {
    let Pass { r, rs, values, c_mean, recovery } = out_to;
    let cond0 = prep.cond_prefix[range.start];
    let m = prep.model;
    let mut f_sq = 0.0;
    let mut xe = [[0.0; 3]; MAX_NODES];
    let mut out = element::ElementResponse::zero();
    let mut eps = [0.0; MAX_NODES];
    let first = range.start;
    for ei in range {
        let e = &m.elements[ei];
        let n = e.nodes.len();
        for (a, &g) in e.nodes.iter().enumerate() {
            xe[a] = x[g];
        }
        let k = thermal_strains(m, e, temp, &mut eps);
        let th = element::Thermal { strain: &eps[..k], rule: m.thermal_rule };
        let want_k = tangent || prep.condensed(ei).is_some();
        element::respond_into(&prep.pre[ei], &xe[..n], &m.materials[e.material], &e.directions, th, want_k, &mut out)
            .ok_or(ei)?;
        c_mean[ei - first] = out.c_mean;
        let slots = &sys.slots[ei];
        let nd = 3 * n;
        for (a, &g) in e.nodes.iter().enumerate() {
            for i in 0..3 {
                let fi = out.f[3 * a + i];
                r[3 * g + i] += fi;
                f_sq += fi * fi;
            }
        }
        // The condensed tangent replaces the corner block; the modes' rows and columns have no slots and are
        // not scattered.
        let mut scattered = nd;
        if let Some(c) = prep.condensed(ei) {
            scattered = CORNERS;
            let q = &mut recovery[(c - cond0) * RECOVERY..(c - cond0 + 1) * RECOVERY];
            let dr = condense::condense(&mut out, q).ok_or(ei)?;
            for (a, &g) in e.nodes[..CORNERS / 3].iter().enumerate() {
                for i in 0..3 {
                    rs[3 * g + i] += dr[3 * a + i];
                }
            }
        }
        if !tangent {
            continue;
        }
        for i in 0..scattered {
            let row = &out.k[i];
            for (j, &sl) in slots[i * nd..i * nd + scattered].iter().enumerate() {
                if sl != NONE {
                    values[sl] += row[j];
                }
            }
        }
        if let Some(extra) = sys.extra.get(ei) {
            for &(i, j, c, sl) in extra {
                let (i, j) = (i as usize, j as usize);
                if i < scattered && j < scattered {
                    values[sl] += c * out.k[i][j];
                }
            }
        }
    }
    Ok(f_sq)
}

/// Nodal forces p ∫ N_a n da of a follower pressure on a flat triangle, a quadratic triangle or a bilinear
/// quadrilateral (2×2 Gauss),
/// with their derivatives: returns (nodes, force per node, ∂f_a/∂x_b blocks).
#[allow(clippy::type_complexity)]
fn face_load(x: &[[f64; 3]], face: &[usize], p: f64) -> Vec<(Vec<usize>, Vec<[f64; 3]>, Vec<Vec<[[f64; 3]; 3]>>)> {
    let (pts, shape): (Vec<([f64; 2], f64)>, fn([f64; 2]) -> (Vec<f64>, Vec<[f64; 2]>)) = match face.len() {
        4 => {
            let g = 1.0 / 3f64.sqrt();
            (vec![([-g, -g], 1.0), ([g, -g], 1.0), ([g, g], 1.0), ([-g, g], 1.0)], |q| {
                let s = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
                let n = s.iter().map(|c| 0.25 * (1.0 + c[0] * q[0]) * (1.0 + c[1] * q[1])).collect();
                let d =
                    s.iter().map(|c| [0.25 * c[0] * (1.0 + c[1] * q[1]), 0.25 * c[1] * (1.0 + c[0] * q[0])]).collect();
                (n, d)
            })
        }
        3 => (vec![([1.0 / 3.0, 1.0 / 3.0], 0.5)], |q| {
            (vec![1.0 - q[0] - q[1], q[0], q[1]], vec![[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
        }),
        // Quadratic triangle (C3D10 face: corners, then mid-sides 1-2, 2-3, 3-1), degree-2 rule: exact for flat
        // faces, where N_a (t1 × t2) is quadratic.
        6 => {
            let pts = [[1.0 / 6.0, 1.0 / 6.0], [2.0 / 3.0, 1.0 / 6.0], [1.0 / 6.0, 2.0 / 3.0]];
            (pts.iter().map(|&p| (p, 1.0 / 6.0)).collect(), |q| {
                let l = [1.0 - q[0] - q[1], q[0], q[1]];
                let dl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
                let mut n: Vec<f64> = l.iter().map(|&li| li * (2.0 * li - 1.0)).collect();
                let mut d: Vec<[f64; 2]> = (0..3).map(|i| dl[i].map(|g| (4.0 * l[i] - 1.0) * g)).collect();
                for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                    n.push(4.0 * l[i] * l[j]);
                    d.push(std::array::from_fn(|k| 4.0 * (l[j] * dl[i][k] + l[i] * dl[j][k])));
                }
                (n, d)
            })
        }
        _ => return Vec::new(),
    };
    let n = face.len();
    let mut f = vec![[0.0; 3]; n];
    let mut k = vec![vec![[[0.0; 3]; 3]; n]; n];
    for (q, w) in pts {
        let (nn, dn) = shape(q);
        let mut t1 = [0.0; 3];
        let mut t2 = [0.0; 3];
        for (b, &node) in face.iter().enumerate() {
            for i in 0..3 {
                t1[i] += dn[b][0] * x[node][i];
                t2[i] += dn[b][1] * x[node][i];
            }
        }
        let nrm = cavity::cross(&t1, &t2);
        let (s1, s2) = (skew(&t1), skew(&t2));
        for a in 0..n {
            for i in 0..3 {
                f[a][i] += p * w * nn[a] * nrm[i];
                for b in 0..n {
                    for j in 0..3 {
                        k[a][b][i][j] += p * w * nn[a] * (-dn[b][0] * s2[i][j] + dn[b][1] * s1[i][j]);
                    }
                }
            }
        }
    }
    vec![(face.to_vec(), f, k)]
}

fn skew(v: &[f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]
}

/// Normalised error (≤ 1 means converged), free-residual norm and its tolerance.
fn error_measure(prep: &Prepared, opts: &SolverOptions, sys: &System, a: &Assembled) -> (f64, f64, f64) {
    let mut rn = 0.0;
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            rn += a.r[g] * a.r[g];
        }
    }
    rn += prep.mode_dofs.iter().map(|&g| a.r[g] * a.r[g]).sum::<f64>();
    rn += sys.rigid_residuals(&a.r, a).iter().map(|x| x * x).sum::<f64>();
    let rn = rn.sqrt();
    let tol = opts.force_tol * a.f_ref + prep.f_floor;
    let mut err = rn / tol;
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            let vt = opts.volume_tol * prep.v_ref[c].abs().max(1e-300);
            err = err.max(a.rv[c].abs() / vt);
        }
    }
    (err, rn, tol)
}

fn worst_node(prep: &Prepared, sys: &System, a: &Assembled) -> u64 {
    prep.model.node_label(worst_index(sys, a))
}

/// Index of the node with the largest free residual component.
fn worst_index(sys: &System, a: &Assembled) -> usize {
    let mut best = (0.0, 0);
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE && a.r[g].abs() >= best.0 {
            best = (a.r[g].abs(), g / 3);
        }
    }
    best.1
}

/// Unknown vector update: displacements of free DOFs and cavity multipliers, then the condensed modes from
/// their element's corner increment (recovery data of `at`, the assembly at `base`).
fn apply(prep: &Prepared, sys: &System, st: &mut State, base: &State, dx: &[f64], s: f64, at: &Assembled) {
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            st.u[g] = base.u[g] + s * dx[e];
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            st.p[c] = base.p[c] + s * dx[pe];
        }
    }
    move_free_rigid(prep, sys, st, base, dx, s);
    recover_modes(prep, st, base, s, at);
}

/// Free rigid directions to base + s·dx, and their bodies' nodes with them.
fn move_free_rigid(prep: &Prepared, sys: &System, st: &mut State, base: &State, dx: &[f64], s: f64) {
    for &(k, e) in &sys.rig_eq {
        st.rig[k] = base.rig[k] + s * dx[e];
    }
    let mut moved: Vec<usize> = sys.rig_eq.iter().map(|&(k, _)| prep.free_dirs[k].0).collect();
    moved.dedup();
    for b in moved {
        place_rigid(prep, st, b);
    }
}

/// Sets the condensed modes of `st` to base + Δα, Δα = −s K_ii⁻¹ r_i − K_ii⁻¹ K_ic Δu_c with Δu_c = st − base at
/// the corners (a step of length s along the Newton direction scales both terms alike).
fn recover_modes(prep: &Prepared, st: &mut State, base: &State, s: f64, at: &Assembled) {
    for (ei, e) in prep.model.elements.iter().enumerate() {
        let Some(c) = prep.condensed(ei) else { continue };
        let du: [f64; CORNERS] = std::array::from_fn(|k| {
            let g = 3 * e.nodes[k / 3] + k % 3;
            st.u[g] - base.u[g]
        });
        let da = condense::recover(&at.recovery[c * RECOVERY..(c + 1) * RECOVERY], &du, s);
        for (m, &n) in e.nodes[CORNERS / 3..].iter().enumerate() {
            for i in 0..3 {
                st.u[3 * n + i] = base.u[3 * n + i] + da[3 * m + i];
            }
        }
    }
}

/// Right-hand side −r* of the global system at an assembly: the condensed free residuals, the volume defects.
fn free_rhs(sys: &System, a: &Assembled) -> Vec<f64> {
    free_rhs_of(sys, &a.r, a)
}

/// [`free_rhs`] with the residual `r` in place of the assembly's own.
fn free_rhs_of(sys: &System, r: &[f64], a: &Assembled) -> Vec<f64> {
    let mut rhs = vec![0.0; sys.pattern.dim()];
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            rhs[e] = -r[g] - a.rs.get(g).copied().unwrap_or(0.0);
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            rhs[pe] = -a.rv[c];
        }
    }
    for (&(_, e), rr) in sys.rig_eq.iter().zip(sys.rigid_residuals(r, a)) {
        rhs[e] = -rr;
    }
    rhs
}

struct Failure {
    reason: String,
    residual: f64,
    tolerance: f64,
    worst_node: u64,
    worst_element: Option<u64>,
}

/// Newton iterations of one increment; on success returns the converged assembly and the iteration count.
#[allow(clippy::too_many_arguments)]
fn newton(
    prep: &Prepared,
    opts: &SolverOptions,
    step: &Step,
    sys: &mut System,
    st: &mut State,
    v_target: &[f64],
    s: f64,
    start: Option<Assembled>,
) -> Result<(Assembled, usize), Failure> {
    let label = |ei: usize| prep.model.elements[ei].label;
    let inverted = |ei: usize| Failure {
        reason: format!("element {} inverted (J ≤ 0)", label(ei)),
        residual: f64::NAN,
        tolerance: f64::NAN,
        worst_node: prep.model.elements[ei].nodes.first().map(|&n| prep.model.node_label(n)).unwrap_or(0),
        worst_element: Some(label(ei)),
    };
    let mut a = match start {
        Some(a) => a,
        None => assemble(prep, step, sys, st, v_target, s, Assembly::Full).map_err(inverted)?,
    };
    let mut frozen = opts.reuse_factorisation && sys.pattern.can_resolve();
    let (mut rn_prev, mut eta_prev): (Option<f64>, f64) = (None, 0.0);
    for it in 0..=opts.max_iterations {
        let (err, rn, tol) = error_measure(prep, opts, sys, &a);
        if std::env::var_os("FE_DEBUG").is_some() {
            eprintln!("  it {it}: err {err:.3e} r {rn:.3e} tol {tol:.3e}");
        }
        if !err.is_finite() {
            return Err(Failure {
                reason: "non-finite residual".into(),
                residual: rn,
                tolerance: tol,
                worst_node: worst_node(prep, sys, &a),
                worst_element: None,
            });
        }
        if err <= 1.0 {
            return Ok((a, it));
        }
        if it == opts.max_iterations {
            return Err(Failure {
                reason: format!("{} iterations without convergence", opts.max_iterations),
                residual: rn,
                tolerance: tol,
                worst_node: worst_node(prep, sys, &a),
                worst_element: None,
            });
        }
        let mut rhs = free_rhs(sys, &a);
        // Modified Newton: while the last factorisation still contracts the error fast, reuse it (a
        // back-substitution instead of a factorisation); otherwise refactorise at the current state.
        if frozen {
            let mut b = rhs.clone();
            if sys.pattern.resolve(&mut b).is_ok() {
                let base = st.clone();
                apply(prep, sys, st, &base, &b, 1.0, &a);
                if let Ok(trial) = assemble(prep, step, sys, st, v_target, s, Assembly::Full) {
                    let (e2, _, _) = error_measure(prep, opts, sys, &trial);
                    if e2 < err {
                        frozen = e2 < 0.25 * err;
                        sys.recycle(std::mem::replace(&mut a, trial));
                        continue;
                    }
                    sys.recycle(trial);
                }
                *st = base;
            }
        }
        frozen = opts.reuse_factorisation;
        // A line-search trial was assembled without the tangent: this iteration needs it.
        if !a.tangent {
            let full = assemble(prep, step, sys, st, v_target, s, Assembly::Full).map_err(inverted)?;
            sys.recycle(std::mem::replace(&mut a, full));
        }
        let mut values = std::mem::take(&mut a.values);
        if opts.inexact_newton {
            eta_prev = forcing_term(rn, rn_prev, eta_prev, tol);
        }
        let params = SolveParams::inexact(symmetric(prep, step), eta_prev);
        rn_prev = Some(rn);
        let mut solved = sys.pattern.solve(&values, &mut rhs, params);
        if solved.is_ok() && opts.contact_active_set && !prep.model.contacts.is_empty() {
            solved = relinearise_closures(prep, sys, st, &a, rn, &mut values, &mut rhs, params);
        }
        sys.give(values);
        solved.map_err(|e| Failure {
            reason: e.to_string(),
            residual: rn,
            tolerance: tol,
            worst_node: worst_node(prep, sys, &a),
            worst_element: None,
        })?;
        let base = st.clone();
        let mut best: Option<(f64, f64, Assembled)> = None;
        let mut last_bad = None;
        let mut step_len = 1.0;
        for _ in 0..if opts.line_search { 5 } else { 1 } {
            apply(prep, sys, st, &base, &rhs, step_len, &a);
            // Without the tangent: most trials end the increment or are rejected; the one Newton goes on from
            // gets its tangent at the top of the next iteration.
            match assemble(prep, step, sys, st, v_target, s, Assembly::Residual) {
                Ok(trial) => {
                    let (e2, _, _) = error_measure(prep, opts, sys, &trial);
                    // A non-finite trial (an overflowing fibre exponential far along the step) is never kept:
                    // as the first trial it used to become `best`, and no shorter step could replace it.
                    let e2 = if e2.is_finite() { e2 } else { f64::INFINITY };
                    if std::env::var_os("FE_DEBUG").is_some() {
                        eprintln!("      trial {step_len}: err {e2:.3e}");
                    }
                    let better = e2.is_finite() && best.as_ref().map(|b| e2 < b.0).unwrap_or(true);
                    if better {
                        if let Some((_, _, old)) = best.replace((e2, step_len, trial)) {
                            sys.recycle(old);
                        }
                    } else {
                        sys.recycle(trial);
                    }
                    if e2 < (1.0 - 1e-4 * step_len) * err {
                        break;
                    }
                }
                Err(ei) => last_bad = Some(ei),
            }
            step_len *= 0.5;
        }
        match best {
            Some((_, sl, trial)) => {
                if std::env::var_os("FE_DEBUG").is_some() {
                    let g = worst_index(sys, &trial);
                    let (xg, wn) = (prep.model.nodes[g], prep.model.node_label(g));
                    let rr: f64 = (0..3).map(|i| trial.r[3 * g + i].powi(2)).sum::<f64>().sqrt();
                    eprintln!("    sl {sl} worst {wn} at {:.1} {:.1} {:.1} |r| {rr:.3e}", xg[0], xg[1], xg[2]);
                }
                apply(prep, sys, st, &base, &rhs, sl, &a);
                sys.recycle(std::mem::replace(&mut a, trial));
            }
            None => {
                return Err(match last_bad {
                    Some(ei) => inverted(ei),
                    None => Failure {
                        reason: "non-finite residual at every line-search step".into(),
                        residual: rn,
                        tolerance: tol,
                        worst_node: worst_node(prep, sys, &a),
                        worst_element: None,
                    },
                })
            }
        }
    }
    unreachable!("the loop returns at max_iterations")
}

/// Rounds of [`relinearise_closures`] per Newton iteration.
const CLOSURE_ROUNDS: usize = 2;

/// Active-set correction of a Newton step `rhs` solved at assembly `a` (tangent `values`): an open slave that the
/// step would press into its facet was linearised without its contact, so the step overshoots (a soft ligament
/// node moved 0.5 mm into the L4 side and the line search backtracked to 1/16 for three iterations running);
/// such slaves are linearised as closed (their penalty at the current, positive gap added to the residual and
/// the tangent) and the step is solved again, as a semismooth Newton method predicts the active set from the
/// step. Only slaves whose predicted penalty force exceeds the residual norm `rn` count.
#[allow(clippy::too_many_arguments)]
fn relinearise_closures(
    prep: &Prepared,
    sys: &mut System,
    st: &State,
    a: &Assembled,
    rn: f64,
    values: &mut [f64],
    rhs: &mut Vec<f64>,
    params: SolveParams,
) -> Result<(), LinalgError> {
    let x = positions(prep.model, &st.u);
    let mut forced: Vec<(usize, usize)> = Vec::new();
    let mut r = a.r.clone();
    for _ in 0..CLOSURE_ROUNDS {
        let new = predicted_closures(prep, sys, (&x, &st.u), rhs, rn, &forced);
        if new.is_empty() {
            break;
        }
        for &(ci, k, dofs, ka) in &new {
            add_contact(sys, &x, dofs, ka, false, &mut r, values);
            forced.push((ci, k));
        }
        if std::env::var_os("FE_DEBUG").is_some() {
            eprintln!("    {} slave(s) linearised as closed", forced.len());
        }
        // From the last correction: the changed tangent and residual differ from the old ones at a few slaves,
        // so the defect there is small and GMRES (if it solves) needs fewer iterations than from zero.
        let mut b = free_rhs_of(sys, &r, a);
        sys.pattern.solve_from(Some(values), &mut b, rhs, params)?;
        *rhs = b;
    }
    Ok(())
}

/// Share of the force tolerance the first correction's linear residual may take.
const FIRST_SHARE: f64 = 0.1;

/// Loosest relative residual an inexact Newton correction is solved to.
const ETA_MAX: f64 = 1e-2;

/// Relative linear residual for the next Newton correction (inexact Newton, Eisenstat and Walker's second
/// forcing term 0.9 (‖r_k‖/‖r_k−1‖)² with their safeguard): loose while the nonlinear iteration contracts
/// slowly, tight once it converges quadratically, never tighter than needed to bring the residual to half the
/// tolerance `tol`; for the first correction of an increment (`rn_prev` none) the linear residual is a tenth of
/// the tolerance (Eisenstat and Walker's 1e-2 there cost the motion increments an extra iteration: the
/// corrected state's nonlinear residual is already about half the tolerance). A direct solve is exact
/// regardless.
fn forcing_term(rn: f64, rn_prev: Option<f64>, eta_prev: f64, tol: f64) -> f64 {
    let Some(p) = rn_prev.filter(|p| *p > 0.0) else { return FIRST_SHARE * tol / rn.max(1e-300) };
    let mut eta = 0.9 * (rn / p).powi(2);
    if 0.9 * eta_prev * eta_prev > 0.1 {
        eta = eta.max(0.9 * eta_prev * eta_prev);
    }
    eta.min(ETA_MAX).max(0.5 * tol / rn.max(1e-300))
}

/// Consistent predictor: linearise about the last converged state so the prescribed increment spreads into the
/// free DOFs (K_ff Δu_f = −r_f − K_fp Δu_p) instead of concentrating in the boundary layer of elements.
/// `st` holds the imposed values on entry; it is left unchanged if the predictor fails or inverts an element.
/// `last` is the converged assembly at `old`: when nothing but prescribed motions changed since, its residual
/// and the last factorisation (a tangent from the end of the previous increment) are reused, which saves an
/// assembly and a factorisation per increment. Returns the assembly at the predicted state for Newton.
#[allow(clippy::too_many_arguments)]
fn predict(
    prep: &Prepared,
    step: &Step,
    sys: &mut System,
    old: &State,
    st: &mut State,
    v_target: &[f64],
    s: f64,
    last: Option<&Assembled>,
    guess: Option<&[f64]>,
) -> Option<Assembled> {
    let mut base = old.clone();
    base.p = st.p.clone();
    base.temp = st.temp.clone();
    if load_only(old, st, v_target) {
        return None;
    }
    let du: Vec<f64> = st.u.iter().zip(&old.u).map(|(n, o)| n - o).collect();
    let frozen = step.pressures.is_empty() && base.p == old.p && base.temp == old.temp;
    let mut rhs = None;
    if let (true, Some(a)) = (frozen, last) {
        let mut b = predictor_rhs(prep, sys, a, &base, &du, v_target)?;
        if sys.pattern.solve_from(None, &mut b, guess.unwrap_or(&[]), SolveParams::exact(true)).is_ok() {
            rhs = Some(b);
        }
    }
    // The assembly the predictor linearised (its recovery data gives the condensed modes).
    let mut fresh = None;
    let rhs = match rhs {
        Some(b) => b,
        None => {
            let a = assemble(prep, step, sys, &base, v_target, s, Assembly::Full).ok()?;
            let mut b = predictor_rhs(prep, sys, &a, &base, &du, v_target);
            let params = SolveParams::exact(symmetric(prep, step));
            let solved = b
                .as_mut()
                .is_some_and(|b| sys.pattern.solve_from(Some(&a.values), b, guess.unwrap_or(&[]), params).is_ok());
            fresh = Some(a);
            match (solved, b) {
                (true, Some(b)) => b,
                _ => {
                    fresh.into_iter().for_each(|a| sys.recycle(a));
                    return None;
                }
            }
        }
    };
    let mut trial = st.clone();
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            trial.u[g] = old.u[g] + rhs[e];
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            trial.p[c] = old.p[c] + rhs[pe];
        }
    }
    move_free_rigid(prep, sys, &mut trial, old, &rhs, 1.0);
    if let Some(lin) = fresh.as_ref().or(last) {
        recover_modes(prep, &mut trial, &base, 1.0, lin);
    }
    if let Some(a) = fresh {
        sys.recycle(a);
    }
    let at = assemble(prep, step, sys, &trial, v_target, s, Assembly::Full).ok()?;
    *st = trial;
    Some(at)
}

/// The increment moves no prescribed displacement and no cavity volume (only temperatures or pressures change):
/// the consistent predictor has nothing to spread, [`extrapolate`] may start it instead.
fn load_only(old: &State, st: &State, v_target: &[f64]) -> bool {
    v_target.is_empty() && st.u == old.u
}

/// Start of an increment that moves no prescribed displacement (a temperature, pressure or cavity load changes):
/// the displacements extrapolated linearly from the last two converged increments, u_n + ρ (u_n − u_n−1) with
/// ρ = Δt_new/Δt_old, as ABAQUS/Standard's `*STEP, EXTRAPOLATION=LINEAR` default does, if its residual is
/// smaller than that of the last converged state (otherwise `None`: Newton starts there). `st` holds the
/// imposed values on entry and the chosen start on return.
#[allow(clippy::too_many_arguments)]
fn extrapolate(
    prep: &Prepared,
    opts: &SolverOptions,
    step: &Step,
    sys: &System,
    (u_prev, u_now, ratio): (&[f64], &[f64], f64),
    st: &mut State,
    v_target: &[f64],
    s: f64,
) -> Option<Assembled> {
    let mut trial = st.clone();
    let free = |g: usize| sys.eq[g] != NONE;
    for g in (0..trial.u.len()).filter(|&g| free(g)).chain(prep.mode_dofs.iter().copied()) {
        trial.u[g] = u_now[g] + ratio * (u_now[g] - u_prev[g]);
    }
    let ex = assemble(prep, step, sys, &trial, v_target, s, Assembly::Full).ok()?;
    let plain = match assemble(prep, step, sys, st, v_target, s, Assembly::Residual) {
        Ok(a) => a,
        Err(_) => {
            *st = trial;
            return Some(ex);
        }
    };
    let (e_ex, e_plain) = (error_measure(prep, opts, sys, &ex).0, error_measure(prep, opts, sys, &plain).0);
    if std::env::var_os("FE_DEBUG").is_some() {
        eprintln!("  extrapolated start: err {e_ex:.3e} (last converged state {e_plain:.3e})");
    }
    if e_ex < e_plain {
        sys.recycle(plain);
        *st = trial;
        Some(ex)
    } else {
        sys.recycle(ex);
        Some(plain)
    }
}

/// Right-hand side of the predictor at `base` (the last converged displacements): −r_f − K_fp Δu_p for the
/// displacements, the volume defect for cavities; `None` if an element is inverted there.
fn predictor_rhs(
    prep: &Prepared,
    sys: &System,
    a: &Assembled,
    base: &State,
    du: &[f64],
    v_target: &[f64],
) -> Option<Vec<f64>> {
    let m = prep.model;
    let mut rhs = free_rhs(sys, a);
    let x = positions(m, &base.u);
    let mut scratch = [0.0; RECOVERY];
    let mut xe = [[0.0; 3]; MAX_NODES];
    let mut out = element::ElementResponse::zero();
    let mut eps = [0.0; MAX_NODES];
    for (ei, e) in m.elements.iter().enumerate() {
        let n = e.nodes.len();
        if e.nodes.iter().all(|&g| (0..3).all(|i| sys.eq[3 * g + i] != NONE || du[3 * g + i] == 0.0)) {
            continue;
        }
        let dofs: Vec<usize> = e.nodes.iter().flat_map(|&g| (0..3).map(move |i| 3 * g + i)).collect();
        for (k, &g) in e.nodes.iter().enumerate() {
            xe[k] = x[g];
        }
        let k = thermal_strains(m, e, &base.temp, &mut eps);
        let th = element::Thermal { strain: &eps[..k], rule: m.thermal_rule };
        let mat = &m.materials[e.material];
        element::respond_into(&prep.pre[ei], &xe[..n], mat, &e.directions, th, true, &mut out)?;
        if prep.condensed(ei).is_some() {
            condense::condense(&mut out, &mut scratch)?;
        }
        for (i, &gi) in dofs.iter().enumerate() {
            let ei_ = sys.eq[gi];
            if ei_ == NONE {
                continue;
            }
            for (j, &gj) in dofs.iter().enumerate() {
                if sys.eq[gj] == NONE {
                    rhs[ei_] -= out.k[i][j] * du[gj];
                }
            }
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            let g = cavity::gradient(&x, &m.cavities[c].triangles);
            let dv: f64 = g.iter().enumerate().filter(|(k, _)| sys.eq[*k] == NONE).map(|(k, gk)| gk * du[k]).sum();
            rhs[pe] = -(cavity::volume(&x, &m.cavities[c].triangles) + dv - v_target[c]);
        }
    }
    Some(rhs)
}

/// Where a step sits in the whole analysis (for progress reports).
struct Clock {
    total0: f64,
    total_duration: f64,
    steps: usize,
}

#[allow(clippy::too_many_arguments)]
fn run_step(
    prep: &Prepared,
    opts: &SolverOptions,
    si: usize,
    step: &Step,
    d: &Drivers,
    mut sys: System,
    st: &mut State,
    sol: &mut Solution,
    clock: &Clock,
    progress: &mut dyn FnMut(&Progress),
) -> Result<System, FeError> {
    let total0 = clock.total0;
    let mut t = 0.0;
    let mut dt = step.initial_increment.min(step.duration).max(step.min_increment);
    let mut inc = 0;
    // The converged assembly at `st` (the predictor of the next increment starts from it).
    let mut last: Option<Assembled> = None;
    let mut last_iters = 0;
    // The displacements before the last converged increment and that increment's length (extrapolation).
    let mut before: Option<(Vec<f64>, f64)> = None;
    while t < step.duration * (1.0 - 1e-12) {
        let t_new = (t + dt).min(step.duration);
        let dt_now = t_new - t;
        let saved = st.clone();
        if !prep.model.contacts.is_empty() {
            let x_start = positions(prep.model, &saved.u);
            sys.contact_facets = prep
                .model
                .contacts
                .iter()
                .zip(&prep.contact_near)
                .map(|(c, near)| {
                    let held = |(&(s, _), tris): (&(usize, f64), &Vec<usize>)| nearest(&x_start, s, &c.master, tris);
                    c.slaves.iter().zip(near).map(held).collect()
                })
                .collect();
        }
        impose(prep, step, d, t_new, total0 + t_new, st);
        let s = ramp(step, t_new);
        let v_target: Vec<f64> = d.vol_ctrl.iter().map(|v| v.map(|(a, b)| a + s * (b - a)).unwrap_or(0.0)).collect();
        // The factorisation left by the previous increment is a usable predictor tangent only if Newton made it
        // there (after a 0-iteration increment it is older, from a less deformed state).
        let frozen = last.as_ref().filter(|_| last_iters > 0);
        let start = match before.as_ref() {
            Some((u_prev, dt_prev)) if opts.extrapolate && load_only(&saved, st, &v_target) => {
                extrapolate(prep, opts, step, &sys, (u_prev, &saved.u, dt_now / dt_prev), st, &v_target, s)
            }
            _ => {
                // The last increment's change, rescaled, as the predictor's first guess (the prescribed motion
                // advances steadily, so the linear response changes little between increments).
                let guess = before.as_ref().filter(|_| opts.extrapolate).map(|(u_prev, dt_prev)| {
                    let rho = dt_now / dt_prev;
                    let mut x0 = vec![0.0; sys.pattern.dim()];
                    for (g, &e) in sys.eq.iter().enumerate() {
                        if e != NONE {
                            x0[e] = rho * (saved.u[g] - u_prev[g]);
                        }
                    }
                    x0
                });
                predict(prep, step, &mut sys, &saved, st, &v_target, s, frozen, guess.as_deref())
            }
        };
        let report = |inc: usize, t: f64, iterations: usize, cutback: bool| Progress {
            step: si + 1,
            steps: clock.steps,
            step_name: &step.name,
            increment: inc,
            time: t,
            duration: step.duration,
            total_time: total0 + t,
            total_duration: clock.total_duration,
            iterations,
            cutback,
        };
        match newton(prep, opts, step, &mut sys, st, &v_target, s, start) {
            Ok((a, iters)) => {
                inc += 1;
                t = t_new;
                // Once per element and increment: an element is in several sets, and the eigenvalues were
                // 10 % of a disc solve.
                let strains: Vec<f64> = a.c_mean.iter().map(max_log_strain).collect();
                sol.increments.push(record(prep, si, step, (inc, t, total0 + t, iters), st, &a, &strains));
                if opts.keep_fields {
                    sol.fields.push(st.u.chunks(3).map(|c| [c[0], c[1], c[2]]).collect());
                    sol.element_strains.push(strains);
                    sol.temperatures.push(st.temp.clone());
                }
                if let Some(old) = last.replace(a) {
                    sys.recycle(old);
                }
                before = Some((saved.u, dt_now));
                last_iters = iters;
                progress(&report(inc, t, iters, false));
                if iters <= 4 {
                    dt = (dt * 1.5).min(step.max_increment);
                }
            }
            Err(f) => {
                *st = saved;
                // The factorisation left behind belongs to a failed iterate: not a predictor for the retry.
                sys.pattern.forget();
                progress(&report(inc, t, opts.max_iterations, true));
                if dt <= step.min_increment * (1.0 + 1e-9) {
                    return Err(FeError::Diverged {
                        step: si + 1,
                        step_name: step.name.clone(),
                        increment: inc + 1,
                        time: t,
                        dt,
                        reason: f.reason,
                        residual: f.residual,
                        tolerance: f.tolerance,
                        worst_node: f.worst_node,
                        worst_element: f.worst_element,
                    });
                }
                dt = (dt * opts.cutback).max(step.min_increment);
            }
        }
    }
    Ok(sys)
}

#[allow(clippy::too_many_arguments)]
fn record(
    prep: &Prepared,
    si: usize,
    step: &Step,
    (inc, t, total, iterations): (usize, f64, f64, usize),
    st: &State,
    a: &Assembled,
    per_element: &[f64],
) -> IncrementResult {
    let m = prep.model;
    let x = positions(m, &st.u);
    let cavities = m
        .cavities
        .iter()
        .enumerate()
        .map(|(c, cav)| CavityResult {
            name: cav.name.clone(),
            pressure: st.p[c],
            volume: cavity::volume(&x, &cav.triangles),
        })
        .collect();
    let reactions = m
        .rigid_bodies
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let t = rigid_translation(prep, st, b);
            let xr = [body.ref_point[0] + t[0], body.ref_point[1] + t[1], body.ref_point[2] + t[2]];
            let mut f = [0.0; 3];
            let mut mo = [0.0; 3];
            for &n in &body.nodes {
                let rn = [a.r[3 * n], a.r[3 * n + 1], a.r[3 * n + 2]];
                let arm: [f64; 3] = std::array::from_fn(|i| x[n][i] - xr[i]);
                let c = cavity::cross(&arm, &rn);
                for i in 0..3 {
                    f[i] += rn[i];
                    mo[i] += c[i];
                }
            }
            RigidReaction { name: body.name.clone(), force: f, moment: mo }
        })
        .collect();
    let strain_of = |ei: usize| per_element[ei];
    let mut strains: Vec<SetStrain> = m
        .element_sets
        .iter()
        .map(|s| SetStrain {
            name: s.name.clone(),
            max_principal_log_strain: s
                .elements
                .iter()
                .filter(|&&e| e < a.c_mean.len())
                .map(|&e| strain_of(e))
                .fold(f64::NEG_INFINITY, f64::max),
        })
        .collect();
    if strains.is_empty() && !a.c_mean.is_empty() {
        strains.push(SetStrain {
            name: "ALL".into(),
            max_principal_log_strain: (0..a.c_mean.len()).map(strain_of).fold(f64::NEG_INFINITY, f64::max),
        });
    }
    IncrementResult {
        step: si + 1,
        step_name: step.name.clone(),
        increment: inc,
        time: t,
        total_time: total,
        iterations,
        cavities,
        reactions,
        strains,
    }
}

/// Nodal thermal strains α(T − T₀) of element `e` into `out`; returns how many were written (0: no expansion).
pub fn thermal_strains(m: &FeModel, e: &Element, temp: &[f64], out: &mut [f64; MAX_NODES]) -> usize {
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
    let m = nalgebra::Matrix3::new(c[0], c[3], c[5], c[3], c[1], c[4], c[5], c[4], c[2]);
    let e = m.symmetric_eigenvalues();
    0.5 * e.max().max(1e-300).ln()
}

/// Whether the step's tangent is symmetric (no follower pressure, not ccx's thermal rule), so LDLᵀ applies.
fn symmetric(prep: &Prepared, step: &Step) -> bool {
    step.pressures.is_empty() && !prep.unsymmetric
}
