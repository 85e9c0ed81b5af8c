//! `kdfem check`: deck validation, kinematics replay, material stability (issue 5), and with `--solve` the
//! reduced nonlinear FE solve of the deck (issue 6, docs/reference/fe-solve.md).
//!
//! Exit codes: 0 clean (and solved); 1 the deck cannot be turned into a solver model; 3 the check found
//! errors, or the solve diverged (the message names the step, increment, residual and worst node/element).

use crate::check::{self, Options};
use crate::error::{Error, Result};
use crate::fe::{FeError, FeModel, Solution, SolverOptions};
use crate::fe_adapter::{model_and_resolved, DeckOptions};
use crate::inp::Dialect;
use crate::kinematics::VksHistory;
use crate::msd_io::{self, Format};
use crate::output::solve::{
    canal_calipers, canal_csv, canal_history, canal_sections, cavity_csv, increments_csv, segment_stresses, solve_json,
    CaliperCut, CanalLengths,
};
use crate::output::svg::{line_chart, Series};
use crate::tissue::canal::measures::{measured_rings, MeasuredRing, Section, Tissue};
use crate::tissue::disc::nucleus::{nucleus_pressure, nucleus_source, NucleusSource};
use crate::tissue::disc::pressure::NP_SET;
use crate::{fsio, Location};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `kdfem check` (the README's command-line contract); `main.rs` fills them from the command line.
#[derive(Debug, Clone)]
pub struct CheckArgs {
    /// The deck to check (required unless `list_rules`).
    pub deck: Option<PathBuf>,
    /// Print every rule (code, severity, what it finds) and return.
    pub list_rules: bool,
    /// Rule codes whose findings are left out; the exit code counts the rest.
    pub allow: Vec<String>,
    /// Also solve the reduced nonlinear FE model (writes the [`SOLVE_FILES`] beside the report stem).
    pub solve: bool,
    /// Write the findings (and the replay comparison) as JSON to this file.
    pub report: Option<PathBuf>,
    /// Solver the deck is meant for; `Calculix` adds the rules for what CalculiX 2.20 refuses or misreads.
    pub dialect: Dialect,
    /// MSD output text to compare the deck's replayed vertebral kinematics with.
    pub vks: Option<PathBuf>,
    /// How the `vks` file is read (unit overrides, column map).
    pub read: super::MsdReadArgs,
    /// Folder for the solve's outputs (default: the report's folder, else the deck's).
    pub out: Option<PathBuf>,
    /// With `solve`, also write the deformed mesh of every converged increment for ParaView.
    pub vtu: bool,
    /// With `solve`, how C3D8I elements are solved.
    pub c3d8i: C3d8i,
    /// With `solve`, the Newton force tolerance relative to the reference force norm (default: the solver's).
    pub force_tol: Option<f64>,
    /// With `solve`, solve what the solver models even when the deck has parts it leaves out.
    pub partial: bool,
}

/// How `kdfem check --solve` treats C3D8I elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum C3d8i {
    /// Incompatible modes (the deck's element, as ccx and ABAQUS solve it).
    #[default]
    Modes,
    /// Mean-dilatation C3D8 (stable under the large compressions where the modes stall Newton).
    MeanDilatation,
}

/// The files `--solve` writes beside `<stem>`, in the order it writes them; the last only for a deck that names
/// the canal's measurement rings.
pub const SOLVE_FILES: [&str; 5] = [".solve.json", ".increments.csv", ".cavity.csv", ".pressure.svg", ".canal.csv"];

