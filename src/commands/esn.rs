//! `kdfem esn`: the ESN (or DJR) musculoskeletal solve writing MSD output text (issue 3).

use crate::anatomy::subject::Subject;
use crate::error::{Error, Result};
use crate::msd::activity::NAMED;
use crate::msd::{solve, Activity, Criterion, Model, SolveOptions, ZeroLoad};

use std::path::{Path, PathBuf};

/// Arguments of `kdfem esn` (the README's command-line contract); `main.rs` fills them from the command line.
#[derive(Debug, Clone)]
pub struct EsnArgs {
    /// Subject JSON file (height, mass, …; fixtures/subject/); `None`: the embedded default subject.
    pub subject: Option<PathBuf>,
    /// Musculoskeletal model.
    pub model: Model,
    /// Activity: one of [`NAMED`] or an activity JSON file (docs/guide/esn.md).
    pub activity: String,
    /// First thorax-pelvis angle θ_TP (degrees; flexion negative, extension positive).
    pub from: f64,
    /// Last thorax-pelvis angle θ_TP (degrees); for the squat, the squat's angle.
    pub to: f64,
    /// Angle step between frames (degrees, > 0; flexion only).
    pub step: f64,
    /// Muscle recruitment criterion.
    pub criterion: Criterion,
    /// Zero-load state of the discs.
    pub zero_load: ZeroLoad,
    /// Output MSD text (AnyBody layout); `<stem>.report.json` and `<stem>.<figure>.svg` are written beside it.
    pub output: PathBuf,
}

/// Run `kdfem esn`: solve, then write the MSD text, `<stem>.report.json` and `<stem>.<figure>.svg` beside it.
///
/// Nothing is written unless the whole solve succeeds; every file is written atomically.
pub fn run(args: &EsnArgs) -> Result<super::Report> {
    let usage = |m: String| Error::usage(format!("kdfem esn: {m}"));
    let subject = match &args.subject {
        Some(p) => Subject::from_file(p)?,
        None => Subject::default_subject(),
    };
    let (model, criterion) = (args.model, args.criterion);
    let activity = match Activity::named(&args.activity, args.from, args.to, args.step) {
        Some(a) => a,
        None if args.activity.ends_with(".json") => Activity::from_file(Path::new(&args.activity))?,
        None => {
            return Err(usage(format!(
                "unknown activity `{}`; expected {} or an activity .json file",
                args.activity,
                NAMED.join(", ")
            )))
        }
    };
    if !(args.step.is_finite() && args.step > 0.0) && args.activity == "flexion" {
        return Err(usage(format!("--step {} must be a positive number of degrees", args.step)));
    }
    let opts = SolveOptions { zero_load: args.zero_load, ..SolveOptions::default() };
    let side = |suffix: &str| -> PathBuf {
        let mut s = args.output.with_extension("").into_os_string();
        s.push(suffix);
        PathBuf::from(s)
    };
    let sides: Vec<PathBuf> = std::iter::once(".report.json".to_string())
        .chain(crate::output::esn::FIGURE_NAMES.iter().map(|n| format!(".{n}.svg")))
        .map(|s| side(&s))
        .collect();
    let mut inputs: Vec<&Path> = args.subject.iter().map(PathBuf::as_path).collect();
    if args.activity.ends_with(".json") {
        inputs.push(Path::new(&args.activity));
    }
    let outputs: Vec<&Path> =
        std::iter::once(args.output.as_path()).chain(sides.iter().map(PathBuf::as_path)).collect();
    crate::fsio::check_outputs(&outputs, &inputs)?;
    let res = solve(&subject, &activity, model, criterion, &opts)?;
    let json =
        serde_json::to_string_pretty(&res.report).map_err(|e| usage(format!("cannot serialise the report: {e}")))?;
    let plots = crate::output::esn::figures(&res.report);
    crate::msd_io::write_anybody_file(&res.history, &args.output)?;
    crate::fsio::write_atomic(&side(".report.json"), json.as_bytes())?;
    for (name, svg) in &plots {
        crate::fsio::write_atomic(&side(&format!(".{name}.svg")), svg.as_bytes())?;
    }
    let mut text = format!(
        "kdfem esn: {} model, {} criterion, activity {}, {} frames -> {}\n",
        res.report.model,
        res.report.criterion,
        res.report.activity,
        res.report.frames.len(),
        args.output.display()
    );
    if args.activity == "standing" {
        for l in crate::anatomy::geometry::default_build()?.alignment.summary() {
            text.push_str(&format!("  {l}\n"));
        }
    }
    for f in &res.report.frames {
        if let Some(u) = f.units.get("L4L5") {
            text.push_str(&format!(
                "  θ_TP {:>6.1}°  L4L5 pressure {:.3} MPa  compression {:.0} N  shear {:.0} N  (iterations {})\n",
                f.angle_deg, u.pressure_mpa, u.compression_n, u.shear_n, f.iterations
            ));
        }
    }
    Ok(text.into())
}
