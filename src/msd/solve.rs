//! DJR inverse dynamics and the ESN force-dependent kinematics (docs/theory/esn.md, DJR, §3.5).
//!
//! Unknowns per frame: muscle activities a ≥ 0 and, for DJR, the 18 joint reaction forces; for ESN the 36 VKS
//! components q of the six discs. Equations: the 6 × 6 equilibrium equations of L5 … thorax (force, moment about
//! each segment's lower surface node) and, for ESN, the thorax-pelvis driver (3 rotation equations, no reaction).
//!
//! ESN Newton ([choice], equivalent at convergence to AnyBody's FDK "reaction − elastic force → 0" in every disc
//! DOF): at q_k, minimise the criterion over (a, Δq) subject to A(q_k) a + w(q_k) + J Δq = 0 and D Δq = −d(q_k),
//! where w = gravity + external + elastic loads, J = ∂(A a_k + w)/∂q (finite differences, elastic tangent and
//! geometric terms) and D = ∂d/∂q. The linear equalities are polished to rounding after each clarabel solve.
//! Iteration stops when every residual (N, N·m) and the driver error (rad) are below the tolerance.

use super::activity::{Activity, BodyPoint};
use super::cubic::solve_cubic;
use super::model::{reference_point, MsModel, Rigid, BODIES};
use super::recruit::{polish, recruit, RecruitError, Recruited};
use super::report::{EsnReport, FrameReport, UnitFrame};
use super::stiffness::elastic_wrench;
use super::EsnError;
use super::{Criterion, EsnResult, Model, SolveOptions};
use crate::anatomy::geometry::SubjectGeometry;
use crate::anatomy::sn_djr::SnDjrOffsets;
use crate::anatomy::subject::Subject;
use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Result};
use crate::kinematics::djr::rhythm_c;
use crate::kinematics::rotation::matrix_to_rotvec;
use crate::kinematics::{UnitSeries, Vks, VksHistory};
use nalgebra::{DMatrix, DVector, Vector3};
use std::collections::BTreeMap;

/// Nucleus load-sharing correction of eqs. 2.21 and 2.23.
pub(crate) const LOAD_SHARING: f64 = 1.54;
/// Sub-steps of the continuation when a frame does not converge from the previous one.
const CONTINUATION_STEPS: usize = 4;
const DOF_NAMES: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// No equilibrium at `frame` (θ_TP = `angle_deg`), for `reason`.
fn no_equilibrium(frame: usize, angle_deg: f64, reason: String) -> Error {
    EsnError::NoEquilibrium { frame, angle_deg, reason }.into()
}

