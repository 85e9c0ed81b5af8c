//! What each `kdfem` subcommand does, as library functions returning the summary to print.

pub mod canal;
pub mod check;
pub mod esn;
pub mod harness;
pub mod pipeline;
pub mod progress;

use crate::anatomy::geometry::default_geometry;
use crate::error::{Error, Result};
use crate::inp::{self, Deck, Dialect};
use crate::kinematics::VksHistory;
use crate::msd_io::{self, Format};
use crate::tissue::disc::{fortran, swelling, DiscModel};
use crate::translate::mesh::{for_dialect, from_stl, read_prelim, segment_of_name, PrelimMesh};
use crate::translate::{
    replay as replay_deck, translate as translate_history, translate_with_tissue, Tissue, TranslateOptions,
};
use crate::{fsio, Location};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The shipped sample MSD output: DJR kinematics of the default subject, flexion 0° → −30°.
pub const SAMPLE_MSD: &str = include_str!("../../fixtures/sample_flexion_djr.txt");

/// What a command prints and the exit code it asks for (0 success, 3 a check failed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Report {
    /// Human summary for stdout.
    pub text: String,
    /// Process exit code.
    pub exit: u8,
}

impl From<String> for Report {
    fn from(text: String) -> Self {
        Report { text, exit: 0 }
    }
}

/// Arguments of `kdfem translate`.
#[derive(Debug, Clone)]
pub struct TranslateArgs {
    /// MSD output file.
    pub input: PathBuf,
    /// Its format.
    pub format: Format,
    /// Preliminary meshes: one `.inp`, or STL files.
    pub mesh: Vec<PathBuf>,
    /// STL length unit → mm.
    pub stl_scale: f64,
    /// Deck dialect.
    pub dialect: Dialect,
    /// How L4L5's axial DOF is driven.
    pub axial: crate::translate::AxialDrive,
    /// Output deck path.
    pub output: PathBuf,
}

/// How MSD files named on the command line are read: unit overrides and a column map (translate, replay, check).
#[derive(Debug, Clone, Default)]
pub struct MsdReadArgs {
    /// Unit of the file's rotation columns (`None`: the file's own, OpenSim's `inDegrees` line, radians for
    /// AnyBody and CSV); the `…ThoraxPelvis` column of AnyBody and CSV files stays in degrees.
    pub angles: Option<msd_io::AngleUnit>,
    /// Unit of the surface-node translations `<Unit>.T[i]` (`None`: metres, as AnyBody, OpenSim and kdfem write).
    pub lengths: Option<msd_io::LengthUnit>,
    /// JSON file giving roles to columns the readers do not recognise (docs/reference/msd-inputs.md).
    pub columns: Option<PathBuf>,
}

/// The soft-tissue model a command merges into its decks, as the command line names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TissueName {
    /// Rigid vertebrae only.
    None,
    /// The L4L5 intervertebral disc of the dissertation.
    L4L5Disc,
    /// The lumbar canal (not yet available).
    Canal,
}

impl TissueName {
    /// The command-line spelling: `none`, `l4l5-disc`, `canal`.
    pub const fn as_str(self) -> &'static str {
        match self {
            TissueName::None => "none",
            TissueName::L4L5Disc => "l4l5-disc",
            TissueName::Canal => "canal",
        }
    }
}

impl MsdReadArgs {
    /// The reading options, with the column map read and parsed.
    pub fn options(&self) -> Result<msd_io::ReadOptions> {
        let columns = self.columns.as_deref().map(msd_io::ColumnMap::read).transpose()?;
        Ok(msd_io::ReadOptions { angles: self.angles, lengths: self.lengths, columns })
    }
    /// The files these options read besides the MSD file (for the never-overwrite-an-input check).
    pub fn inputs(&self) -> Vec<&Path> {
        self.columns.iter().map(PathBuf::as_path).collect()
    }
}

/// Endplate outlines of the default subject for the parametric bodies.
pub(crate) fn default_endplates() -> std::collections::BTreeMap<crate::anatomy::Segment, (f64, f64)> {
    default_geometry().shapes.iter().map(|(s, v)| (*s, (v.width, v.depth))).collect()
}

