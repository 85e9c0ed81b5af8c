//! `kdfem esn`: the ESN (or DJR) musculoskeletal solve writing MSD output text (issue 3).

use crate::anatomy::subject::Subject;
use crate::error::{Error, Result};
use crate::msd::{solve, Activity, Criterion, Model, SolveOptions, ZeroLoad};

use clap::builder::{PossibleValue, PossibleValuesParser};
use std::path::{Path, PathBuf};

/// Arguments of `kdfem esn` (DESIGN.md command-line contract).
#[derive(Debug, Clone, clap::Args)]
pub struct EsnArgs {
    /// Subject JSON file (height, mass, …; fixtures/subject/); default: the embedded default subject.
    #[arg(long)]
    pub subject: Option<PathBuf>,
    /// Musculoskeletal model.
    #[arg(long, default_value = "esn", ignore_case = true, value_parser = model_values())]
    pub model: String,
    /// Activity: flexion (θ_TP from --from to --to by --step), standing (one frame), chest (standing, then 20 kg
    /// held at the chest), extended (standing, then 20 kg in arms stretched forward), squat (standing, then 20 kg
    /// in hanging arms at θ_TP = --to), or an activity JSON file (docs/esn.md).
    #[arg(long, default_value = "flexion", value_parser = activity_value)]
    pub activity: String,
    /// First thorax-pelvis angle θ_TP (degrees; flexion negative, extension positive).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub from: f64,
    /// Last thorax-pelvis angle θ_TP (degrees); for `--activity squat`, the squat's angle.
    #[arg(long, default_value_t = -30.0, allow_hyphen_values = true)]
    pub to: f64,
    /// Angle step between frames (degrees, > 0; flexion only).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = positive_degrees)]
    pub step: f64,
    /// Muscle recruitment criterion (how the load is shared among the muscles).
    #[arg(long, default_value = "cubic", ignore_case = true, value_parser = criterion_values())]
    pub criterion: String,
    /// Zero-load state of the discs (where a disc carries no force or moment).
    #[arg(long, default_value = "parallel", ignore_case = true, value_parser = zero_load_values())]
    pub zero_load: String,
    /// Output MSD text (AnyBody layout); `<stem>.report.json` and `<stem>.<figure>.svg` are written beside it.
    #[arg(short, long, alias = "out", value_name = "OUT.txt")]
    pub output: PathBuf,
}

/// The values of `--model`, with their help.
fn model_values() -> PossibleValuesParser {
    PossibleValuesParser::new([
        PossibleValue::new("esn").help("elastic surface nodes: six-DOF discs, force-dependent kinematics"),
        PossibleValue::new("djr").help("default joints and rhythm: spherical joints, fixed spinal rhythm"),
    ])
}

/// The values of `--criterion`, with their help.
fn criterion_values() -> PossibleValuesParser {
    PossibleValuesParser::new([
        PossibleValue::new("cubic").help("minimise Σ (f/N)³, AnyBody's default polynomial criterion"),
        PossibleValue::new("quadratic").help("minimise Σ (f/N)²"),
        PossibleValue::new("minmax").alias("min/max").help("minimise the largest muscle activity f/N"),
    ])
}

/// The values of `--zero-load`, with their help.
fn zero_load_values() -> PossibleValuesParser {
    PossibleValuesParser::new([
        PossibleValue::new("parallel")
            .alias("parallel-endplates")
            .help("endplates parallel at the zero-load height h0 (the dissertation's model)"),
        PossibleValue::new("standing")
            .aliases(["standing-skeleton", "physiological-neutral"])
            .help("the standing skeleton carries no disc load (not the dissertation's model)"),
    ])
}

/// `--step`: a positive, finite number of degrees.
pub fn positive_degrees(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("expected a positive number of degrees, found {v}")),
        Err(_) => Err(format!("expected a number of degrees such as 1 or 2.5, found `{s}`")),
    }
}

/// The activity names `--activity` takes besides a `.json` file.
const ACTIVITIES: [&str; 5] = ["flexion", "standing", "chest", "extended", "squat"];

/// `--activity`: one of [`ACTIVITIES`] or a path ending in `.json`.
fn activity_value(s: &str) -> std::result::Result<String, String> {
    if ACTIVITIES.contains(&s) || s.ends_with(".json") {
        Ok(s.to_string())
    } else {
        Err(format!("expected one of {} or an activity .json file", ACTIVITIES.join(", ")))
    }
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
    let model: Model = args.model.parse().map_err(usage)?;
    let criterion: Criterion = args.criterion.parse().map_err(usage)?;
    let activity = match args.activity.as_str() {
        "flexion" => Activity::flexion(args.from, args.to, args.step),
        "standing" => Activity::standing(),
        "chest" | "extended" => {
            Activity::load_posture(&args.activity, -30.0).ok_or_else(|| usage("activity".into()))?
        }
        "squat" => Activity::load_posture("squat", args.to).ok_or_else(|| usage("activity".into()))?,
        other if other.ends_with(".json") => Activity::from_file(Path::new(other))?,
        other => {
            return Err(usage(format!(
            "unknown activity `{other}`; expected flexion, standing, chest, extended, squat or an activity .json file"
        )))
        }
    };
    if !(args.step.is_finite() && args.step > 0.0) && args.activity == "flexion" {
        return Err(usage(format!("--step {} must be a positive number of degrees", args.step)));
    }
    let zero_load: ZeroLoad = args.zero_load.parse().map_err(usage)?;
    let opts = SolveOptions { zero_load, ..SolveOptions::default() };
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