/// Solve `activity` for `subject` with `model` and `criterion` (module doc); no partial result on error.
pub fn solve(
    subject: &Subject,
    activity: &Activity,
    model: Model,
    criterion: Criterion,
    opts: &SolveOptions,
) -> Result<EsnResult> {
    activity.check(std::path::Path::new("activity"))?;
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) || opts.max_iterations == 0 {
        return Err(EsnError::Options("the tolerance must be positive and max_iterations at least 1".into()).into());
    }
    let ms = MsModel::with_options(subject, opts.mirror_muscles, opts.zero_load)?;
    let geo = SubjectGeometry { surface_nodes: ms.nodes.clone(), joints: ms.joints.clone(), shapes: BTreeMap::new() };
    let offsets: BTreeMap<Unit, SnDjrOffsets> =
        Unit::DISCS.iter().filter_map(|&u| SnDjrOffsets::measure(&geo, u).map(|o| (u, o))).collect();
    let djr_vks = |deg: f64| -> BTreeMap<Unit, Vks> {
        offsets.iter().map(|(&u, o)| (u, o.vks(&Vector3::new(0.0, 0.0, rhythm_c(u) * deg.to_radians())))).collect()
    };
    let mut frames = Vec::new();
    let mut series: BTreeMap<Unit, UnitSeries> = BTreeMap::new();
    let mut q_prev: Option<(f64, BTreeMap<Unit, Vks>)> = None;
    let mut warm: Option<DVector<f64>> = None;
    let mut esn_warm = EsnWarm::default();
    for (fi, fr) in activity.frames.iter().enumerate() {
        let mut loads = vec![BodyPoint { mass_kg: ms.arms_mass, position: fr.arms_com() }];
        if fr.hand_load_kg > 0.0 {
            loads.push(BodyPoint { mass_kg: fr.hand_load_kg, position: fr.hands() });
        }
        let target = djr_vks(fr.angle_deg);
        let sol = match model {
            Model::Djr => djr_frame(&ms, &target, &loads, criterion, opts, fi, &mut warm)?,
            Model::Esn => {
                // Start: the SN driver at the first frame, then the previous solution moved by the driver's change.
                let shifted = |from: &(f64, BTreeMap<Unit, Vks>), to: &BTreeMap<Unit, Vks>| -> BTreeMap<Unit, Vks> {
                    let da = djr_vks(from.0);
                    from.1
                        .iter()
                        .map(|(u, v)| (*u, Vks { t: v.t + to[u].t - da[u].t, r: v.r + to[u].r - da[u].r }))
                        .collect()
                };
                // The first frame starts from the SN driver's rotations with every disc at its zero-load height:
                // the standing skeleton's anatomical heights differ from h0 by up to 2 mm (tens of kN in table
                // 2.2's compression row), a preload the FDK relaxes; starting relaxed saves that descent.
                let relaxed = |t: &BTreeMap<Unit, Vks>| -> BTreeMap<Unit, Vks> {
                    t.iter().map(|(u, v)| (*u, Vks { t: Vector3::new(v.t.x, ms.h0[u], v.t.z), r: v.r })).collect()
                };
                let start = q_prev.as_ref().map_or_else(|| relaxed(&target), |p| shifted(p, &target));
                let saved = esn_warm.clone();
                let s = match esn_frame(&ms, &target, start, &loads, criterion, opts, fi, fr.angle_deg, &mut esn_warm) {
                    Ok(s) => s,
                    // Continuation: from the previous frame in CONTINUATION_STEPS sub-steps of the angle and the
                    // hand load; the intermediate states are not recorded. The first error is the one reported.
                    Err(first) => {
                        let Some(prev) = q_prev.clone() else { return Err(first) };
                        esn_warm = saved;
                        let prev_load = fi.checked_sub(1).map_or(0.0, |k| activity.frames[k].hand_load_kg);
                        let mut state = prev.clone();
                        let mut last = None;
                        for k in 1..=CONTINUATION_STEPS {
                            let f = k as f64 / CONTINUATION_STEPS as f64;
                            let ang = prev.0 + (fr.angle_deg - prev.0) * f;
                            let tk = djr_vks(ang);
                            let mut lk = loads.clone();
                            if let Some(h) = lk.get_mut(1) {
                                h.mass_kg = prev_load + (fr.hand_load_kg - prev_load) * f;
                            }
                            let st = shifted(&state, &tk);
                            let Ok(sk) = esn_frame(&ms, &tk, st, &lk, criterion, opts, fi, fr.angle_deg, &mut esn_warm)
                            else {
                                return Err(first);
                            };
                            state = (ang, sk.vks.clone());
                            last = Some(sk);
                        }
                        last.ok_or(first)?
                    }
                };
                q_prev = Some((fr.angle_deg, s.vks.clone()));
                s
            }
        };
        frames.push(frame_report(&ms, fr.angle_deg, fr.hand_load_kg, &sol));
        for u in Unit::DISCS {
            let e = series.entry(u).or_default();
            let uf = &sol.units[&u];
            e.vks.push(sol.vks[&u]);
            e.force.get_or_insert_with(Vec::new).push(uf.0);
            e.moment.get_or_insert_with(Vec::new).push(uf.1);
            e.pressure.get_or_insert_with(Vec::new).push(uf.2);
        }
    }
    fill_shares(&mut frames);
    let model_name = match model {
        Model::Esn => "esn",
        Model::Djr => "djr",
    };
    let crit = match criterion {
        Criterion::Cubic => "cubic",
        Criterion::Quadratic => "quadratic",
        Criterion::MinMax => "minmax",
    };
    let notes = notes(model, opts.zero_load);
    let mut meta = BTreeMap::new();
    meta.insert("subject".to_string(), subject.name.clone());
    meta.insert("model".to_string(), model_name.to_string());
    meta.insert("criterion".to_string(), crit.to_string());
    meta.insert("activity".to_string(), activity.name.clone());
    meta.insert("source".to_string(), "kdfem esn (Jaradat 2022, ch. 2)".to_string());
    // The standing frame (θ_TP = 0, no hand load) is the FE models' reference: they are built on the anatomical
    // standing geometry (the initial poses) and driven by the VKS changes from this frame.
    if let Some(k) = activity.frames.iter().position(|f| f.angle_deg == 0.0 && f.hand_load_kg == 0.0) {
        meta.insert(crate::kinematics::STANDING_FRAME_KEY.to_string(), k.to_string());
    }
    let mut history = VksHistory {
        times: (0..activity.frames.len()).map(|i| i as f64).collect(),
        input_angle_deg: Some(activity.frames.iter().map(|f| f.angle_deg).collect()),
        units: series,
        initial: ms.nodes.clone(),
        meta,
        notes: notes.clone(),
    };
    crate::kinematics::jumps::note_jumps(&mut history);
    let notes = history.notes.clone();
    let report = EsnReport {
        model: model_name.into(),
        criterion: crit.into(),
        activity: activity.name.clone(),
        subject: subject.name.clone(),
        options: opts.clone(),
        frames,
        notes,
    };
    Ok(EsnResult { history, report })
}

fn notes(model: Model, zero_load: super::ZeroLoad) -> Vec<String> {
    let mut n = vec![
        "reduced lumbar model: MyoTorso skeleton and 210 fascicles, sacrum fixed (no hips, no legs), no ligaments, \
         no facet joints, no intra-abdominal pressure"
            .to_string(),
        match zero_load {
            super::ZeroLoad::ParallelEndplates => {
                "ESN (elastic surface nodes) zero load at parallel endplates (Jaradat 2022, eqs. 2.4-2.5): surface nodes at the \
                 endplate centres of the standing skeleton, discs pre-bent by their standing wedges"
                    .to_string()
            }
            super::ZeroLoad::StandingSkeleton => {
                "ESN (elastic surface nodes) zero load at the standing skeleton (physiological neutral, not the \
                 dissertation's model): upper nodes placed h0 above the lower nodes"
                    .to_string()
            }
        },
        "flexion/extension moment: constant terms of Jaradat 2022 table 2.2 removed so M(0) = 0 (our reading); the slope \
         kink at 0 is not blended but solved as a nonsmooth equilibrium (active set)"
            .to_string(),
    ];
    if model == Model::Djr {
        n.push("DJR (default joints and rhythm): force/moment columns are the joint reaction on the upper segment (no moment)".into());
    }
    n
}