/// Load the preliminary meshes named by `--mesh`.
fn load_mesh(paths: &[PathBuf], stl_scale: f64, dialect: Dialect) -> Result<Option<PrelimMesh>> {
    let Some(first) = paths.first() else { return Ok(None) };
    let is_stl = |p: &Path| p.extension().map(|e| e.eq_ignore_ascii_case("stl")).unwrap_or(false);
    if paths.iter().all(|p| is_stl(p)) {
        let mut meshes = Vec::new();
        for p in paths {
            let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let Some(seg) = segment_of_name(stem) else {
                return Err(Error::invalid(Location::new(p, 0, 0), format!("cannot tell which vertebra `{stem}` is (name STL files after their vertebra: sacrum, L5…L1 / lumbar5…lumbar1, T12)")));
            };
            meshes.push((seg, crate::stl::read_stl_file(p)?));
        }
        return Ok(Some(from_stl(&meshes, stl_scale, dialect)));
    }
    if paths.len() != 1 {
        return Err(Error::invalid(
            Location::new(first, 0, 0),
            "--mesh takes one preliminary .inp deck or several STL files, not a mix",
        ));
    }
    let deck = inp::parse_file(first)?;
    // Resolving checks every name the deck refers to (sets, rigid bodies…) before anything is merged.
    inp::resolve(&deck)?;
    Ok(Some(for_dialect(read_prelim(&deck, first)?, dialect)))
}

pub(crate) fn summary_of(deck: &Deck, h: &VksHistory, out: &Path, dialect: Dialect) -> String {
    let count = |kw: &str| deck.cards_named(kw).count();
    let elements: usize = deck.cards_named("ELEMENT").map(|c| c.data.len()).sum();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "wrote {} ({} dialect)",
        out.display(),
        if dialect == Dialect::Abaqus { "abaqus" } else { "calculix" }
    );
    let _ = writeln!(
        s,
        "  frames: {} ({} s → {} s); units: {}",
        h.len(),
        h.times.first().unwrap_or(&0.0),
        h.times.last().unwrap_or(&0.0),
        h.units.keys().map(|u| u.name()).collect::<Vec<_>>().join(" ")
    );
    let _ = writeln!(
        s,
        "  rigid bodies: {}; amplitudes: {}; elements: {}; steps: {}",
        count("RIGID BODY"),
        count("AMPLITUDE"),
        elements,
        count("STEP")
    );
    for n in &h.notes {
        let _ = writeln!(s, "  note: {n}");
    }
    s.trim_end().to_string()
}

/// Write a deck atomically in the given dialect.
pub(crate) fn write_deck(deck: &Deck, dialect: Dialect, path: &Path) -> Result<()> {
    let text = inp::write(deck, dialect)?;
    fsio::write_atomic(path, text.as_bytes())
}

/// How the note begins that names the units whose initial poses are the default subject's.
pub const DEFAULT_POSES_NOTE: &str = crate::translate::deck::DEFAULT_POSES_NOTE;

/// Give units without initial surface-node poses (AnyBody and CSV files carry none) the default
/// subject's standing poses, and say so in the history's notes.
pub fn fill_initial_poses(h: &mut VksHistory) {
    let g = default_geometry();
    let missing: Vec<_> = h.units.keys().filter(|u| !h.initial.contains_key(u)).copied().collect();
    if missing.is_empty() {
        return;
    }
    // The given poses may live in another global frame (AnyBody's ground, 1 m up): carry the default
    // skeleton into that frame by the rigid motion that lays its node on the first given one.
    let anchor = h.initial.iter().find_map(|(u, p)| g.surface_nodes.get(u).map(|d| (d.lower, p.lower)));
    let (rot, shift) = match anchor {
        Some((from, to)) => crate::translate::chain::rigid_motion(&from, &to),
        None => (nalgebra::Matrix3::identity(), nalgebra::Vector3::zeros()),
    };
    for u in &missing {
        if let Some(p) = g.surface_nodes.get(u) {
            let pair =
                crate::kinematics::NodePair { upper: p.upper.moved(&rot, &shift), lower: p.lower.moved(&rot, &shift) };
            h.initial.insert(*u, pair);
        }
    }
    let names: Vec<&str> = missing.iter().map(|u| u.name()).collect();
    h.notes.push(format!(
        "{DEFAULT_POSES_NOTE} {} are not in the input: the default subject's standing poses were used{}",
        names.join(" "),
        if anchor.is_some() { ", placed in the input's frame through the poses it gives" } else { "" }
    ));
}