/// Run `kdfem check`: exit 3 when errors are found or a solve diverges.
pub fn run(args: &CheckArgs) -> Result<super::Report> {
    if args.list_rules {
        return Ok(super::Report { text: check::registry::listing(), exit: 0 });
    }
    let dialect = args.dialect;
    let deck = deck_of(args)?;
    // A deck that cannot be opened is an input error (exit 1), not a failed check.
    std::fs::File::open(deck).map_err(|e| Error::io(deck, e))?;
    let inputs: Vec<&Path> = std::iter::once(deck).chain(args.vks.as_deref()).chain(args.read.inputs()).collect();
    if let Some(p) = &args.report {
        fsio::check_output(p, &inputs)?;
    }
    if args.solve {
        let (dir, stem) = outputs(args);
        fsio::check_output_folder(&dir)?;
        let files: Vec<PathBuf> = SOLVE_FILES.iter().map(|x| dir.join(format!("{stem}{x}"))).collect();
        let mut all: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
        all.extend(args.report.as_deref());
        fsio::check_outputs(&all, &inputs)?;
    }
    let mut r = check::check_file(deck, &Options { dialect });
    let allowed: Vec<String> = args.allow.iter().map(|c| c.trim().to_ascii_uppercase()).collect();
    r.diagnostics.retain(|d| !allowed.iter().any(|a| a == d.code));
    let history = match &args.vks {
        Some(p) => {
            let h = msd_io::read_path_with(p, Format::Auto, &args.read.options()?)?;
            r.compare_with(&h, p);
            Some(h)
        }
        None => None,
    };
    if let Some(p) = &args.report {
        let text = serde_json::to_string_pretty(&r.to_json())
            .map_err(|e| Error::invalid(Location::new(p, 0, 0), format!("cannot encode the report: {e}")))?;
        fsio::write_atomic(p, text.as_bytes())?;
    }
    let mut text = r.text();
    let mut exit = if r.has_errors() { 3 } else { 0 };
    if args.solve {
        if exit != 0 {
            text.push_str("\n--solve: not solved, the check found errors");
        } else {
            let (t, e) = solve_deck(args, history.as_ref())?;
            text.push('\n');
            text.push_str(&t);
            exit = e;
        }
    }
    Ok(super::Report { text, exit })
}

/// Where the solve's files go and how they are named.
fn outputs(args: &CheckArgs) -> (PathBuf, String) {
    let named = args.report.as_deref().or(args.deck.as_deref()).unwrap_or(Path::new("deck"));
    let stem = named.file_stem().and_then(|s| s.to_str()).unwrap_or("deck").to_string();
    let dir = args
        .out
        .clone()
        .or_else(|| named.parent().map(Path::to_path_buf))
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("."));
    (dir, stem)
}

/// Thorax-pelvis angle at each increment, from the MSD history: the last step's time runs over the frames.
fn angles(model: &FeModel, sol: &Solution, h: Option<&VksHistory>) -> Vec<Option<f64>> {
    let last = model.steps.len();
    let curve = h.and_then(|h| {
        let a = h.input_angle_deg.as_ref()?;
        let t0 = *h.times.first()?;
        let points: Vec<(f64, f64)> = h.times.iter().zip(a).map(|(t, a)| (t - t0, *a)).collect();
        (!points.is_empty()).then_some(crate::fe::Amplitude { points, total_time: false })
    });
    sol.increments
        .iter()
        .map(|r| {
            let c = curve.as_ref()?;
            if r.step != last || last < 2 {
                return c.points.first().map(|p| p.1);
            }
            Some(c.at(r.time))
        })
        .collect()
}

/// Adapt, solve and write the results; returns the summary and the exit code.
fn solve_deck(args: &CheckArgs, h: Option<&VksHistory>) -> Result<(String, u8)> {
    let (dir, stem) = outputs(args);
    let o = solve_to_files(
        deck_of(args)?,
        h,
        &dir,
        &stem,
        "Nucleus pressure (kdfem check --solve)",
        args.vtu,
        &DeckOptions { incompatible_modes: args.c3d8i == C3d8i::Modes, ..Default::default() },
        args.force_tol.unwrap_or(SolverOptions::default().force_tol),
        args.partial,
    )?;
    Ok((o.text, o.exit))
}

/// What [`solve_to_files`] did.
pub(crate) struct SolveOutcome {
    /// Summary lines.
    pub text: String,
    /// 0 solved, 1 the deck cannot be solved, 3 the solve diverged.
    pub exit: u8,
    /// Per converged increment, the nucleus pressure and where it was reached.
    pub curve: Vec<CurvePoint>,
    /// Number of steps of the model.
    pub steps: usize,
    /// Converged increments, and total time reached / total duration of the steps.
    pub increments: usize,
    /// Total time reached.
    pub time: f64,
    /// Sum of the step durations.
    pub duration: f64,
    /// The canal measures at the MSD frames, when the deck names the canal rings and the history is known.
    pub canal: Option<crate::tissue::canal::measures::GradeHistory>,
}

