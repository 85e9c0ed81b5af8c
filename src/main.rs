//! The `kdfem` command line: argument parsing, calls into the library, printing, exit codes.
//!
//! Exit codes (README): 0 success; 1 the input is wrong; 2 usage error; 3 a check failed.

use clap::{Parser, Subcommand, ValueEnum};
use kdfem::commands::{self as cli, Report};
use kdfem::msd::activity::NAMED;
use std::path::PathBuf;
use std::process::ExitCode;

/// Lumbar spine kinematics → ABAQUS / CalculiX decks.
///
/// kdfem reads the output of a musculoskeletal model (MSD: AnyBody, OpenSim, or its own `kdfem esn`): the motion
/// of each lumbar level over an activity, as vertebral kinematics (VKS: each level's upper-endplate surface-node
/// pose relative to the lower one). It writes finite element decks that move the vertebrae through that motion,
/// optionally with the L4L5 disc, checks decks and solves them with a reduced FE solver. Terms (MSD, VKS, ESN,
/// DJR, RP, …): see the README, section "Terms".
#[derive(Parser)]
#[command(
    name = "kdfem",
    version,
    after_help = "Examples:
  kdfem demo                                  # the pipeline on the default subject, into ./out
  kdfem translate motion.sto -o out/flex.inp  # an OpenSim or AnyBody motion file → deck
  kdfem check out/flex.inp                    # validate a deck

Exit codes:
  0  success
  1  the input is wrong (the message names file:line:column and what was expected)
  2  usage error, or an output that would replace an input (nothing is written)
  3  a check failed (errors found, or a solve did not converge)

`kdfem <command> --help` explains each command; terms (MSD, VKS, ESN, DJR, RP…): README, section Terms."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Soft-tissue model to merge into the deck.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum Tissue {
    /// Rigid vertebrae only.
    None,
    /// The L4L5 intervertebral disc of the dissertation (annulus with fibres, nucleus, endplates, ligaments).
    L4l5Disc,
    /// The lumbar canal with progressive L4 stenosis (abaqus dialect; one deck per grade).
    Canal,
}

/// Stenosis grade of the canal decks.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum GradeArg {
    /// Non-stenotic.
    #[value(name = "0")]
    G0,
    /// AP canal depth at L4 reduced by 1.57 mm (to the critical 11.18 mm).
    #[value(name = "1")]
    G1,
    /// Reduced by 2.80 mm.
    #[value(name = "2")]
    G2,
    /// All three, one deck each (`<stem>_grade<g>.inp`).
    All,
}

impl From<GradeArg> for cli::canal::Grades {
    fn from(g: GradeArg) -> Self {
        match g {
            GradeArg::G0 => Self::One(0),
            GradeArg::G1 => Self::One(1),
            GradeArg::G2 => Self::One(2),
            GradeArg::All => Self::All,
        }
    }
}

/// Canal mesh density.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum CanalMeshArg {
    /// 16 elements round, 10 mm along (5 mm over the L3L4-L4L5 segment), one layer per part.
    Coarse,
    /// 16 round, 2 mm along (1 mm over the segment), two layers in the cauda equina and fat.
    Default,
    /// The default refined by two.
    Fine,
}

/// Where the L4 foramen ring is heated in the stenosis step.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum RingHeatingArg {
    /// The AP walls (posterior body wall and lamina): cos² of the angle from anterior times the grade
    /// temperature, the pedicles unheated, so the grades narrow the canal's depth.
    ApWalls,
    /// The whole ring at the grade temperature (the specification's literal reading; the lateral fat then
    /// collapses the dural sac sideways, docs/theory/canal.md).
    Uniform,
}

/// How each stenosis grade's ring temperature is found.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum GradeCalibrationArg {
    /// On the heated ring alone (no whole-model solve; the model's reduction may differ by a few hundredths
    /// of a millimetre).
    Ring,
    /// On the ring alone, then a secant on the whole deck's first two steps (our FE solver) until its SCD
    /// reduction from grade 0 is within 0.01 mm of the grade's (the coarse grade 2's flexion then fails at its
    /// first increment, docs/theory/canal.md).
    Model,
}

impl From<GradeCalibrationArg> for cli::canal::Calibration {
    fn from(c: GradeCalibrationArg) -> Self {
        match c {
            GradeCalibrationArg::Model => Self::Model,
            GradeCalibrationArg::Ring => Self::Ring,
        }
    }
}

impl From<RingHeatingArg> for kdfem::tissue::canal::ring::Heating {
    fn from(h: RingHeatingArg) -> Self {
        match h {
            RingHeatingArg::ApWalls => Self::ApWalls,
            RingHeatingArg::Uniform => Self::Uniform,
        }
    }
}

impl From<CanalMeshArg> for cli::canal::CanalMesh {
    fn from(m: CanalMeshArg) -> Self {
        match m {
            CanalMeshArg::Coarse => Self::Coarse,
            CanalMeshArg::Default => Self::Default,
            CanalMeshArg::Fine => Self::Fine,
        }
    }
}

impl From<Tissue> for cli::TissueName {
    fn from(t: Tissue) -> Self {
        match t {
            Tissue::None => Self::None,
            Tissue::L4l5Disc => Self::L4L5Disc,
            Tissue::Canal => Self::Canal,
        }
    }
}