/// Read the MSD output and the meshes and build the deck `kdfem translate` writes (`output` unused).
pub fn build_deck(a: &TranslateArgs) -> Result<(Deck, VksHistory)> {
    build_deck_with_tissue(a, &Tissue::None).map(|(d, h, _)| (d, h))
}

/// [`build_deck`] with a soft-tissue model; also returns the disc that was built.
pub fn build_deck_with_tissue(a: &TranslateArgs, tissue: &Tissue) -> Result<(Deck, VksHistory, Option<DiscModel>)> {
    build_deck_read(a, tissue, &msd_io::ReadOptions::default())
}

/// The MSD history of `a.input` read with `read` (initial poses filled, jumps noted) and the translate options
/// of `a` (its meshes loaded): what every deck built from `a` starts from.
pub(crate) fn read_for_translate(
    a: &TranslateArgs,
    read: &msd_io::ReadOptions,
) -> Result<(VksHistory, TranslateOptions)> {
    let mut h = msd_io::read_path_with(&a.input, a.format, read)?;
    fill_initial_poses(&mut h);
    crate::kinematics::jumps::note_jumps(&mut h);
    let mesh = load_mesh(&a.mesh, a.stl_scale, a.dialect)?;
    let opts = TranslateOptions {
        dialect: a.dialect,
        source: a.input.clone(),
        endplates: default_endplates(),
        mesh,
        axial: a.axial,
    };
    Ok((h, opts))
}

/// [`build_deck_with_tissue`] reading the MSD file with `read`; a disc outside physiological shape is refused.
pub fn build_deck_read(
    a: &TranslateArgs,
    tissue: &Tissue,
    read: &msd_io::ReadOptions,
) -> Result<(Deck, VksHistory, Option<DiscModel>)> {
    let (h, opts) = read_for_translate(a, read)?;
    let (deck, disc) = translate_with_tissue(&h, &opts, &tissue_for(tissue, a.dialect))?;
    if let Some(d) = &disc {
        crate::tissue::disc::check_shape(d, &h, &a.input)?;
    }
    Ok((deck, h, disc))
}

/// The tissue as written in a dialect: the calculix disc uses the coarse mesh, where the shipped nucleus swelling
/// holds (tissue::disc::swelling) and ccx runs the default flexion to the end; at refine 2 ccx 2.20 stopped at
/// 14.4 s of the 31 s flexion, and with the refine-1 swelling it over-stretches a fibre in step 1 (both measured).
pub(crate) fn tissue_for(tissue: &Tissue, dialect: Dialect) -> Tissue {
    match (tissue, dialect) {
        (Tissue::L4L5Disc(o), Dialect::Calculix) => {
            let mut o = *o;
            o.mesh.refine = 1;
            Tissue::L4L5Disc(o)
        }
        (t, _) => t.clone(),
    }
}

/// `kdfem translate`: read the MSD output, build the deck, write it; returns the summary.
pub fn translate(a: &TranslateArgs) -> Result<String> {
    translate_tissue(a, &Tissue::None)
}

/// The `UANISOHYPER_INV` file written next to an abaqus deck with the disc: `<stem>_uanisohyper_inv.f`.
pub fn fortran_path(deck: &Path) -> PathBuf {
    let stem = deck.file_stem().and_then(|s| s.to_str()).unwrap_or("deck");
    deck.with_file_name(format!("{stem}_{}", fortran::FILE_NAME))
}

/// `kdfem translate --tissue …`: as [`translate`], plus the disc's Fortran file (abaqus dialect).
pub fn translate_tissue(a: &TranslateArgs, tissue: &Tissue) -> Result<String> {
    translate_tissue_with(a, tissue, false)
}