/// A solved frame.
struct FrameSol {
    vks: BTreeMap<Unit, Vks>,
    /// Per unit: force and moment in the lower node frame, pressure (Pa).
    units: BTreeMap<Unit, (Vector3<f64>, Vector3<f64>, f64)>,
    activity: DVector<f64>,
    iterations: usize,
    ip_iterations: u32,
    residual: f64,
    /// Discs held at the flexion/extension kink (θz = 0) at the solution (ESN).
    at_kink: Vec<String>,
}

fn why(cause: RecruitError, frame: usize) -> Error {
    EsnError::Recruitment { frame, cause }.into()
}

fn weights(a: &DVector<f64>, free: usize) -> DVector<f64> {
    DVector::from_iterator(a.len() + free, a.iter().map(|v| v.abs() + 1e-9).chain(std::iter::repeat_n(1.0, free)))
}

fn hstack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    m.view_mut((0, 0), a.shape()).copy_from(a);
    m.view_mut((0, a.ncols()), b.shape()).copy_from(b);
    m
}

fn djr_frame(
    ms: &MsModel,
    vks: &BTreeMap<Unit, Vks>,
    loads: &[BodyPoint],
    criterion: Criterion,
    opts: &SolveOptions,
    frame: usize,
    warm: &mut Option<DVector<f64>>,
) -> Result<FrameSol> {
    let g = ms.config_from_vks(vks);
    let a = ms.muscle_matrix(&g);
    let mut b_mat = DMatrix::zeros(36, 18);
    for (k, u) in Unit::DISCS.iter().enumerate() {
        let p = g[&u.lower()].point(&ms.joints[u].r);
        for d in 0..3 {
            b_mat.set_column(3 * k + d, &ms.pair_force(&g, *u, &p, &Vector3::ith(d, 1.0)));
        }
    }
    let w = external(ms, &g, loads, opts);
    let rhs = -w;
    let fast = if criterion == Criterion::Cubic { djr_cubic(&a, &b_mat, &rhs, warm) } else { None };
    log::trace!("djr frame {frame}: dual {}", fast.as_ref().map_or(-1, |r| r.iterations as i64));
    let Recruited { activity, free, iterations } = match fast {
        Some(r) => r,
        None => recruit(&a, &b_mat, &rhs, criterion).map_err(|e| why(e, frame))?,
    };
    let m = hstack(&a, &b_mat);
    let x0 = DVector::from_iterator(228, activity.iter().chain(free.iter()).copied());
    let x = polish(&m, &x0, &rhs, &weights(&activity, 18));
    let residual = (&m * &x - &rhs).amax();
    let act = x.rows(0, 210).map(|v| v.max(0.0));
    let mut units = BTreeMap::new();
    for (k, u) in Unit::DISCS.iter().enumerate() {
        let f = Vector3::new(x[210 + 3 * k], x[211 + 3 * k], x[212 + 3 * k]);
        let lower = g[&u.lower()].pose(&ms.nodes[u].lower);
        let ep_u = g[&u.upper()].pose(&ms.endplates[u].upper).axes.column(1).into_owned();
        let ep_l = g[&u.lower()].pose(&ms.endplates[u].lower).axes.column(1).into_owned();
        let p = LOAD_SHARING * (f.dot(&ep_u).abs() + f.dot(&ep_l).abs()) / (2.0 * ms.area[u]);
        units.insert(*u, (lower.axes.transpose() * f, Vector3::zeros(), p));
    }
    Ok(FrameSol {
        vks: vks.clone(),
        units,
        activity: act,
        iterations: 1,
        ip_iterations: iterations,
        residual,
        at_kink: Vec::new(),
    })
}

/// Cubic DJR recruitment by the dual Newton of [`solve_cubic`]: the reactions z are free, so the multipliers λ of
/// A a + B z = rhs satisfy Bᵀλ = 0; with λ = N μ (N an orthonormal basis of B's left null space) the problem is
/// min Σa³ s.t. NᵀA a = Nᵀrhs, and z follows from B z = rhs − A a by least squares. `warm` carries λ between frames.
fn djr_cubic(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    rhs: &DVector<f64>,
    warm: &mut Option<DVector<f64>>,
) -> Option<Recruited> {
    let m = b.nrows();
    let btb = b.tr_mul(b);
    let btb_inv = btb.clone().cholesky()?.inverse();
    let proj = DMatrix::identity(m, m) - b * btb_inv * b.transpose();
    let eig = nalgebra::SymmetricEigen::new(proj);
    let cols: Vec<usize> = (0..m).filter(|&k| eig.eigenvalues[k] > 0.5).collect();
    let n = DMatrix::from_fn(m, cols.len(), |r, c| eig.eigenvectors[(r, cols[c])]);
    let l = n.tr_mul(a);
    let c = n.tr_mul(rhs);
    let mu0 = warm.as_ref().map(|lam| n.tr_mul(lam));
    let tol = 1e-10 * c.amax().max(1.0);
    let sol = solve_cubic(&l, &c, None, mu0.as_ref(), tol, 80)?;
    let resid = rhs - a * &sol.activity;
    let z = btb.cholesky()?.solve(&b.tr_mul(&resid));
    *warm = Some(&n * &sol.multipliers);
    Some(Recruited { activity: sol.activity, free: z, iterations: sol.iterations })
}