/// `--axial` of `translate`.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Axial {
    /// Driven by the input's motion.
    Kinematic,
    /// Driven by the input's L4L5 compression force.
    Force,
}

/// `--format` of `translate`: the layout of the MSD output file.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum MsdFormat {
    /// Detect from the content and the file name.
    Auto,
    /// AnyBody `AnyOutputFile` text (also what `kdfem esn` and `kdfem kinematics` write).
    #[value(name = "anybody")]
    AnyBody,
    /// OpenSim storage: legacy `.mot` or OpenSim 4 `.sto`.
    #[value(name = "opensim")]
    OpenSim,
    /// Our CSV: `t,ThoraxPelvis,<Unit>.T[0],…`.
    Csv,
}

impl From<MsdFormat> for kdfem::msd_io::Format {
    fn from(f: MsdFormat) -> Self {
        match f {
            MsdFormat::Auto => Self::Auto,
            MsdFormat::AnyBody => Self::AnyBody,
            MsdFormat::OpenSim => Self::OpenSim,
            MsdFormat::Csv => Self::Csv,
        }
    }
}

/// `--dialect` of `translate`.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum DeckDialect {
    /// ABAQUS/Standard.
    Abaqus,
    /// A flat deck CalculiX 2.20 (`ccx`) runs as written.
    #[value(alias = "ccx")]
    Calculix,
}

impl From<DeckDialect> for kdfem::inp::Dialect {
    fn from(d: DeckDialect) -> Self {
        match d {
            DeckDialect::Abaqus => Self::Abaqus,
            DeckDialect::Calculix => Self::Calculix,
        }
    }
}

/// `--stl-units` of `translate`: the length unit STL meshes are written in.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum StlUnits {
    /// Metres (what musculoskeletal models export).
    M,
    /// Millimetres.
    Mm,
}

/// `--angles`: the unit of an MSD file's rotation columns.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum AngleArg {
    /// Degrees.
    Deg,
    /// Radians.
    Rad,
}

/// `--lengths`: the unit of an MSD file's translation columns.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum LengthArg {
    /// Metres (what AnyBody, OpenSim and kdfem write).
    M,
    /// Millimetres.
    Mm,
}

/// How MSD files named on the command line are read: unit overrides and a column map (translate, replay, check).
#[derive(Debug, Clone, Default, clap::Args)]
struct MsdReadCli {
    /// Unit of the file's rotation columns (default: the file's own, OpenSim's `inDegrees` line, radians for
    /// AnyBody and CSV); the `…ThoraxPelvis` column of AnyBody and CSV files stays in degrees.
    #[arg(long, value_enum, value_name = "deg|rad")]
    angles: Option<AngleArg>,
    /// Unit of the surface-node translations `<Unit>.T[i]` (default m, as AnyBody, OpenSim and kdfem write them).
    #[arg(long, value_enum, value_name = "m|mm")]
    lengths: Option<LengthArg>,
    /// JSON object giving roles to columns the readers do not recognise, e.g. `{"L4-5 flex": "L4L5.FE"}`
    /// (roles and format: docs/reference/msd-inputs.md); default: none, columns are recognised by name.
    #[arg(long, value_name = "MAP.json")]
    columns: Option<PathBuf>,
}

impl From<MsdReadCli> for cli::MsdReadArgs {
    fn from(a: MsdReadCli) -> Self {
        use kdfem::msd_io::{AngleUnit, LengthUnit};
        cli::MsdReadArgs {
            angles: a.angles.map(|u| match u {
                AngleArg::Deg => AngleUnit::Deg,
                AngleArg::Rad => AngleUnit::Rad,
            }),
            lengths: a.lengths.map(|u| match u {
                LengthArg::M => LengthUnit::M,
                LengthArg::Mm => LengthUnit::Mm,
            }),
            columns: a.columns,
        }
    }
}

/// `--model` of `esn`.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum ModelArg {
    /// Elastic surface nodes: six-DOF discs, force-dependent kinematics.
    Esn,
    /// Default joints and rhythm: spherical joints, fixed spinal rhythm.
    Djr,
}

/// `--criterion` of `esn`: how the load is shared among the muscles.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum CriterionArg {
    /// Minimise Σ (f/N)³, AnyBody's default polynomial criterion.
    Cubic,
    /// Minimise Σ (f/N)².
    Quadratic,
    /// Minimise the largest muscle activity f/N.
    #[value(alias = "min/max")]
    Minmax,
}

/// `--zero-load` of `esn`: where a disc carries no force or moment.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
enum ZeroLoadArg {
    /// Endplates parallel at the zero-load height h0 (the dissertation's model).
    #[value(alias = "parallel-endplates")]
    Parallel,
    /// The standing skeleton carries no disc load (not the dissertation's model).
    #[value(aliases = ["standing-skeleton", "physiological-neutral"])]
    Standing,
}

/// `--step`: a positive, finite number of degrees.
fn positive_degrees(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("expected a positive number of degrees, found {v}")),
        Err(_) => Err(format!("expected a number of degrees such as 1 or 2.5, found `{s}`")),
    }
}

