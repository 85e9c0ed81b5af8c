//! `kdfem pipeline`: kinematics → MSD output text → translate with the disc (both dialects) → check →
//! reduced FE solve of the abaqus deck (nucleus pressure curve, issue 6) → ccx run of the calculix deck when
//! ccx is available → summary, all in one folder (issue 4).
//!
//! The kinematics come from the ESN solver ([`pipeline_history`]: `crate::msd::solve` with the cubic criterion),
//! so the MSD output text carries ESN kinematics, disc loads and the standing L4L5 pressure that the nucleus
//! takes as its initial pressure.

use super::{fill_initial_poses, fortran_path, write_deck, Report, TissueName};
use crate::anatomy::subject::Subject;
use crate::error::{Error, Result};
use crate::inp::Dialect;
use crate::kinematics::VksHistory;
use crate::msd::{Activity, Criterion, Model, SolveOptions};
use crate::msd_io::{self, Format};
use crate::tissue::disc::{fortran, pressure, DiscOptions};
use crate::translate::deck::QUASI_STATIC_PERIOD;
use crate::translate::{translate_with_tissue, Tissue, TranslateOptions};
use crate::{fsio, Location};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `kdfem pipeline` (the README's command-line contract); `main.rs` fills them from the command line.
#[derive(Debug, Clone)]
pub struct PipelineArgs {
    /// Subject JSON file (height, mass, …; fixtures/subject/); `None`: the embedded default subject.
    pub subject: Option<PathBuf>,
    /// Activity solved by the ESN (elastic-surface-node) musculoskeletal model: one of [`ACTIVITIES`].
    pub activity: String,
    /// Soft-tissue model merged into the decks.
    pub tissue: TissueName,
    /// Output folder (created when missing): the MSD output text, both decks, check reports, the solve's files.
    pub output: PathBuf,
    /// Run ccx on the calculix deck and compare its nucleus pressure with ours per frame (also with
    /// KDFEM_PIPELINE_CCX=1).
    pub ccx: bool,
    /// Solve the abaqus deck with the reduced FE solver (on by default).
    pub solve: bool,
    /// `--tissue canal`: the grades and the mesh.
    pub canal: super::canal::CanalRun,
}

impl PipelineArgs {
    /// The default subject, `activity`, the L4L5 disc, into `output`, with our FE solve and without the ccx run.
    pub fn new(activity: &str, output: &std::path::Path) -> Self {
        PipelineArgs {
            subject: None,
            activity: activity.into(),
            tissue: TissueName::L4L5Disc,
            output: output.to_path_buf(),
            ccx: false,
            solve: true,
            canal: super::canal::CanalRun::default(),
        }
    }
}

/// The activities `kdfem pipeline` runs, with what each is.
pub const ACTIVITIES: [(&str, &str); 5] = [
    ("flexion", "thorax-pelvis angle θ_TP from 0° (standing) to −30° in 1° frames"),
    ("standing", "one standing frame, no load in the hands"),
    ("chest", "standing, then 20 kg held at the chest"),
    ("extended", "standing, then 20 kg in arms stretched forward"),
    ("squat", "standing, then 20 kg in hanging arms at θ_TP = −30°"),
];

/// Where the kinematics come from, said in the summary.
pub const KINEMATICS_NOTE: &str = "kinematics: the ESN musculoskeletal model (elastic surface nodes, Jaradat 2022): \
force-dependent kinematics of the six discs (210 muscle fascicles, cubic recruitment, 20 kg in the hands for \
chest/extended/squat; docs/guide/esn.md)";

/// The ESN VKS history of an activity for `subject`: flexion 0° → −30° in 1° frames; standing as one frame (the
/// translator ramps the zero-load state → standing over 60 s); a load posture as two frames, ESN standing then
/// the posture with its 20 kg, 60 s apart (the quasi-static ramp). Err when the activity is unknown; an ESN
/// solve that does not converge is an Err naming the frame, unit and DOF (`run` reports it with exit 3).
pub fn pipeline_history(subject: &Subject, activity: &str) -> Result<VksHistory> {
    esn_history(subject, &pipeline_activity(activity)?, activity)
}

/// The ESN history of `act` (named `activity` in the notes and the meta), as [`pipeline_history`] describes.
fn esn_history(subject: &Subject, act: &Activity, activity: &str) -> Result<VksHistory> {
    let r = crate::msd::solve(subject, act, Model::Esn, Criterion::Cubic, &SolveOptions::default())?;
    let mut h = r.history;
    // What a reader of the summary must know about the solution: discs held at the kink, overloaded muscles.
    let kinked: Vec<String> = r
        .report
        .frames
        .iter()
        .filter(|f| !f.at_kink.is_empty())
        .map(|f| format!("{}° ({})", f.angle_deg, f.at_kink.join(", ")))
        .collect();
    if !kinked.is_empty() {
        h.notes.push(format!(
            "ESN (elastic surface nodes): discs held at the flexion/extension kink (θz = 0, a nonsmooth equilibrium) at θ_TP = {}",
            kinked.join(", ")
        ));
    }
    for f in &r.report.frames {
        if f.max_activity > 1.0 {
            h.notes.push(format!(
                "ESN (elastic surface nodes) at thorax-pelvis angle θ_TP = {}° with {} kg: largest muscle activity {:.2} > 1, i.e. muscles beyond their strength",
                f.angle_deg, f.hand_load_kg, f.max_activity
            ));
        }
    }
    if act.frames.len() == 2 && activity != "flexion" {
        // Standing → posture: a quasi-static ramp (the translator takes the frames' times as they are).
        h.times = vec![0.0, QUASI_STATIC_PERIOD];
        h.notes.push(format!(
            "load posture `{activity}`: ESN (elastic-surface-node) standing, then the posture with 20 kg, {QUASI_STATIC_PERIOD} s apart"
        ));
    }
    h.meta.insert("activity".into(), activity.into());
    Ok(h)
}

/// The ESN activity of a pipeline activity name; Err (input error) for an unknown name.
pub fn pipeline_activity(activity: &str) -> Result<Activity> {
    // Flexion 0° → −30° in 1° frames; the squat holds its 20 kg at −30°, where the flexion ends (chest and
    // extended hold it upright).
    Activity::named(activity, 0.0, -30.0, 1.0).ok_or_else(|| {
        Error::invalid(
            Location::new("--activity", 0, 0),
            format!("unknown activity `{activity}` (expected flexion, standing, chest, extended or squat)"),
        )
    })
}

/// Run `kdfem pipeline`.
pub fn run(args: &PipelineArgs) -> Result<Report> {
    fsio::check_output_folder(&args.output)?;
    let subject = match &args.subject {
        Some(p) => Subject::from_file(p)?,
        None => Subject::default_subject(),
    };
    let who = match &args.subject {
        Some(p) => format!("subject {}", p.display()),
        None => "default subject".to_string(),
    };
    let tissue = match args.tissue {
        TissueName::L4L5Disc => Tissue::L4L5Disc(DiscOptions::default()),
        TissueName::None => Tissue::None,
        TissueName::Canal => Tissue::None,
    };
    let dir = &args.output;
    let act = args.activity.as_str();
    // 1. Kinematics → MSD output text (the file the translator reads, as from AnyBody).
    // An unknown activity is an input error; a solve that finds no equilibrium is exit 3 with nothing written.
    let activity = pipeline_activity(act)?;
    let h = match esn_history(&subject, &activity, act) {
        Ok(h) => h,
        Err(e) => {
            return Ok(Report {
                text: format!(
                    "kdfem pipeline: {who}, activity `{act}`: the ESN (elastic-surface-node) musculoskeletal solve did not converge, no output written: {e}"
                ),
                exit: 3,
            })
        }
    };
    let msd = dir.join(format!("msd_{act}.txt"));
    msd_io::write_anybody_file(&h, &msd)?;
    // 2. Translate from the text, both dialects.
    let mut h = msd_io::read_path(&msd, Format::Auto)?;
    fill_initial_poses(&mut h);
    let mut s = String::new();
    let mut json = serde_json::Map::new();
    let _ = writeln!(s, "kdfem pipeline: {who}, activity `{act}`, tissue {}", args.tissue.as_str());
    let _ = writeln!(s, "  {KINEMATICS_NOTE}");
    let _ = writeln!(
        s,
        "  ESN musculoskeletal solve: {} frames, every frame converged (equilibrium residual < 1e-6 N, N·m)",
        h.len()
    );
    let _ = writeln!(s, "  musculoskeletal-model (MSD) output text: {}", msd.display());
    // Every subject stands on the default skeleton (its anthropometrics scale masses and muscles only).
    let alignment = &crate::anatomy::geometry::default_build()?.alignment;
    for l in alignment.summary() {
        let _ = writeln!(s, "  {l}");
    }
    json.insert("standing_alignment".into(), serde_json::to_value(alignment).unwrap_or_default());
    let tag = if matches!(tissue, Tissue::None) { "kinematics" } else { "l4l5" };
    json.insert("activity".into(), act.into());
    json.insert("msd_output".into(), msd.display().to_string().into());
    if args.tissue == TissueName::Canal {
        let o = super::canal::pipeline_stage(&h, &msd, dir, act, args.canal, args.solve, &mut s, &mut json)?;
        return finish(dir, s, json, &h, o.check_errors > 0 || o.solve_failed);
    }
    let mut ccx_deck = None;
    let mut abaqus_deck = None;
    let mut checked_errors = 0;
    for dialect in [Dialect::Abaqus, Dialect::Calculix] {
        let d = if dialect == Dialect::Abaqus { "abaqus" } else { "calculix" };
        let out = dir.join(format!("{tag}_{act}_{d}.inp"));
        let opts = TranslateOptions { dialect, source: msd.clone(), ..Default::default() };
        let opts = TranslateOptions { endplates: super::default_endplates(), ..opts };
        let t = super::tissue_for(&tissue, dialect);
        let (deck, disc) = translate_with_tissue(&h, &opts, &t)?;
        write_deck(&deck, dialect, &out)?;
        let _ = writeln!(s, "  {d} deck: {} ({} frames)", out.display(), h.len());
        // 3. Check each deck as written, with the rules of its dialect.
        let report = crate::check::check_file(&out, &crate::check::Options { dialect });
        let (e, w) = (report.count(crate::check::Severity::Error), report.count(crate::check::Severity::Warning));
        let _ = writeln!(
            s,
            "    check: {e} error(s), {w} warning(s){}",
            if e + w > 0 { format!(" (`kdfem check {}`)", out.display()) } else { String::new() }
        );
        json.insert(format!("{d}_check_errors"), e.into());
        json.insert(format!("{d}_check_warnings"), w.into());
        checked_errors += e;
        json.insert(format!("{d}_deck"), out.display().to_string().into());
        if let Some(m) = &disc {
            if dialect == Dialect::Abaqus {
                let f = fortran_path(&out);
                fsio::write_atomic(&f, fortran::uanisohyper_source(&m.af).as_bytes())?;
                let _ = writeln!(s, "  annulus UANISOHYPER_INV (Fortran): {}", f.display());
                json.insert("fortran".into(), f.display().to_string().into());
                let _ = writeln!(s, "  {}", m.pressure_source);
                json.insert("initial_pressure_mpa".into(), m.pressure_mpa.into());
                json.insert("pressure_source".into(), m.pressure_source.clone().into());
            }
        }
        if dialect == Dialect::Calculix {
            ccx_deck = Some(out);
        } else {
            abaqus_deck = Some(out);
        }
    }
    // 4. Our reduced FE solve of the abaqus deck (the full model: Yeoh + fibre annulus, fluid-cavity nucleus).
    let mut solve_failed = false;
    let mut ours = Vec::new();
    match (&abaqus_deck, matches!(tissue, Tissue::None) || checked_errors > 0, args.solve) {
        (Some(deck), false, true) => (solve_failed, ours) = solve_stage(deck, &h, &mut s, &mut json)?,
        (Some(deck), false, false) => {
            let _ = writeln!(s, "  FE solve: not run (--no-solve; `kdfem check {} --solve` runs it)", deck.display());
        }
        _ => {}
    }
    // A ccx run of the 31-frame deck takes minutes on a shared 2-core machine, so it is opt-in.
    let run_ccx = args.ccx || std::env::var("KDFEM_PIPELINE_CCX").as_deref() == Ok("1");
    let mut ccx_frames = Vec::new();
    match (crate::ccx::find(), ccx_deck, run_ccx) {
        (_, Some(deck), false) => {
            let _ =
                writeln!(s, "  ccx: not run (`--ccx` runs it here, or `ccx -i {}`)", deck.with_extension("").display());
        }
        (Some(ccx), Some(deck), _) if !matches!(tissue, Tissue::None) => {
            let run = crate::ccx::run(&ccx, &deck)?;
            let csv = deck.with_extension("np_pressure.csv");
            let rows = pressure::write_pressure_csv(&run.dat, &csv)?;
            let ok = run.status == 0 && run.errors.is_empty() && run.ignored.is_empty();
            let _ = writeln!(
                s,
                "  ccx: exit {}, {} errors, {} ignored cards; nucleus pressure per increment: {} ({} rows{})",
                run.status,
                run.errors.len(),
                run.ignored.len(),
                csv.display(),
                rows.len(),
                rows.last().map(|r| format!(", last {:.4} MPa at t = {} s", r.1, r.0)).unwrap_or_default()
            );
            json.insert("ccx_ok".into(), ok.into());
            json.insert("ccx_pressure_csv".into(), csv.display().to_string().into());
            let theirs = ccx_frame_pressures(&rows, &h);
            ccx_frames.clone_from(&theirs);
            if !theirs.is_empty() {
                let _ = writeln!(s, "  ccx nucleus pressure per frame beside ours (abaqus deck), MPa:");
                let mut per_frame = Vec::new();
                for (a, pc) in &theirs {
                    let po = ours.iter().find(|(b, _)| (a - b).abs() < 1e-9).map(|x| x.1);
                    let d = po.map(|po| format!("{:+.1} %", 100.0 * (pc - po) / po)).unwrap_or_default();
                    let po_s = po.map(|v| format!("{v:.4}")).unwrap_or_else(|| "n/a".into());
                    let _ = writeln!(s, "    {a:>6.1}°  ccx {pc:.4}  ours {po_s}  {d}");
                    per_frame.push(serde_json::json!({ "angle_deg": a, "ccx_mpa": pc, "ours_mpa": po }));
                }
                json.insert("ccx_nucleus_pressure".into(), per_frame.into());
            }
        }
        (None, _, _) => {
            let _ = writeln!(s, "  ccx: not installed, the calculix deck was not run");
        }
        _ => {}
    }
    let rows = comparisons(&h, &ours, &ccx_frames);
    if !rows.is_empty() {
        let _ = writeln!(s, "  beside published figures (value, target, difference):");
        for c in &rows {
            let _ = writeln!(
                s,
                "    {:<34} {:>9.3} {:>9.3} {:>+7.1} %  {}",
                c.figure,
                c.value,
                c.target,
                100.0 * (c.value - c.target) / c.target,
                c.source
            );
        }
        json.insert("comparisons".into(), serde_json::to_value(&rows).unwrap_or_default());
    }
    if let (Some(deck), false) = (&abaqus_deck, ours.is_empty()) {
        let svg = deck.with_extension("pressure.svg");
        fsio::write_atomic(&svg, pressure_chart(&h, &ours, &ccx_frames).as_bytes())?;
        let _ = writeln!(s, "  pressure plot (FE, ESN, ccx, in vivo): {}", svg.display());
    }
    finish(dir, s, json, &h, checked_errors > 0 || solve_failed)
}

/// The notes, the report JSON and the summary text; exit 3 when `failed` (a deck the checker finds errors in,
/// or a solve that did not reach the end, is a failed pipeline: README).
fn finish(
    dir: &std::path::Path,
    mut s: String,
    json: serde_json::Map<String, serde_json::Value>,
    h: &VksHistory,
    failed: bool,
) -> Result<Report> {
    for n in &h.notes {
        let _ = writeln!(s, "  note: {n}");
    }
    let report = dir.join("pipeline_report.json");
    let text = serde_json::to_string_pretty(&serde_json::Value::Object(json)).unwrap_or_default();
    fsio::write_atomic(&report, text.as_bytes())?;
    let summary = dir.join("pipeline_summary.txt");
    let _ = write!(s, "  report: {} (summary: {})", report.display(), summary.display());
    fsio::write_atomic(&summary, s.as_bytes())?;
    Ok(Report { text: s, exit: if failed { 3 } else { 0 } })
}

/// Nucleus pressure at each MSD frame (angle, MPa): the motion (last) step's time runs over the frames from
/// the first frame's time; frame 0 is the end of the step before it. Linear between the converged increments
/// that bracket a frame (the solver's increments need not land on the frames); only frames the solve reached.
pub(crate) fn frame_pressures(o: &super::check::SolveOutcome, h: &VksHistory) -> Vec<(f64, f64)> {
    let last = o.steps;
    let mut table: Vec<(f64, f64)> = Vec::new();
    if let Some(prev) = o.curve.iter().rev().find(|c| c.step + 1 == last) {
        table.push((0.0, prev.pressure));
    }
    table.extend(o.curve.iter().filter(|c| c.step == last).map(|c| (c.time, c.pressure)));
    at_frames(table, 0.0, h)
}

/// A pressure curve (time, MPa) at each frame of `h` it covers, as (angle, MPa): frame k sits at time
/// `shift + t_k − t_0` of the curve, linear between the curve's points.
fn at_frames(points: Vec<(f64, f64)>, shift: f64, h: &VksHistory) -> Vec<(f64, f64)> {
    let (Some(angles), Some(&t0)) = (h.input_angle_deg.as_ref(), h.times.first()) else { return vec![] };
    let (Some(&(first, _)), Some(&(end, _))) = (points.first(), points.last()) else { return vec![] };
    let curve = crate::fe::Amplitude { points, total_time: false };
    h.times
        .iter()
        .zip(angles)
        .map(|(t, a)| (shift + t - t0, *a))
        .filter(|(t, _)| *t >= first - 1e-9 && *t <= end + 1e-9)
        .map(|(t, a)| (a, curve.at(t)))
        .collect()
}

/// Solve `deck` with the reduced FE solver into the deck's folder (`<stem>.solve.json`, `.increments.csv`,
/// `.cavity.csv`, `.pressure.svg`) and add the nucleus pressure curve to the summary; true if it did not
/// reach the end of the last step.
/// One figure of the run beside its published value.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// What is compared.
    pub figure: String,
    /// This run's value.
    pub value: f64,
    /// The published value.
    pub target: f64,
    /// Where the published value comes from.
    pub source: String,
}