fn external(ms: &MsModel, g: &BTreeMap<Segment, Rigid>, loads: &[BodyPoint], opts: &SolveOptions) -> DVector<f64> {
    if opts.gravity {
        ms.external_loads(g, loads)
    } else {
        DVector::zeros(36)
    }
}

fn q_to_vks(q: &DVector<f64>) -> BTreeMap<Unit, Vks> {
    Unit::DISCS
        .iter()
        .enumerate()
        .map(|(k, &u)| {
            let t = Vector3::new(q[6 * k], q[6 * k + 1], q[6 * k + 2]);
            let r = Vector3::new(q[6 * k + 3], q[6 * k + 4], q[6 * k + 5]);
            (u, Vks { t, r })
        })
        .collect()
}

fn vks_to_q(v: &BTreeMap<Unit, Vks>) -> DVector<f64> {
    let mut q = DVector::zeros(36);
    for (k, u) in Unit::DISCS.iter().enumerate() {
        let x = v.get(u).copied().unwrap_or_default();
        for d in 0..3 {
            q[6 * k + d] = x.t[d];
            q[6 * k + 3 + d] = x.r[d];
        }
    }
    q
}

/// Per unit: elastic force and moment in the lower node frame.
type UnitWrenches = BTreeMap<Unit, (Vector3<f64>, Vector3<f64>)>;

/// Elastic loads (36) and the per-unit wrench in the lower frame; Err names the unit and DOF out of range.
fn elastic(
    ms: &MsModel,
    g: &BTreeMap<Segment, Rigid>,
    v: &BTreeMap<Unit, Vks>,
) -> std::result::Result<(DVector<f64>, UnitWrenches), String> {
    let mut w = DVector::zeros(36);
    let mut per = BTreeMap::new();
    for u in Unit::DISCS {
        let x = v[&u];
        let (f, m) = elastic_wrench(&x.t, &x.r, ms.h0[&u]).map_err(|e| format!("unit {u}: {e}"))?;
        let lower = g[&u.lower()].pose(&ms.nodes[&u].lower);
        let upper = g[&u.upper()].pose(&ms.nodes[&u].upper);
        w += ms.pair_force(g, u, &upper.r, &(lower.axes * f));
        w += ms.pair_moment(u, &(lower.axes * m));
        per.insert(u, (f, m));
    }
    Ok((w, per))
}

/// Activities, multipliers (driver rows, then one per disc held at the kink) and the kink set carried from one
/// ESN frame to the next (warm start).
#[derive(Debug, Clone, Default)]
struct EsnWarm {
    act: Option<DVector<f64>>,
    mu: Option<DVector<f64>>,
    kink: [bool; 6],
}

/// Sign changes of a disc's θz within a frame after which the disc is held at the kink (branch cycling).
const KINK_AFTER_FLIPS: usize = 2;
/// Releases of a disc from the kink within a frame before the kink is accepted as it is (guards against cycling
/// between the kink and a branch when the release test is degenerate).
const MAX_RELEASES: usize = 2;
/// Distance from the kink (rad) at which a released disc restarts on its new branch.
const RELEASE_NUDGE: f64 = 1e-6;

/// Weight of the driver error (rad) against the equilibrium residuals (N, N·m) in the line-search merit.
const DRIVER_WEIGHT: f64 = 1e3;
/// Largest proximal weight: beyond it the dual Newton loses accuracy and the damping stops helping.
const MAX_PROX: f64 = 1e3;
/// Newton iterations of a frame before the feasibility phase may start (esn_frame). The optimality part of the
/// SQP step converges only linearly (no Lagrangian curvature in q), so the later this starts, the closer the
/// activities are to the criterion's optimum; 40 lets the standing frame, started from the SN driver, reach the
/// path-followed optimum closely at the cost of a few more iterations.
const FEASIBILITY_AFTER: usize = 40;