/// `--activity` of `esn`: one of the named activities or a path ending in `.json`.
fn esn_activity(s: &str) -> Result<String, String> {
    if NAMED.contains(&s) || s.ends_with(".json") {
        Ok(s.to_string())
    } else {
        Err(format!("expected one of {} or an activity .json file", NAMED.join(", ")))
    }
}

/// Arguments of `kdfem esn` (the README's command-line contract).
#[derive(Debug, Clone, clap::Args)]
struct EsnCli {
    /// Subject JSON file (height, mass, …; fixtures/subject/); default: the embedded default subject.
    #[arg(long)]
    subject: Option<PathBuf>,
    /// Musculoskeletal model.
    #[arg(long, value_enum, default_value = "esn", ignore_case = true)]
    model: ModelArg,
    /// Activity: flexion (θ_TP from --from to --to by --step), standing (one frame), chest (standing, then 20 kg
    /// held at the chest), extended (standing, then 20 kg in arms stretched forward), squat (standing, then 20 kg
    /// in hanging arms at θ_TP = --to), or an activity JSON file (docs/guide/esn.md).
    #[arg(long, default_value = "flexion", value_parser = esn_activity)]
    activity: String,
    /// First thorax-pelvis angle θ_TP (degrees; flexion negative, extension positive).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    from: f64,
    /// Last thorax-pelvis angle θ_TP (degrees); for `--activity squat`, the squat's angle.
    #[arg(long, default_value_t = -30.0, allow_hyphen_values = true)]
    to: f64,
    /// Angle step between frames (degrees, > 0; flexion only).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = positive_degrees)]
    step: f64,
    /// Muscle recruitment criterion (how the load is shared among the muscles).
    #[arg(long, value_enum, default_value = "cubic", ignore_case = true)]
    criterion: CriterionArg,
    /// Zero-load state of the discs (where a disc carries no force or moment).
    #[arg(long, value_enum, default_value = "parallel", ignore_case = true)]
    zero_load: ZeroLoadArg,
    /// Output MSD text (AnyBody layout); `<stem>.report.json` and `<stem>.<figure>.svg` are written beside it.
    #[arg(short, long, alias = "out", value_name = "OUT.txt")]
    output: PathBuf,
}

impl From<EsnCli> for cli::esn::EsnArgs {
    fn from(a: EsnCli) -> Self {
        use kdfem::msd::{Criterion, Model, ZeroLoad};
        cli::esn::EsnArgs {
            subject: a.subject,
            model: match a.model {
                ModelArg::Esn => Model::Esn,
                ModelArg::Djr => Model::Djr,
            },
            activity: a.activity,
            from: a.from,
            to: a.to,
            step: a.step,
            criterion: match a.criterion {
                CriterionArg::Cubic => Criterion::Cubic,
                CriterionArg::Quadratic => Criterion::Quadratic,
                CriterionArg::Minmax => Criterion::MinMax,
            },
            zero_load: match a.zero_load {
                ZeroLoadArg::Parallel => ZeroLoad::ParallelEndplates,
                ZeroLoadArg::Standing => ZeroLoad::StandingSkeleton,
            },
            output: a.output,
        }
    }
}

/// `--c3d8i` of `check --solve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum C3d8iArg {
    /// Incompatible modes (the deck's element).
    Modes,
    /// Mean-dilatation C3D8.
    MeanDilatation,
}

/// A relative tolerance in (0, 1).
fn relative_tolerance(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1.0 => Ok(v),
        Ok(v) => Err(format!("expected a relative tolerance between 0 and 1, found {v}")),
        Err(_) => Err(format!("expected a number such as 1e-5, found `{s}`")),
    }
}

/// Arguments of `kdfem check` (the README's command-line contract).
#[derive(Debug, Clone, clap::Args)]
struct CheckCli {
    /// The deck to check.
    #[arg(required_unless_present = "list_rules")]
    deck: Option<PathBuf>,
    /// Print every rule (code, severity, what it finds) and exit.
    #[arg(long)]
    list_rules: bool,
    /// Leave out the findings of this rule code (repeatable, e.g. `--allow KD-W203`); the exit code counts the rest.
    #[arg(long = "allow", value_name = "CODE")]
    allow: Vec<String>,
    /// Also solve the reduced nonlinear FE model (writes `<stem>.solve.json`, `<stem>.increments.csv`,
    /// `<stem>.cavity.csv`, `<stem>.pressure.svg`; pressures in MPa); off by default.
    #[arg(long)]
    solve: bool,
    /// Write the findings (and the replay comparison) as JSON to this file; default: no report file.
    #[arg(long, value_name = "REPORT.json")]
    report: Option<PathBuf>,
    /// Solver the deck is meant for; `calculix` adds the rules for what CalculiX 2.20 refuses or misreads.
    #[arg(long, value_enum, default_value = "abaqus", ignore_case = true)]
    dialect: DeckDialect,
    /// MSD output text to compare the deck's replayed vertebral kinematics with (translations in m, rotations in
    /// rad; its thorax-pelvis angle, degrees, also labels the solve's pressure curve); default: no comparison.
    #[arg(long)]
    vks: Option<PathBuf>,
    /// How the --vks file is read (unit overrides, column map).
    #[command(flatten)]
    read: MsdReadCli,
    /// Folder for the solve's outputs (default: the report's folder, else the deck's; `--out` also works).
    #[arg(short = 'o', long = "output", alias = "out", value_name = "DIR")]
    out: Option<PathBuf>,
    /// With --solve, also write the deformed mesh (mm) of every converged increment for ParaView
    /// (`<stem>_0001.vtu`, … and the time series `<stem>.pvd`); off by default.
    #[arg(long, requires = "solve")]
    vtu: bool,
    /// With --solve, how C3D8I elements are solved: `modes` (their incompatible modes, as ccx and ABAQUS do) or
    /// `mean-dilatation` (as C3D8, stable under the large compressions where the modes stall Newton).
    #[arg(long, value_enum, default_value = "modes", requires = "solve")]
    c3d8i: C3d8iArg,
    /// With --solve, the Newton force tolerance: converged when the residual norm is at most this fraction of the
    /// reference force norm (default 1e-5; tighter costs about one iteration per increment per decade).
    #[arg(long, value_parser = relative_tolerance, requires = "solve")]
    force_tol: Option<f64>,
    /// With --solve, solve what the solver models even when the deck has elements, materials or sections it
    /// leaves out (off by default: such a deck exits 3 with the list); the report says what was left out.
    #[arg(long, requires = "solve")]
    partial: bool,
}