/// The run's figures at standing (0°) and at −30° beside the dissertation's (ESN L4L5 compression, docs/theory/esn.md, ESN)
/// and Wilke's in vivo nucleus pressures; empty for a history without those angles.
pub fn comparisons(h: &VksHistory, ours: &[(f64, f64)], ccx: &[(f64, f64)]) -> Vec<Comparison> {
    let mut out = Vec::new();
    let Some(angles) = h.input_angle_deg.as_ref() else { return out };
    let frame = |deg: f64| angles.iter().position(|a| (a - deg).abs() < 1e-9);
    let at = |v: &[(f64, f64)], deg: f64| v.iter().find(|(a, _)| (a - deg).abs() < 1e-9).map(|x| x.1);
    let unit = h.units.get(&crate::anatomy::Unit::L4L5);
    let mut push = |figure: String, value: Option<f64>, target: f64, source: &str| {
        if let Some(value) = value.filter(|v| v.is_finite()) {
            out.push(Comparison { figure, value, target, source: source.into() });
        }
    };
    for (deg, compression, (_, wilke)) in [(0.0, 856.0, WILKE_1999_MPA[0]), (-30.0, 1305.0, WILKE_1999_MPA[1])] {
        let Some(k) = frame(deg) else { continue };
        let f = unit.and_then(|u| u.force.as_ref()).and_then(|f| f.get(k)).map(|f| f.y);
        push(format!("ESN L4L5 compression at {deg}° (N)"), f, compression, "Jaradat 2022 dissertation");
        let p = unit.and_then(|u| u.pressure.as_ref()).and_then(|p| p.get(k)).map(|p| p * 1e-6);
        push(format!("ESN L4L5 pressure at {deg}° (MPa)"), p, wilke, "Wilke et al. 1999, in vivo");
        push(format!("FE nucleus pressure at {deg}° (MPa)"), at(ours, deg), wilke, "Wilke et al. 1999, in vivo");
        push(format!("ccx nucleus pressure at {deg}° (MPa)"), at(ccx, deg), wilke, "Wilke et al. 1999, in vivo");
    }
    out
}