/// [`translate_tissue`]; with `ccx_calibrate` (calculix disc decks), the nucleus swelling is measured with ccx
/// on this deck's step 1 before the deck is written ([`swelling::calibrate_with_ccx`]).
pub fn translate_tissue_with(a: &TranslateArgs, tissue: &Tissue, ccx_calibrate: bool) -> Result<String> {
    translate_tissue_read(a, tissue, ccx_calibrate, &MsdReadArgs::default())
}

/// [`translate_tissue_with`] reading the MSD file as `read` says (`--angles`, `--lengths`, `--columns`).
pub fn translate_tissue_read(
    a: &TranslateArgs,
    tissue: &Tissue,
    ccx_calibrate: bool,
    read: &MsdReadArgs,
) -> Result<String> {
    let inputs: Vec<&Path> =
        std::iter::once(a.input.as_path()).chain(a.mesh.iter().map(PathBuf::as_path)).chain(read.inputs()).collect();
    let fortran =
        (a.dialect == Dialect::Abaqus && matches!(tissue, Tissue::L4L5Disc(_))).then(|| fortran_path(&a.output));
    let outputs: Vec<&Path> = std::iter::once(a.output.as_path()).chain(fortran.as_deref()).collect();
    fsio::check_outputs(&outputs, &inputs)?;
    let (mut deck, h, disc) = build_deck_read(a, tissue, &read.options()?)?;
    let mut calibrated = None;
    if ccx_calibrate {
        let (Some(d), Dialect::Calculix) = (&disc, a.dialect) else {
            return Err(Error::usage("--ccx-calibrate needs --tissue l4l5-disc --dialect calculix"));
        };
        let Some(ccx) = crate::ccx::find() else {
            return Err(Error::usage("--ccx-calibrate runs ccx, which is not on the PATH"));
        };
        calibrated = Some(calibrate_in_scratch(&ccx, &mut deck, &a.output, d.pressure_mpa)?);
    }
    write_deck(&deck, a.dialect, &a.output)?;
    let mut s = summary_of(&deck, &h, &a.output, a.dialect);
    if let Some(d) = &disc {
        s.push_str(&disc_summary(d, &a.output, a.dialect)?);
    }
    if a.axial == crate::translate::AxialDrive::Force {
        s.push_str("\n  L4L5 axial DOF driven by the input's compression force (L4L5.FE[1]); the rest kinematic");
        if a.dialect == Dialect::Calculix {
            let _ = write!(s, "\n  {}", crate::translate::deck::CCX_AXIAL_NOTE);
        }
    }
    if let Some((strain, curve)) = calibrated {
        let _ = write!(
            s,
            "\n  nucleus swelling strain {strain:.6}: measured with ccx on this deck's step 1 ({} increments up to {:.3} MPa)",
            curve.points.len() - 1,
            curve.max_pressure()
        );
    }
    Ok(s)
}

/// [`swelling::calibrate_with_ccx`] in a scratch folder beside `output`, removed afterwards.
pub(crate) fn calibrate_in_scratch(
    ccx: &Path,
    deck: &mut Deck,
    output: &Path,
    p0: f64,
) -> Result<(f64, swelling::SwellingCurve)> {
    let parent = output.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = output.file_stem().and_then(|s| s.to_str()).unwrap_or("deck");
    let work = parent.join(format!(".{stem}.ccx-calibrate.{}", std::process::id()));
    std::fs::create_dir_all(&work).map_err(|e| Error::io(&work, e))?;
    let r = swelling::calibrate_with_ccx(ccx, deck, output, p0, &work);
    let _ = std::fs::remove_dir_all(&work);
    r
}

/// Write the disc's side files (the Fortran for abaqus) and describe the disc.
fn disc_summary(d: &DiscModel, deck: &Path, dialect: Dialect) -> Result<String> {
    let mut s = String::new();
    let (h, w) = d.height_wedge;
    let _ = write!(
        s,
        "\n  disc: L4L5, {} elements, centre height {h:.2} mm, wedge {w:.2}°\n  {}",
        d.deck_elements(dialect),
        d.pressure_source
    );
    if dialect == Dialect::Abaqus {
        let f = fortran_path(deck);
        fsio::write_atomic(&f, fortran::uanisohyper_source(&d.af).as_bytes())?;
        let _ = write!(s, "\n  annulus UANISOHYPER_INV: {} (abaqus job=… user={})", f.display(), f.display());
    }
    Ok(s)
}