impl From<CheckCli> for cli::check::CheckArgs {
    fn from(a: CheckCli) -> Self {
        cli::check::CheckArgs {
            deck: a.deck,
            list_rules: a.list_rules,
            allow: a.allow,
            solve: a.solve,
            report: a.report,
            dialect: a.dialect.into(),
            vks: a.vks,
            read: a.read.into(),
            out: a.out,
            vtu: a.vtu,
            c3d8i: match a.c3d8i {
                C3d8iArg::Modes => cli::check::C3d8i::Modes,
                C3d8iArg::MeanDilatation => cli::check::C3d8i::MeanDilatation,
            },
            force_tol: a.force_tol,
            partial: a.partial,
        }
    }
}

/// `--activity` of `pipeline`, with the help of each value.
fn pipeline_activities() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(
        cli::pipeline::ACTIVITIES.iter().map(|(name, help)| clap::builder::PossibleValue::new(*name).help(*help)),
    )
}

/// Arguments of `kdfem pipeline` (the README's command-line contract).
#[derive(Debug, Clone, clap::Args)]
struct PipelineCli {
    /// Subject JSON file (height, mass, …; fixtures/subject/); default: the embedded default subject.
    #[arg(long)]
    subject: Option<PathBuf>,
    /// Activity solved by the ESN (elastic-surface-node) musculoskeletal model.
    #[arg(long, default_value = "flexion", value_parser = pipeline_activities())]
    activity: String,
    /// Soft-tissue model merged into the decks.
    #[arg(long, value_enum, default_value = "l4l5-disc")]
    tissue: Tissue,
    /// Output folder (created when missing): the MSD output text, both decks, check reports, the solve's files.
    #[arg(short, long, alias = "out", value_name = "DIR")]
    output: PathBuf,
    /// Run ccx on the calculix deck and compare its nucleus pressure with ours per frame (also with
    /// KDFEM_PIPELINE_CCX=1); minutes on a 2-core machine; off by default.
    #[arg(long)]
    ccx: bool,
    /// Skip our reduced FE solve of the abaqus deck: write the MSD text, the decks, their checks and the report
    /// only (for decks meant for ABAQUS; `kdfem check DECK --solve` solves one later).
    #[arg(long)]
    no_solve: bool,
    /// `--tissue canal`: the stenosis grade (each grade's ring temperature is calibrated first).
    #[arg(long, value_enum, default_value = "all")]
    grade: GradeArg,
    /// `--tissue canal`: the canal mesh.
    #[arg(long, value_enum, default_value = "default")]
    canal_mesh: CanalMeshArg,
    /// `--tissue canal`: where the L4 foramen ring is heated.
    #[arg(long, value_enum, default_value = "ap-walls")]
    ring_heating: RingHeatingArg,
    /// `--tissue canal`: how each grade's ring temperature is found.
    #[arg(long, value_enum, default_value = "ring")]
    grade_calibration: GradeCalibrationArg,
    /// `--tissue canal`: mesh the nerve roots' sleeves across the fat, held at the canal wall by their vertebrae
    /// (the coarse grade-1 flexion does not solve with them yet, docs/theory/canal.md).
    #[arg(long)]
    root_sleeves: bool,
    /// `--tissue canal`: mesh the ligamentum flavum over each interlaminar gap, held by the laminae above and
    /// below (docs/theory/canal.md).
    #[arg(long)]
    ligamentum_flavum: bool,
    /// `--tissue canal`: mesh the five lumbar discs, L4L5's nucleus a fluid cavity, the others' a ramped pressure,
    /// the PLL over each tied to its annulus (docs/theory/canal.md).
    #[arg(long)]
    discs: bool,
}