/// One ESN frame: Newton on F(q, a) = (A(q) a + w(q), d(q)) = 0 with, at each iterate, the activities of the
/// cubic criterion subject to the linearised equations (module doc). The step (Δq, Δa) solves J_F (Δq, Δa) = −F
/// exactly (J_F = [J, A; D, 0], J by finite differences at the current activities), so it is a descent
/// direction of ‖F‖²: the line search moves q *and* a along it, which is what removes the limit cycle between
/// re-recruited activities and geometry. When a full step is refused, a proximal term (ρ/2)‖a − a_k‖² damps
/// the next recruitment; it vanishes at convergence, so the solution is the criterion's optimum.
#[allow(clippy::too_many_arguments)]
fn esn_frame(
    ms: &MsModel,
    target: &BTreeMap<Unit, Vks>,
    start: BTreeMap<Unit, Vks>,
    loads: &[BodyPoint],
    criterion: Criterion,
    opts: &SolveOptions,
    frame: usize,
    angle: f64,
    warm: &mut EsnWarm,
) -> Result<FrameSol> {
    let target_rot = ms.config_from_vks(target)[&Segment::Thorax].rot;
    let residual =
        |q: &DVector<f64>, act: &DVector<f64>| -> std::result::Result<(DVector<f64>, Vector3<f64>), String> {
            let v = q_to_vks(q);
            let g = ms.config_from_vks(&v);
            let (e, _) = elastic(ms, &g, &v)?;
            let r = ms.muscle_load(&g, act) + external(ms, &g, loads, opts) + e;
            let d = matrix_to_rotvec(&(g[&Segment::Thorax].rot * target_rot.transpose()));
            Ok((r, d))
        };
    // ℓ1 exact-penalty merit Σa³ + π_r‖r‖₁ + π_d‖d‖₁: the step moves along the equations *and* towards the
    // criterion's optimum, so a merit of the residual alone would refuse the optimality part of it.
    let merit = |r: &DVector<f64>, d: &Vector3<f64>, a: &DVector<f64>, pr: f64, pd: f64, feasibility: bool| {
        let crit: f64 =
            if criterion == Criterion::Cubic && !feasibility { a.iter().map(|v| v * v * v).sum() } else { 0.0 };
        crit + pr * r.iter().map(|v| v.abs()).sum::<f64>() + pd * d.iter().map(|v| v.abs()).sum::<f64>()
    };
    let out_of_range = |m: String| no_equilibrium(frame, angle, format!("{m}; no equilibrium found"));
    let n = ms.muscles.len();
    let mut q = vks_to_q(&start);
    let mut act = warm.act.clone().filter(|a| a.len() == n).unwrap_or_else(|| DVector::zeros(n));
    let mut mu = warm.mu.clone();
    // Active set of the flexion/extension kink (module doc of stiffness.rs): a disc in `kink` is held at θz = 0
    // and its z moment is replaced by a reaction that the recruitment must make zero. Free discs use the true
    // piecewise moment (semismooth Newton); a free disc whose θz changes sign KINK_AFTER_FLIPS times is put on
    // the kink. At convergence the kink's one-sided directional derivatives of the criterion decide whether a
    // held disc is released, and to which side.
    let mut kink = warm.kink;
    let mut mu_set: Vec<usize> = (0..6).filter(|&k| kink[k]).collect();
    let mut flips = [0usize; 6];
    let mut releases = [0usize; 6];
    let mut forced = 0usize;
    let mut pending_release: Option<(usize, bool)> = None;
    // Iteration at which the current active set began: the feasibility phase counts from it, so a changed
    // problem (a disc released or held) is first solved for optimality, not just for the nearest equilibrium.
    let mut phase_start = 0usize;
    for k in 0..6 {
        if kink[k] {
            q[6 * k + 5] = 0.0;
        }
    }
    let mut ip = 0u32;
    let mut rho = 0.0f64;
    let mut stalled = false;
    let mut feasibility = false;
    // Penalty weights of the merit (per N or N·m, per rad); grown from the multipliers.
    let (mut pen_r, mut pen_d) = (1e-6f64, DRIVER_WEIGHT * 1e-6);
    for it in 1..=opts.max_iterations {
        let (r, d) = residual(&q, &act).map_err(out_of_range)?;
        if r.amax().max(d.amax()) < opts.tolerance {
            // A disc held at the kink whose release lowers the criterion leaves it, on the side that does.
            if let Some((k, ext)) = pending_release.take().filter(|&(k, _)| kink[k] && releases[k] < MAX_RELEASES) {
                releases[k] += 1;
                kink[k] = false;
                flips[k] = 0;
                q[6 * k + 5] = if ext { RELEASE_NUDGE } else { -RELEASE_NUDGE };
                phase_start = it;
                feasibility = false;
                rho = 0.0;
                continue;
            }
            warm.act = Some(act.clone());
            warm.mu = mu;
            warm.kink = kink;
            return Ok(finish(ms, &q, &act, r.amax(), it, ip, &kink));
        }
        let kinked: Vec<usize> = (0..6).filter(|&k| kink[k]).collect();
        if kinked != mu_set {
            // New rows: keep the driver multipliers, start the kink rows from zero.
            mu = mu.map(|m| {
                DVector::from_iterator(3 + kinked.len(), (0..3 + kinked.len()).map(|i| if i < 3 { m[i] } else { 0.0 }))
            });
            mu_set = kinked.clone();
        }
        // Feasibility phase: near the solution the optimality part of the step (along the equations' manifold)
        // converges only linearly and keeps the residual at ~1e-4; there the proximal term is held at its
        // maximum and the merit is the residual alone, so Newton closes the equations quadratically with
        // activities that differ from the criterion's optimum by O(residual).
        if !feasibility && it > phase_start + FEASIBILITY_AFTER && r.amax() < 1e-2 {
            feasibility = true;
        }
        if feasibility {
            rho = MAX_PROX;
        }
        // Jacobians by forward differences at fixed activities.
        let mut j = DMatrix::zeros(36, 36);
        let mut dmat = DMatrix::zeros(3, 36);
        for c in 0..36 {
            let h = if c % 6 < 3 { 1e-8 } else { 1e-7 };
            let mut qh = q.clone();
            qh[c] += h;
            let (rh, dh) = residual(&qh, &act).map_err(out_of_range)?;
            j.set_column(c, &((rh - &r) / h));
            dmat.set_column(c, &((dh - d) / h));
        }
        let g = ms.config_from_vks(&q_to_vks(&q));
        let a_mat = ms.muscle_matrix(&g);
        // Discs on the kink: θz stays 0, its column becomes the reaction moment ρ about the disc's z axis (which
        // does not move the driver). The one-sided columns are kept for the release test.
        let mut one_sided = Vec::new();
        for &k in &kinked {
            let c = 6 * k + 5;
            let u = Unit::DISCS[k];
            one_sided.push((j.column(c).into_owned(), Vector3::new(dmat[(0, c)], dmat[(1, c)], dmat[(2, c)])));
            let lower = g[&u.lower()].pose(&ms.nodes[&u].lower);
            j.set_column(c, &ms.pair_moment(u, &(lower.axes * Vector3::z())));
            dmat.column_mut(c).fill(0.0);
        }
        // Eliminate Δq = −J⁻¹(A a + base) (base = loads at q_k without the muscles); the driver D Δq = −d then
        // leaves 3 equalities on the activities: (D J⁻¹ A) a = d − D J⁻¹ base, and each kink disc one more,
        // ρ = 0: (J⁻¹A)_ρ a = −(J⁻¹ base)_ρ.
        let base = &r - &a_mat * &act;
        let lu = j.clone().lu();
        let (Some(ja), Some(jb)) = (lu.solve(&a_mat), lu.solve(&base)) else {
            return Err(no_equilibrium(
                frame,
                angle,
                "the disc stiffness matrix is singular at this configuration; no equilibrium found".into(),
            ));
        };
        let nk = kinked.len();
        let mut lhs = DMatrix::zeros(3 + nk, n);
        lhs.rows_mut(0, 3).copy_from(&(&dmat * &ja));
        let mut rhs = DVector::zeros(3 + nk);
        rhs.rows_mut(0, 3).copy_from(&(DVector::from_column_slice(d.as_slice()) - &dmat * &jb));
        for (i, &k) in kinked.iter().enumerate() {
            lhs.set_row(3 + i, &ja.row(6 * k + 5));
            rhs[3 + i] = -jb[6 * k + 5];
        }
        let tol_c = 1e-10 * rhs.amax().max(1e-9);
        let fast = if criterion == Criterion::Cubic {
            solve_cubic(&lhs, &rhs, Some((rho, &act)), mu.as_ref(), tol_c, 80)
        } else {
            None
        };
        let fast_ok = fast.is_some();
        let fresh = match fast {
            Some(s) => {
                ip += s.iterations;
                // Exact-penalty weights of the merit: at least twice the multipliers of the linearised equations
                // (λ = J⁻ᵀDᵀμ for the equilibrium rows, μ for the driver), never decreasing within a frame.
                let mu_d = s.multipliers.rows(0, 3).into_owned();
                let mut gv = dmat.transpose() * &mu_d;
                for (i, &k) in kinked.iter().enumerate() {
                    gv[6 * k + 5] += s.multipliers[3 + i];
                }
                let lam = j.transpose().lu().solve(&gv);
                pen_r = pen_r.max(2.0 * lam.map_or(0.0, |l| l.amax()));
                pen_d = pen_d.max(2.0 * mu_d.amax());
                pending_release = release_test(&lu, &dmat, &kinked, &one_sided, &s.multipliers);
                mu = Some(s.multipliers);
                s.activity
            }
            None => {
                let rec = recruit(&lhs, &DMatrix::zeros(3, 0), &rhs, criterion).map_err(|e| why(e, frame))?;
                ip += rec.iterations;
                polish(&lhs, &rec.activity, &rhs, &weights(&rec.activity, 0)).map(|v| v.max(0.0))
            }
        };
        let mut dq = -(&ja * &fresh + &jb);
        // One step of iterative refinement: J is ill-conditioned along the column's soft modes in flexion, and
        // the rounding of J⁻¹A a would otherwise floor the residual near the tolerance.
        let lin = &j * &dq + &a_mat * &fresh + &base;
        if let Some(corr) = lu.solve(&lin) {
            dq -= corr;
        }
        // On the kink the ρ entries are reactions (zero by the kink rows), not rotations.
        for &k in &kinked {
            dq[6 * k + 5] = 0.0;
        }
        let da = &fresh - &act;
        // Step limit: at most 0.5 mm and 1° per step (the moment polynomials are stiff far from the start).
        let mut scale: f64 = 1.0;
        for c in 0..36 {
            let lim = if c % 6 < 3 { 5e-4 } else { 1f64.to_radians() };
            if dq[c].abs() > lim {
                scale = scale.min(lim / dq[c].abs());
            }
        }
        // Backtracking on ‖F‖² along (Δq, Δa) (Armijo; the directional derivative is −2‖F‖² at a full step).
        let now = merit(&r, &d, &act, pen_r, pen_d, feasibility);
        let mut alpha = scale;
        let mut accepted = None;
        for _ in 0..30 {
            let (qt, at) = (&q + &dq * alpha, &act + &da * alpha);
            if let Ok((rt, dt)) = residual(&qt, &at) {
                if merit(&rt, &dt, &at, pen_r, pen_d, feasibility) < now {
                    accepted = Some((qt, at));
                    break;
                }
            }
            alpha *= 0.5;
        }
        if log::log_enabled!(log::Level::Trace) {
            // Smallest singular value of the rotational block of J (N·m/rad): the column's stability margin.
            let rot: Vec<usize> = (0..36).filter(|c| c % 6 >= 3).collect();
            let jr = DMatrix::from_fn(18, 18, |a, b| j[(rot[a], rot[b])]);
            log::trace!(
                "esn frame {frame} it {it}: |r| {:.3e} |d| {:.3e} alpha {alpha:.3e} scale {scale:.3e} rho {rho:.1e} \
                 dual {} smin_rot {:.3e} amax {:.3} kink {kinked:?} theta_z {:?}",
                r.amax(),
                d.amax(),
                fast_ok,
                jr.singular_values().min(),
                act.amax(),
                (0..6).map(|k| (q[6 * k + 5].to_degrees() * 1e3).round() / 1e3).collect::<Vec<_>>()
            );
        }
        let Some((qn, an)) = accepted else {
            // A stalled step next to the kink: hold the free disc nearest to it there and go on.
            let near = (0..6)
                .filter(|&k| !kink[k] && q[6 * k + 5].to_degrees().abs() < super::stiffness::KINK_BAND_DEG)
                .min_by(|&a, &b| q[6 * a + 5].abs().total_cmp(&q[6 * b + 5].abs()));
            if let (Some(k), true) = (near, forced < 3) {
                forced += 1;
                kink[k] = true;
                q[6 * k + 5] = 0.0;
                phase_start = it;
                feasibility = false;
                continue;
            }
            stalled = true;
            break;
        };
        // Branch cycling: a free disc whose θz keeps changing sign is put on the kink.
        for k in 0..6 {
            let c = 6 * k + 5;
            if !kink[k] && q[c] * qn[c] < 0.0 {
                flips[k] += 1;
            }
        }
        q = qn;
        act = an;
        for k in 0..6 {
            if !kink[k] && flips[k] >= KINK_AFTER_FLIPS {
                kink[k] = true;
                q[6 * k + 5] = 0.0;
                phase_start = it;
                feasibility = false;
            }
        }
        // Full steps relax the proximal damping, refused ones strengthen it.
        rho = if alpha >= scale * 0.999 {
            if rho > 1e-6 {
                rho * 0.1
            } else {
                0.0
            }
        } else {
            (rho * 10.0).clamp(0.1, MAX_PROX)
        };
    }
    // No convergence: name the largest residual.
    let (r, d) = residual(&q, &act).map_err(out_of_range)?;
    let (k, val) = r.iter().enumerate().fold((0, 0.0f64), |b, (i, v)| if v.abs() > b.1.abs() { (i, *v) } else { b });
    let seg = BODIES[k / 6];
    let unit = Unit::DISCS.iter().find(|u| u.upper() == seg).copied().unwrap_or(Unit::T12L1);
    let at_kink: Vec<String> = Unit::DISCS
        .iter()
        .enumerate()
        .filter(|(k, _)| kink[*k] || q[6 * k + 5].to_degrees().abs() < super::stiffness::KINK_BAND_DEG)
        .map(|(_, u)| u.to_string())
        .collect();
    let hint = if act.amax() > 1.0 {
        " (muscle activities above 1: the muscles are too weak for the load)".to_string()
    } else if !at_kink.is_empty() {
        format!(
            " (Newton stalled: {} at the flexion/extension kink of the disc moment, |θz| < {}°, where the optimum \
             is not smooth)",
            at_kink.join(", "),
            super::stiffness::KINK_BAND_DEG
        )
    } else if stalled {
        " (Newton stalled: no step along the Newton direction reduces the residual)".to_string()
    } else {
        " (Newton stalled: the disc stiffness is too low for the load, or the step limit is too tight)".to_string()
    };
    Err(no_equilibrium(
        frame,
        angle,
        format!(
            "no equilibrium after {} iterations; largest residual {val:.3e} in {} of {} (the disc unit below it is \
             {unit}), driver error {:.2e} rad{hint}",
            opts.max_iterations,
            DOF_NAMES[k % 6],
            seg.label(),
            d.amax()
        ),
    ))
}