/// Wilke et al. 1999 (in vivo L4L5 nucleus pressure, one subject): relaxed standing and standing bent forward
/// (MPa). The flexed value is drawn at the pipeline's deepest flexion, −30°: the study reports the posture, not
/// the angle.
pub const WILKE_1999_MPA: [(f64, f64); 2] = [(0.0, 0.5), (-30.0, 1.1)];

/// The pipeline's pressure plot: the FE nucleus pressure per frame (abaqus deck, ours), the ESN's L4L5 pressure
/// (table 2.2's compression over its 18 cm² disc area), ccx's when it ran, and Wilke's in vivo points.
fn pressure_chart(h: &VksHistory, ours: &[(f64, f64)], ccx: &[(f64, f64)]) -> String {
    use crate::output::svg::{line_chart_with, Series};
    let mut lines = vec![Series { label: "FE (abaqus deck)".into(), points: ours.to_vec() }];
    let esn = h.units.get(&crate::anatomy::Unit::L4L5).and_then(|u| u.pressure.as_ref());
    if let (Some(p), Some(a)) = (esn, h.input_angle_deg.as_ref()) {
        lines.push(Series {
            label: "ESN musculoskeletal model".into(),
            points: a.iter().zip(p).map(|(a, p)| (*a, p * 1e-6)).collect(),
        });
    }
    if !ccx.is_empty() {
        lines.push(Series { label: "ccx (calculix deck)".into(), points: ccx.to_vec() });
    }
    let in_vivo = [Series { label: "in vivo (Wilke 1999)".into(), points: WILKE_1999_MPA.to_vec() }];
    line_chart_with("L4L5 nucleus pressure", "thorax-pelvis angle (deg)", "pressure (MPa)", &lines, &in_vivo)
}