impl From<PipelineCli> for cli::pipeline::PipelineArgs {
    fn from(a: PipelineCli) -> Self {
        cli::pipeline::PipelineArgs {
            subject: a.subject,
            activity: a.activity,
            tissue: a.tissue.into(),
            output: a.output,
            ccx: a.ccx,
            solve: !a.no_solve,
            canal: cli::canal::CanalRun {
                grades: a.grade.into(),
                mesh: a.canal_mesh.into(),
                heating: a.ring_heating.into(),
                calibration: a.grade_calibration.into(),
                root_sleeves: a.root_sleeves,
                flavum: a.ligamentum_flavum,
                discs: a.discs,
            },
        }
    }
}

/// `--engine` of `sweep`.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum SweepEngine {
    /// In this process, on `--jobs` workers.
    Local,
    /// A SLURM job array (`sweep.sbatch`), one task per unfinished case.
    Slurm,
}

/// Arguments of `kdfem sweep`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    /// The study file (TOML; README, section "Parameter studies").
    #[arg(required = true, value_name = "STUDY.toml")]
    study: Option<PathBuf>,
    /// The study folder (created when missing): `cases/<id>/`, `manifest.csv`, `results.csv`…
    #[arg(short, long, alias = "out", value_name = "DIR", required = true)]
    output: Option<PathBuf>,
    /// Cases run at once (local engine); default: the available cores.
    #[arg(short, long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// Where the cases run.
    #[arg(long, value_enum, default_value = "local")]
    engine: SweepEngine,
    /// Most array tasks running at once (the `%M` of `--array=0-K%M`; slurm engine).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    max_parallel: Option<u32>,
    /// CPUs per array task (overrides the study's `[slurm] cpus`; default 1).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    cpus: Option<u32>,
    /// Memory per array task, as sbatch takes it (`2G`; overrides `[slurm] mem`).
    #[arg(long)]
    mem: Option<String>,
    /// Wall time per array task (`HH:MM:SS`; overrides `[slurm] time`).
    #[arg(long)]
    time: Option<String>,
    /// SLURM partition (overrides `[slurm] partition`).
    #[arg(long)]
    partition: Option<String>,
    /// Write `DIR/sweep.sbatch` without submitting it (slurm engine).
    #[arg(long)]
    dry_run: bool,
    /// Wait for the job array to end, then collect (slurm engine).
    #[arg(long)]
    wait: bool,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Run one case of a prepared study folder (what each SLURM array task runs).
    RunCase {
        /// The study folder.
        dir: PathBuf,
        /// The case id (a `cases/<id>` folder, a `case` of the manifest).
        id: String,
    },
    /// Merge the finished cases into `DIR/results.csv`, `DIR/results.json` and summary SVGs.
    Collect {
        /// The study folder.
        dir: PathBuf,
    },
}

/// Run `kdfem sweep …`.
fn sweep(a: SweepArgs) -> kdfem::error::Result<Report> {
    use kdfem::error::Error;
    match a.action {
        Some(SweepAction::RunCase { dir, id }) => return kdfem::sweep::run_case(&dir, &id),
        Some(SweepAction::Collect { dir }) => return kdfem::sweep::collect::collect(&dir),
        None => {}
    }
    let (Some(study), Some(dir)) = (a.study, a.output) else {
        return Err(Error::usage("kdfem sweep: name the study file and the folder: kdfem sweep STUDY.toml -o DIR"));
    };
    let slurm = a.engine == SweepEngine::Slurm;
    if !slurm && (a.dry_run || a.wait || a.max_parallel.is_some()) {
        return Err(Error::usage("kdfem sweep: --dry-run, --wait and --max-parallel need --engine slurm"));
    }
    if a.dry_run && a.wait {
        return Err(Error::usage("kdfem sweep: --dry-run submits nothing, so there is nothing to --wait for"));
    }
    let opts = kdfem::sweep::SweepOptions {
        jobs: a.jobs.map(|j| j as usize),
        engine: if slurm { kdfem::sweep::Engine::Slurm } else { kdfem::sweep::Engine::Local },
        slurm: kdfem::sweep::study::SlurmOptions {
            cpus: a.cpus,
            mem: a.mem,
            time: a.time,
            partition: a.partition,
            max_parallel: a.max_parallel,
        },
        dry_run: a.dry_run,
        wait: a.wait,
        binary: None,
    };
    kdfem::sweep::sweep(&study, &dir, &opts)
}