/// Release test of the discs held at the kink (one at a time). With θz = t imposed on disc k, the criterion's
/// value V(t) has the one-sided derivatives V'(0±) = μᵀ ∂c/∂t, c the right-hand side of the reduced equalities:
/// μ_dᵀ(D_k − D̃v) − Σ_j ν_j v_j − ν_k (s − s_fd), v = J̃⁻¹ J_k, with s the branch slope (extension for t > 0,
/// flexion for t < 0) and s_fd the slope in the forward-difference column J_k (the extension one, taken at 0).
/// The kink is the solution when V'(0+) ≥ 0 ≥ V'(0−), i.e. the slope −B/ν_k that would make it stationary lies
/// between the two one-sided slopes. Otherwise returns the disc and side (true = extension) of steepest descent.
fn release_test(
    lu: &nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    dmat: &DMatrix<f64>,
    kinked: &[usize],
    one_sided: &[(DVector<f64>, Vector3<f64>)],
    mult: &DVector<f64>,
) -> Option<(usize, bool)> {
    use super::stiffness::{SLOPE_EXT0, SLOPE_FLEX0};
    let per_rad = 180.0 / std::f64::consts::PI;
    let (s_e, s_f) = (SLOPE_EXT0 * per_rad, SLOPE_FLEX0 * per_rad);
    let mu_d = Vector3::new(mult[0], mult[1], mult[2]);
    let mut best: Option<(usize, bool, f64)> = None;
    for (i, &k) in kinked.iter().enumerate() {
        let (col, dcol) = &one_sided[i];
        let v = lu.solve(col)?;
        let dv = dmat * &v;
        let mut b = mu_d.dot(&(dcol - Vector3::new(dv[0], dv[1], dv[2])));
        for (jj, &kj) in kinked.iter().enumerate() {
            b -= mult[3 + jj] * v[6 * kj + 5];
        }
        let nu = mult[3 + i];
        let vp = b; // s = s_fd = s_e
        let vm = b - nu * (s_f - s_e);
        let tol = 1e-6 * (vp.abs() + vm.abs()) + 1e-14;
        for (ext, descent) in [(true, -vp), (false, vm)] {
            if descent > tol && best.is_none_or(|bb| descent > bb.2) {
                best = Some((k, ext, descent));
            }
        }
    }
    best.map(|(k, ext, _)| (k, ext))
}