/// One converged increment of [`SolveOutcome::curve`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct CurvePoint {
    /// Thorax-pelvis angle (deg) from the MSD history, when known.
    pub angle: Option<f64>,
    /// 1-based step.
    pub step: usize,
    /// Step time.
    pub time: f64,
    /// Total time.
    pub total_time: f64,
    /// Nucleus pressure (MPa).
    pub pressure: f64,
}

/// The pipeline's solve of a deck it wrote: the default solver and deck options, the result files beside the
/// deck under its stem, the MSD history for the frames; also the wall time (s) and whether it reached the end.
pub(crate) fn solve_beside(deck: &Path, h: &VksHistory, title: &str) -> Result<(SolveOutcome, f64, bool)> {
    let dir = deck.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = deck.file_stem().and_then(|x| x.to_str()).unwrap_or("deck");
    let t = std::time::Instant::now();
    let o = solve_to_files(
        deck,
        Some(h),
        dir,
        stem,
        title,
        false,
        &DeckOptions::default(),
        SolverOptions::default().force_tol,
        false,
    )?;
    let reached = o.exit == 0 && (o.time - o.duration).abs() <= 1e-9 * o.duration.max(1.0);
    Ok((o, t.elapsed().as_secs_f64(), reached))
}

/// Adapt the deck at `deck` with `deck_opts`, solve it, write `<stem>.{solve.json,increments.csv,cavity.csv,pressure.svg}` in
/// `dir` (the increments that converged when Newton stops, exit 3; nothing when no increment did or the model
/// cannot be solved), and with `vtu` the VTU series and `<stem>.pvd`; `h` labels the increments with
/// the MSD thorax-pelvis angle; Newton stops at the relative residual `force_tol`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_to_files(
    deck: &Path,
    h: Option<&VksHistory>,
    dir: &Path,
    stem: &str,
    title: &str,
    vtu: bool,
    deck_opts: &DeckOptions,
    force_tol: f64,
    partial: bool,
) -> Result<SolveOutcome> {
    let parsed = crate::inp::parse_file(deck)?;
    let fail = |text: String, exit: u8| SolveOutcome {
        text,
        exit,
        curve: vec![],
        steps: 0,
        increments: 0,
        time: 0.0,
        duration: 0.0,
        canal: None,
    };
    let (model, resolved) = match model_and_resolved(&parsed, deck_opts) {
        Ok(m) => m,
        Err(e) => return Ok(fail(format!("--solve: the deck cannot be solved: {e}"), 1)),
    };
    let mut text = format!(
        "--solve: {} nodes, {} elements, {} cavities, {} rigid bodies, {} ties, {} steps\n",
        model.mesh_nodes(),
        model.elements.len(),
        model.cavities.len(),
        model.rigid_bodies.len(),
        model.ties.len(),
        model.steps.len()
    );
    for n in &model.unmodelled {
        let _ = writeln!(text, "  not modelled: {n}");
    }
    if model.elements.is_empty() {
        let _ = writeln!(
            text,
            "--solve: nothing to solve: the deck has no element the solver models; no result files written"
        );
        return Ok(fail(text, 3));
    }
    if !model.left_out.is_empty() && !partial {
        let _ = writeln!(
            text,
            "--solve: not solved: the solver leaves out {} (listed above); `--partial` solves the rest, and its report says what was left out",
            model.left_out.join("; ")
        );
        return Ok(fail(text, 3));
    }
    let source = nucleus_source(&model, NP_SET);
    let CanalNodes { rings, scd_pair, ce_axis, calipers } = canal_nodes(&resolved, &model);
    let opts = SolverOptions {
        keep_fields: vtu || matches!(source, Some(NucleusSource::Solid(_))) || !rings.is_empty(),
        force_tol,
        ..Default::default()
    };
    // A progress bar on stderr when it is a terminal (silent in pipes, tests and CI).
    // A solve that stops on convergence still writes what converged before it (the files say how far it got);
    // a model the solver cannot take writes nothing.
    let (sol, stopped) = match crate::commands::progress::solve_partial_with_bar(&model, &opts) {
        (s, None) => (s, None),
        (s, Some(e @ FeError::Diverged { .. })) if !s.increments.is_empty() => (s, Some(e)),
        (_, Some(e @ FeError::Diverged { .. })) => {
            let _ = writeln!(text, "--solve: {e}; no increment converged, no result files written");
            return Ok(fail(text, 3));
        }
        (_, Some(e)) => {
            let _ = writeln!(text, "--solve: {e}; no result files written");
            return Ok(fail(text, 1));
        }
    };
    let nucleus = source.as_ref().map(|s| nucleus_pressure(&model, &sol, s)).unwrap_or_default();
    let angle = angles(&model, &sol, h);
    let path = |ext: &str| dir.join(format!("{stem}{ext}"));
    let json = serde_json::to_string_pretty(&solve_json(&model, &sol, source.as_ref(), &nucleus, &angle))
        .map_err(|e| Error::invalid(Location::new(path(SOLVE_FILES[0]), 0, 0), format!("cannot encode: {e}")))?;
    fsio::write_atomic(&path(SOLVE_FILES[0]), json.as_bytes())?;
    fsio::write_atomic(&path(SOLVE_FILES[1]), increments_csv(&sol, &nucleus, &angle).as_bytes())?;
    fsio::write_atomic(&path(SOLVE_FILES[2]), cavity_csv(&sol).as_bytes())?;
    let use_angle = angle.iter().all(Option::is_some) && !angle.is_empty();
    let points: Vec<(f64, f64)> = sol
        .increments
        .iter()
        .zip(&nucleus)
        .zip(&angle)
        .map(|((r, p), a)| (if use_angle { a.unwrap_or(f64::NAN) } else { r.total_time }, *p))
        .collect();
    let x_label = if use_angle { "thorax-pelvis angle (deg)" } else { "total time (s)" };
    let svg =
        line_chart(title, x_label, "pressure (MPa)", &[Series { label: "nucleus".into(), points: points.clone() }]);
    fsio::write_atomic(&path(SOLVE_FILES[3]), svg.as_bytes())?;
    let sections = canal_sections(&model, &sol, &rings);
    let calipers = canal_calipers(&model, &sol, &calipers);
    let lengths = CanalLengths::of(&model, &sol, scd_pair, &ce_axis);
    if !rings.is_empty() {
        fsio::write_atomic(&path(SOLVE_FILES[4]), canal_csv(&sol, &rings, (&sections, &calipers), &angle).as_bytes())?;
    }
    let canal = match (h, rings.is_empty()) {
        (Some(h), false) => h.input_angle_deg.as_ref().map(|angles| {
            let t0 = h.times.first().copied().unwrap_or(0.0);
            let times: Vec<f64> = h.times.iter().map(|t| t - t0).collect();
            canal_history(
                &sol,
                (&rings, &sections, &calipers),
                (&lengths, &segment_stresses(&model, &sol)),
                &times,
                angles,
            )
        }),
        _ => None,
    };
    match &stopped {
        None => {
            let _ = writeln!(text, "--solve: {} increments converged", sol.increments.len());
        }
        Some(e) => {
            let last = sol.increments.last().map(|r| (r.step, r.time)).unwrap_or_default();
            let _ = writeln!(
                text,
                "--solve: {e}\n--solve: stopped after {} converged increments (step {}, step time {:.6}); the result \
                 files hold those increments",
                sol.increments.len(),
                last.0,
                last.1
            );
        }
    }
    for s in &sol.stabilised {
        let ratio = if s.strain_energy.abs() > 0.0 { s.dissipated / s.strain_energy.abs() } else { f64::NAN };
        let _ = writeln!(
            text,
            "  step {} stabilised (*STATIC, STABILIZE): damping factor {:.3e}, dissipated {:.4e} N·mm = {:.2} % of the \
             strain energy change {:.4e} N·mm{}",
            s.step,
            s.factor,
            s.dissipated,
            100.0 * ratio,
            s.strain_energy,
            if ratio > 0.05 { " (above 5 %: the damping, not the model, carried part of the load)" } else { "" }
        );
    }
    if vtu {
        let files = crate::output::vtu::write_vtu(&sol, &model, &dir.join(stem))?;
        let _ = writeln!(text, "--solve: {} VTU files and {stem}.pvd for ParaView", files.len().saturating_sub(1));
    }
    // Start the summary where the last step begins (the end of the prestress step), not at the first
    // increment of the pressure ramp.
    let last_step = sol.increments.last().map_or(1, |r| r.step);
    let previous_end = sol.increments.iter().rposition(|r| r.step < last_step);
    let start = previous_end.unwrap_or(0);
    if let (Some(first), Some(last)) = (points.get(start), points.last()) {
        let _ = writeln!(
            text,
            "  nucleus pressure {:.4} MPa → {:.4} MPa ({} {:.3} → {:.3})",
            first.1,
            last.1,
            if use_angle { "angle" } else { "time" },
            first.0,
            last.0
        );
    }
    // Every other cavity (the canal's CSF) by name, over the last step.
    let nucleus_cavity = match source {
        Some(NucleusSource::Cavity(c)) => Some(c),
        _ => None,
    };
    for (c, cav) in model.cavities.iter().enumerate().filter(|(c, _)| Some(*c) != nucleus_cavity) {
        let at = |k: usize| sol.increments.get(k).and_then(|r| r.cavities.get(c)).map(|r| (r.pressure, r.volume));
        if let (Some(a), Some(b)) = (at(start), sol.increments.len().checked_sub(1).and_then(at)) {
            let _ = writeln!(
                text,
                "  cavity {} pressure {:.4} MPa → {:.4} MPa, volume {:.6e} → {:.6e} mm³ (over the last step)",
                cav.name, a.0, b.0, a.1, b.1
            );
        }
    }
    // The canal rings' change over the last step: from its start (the previous step's end, else the undeformed mesh).
    let undeformed: Vec<Section> = rings.iter().map(|r| r.section(|n| Vector3::from(model.nodes[n]))).collect();
    let before = match previous_end {
        Some(k) => sections.get(k),
        None => Some(&undeformed),
    };
    if let (Some(first), Some(last)) = (before, sections.last()) {
        for ((ring, a), b) in rings.iter().zip(first).zip(last) {
            let _ = writeln!(
                text,
                "  canal {} {}: AP {:.3} → {:.3} mm, lateral {:.3} → {:.3} mm, area {:.2} → {:.2} mm² (node pairs)",
                ring.level.as_str(),
                ring.tissue.as_str(),
                a.ap,
                b.ap,
                a.lat,
                b.lat,
                a.area(),
                b.area()
            );
        }
    }
    // From the last step's start, as the rings: the previous step's end, else the undeformed mesh.
    let (scd_start, sac_start) = match previous_end {
        Some(k) => (lengths.scd.get(k).copied(), lengths.sac.get(k).copied()),
        None => CanalLengths::at(scd_pair, &ce_axis, |n| Vector3::from(model.nodes[n])),
    };
    if let (Some(a), Some(b)) = (scd_start, lengths.scd.last()) {
        let _ = writeln!(text, "  canal L4 SCD (the ring's inner wall, 0°-180°): {a:.3} → {b:.3} mm");
    }
    if let (Some(a), Some(b)) = (sac_start, lengths.sac.last()) {
        let _ = writeln!(
            text,
            "  canal sac (the cauda equina's axis, cap to cap): {a:.3} → {b:.3} mm, ΔL/L {:+.3} %",
            100.0 * (b / a - 1.0)
        );
    }
    if let Some(last) = sol.increments.last() {
        for c in &last.contacts {
            let _ = writeln!(
                text,
                "  contact {}: {} slaves closed at the end, normal force {:.4} N over {:.3} mm²",
                c.name, c.closed, c.normal_force, c.area
            );
        }
    }
    let canal_file = if rings.is_empty() { "" } else { ",canal.csv" };
    let _ = writeln!(
        text,
        "  wrote {}.{{solve.json,increments.csv,cavity.csv,pressure.svg{canal_file}}} in {}",
        stem,
        dir.display()
    );
    let curve = sol
        .increments
        .iter()
        .zip(nucleus.iter().chain(std::iter::repeat(&f64::NAN)))
        .zip(&angle)
        .map(|((r, p), a)| CurvePoint { angle: *a, step: r.step, time: r.time, total_time: r.total_time, pressure: *p })
        .collect();
    Ok(SolveOutcome {
        text,
        exit: if stopped.is_some() { 3 } else { 0 },
        curve,
        steps: model.steps.len(),
        increments: sol.increments.len(),
        time: sol.increments.last().map(|r| r.total_time).unwrap_or(0.0),
        duration: model.steps.iter().map(|s| s.duration).sum(),
        canal,
    })
}