#[derive(Subcommand)]
enum Command {
    /// Translate a musculoskeletal-model (MSD) output file into a kinematics-driven ABAQUS or CalculiX deck.
    ///
    /// The input is the motion history a musculoskeletal model writes (AnyBody, OpenSim, our CSV, or `kdfem esn`):
    /// per lumbar level, the vertebral kinematics (VKS: the pose of the upper vertebra's endplate surface node
    /// relative to the lower one's), or joint angles, which are mapped to it. Expected columns and units: the first
    /// column is time (s); `<Unit>.T[0..2]` translations (m, see `--lengths`); `<Unit>.R[0..2]` rotation vectors
    /// (rad, see `--angles`; OpenSim files follow their `inDegrees` line); optional `.FE[0..2]` (N), `.ME[0..2]`
    /// (N·m), `.Pressure` (Pa) and the thorax-pelvis angle `…ThoraxPelvis` (θ_TP, degrees), with `<Unit>` one of
    /// L5Sacrum, L4L5, L3L4, L2L3, L1L2, T12L1. OpenSim per-level coordinates (`L4_L5_FE`, …) and the lumped lumbar
    /// joint (`lumbar_extension`, `lumbar_bending`, `lumbar_rotation`) are read too; the README's table "MSD output
    /// formats read" lists every layout and naming variant, and `--columns MAP.json` names any other column.
    ///
    /// The reference state is the subject's standing posture (the first frame when the subject is standing in it):
    /// the vertebrae, and with `--tissue l4l5-disc` the disc, are built on the input's standing geometry (its
    /// initial surface-node poses, else the default subject's), and each frame prescribes its change from standing.
    /// The deck is in mm, N, MPa, s; each vertebra is a rigid body driven through its reference point (RP). Terms:
    /// see the README, section "Terms".
    #[command(after_help = "Examples:
  kdfem translate fixtures/sample_flexion_djr.txt -o out/flexion.inp
  kdfem translate motion.sto --format opensim --tissue l4l5-disc -o out/disc.inp
  kdfem translate motion.txt --tissue l4l5-disc --dialect calculix --ccx-calibrate -o out/ccx.inp

Exit codes:
  0  written
  1  the input is wrong (the message names file:line:column and the likely cause)
  2  usage error, or an output that would replace an input or a non-regular file (nothing is
     written)")]
    Translate {
        /// The MSD output file (AnyBody text, OpenSim .mot/.sto, or CSV).
        input: PathBuf,
        /// Layout of the input file; `auto` decides from its content and name.
        #[arg(long, value_enum, ignore_case = true, default_value = "auto")]
        format: MsdFormat,
        /// Preliminary vertebra meshes: one .inp deck (mm), or STL files (in `--stl-units`) named after their
        /// vertebra (lumbar4.stl, L4.stl…); default: a parametric body per vertebra from the subject's endplates.
        #[arg(long, num_args = 1..)]
        mesh: Vec<PathBuf>,
        /// Length unit of STL meshes (musculoskeletal models export metres).
        #[arg(long, value_enum, ignore_case = true, default_value = "m")]
        stl_units: StlUnits,
        /// Soft-tissue model merged into the deck.
        #[arg(long, value_enum, default_value = "none")]
        tissue: Tissue,
        /// Solver the deck is written for.
        #[arg(long, value_enum, ignore_case = true, default_value = "abaqus")]
        dialect: DeckDialect,
        /// Calculix disc decks: measure the nucleus swelling for the initial pressure with ccx on this deck's step 1
        /// (the shipped calibration holds for the default subject's disc at refine 1 only); off by default.
        #[arg(long)]
        ccx_calibrate: bool,
        /// How L4L5's axial DOF is driven: `kinematic` (the input's motion, like every DOF) or `force` (the input's
        /// L4L5 compression `L4L5.FE[1]`, N, as a load on L4 along its standing axis; needs `--tissue l4l5-disc`).
        /// Use `force` when the musculoskeletal model's disc is stiffer or softer than the FE disc.
        #[arg(long, value_enum, default_value = "kinematic")]
        axial: Axial,
        /// `--tissue canal`: the stenosis grade (each grade's ring temperature is calibrated first).
        #[arg(long, value_enum, default_value = "all")]
        grade: GradeArg,
        /// `--tissue canal`: the canal mesh.
        #[arg(long, value_enum, default_value = "default")]
        canal_mesh: CanalMeshArg,
        /// `--tissue canal`: where the L4 foramen ring is heated.
        #[arg(long, value_enum, default_value = "ap-walls")]
        ring_heating: RingHeatingArg,
        /// `--tissue canal`: how each grade's ring temperature is found.
        #[arg(long, value_enum, default_value = "ring")]
        grade_calibration: GradeCalibrationArg,
        /// `--tissue canal`: mesh the nerve roots' sleeves across the fat, held at the canal wall by their
        /// vertebrae (the coarse grade-1 flexion does not solve with them yet, docs/theory/canal.md).
        #[arg(long)]
        root_sleeves: bool,
        /// `--tissue canal`: mesh the ligamentum flavum over each interlaminar gap, held by the laminae above and
        /// below (docs/theory/canal.md).
        #[arg(long)]
        ligamentum_flavum: bool,
        /// `--tissue canal`: mesh the five lumbar discs, L4L5's nucleus a fluid cavity, the others' a ramped
        /// pressure, the PLL over each tied to its annulus (docs/theory/canal.md).
        #[arg(long)]
        discs: bool,
        /// How the MSD file is read.
        #[command(flatten)]
        read: MsdReadCli,
        /// Output deck (.inp); an abaqus deck with the disc also gets `<stem>_uanisohyper_inv.f` beside it.
        #[arg(short, long, alias = "out", value_name = "DECK.inp")]
        output: PathBuf,
    },
    /// Write the default subject's DJR kinematics (spinal rhythm, no muscles) over a flexion as MSD output text.
    ///
    /// DJR is the dissertation's comparison model (default joints and rhythm): spherical joints between the
    /// vertebrae, and the trunk's thorax-pelvis angle θ_TP shared among the levels by a fixed spinal rhythm
    /// (Jaradat 2022, table 2.1). The motion is written in surface-node terms (VKS, eqs. 2.10-2.16) in the AnyBody
    /// layout that `translate` reads; no forces are computed (use `kdfem esn` for those). Terms: see the README,
    /// section "Terms".
    #[command(after_help = "Examples:
  kdfem kinematics -o out/flexion_djr.txt                       # 0° → −30° in 1° frames
  kdfem kinematics --from 10 --to -40 --step 5 -o out/range.txt
  kdfem kinematics -o out/k.txt && kdfem translate out/k.txt -o out/k.inp

Exit codes:
  0  written
  1  an angle is not a finite number, or more than 100000 frames
  2  usage error (--step not a positive number), or an output that would replace an input or a
     non-regular file")]
    Kinematics {
        /// First thorax-pelvis angle θ_TP (degrees; flexion negative, extension positive).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        from: f64,
        /// Last thorax-pelvis angle θ_TP (degrees).
        #[arg(long, default_value_t = -30.0, allow_hyphen_values = true)]
        to: f64,
        /// Angle step between frames (degrees, > 0); one frame per second.
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = positive_degrees)]
        step: f64,
        /// Output MSD text (AnyBody layout).
        #[arg(short, long, alias = "out", value_name = "OUT.txt")]
        output: PathBuf,
    },
    /// Compose a kdfem deck's vertebra motions back into per-level kinematics; compare with an MSD file.
    ///
    /// Reads a deck that `kdfem translate` wrote, composes the motions prescribed on each vertebra's reference
    /// point (RP) along the chain from the sacrum, and prints the vertebral kinematics (VKS) they give at every
    /// amplitude time. With `--vks` it sets them beside that MSD output file and prints, per level, the largest
    /// difference in translation (m) and rotation (rad); a deck that reproduces its input differs by < 1e-9.
    /// Terms: see the README, section "Terms".
    #[command(after_help = "Examples:
  kdfem replay out/flexion.inp
  kdfem replay out/flexion.inp --vks fixtures/sample_flexion_djr.txt
  kdfem replay out/opensim.inp --vks motion.mot --angles deg