fn finish(
    ms: &MsModel,
    q: &DVector<f64>,
    act: &DVector<f64>,
    residual: f64,
    iterations: usize,
    ip: u32,
    kink: &[bool; 6],
) -> FrameSol {
    let v = q_to_vks(q);
    let g = ms.config_from_vks(&v);
    let mut units = BTreeMap::new();
    // elastic() succeeded at this q in the last evaluation, so the wrench is in range.
    if let Ok((_, per)) = elastic(ms, &g, &v) {
        for (u, (f, m)) in per {
            let lower = g[&u.lower()].pose(&ms.nodes[&u].lower);
            let upper = g[&u.upper()].pose(&ms.nodes[&u].upper);
            // Eq. 2.22: F_E in S_upper's frame; eq. 2.23.
            let f_up = upper.axes.transpose() * (lower.axes * f);
            let p = LOAD_SHARING * (f.y.abs() + f_up.y.abs()) / (2.0 * ms.area[&u]);
            units.insert(u, (f, m, p));
        }
    }
    let _ = reference_point;
    let at_kink = Unit::DISCS.iter().zip(kink).filter(|(_, k)| **k).map(|(u, _)| u.name().to_string()).collect();
    FrameSol { vks: v, units, activity: act.clone(), iterations, ip_iterations: ip, residual, at_kink }
}