/// The canal's named nodes in a deck, as solver nodes: its measurement rings (one-node sets
/// `<LEVEL>_<RING>_<ANGLE>`), the L4 ring's SCD pair (`cards::SCD_SETS`) and the cauda equina's axis
/// (`cards::CE_AXIS_SET`, in its order); each absent when a set is missing or names a node the model lacks.
pub(crate) struct CanalNodes {
    pub(crate) rings: Vec<MeasuredRing>,
    pub(crate) scd_pair: Option<[usize; 2]>,
    pub(crate) ce_axis: Vec<usize>,
    /// Each ring's section caliper: the plane of the level's dura ring, carried by the level's bones
    /// (`RP_<V>` sets naming their rigid bodies' reference nodes; fixed without them), cutting the tissue
    /// part's free boundary.
    pub(crate) calipers: Vec<Option<CaliperCut>>,
}

pub(crate) fn canal_nodes(m: &crate::inp::Model, model: &FeModel) -> CanalNodes {
    use crate::tissue::canal::cards::{CE_AXIS_SET, SCD_SETS};
    let index: std::collections::HashMap<u64, usize> =
        model.node_labels.iter().enumerate().map(|(i, &l)| (l, i)).collect();
    let nodes =
        |name: &str| -> Option<Vec<usize>> { m.nsets.get(name)?.ids.iter().map(|id| index.get(id).copied()).collect() };
    let one = |name: &str| match nodes(name)?.as_slice() {
        [n] => Some(*n),
        _ => None,
    };
    let rings = measured_rings(one);
    // A rigid body is named by its reference node's label, which is not a mesh node of the solver's model.
    let rp_label = |v: &str| match m.nsets.get(&format!("RP_{v}"))?.ids.as_slice() {
        [id] => Some(*id),
        _ => None,
    };
    // Each part's boundary once, for both levels' planes.
    let mut faces = std::collections::HashMap::new();
    let calipers = rings
        .iter()
        .map(|r| {
            let f = faces.entry(r.tissue).or_insert_with(|| part_faces(r.tissue, model)).clone()?;
            caliper_cut(r, &rings, &rp_label, model, f)
        })
        .collect();
    CanalNodes {
        rings,
        scd_pair: one(SCD_SETS[0]).zip(one(SCD_SETS[1])).map(|(a, p)| [a, p]),
        ce_axis: nodes(CE_AXIS_SET).unwrap_or_default(),
        calipers,
    }
}