Exit codes:
  0  replayed (differences are printed, not judged: `kdfem check --vks` judges them)
  1  the deck or the MSD file is wrong (the message names file:line:column)
  2  usage error")]
    Replay {
        /// The deck (.inp) to replay.
        deck: PathBuf,
        /// MSD output text to compare with (default: no comparison).
        #[arg(long)]
        vks: Option<PathBuf>,
        /// How the --vks file is read.
        #[command(flatten)]
        read: MsdReadCli,
    },
    /// Musculoskeletal solve (ESN or DJR model) of the default or a given subject, writing MSD output text.
    ///
    /// The ESN model (elastic surface nodes, the dissertation's model) replaces the joints between the vertebrae by
    /// elastic discs and finds each level's six-DOF motion by force-dependent kinematics, with 210 muscle fascicles
    /// recruited by the chosen criterion; `--model djr` solves the comparison model (spherical joints, spinal
    /// rhythm). For every frame of the activity it writes the vertebral kinematics (VKS), disc forces (N), moments
    /// (N·m) and pressure (Pa) in the AnyBody layout `translate` reads, plus `<stem>.report.json` and SVG figures
    /// beside it (docs/guide/esn.md). Terms: see the README, section "Terms".
    #[command(after_help = "Examples:
  kdfem esn -o out/msd_flexion.txt                          # ESN flexion 0° → −30°, cubic
  kdfem esn --activity squat --to -30 -o out/msd_squat.txt  # squat with 20 kg at θ_TP = −30°
  kdfem esn --model djr --criterion quadratic --from 20 --to -30 --step 5 -o out/djr.txt

Exit codes:
  0  written
  1  the input is wrong (subject or activity file), or the solve found no equilibrium (nothing is
     written)
  2  usage error (--step not a positive number), or an output that would replace an input")]
    Esn(EsnCli),
    /// Validate a deck (and with --solve, run the reduced FE solver).
    ///
    /// Every rule runs in one pass and prints `file:line:column: severity CODE: message`; `--list-rules` lists
    /// the codes (docs/reference/check-codes.md) and `--allow CODE` silences one. `--dialect calculix` adds the traps of CalculiX
    /// 2.20. With `--vks` the deck's reference-point (RP) motions are replayed and compared with the MSD output
    /// file they came from. `--solve` runs the reduced nonlinear FE solve (deformable solids, fluid-cavity
    /// nucleus, rigid vertebrae driven by their amplitudes) and writes the nucleus pressure per increment.
    /// Terms: see the README, section "Terms".
    #[command(after_help = "Examples:
  kdfem check out/disc.inp
  kdfem check out/disc_ccx.inp --dialect calculix --report out/check.json --allow KD-W203
  kdfem check out/disc.inp --solve --vks out/msd_flexion.txt -o out/solve
  kdfem check --list-rules

Exit codes:
  0  no error (warnings and notes do not count)
  1  the deck cannot be opened, or cannot be turned into a solver model
  2  usage error, or an output that would replace an input
  3  errors found, nothing modelled to solve, parts left out (without --partial), or the solve
     diverged")]
    Check(CheckCli),
    /// ESN solve → translate with tissue → check → FE solve, into one folder.
    ///
    /// Solves the elastic-surface-node (ESN) musculoskeletal model for the activity, writes its MSD output, translates
    /// it into abaqus and calculix decks with the L4L5 disc, checks both, solves the abaqus deck with the reduced
    /// FE solver and compares the figures with published ones (the dissertation, in vivo pressures). Terms: see
    /// the README, section "Terms".
    #[command(after_help = "Examples:
  kdfem pipeline -o out/flexion
  kdfem pipeline --activity squat -o out/squat
  kdfem pipeline --ccx -o out/flexion        # also runs CalculiX (minutes)