/// ccx's mean nucleus pressure at each frame of `h` that its run reached (angle, MPa): the `.dat` rows (total
/// time, pressure) interpolated at step 1's end plus the frame's time from the first.
pub(crate) fn ccx_frame_pressures(rows: &[(f64, f64, usize)], h: &VksHistory) -> Vec<(f64, f64)> {
    // The motion starts after step 1's second.
    at_frames(rows.iter().map(|r| (r.0, r.1)).collect(), 1.0, h)
}

fn solve_stage(
    deck: &std::path::Path,
    h: &VksHistory,
    s: &mut String,
    json: &mut serde_json::Map<String, serde_json::Value>,
) -> Result<(bool, Vec<(f64, f64)>)> {
    let (o, secs, reached) = super::check::solve_beside(deck, h, "Nucleus pressure (kdfem pipeline)")?;
    let dir = deck.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let stem = deck.file_stem().and_then(|x| x.to_str()).unwrap_or("deck");
    let _ = writeln!(s, "  FE solve of the abaqus deck ({secs:.1} s):");
    for l in o.text.lines() {
        let _ = writeln!(s, "    {}", l.trim_start());
    }
    let frames = frame_pressures(&o, h);
    let pts: Vec<String> = frames.iter().map(|(a, p)| format!("{a:.0}°: {p:.4}")).collect();
    let _ = writeln!(s, "    nucleus pressure per frame (angle: MPa): {}", pts.join(", "));
    let curve: Vec<serde_json::Value> = o
        .curve
        .iter()
        .map(|c| {
            serde_json::json!({
                "step": c.step, "time": c.time, "total_time": c.total_time,
                "angle_deg": c.angle, "pressure_mpa": c.pressure,
            })
        })
        .collect();
    let per_frame: Vec<serde_json::Value> =
        frames.iter().map(|(a, p)| serde_json::json!({ "angle_deg": a, "pressure_mpa": p })).collect();
    json.insert(
        "fe_solve".into(),
        serde_json::json!({
            "exit": o.exit,
            "reached_end": reached,
            "increments": o.increments,
            "total_time": o.time,
            "total_duration": o.duration,
            "seconds": secs,
            "solve_json": dir.join(format!("{stem}.solve.json")).display().to_string(),
            "nucleus_pressure_increments": curve,
            "nucleus_pressure": per_frame,
        }),
    );
    Ok((!reached, frames))
}