/// The free boundary of a tissue's part (`DURA`, `CE`); `None` when the model lacks the part.
fn part_faces(tissue: Tissue, model: &FeModel) -> Option<std::rc::Rc<[Vec<usize>]>> {
    use crate::tissue::canal::cards::part_name;
    use crate::tissue::canal::mesh::CanalPart;
    let part = part_name(match tissue {
        Tissue::Dura => CanalPart::Dura,
        Tissue::CaudaEquina => CanalPart::CaudaEquina,
    });
    let set = model.element_sets.iter().find(|s| s.name.eq_ignore_ascii_case(part))?;
    Some(model.boundary_faces(&set.elements).into())
}

/// The section caliper of `ring`: the plane of its level's dura ring (else its own), the level's bones that the
/// deck names (none: the plane stays where it is), the tissue part's boundary `faces`.
fn caliper_cut(
    ring: &MeasuredRing,
    rings: &[MeasuredRing],
    rp_label: &dyn Fn(&str) -> Option<u64>,
    model: &FeModel,
    faces: std::rc::Rc<[Vec<usize>]>,
) -> Option<CaliperCut> {
    use crate::tissue::canal::section::Plane;
    let dura = rings.iter().find(|r| r.level == ring.level && r.tissue == Tissue::Dura).unwrap_or(ring);
    let plane = Plane::of_ring(dura.nodes.map(|n| nalgebra::Vector3::from(model.nodes[n])))?;
    let bodies: Vec<usize> = ring
        .level
        .bones()
        .iter()
        .filter_map(|v| {
            let label = rp_label(v)?.to_string();
            model.rigid_bodies.iter().position(|b| b.name == label)
        })
        .collect();
    Some(CaliperCut { plane, bodies, faces })
}

/// The deck named on the command line (required unless `--list-rules`).
fn deck_of(args: &CheckArgs) -> Result<&Path> {
    args.deck.as_deref().ok_or_else(|| Error::usage("kdfem check: name the deck to check (or pass --list-rules)"))
}