fn frame_report(ms: &MsModel, angle: f64, load: f64, s: &FrameSol) -> FrameReport {
    let mut by_group: BTreeMap<String, f64> = BTreeMap::new();
    for (m, a) in ms.muscles.iter().zip(s.activity.iter()) {
        *by_group.entry(m.group.clone()).or_default() += a * m.strength;
    }
    let units = s
        .units
        .iter()
        .map(|(u, (f, m, p))| {
            let v = s.vks[u];
            let uf = UnitFrame {
                t: v.t.into(),
                r: v.r.into(),
                force: (*f).into(),
                moment: (*m).into(),
                compression_n: f.y,
                shear_n: f.x,
                pressure_mpa: p / 1e6,
                sagittal_share: 0.0,
            };
            (u.name().to_string(), uf)
        })
        .collect();
    FrameReport {
        angle_deg: angle,
        hand_load_kg: load,
        units,
        muscle_force_by_group_n: by_group,
        max_activity: s.activity.amax(),
        sum_activity_cubed: s.activity.iter().map(|a| a * a * a).sum(),
        iterations: s.iterations,
        ip_iterations: s.ip_iterations,
        residual: s.residual,
        at_kink: s.at_kink.clone(),
    }
}

/// Each unit's share of the change of the summed sagittal rotation (L1-sacrum: the five lumbar discs).
fn fill_shares(frames: &mut [FrameReport]) {
    let lumbar = ["L5Sacrum", "L4L5", "L3L4", "L2L3", "L1L2"];
    let Some(first) = frames.first().cloned() else { return };
    for f in frames.iter_mut() {
        let d: BTreeMap<&str, f64> = lumbar
            .iter()
            .map(|n| (*n, f.units.get(*n).map_or(0.0, |u| u.r[2]) - first.units.get(*n).map_or(0.0, |u| u.r[2])))
            .collect();
        let total: f64 = d.values().sum();
        for n in lumbar {
            if let Some(u) = f.units.get_mut(n) {
                u.sagittal_share = if total.abs() > 1e-9 { d[n] / total } else { 0.0 };
            }
        }
    }
}