Exit codes:
  0  done
  1  an input is wrong
  2  usage error, or an output folder that is not a folder
  3  a check or a solve failed")]
    Pipeline(PipelineCli),
    /// The pipeline on the embedded default subject (flexion 0° → −30°, L4L5 disc) into ./out.
    ///
    /// Runs `kdfem pipeline -o DIR` with the defaults: the elastic-surface-node (ESN) solve of the default subject's
    /// flexion from standing to 30° (1° frames), the abaqus deck with the L4L5 disc (and its UANISOHYPER_INV
    /// Fortran file), the calculix variant, the checks of both and the FE solve of the abaqus deck, about 20 s.
    /// Terms: see the README, section "Terms".
    #[command(after_help = "Examples:
  kdfem demo
  kdfem demo -o /tmp/kdfem-demo

Exit codes:
  0  done
  1  an input is wrong
  2  usage error, or an output folder that is not a folder
  3  a check or a solve failed")]
    Demo {
        /// Output folder (created when missing).
        #[arg(short, long, alias = "out", value_name = "DIR", default_value = "out")]
        output: PathBuf,
    },
    /// Parameter studies: cross a study file's axes into cases and run them locally or as a SLURM job array.
    ///
    /// Each case (a subject, activity, model, criterion, tissue, grade and refine) runs the ESN solve of `kdfem
    /// esn` and, with `[run] solve` and the L4L5 disc, the FE solve of `kdfem check --solve` or CalculiX, in
    /// `DIR/cases/<id>/` (the id: FNV-1a of the case's parameters). `DIR/manifest.csv` says each case's status; a
    /// second run skips the cases done with the same inputs and re-runs the failed ones. `--engine slurm` writes
    /// `DIR/sweep.sbatch` (one array task per unfinished case, each running `kdfem sweep run-case DIR ID`) and
    /// submits it. `kdfem sweep collect DIR` merges the results into `DIR/results.csv` (README, "Parameter
    /// studies").
    #[command(after_help = "Examples:
  kdfem sweep study.toml -o out/study --jobs 2
  kdfem sweep study.toml -o /shared/study --engine slurm --max-parallel 8 --wait
  kdfem sweep study.toml -o /shared/study --engine slurm --dry-run   # only writes sweep.sbatch
  kdfem sweep collect out/study

Exit codes:
  0  every case done
  1  the study file is wrong (the message names file:line:column and what was expected)
  2  usage error (bad options, a folder that is not a study folder)
  3  a case failed (the list follows; the others ran), or cases are left pending")]
    Sweep(SweepArgs),
}

fn main() -> ExitCode {
    kdfem::init_logging();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Translate {
            input,
            format,
            mesh,
            stl_units,
            tissue,
            dialect,
            ccx_calibrate,
            axial,
            grade,
            canal_mesh,
            ring_heating,
            grade_calibration,
            root_sleeves,
            ligamentum_flavum,
            discs,
            read,
            output,
        } => {
            let scale = match stl_units {
                StlUnits::M => 1000.0,
                StlUnits::Mm => 1.0,
            };
            let t = if tissue == Tissue::L4l5Disc {
                kdfem::translate::Tissue::L4L5Disc(Default::default())
            } else {
                kdfem::translate::Tissue::None
            };
            let axial = match axial {
                Axial::Kinematic => kdfem::translate::AxialDrive::Kinematic,
                Axial::Force => kdfem::translate::AxialDrive::Force,
            };
            let (format, dialect) = (format.into(), dialect.into());
            let args = cli::TranslateArgs { input, format, mesh, stl_scale: scale, dialect, axial, output };
            if tissue == Tissue::Canal {
                let run = cli::canal::CanalRun {
                    grades: grade.into(),
                    mesh: canal_mesh.into(),
                    heating: ring_heating.into(),
                    calibration: grade_calibration.into(),
                    root_sleeves,
                    flavum: ligamentum_flavum,
                    discs,
                };
                cli::canal::translate(&args, run, &read.into()).map(Report::from)
            } else {
                cli::translate_tissue_read(&args, &t, ccx_calibrate, &read.into()).map(Report::from)
            }
        }
        Command::Kinematics { from, to, step, output } => cli::kinematics(from, to, step, &output).map(Report::from),
        Command::Replay { deck, vks, read } => cli::replay_read(&deck, vks.as_deref(), &read.into()).map(Report::from),
        Command::Demo { output } => cli::demo(&output),
        Command::Esn(a) => cli::esn::run(&a.into()),
        Command::Check(a) => cli::check::run(&a.into()),
        Command::Pipeline(a) => cli::pipeline::run(&a.into()),
        Command::Sweep(a) => sweep(a),
    };
    match result {
        Ok(r) => {
            println!("{}", r.text);
            ExitCode::from(r.exit)
        }
        Err(e) => {
            eprintln!("kdfem: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