/// `kdfem kinematics`: the default subject's DJR kinematics as MSD output text.
pub fn kinematics(from: f64, to: f64, step: f64, output: &Path) -> Result<String> {
    if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0) {
        return Err(Error::usage("--from, --to must be finite and --step positive (degrees)"));
    }
    if ((to - from).abs() / step) > 100_000.0 {
        return Err(Error::usage("more than 100000 frames: choose a larger --step"));
    }
    fsio::check_output(output, &[])?;
    let h = crate::anatomy::sn_djr::djr_flexion_history(from, to, step);
    msd_io::write_anybody_file(&h, output)?;
    Ok(format!(
        "wrote {} ({} frames, thorax-pelvis {from}° → {to}°, DJR kinematics: default joints and spinal rhythm, no muscles)",
        output.display(),
        h.len()
    ))
}

/// `kdfem replay`: the VKS the deck prescribes; with an MSD file, the largest difference per unit.
pub fn replay(deck_path: &Path, vks: Option<&Path>) -> Result<String> {
    replay_read(deck_path, vks, &MsdReadArgs::default())
}

/// [`replay`] reading the `--vks` file as `read` says.
pub fn replay_read(deck_path: &Path, vks: Option<&Path>, read: &MsdReadArgs) -> Result<String> {
    let read = read.options()?;
    let deck = inp::parse_file(deck_path)?;
    inp::resolve(&deck)?;
    let m = replay_deck(&deck)?;
    let replayed = m.vks();
    let mut s = format!(
        "{}: {} amplitude times, units {}\n",
        deck_path.display(),
        m.times.len(),
        replayed.keys().map(|u| u.name()).collect::<Vec<_>>().join(" ")
    );
    if let Some(p) = vks {
        let h = msd_io::read_path_with(p, Format::Auto, &read)?;
        let _ = writeln!(s, "{:<10} {:>14} {:>14}", "unit", "max |ΔT| (m)", "max |ΔR| (rad)");
        for d in crate::check::replay::compare(m.times.len(), &replayed, &h) {
            match d.max {
                Some((dt, dr)) => _ = writeln!(s, "{:<10} {:>14.3e} {:>14.3e}", d.unit.name(), dt, dr),
                None => _ = writeln!(s, "{:<10} not in the deck", d.unit.name()),
            }
        }
    }
    Ok(s.trim_end().to_string())
}

/// `kdfem demo`: the pipeline on the embedded default subject, flexion 0° → −30°, into `dir`.
pub fn demo(dir: &Path) -> Result<Report> {
    fsio::check_output_folder(dir)?;
    pipeline::run(&pipeline::PipelineArgs::new("flexion", dir))
}

/// The shipped sample translated into both dialects under `dir`, without tissue (kinematics only).
pub fn demo_kinematics(dir: &Path) -> Result<String> {
    let sample = dir.join("sample_flexion_djr.txt");
    fsio::write_atomic(&sample, SAMPLE_MSD.as_bytes())?;
    let h = msd_io::read_str(SAMPLE_MSD, &sample, Format::Auto)?;
    let mut s = format!("kdfem demo: default subject, DJR kinematics (default joints and spinal rhythm), flexion 0° → −30° ({} frames)\n", h.len());
    for (dialect, name) in
        [(Dialect::Abaqus, "l5s1-t12_kinematics_abaqus.inp"), (Dialect::Calculix, "l5s1-t12_kinematics_calculix.inp")]
    {
        let out = dir.join(name);
        let opts =
            TranslateOptions { dialect, source: sample.clone(), endplates: default_endplates(), ..Default::default() };
        let deck = translate_history(&h, &opts)?;
        write_deck(&deck, dialect, &out)?;
        let _ = writeln!(s, "{}", summary_of(&deck, &h, &out, dialect));
    }
    let _ = write!(
        s,
        "next: `ccx -i {}` runs the calculix deck; `kdfem replay {} --vks {}` checks it",
        dir.join("l5s1-t12_kinematics_calculix").display(),
        dir.join("l5s1-t12_kinematics_abaqus.inp").display(),
        sample.display()
    );
    Ok(s)
}
