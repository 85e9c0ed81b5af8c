//! `--tissue canal` on the command line: which grades, on which mesh, and each grade's temperature calibrated on
//! the heated L4 foramen ring before its deck is written (docs/theory/canal.md).

use crate::error::Result;
use crate::inp::Deck;
use crate::tissue::canal::mesh::CanalMeshOptions;
use crate::tissue::canal::ring::{calibrate_grade, Heating, RingMesh};
use crate::tissue::canal::{GRADE_REDUCTION_MM, GRADE_TOLERANCE_MM};
use crate::translate::canal::{CanalOptions, GradeCalibration, STENOSE_STEP};
use crate::translate::Tissue;
use std::path::{Path, PathBuf};

/// The stenosis grades to write (`--grade`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Grades {
    /// One grade, 0, 1 or 2.
    One(u8),
    /// Grades 0, 1 and 2, one deck each.
    #[default]
    All,
}

impl Grades {
    /// The grades, in order.
    pub fn list(self) -> Vec<u8> {
        match self {
            Grades::One(g) => vec![g],
            Grades::All => vec![0, 1, 2],
        }
    }
}

/// The canal mesh by name (`--canal-mesh`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CanalMesh {
    /// [`CanalMeshOptions::coarse`]: 16 round, 10 mm stations.
    Coarse,
    /// The default mesh: 16 round, 2 mm stations (1 mm over the segment), two layers in the CE and fat.
    #[default]
    Default,
    /// The default refined by two.
    Fine,
}

impl CanalMesh {
    /// Its options.
    pub fn options(self) -> CanalMeshOptions {
        match self {
            CanalMesh::Coarse => CanalMeshOptions::coarse(),
            CanalMesh::Default => CanalMeshOptions::default(),
            CanalMesh::Fine => CanalMeshOptions::default().refined(2),
        }
    }

    /// The discs' mesh at this density: the L4L5 disc deck's refinement 2 at the default, 1 coarse, 4 fine.
    pub fn disc_options(self) -> crate::tissue::disc::mesh::MeshOptions {
        let refine = match self {
            CanalMesh::Coarse => 1,
            CanalMesh::Default => 2,
            CanalMesh::Fine => 4,
        };
        crate::tissue::disc::mesh::MeshOptions { refine, ..Default::default() }
    }
}

/// How each grade's ring temperature is found (`--grade-calibration`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Calibration {
    /// On the heated ring alone (canal-model §7.3): the whole model's reduction then differs by the tissues'
    /// reaction and by the deck's coarser ring (0.035 mm in grade 2 on the coarse mesh).
    #[default]
    Ring,
    /// On the ring first, then a secant on the whole deck's steps Pressurise and Stenose until its SCD falls
    /// below grade 0's by the grade's reduction within [`GRADE_TOLERANCE_MM`] (not the default: at the coarse
    /// grade 2's T = 0.25745 the flexion inverts an element at its first increment, docs/theory/canal.md).
    Model,
}

/// Whole-model solves a grade's secant may spend, the ring's temperature first.
const MAX_MODEL_SOLVES: usize = 5;

/// Each grade's canal options, its ring temperature calibrated (grade 0 stays at T = 0): on the ring alone, and
/// with [`Calibration::Model`] on the whole deck `build` writes for given options (grade 0's solved once, as the
/// baseline).
pub fn grade_options(
    grades: Grades,
    mesh: CanalMeshOptions,
    discs: Option<crate::tissue::disc::mesh::MeshOptions>,
    calibration: Calibration,
    build: &dyn Fn(&CanalOptions) -> Result<Deck>,
) -> Result<Vec<CanalOptions>> {
    let mut out = Vec::new();
    let mut scd0 = None;
    for grade in grades.list() {
        let mut o = CanalOptions { mesh, grade, discs, ..CanalOptions::default() };
        let target = GRADE_REDUCTION_MM[grade.min(2) as usize];
        let ring = calibrate_grade(&o.ring(), &RingMesh::default(), target)?.temperature;
        o.temperature = ring;
        if target > GRADE_TOLERANCE_MM {
            o.calibration =
                Some(GradeCalibration { ring_temperature: ring, model_reduction_mm: None, model_solves: 0 });
            if calibration == Calibration::Model {
                // A failed solve names the grade and temperature it was trying.
                let scd_at = |o: &CanalOptions| {
                    stenosed_scd(&build(o)?).map_err(|e| {
                        crate::Error::failed(format!(
                            "grade {grade} calibration on the whole model, steps Pressurise and Stenose at T = \
                             {:.5}: {e} (`--grade-calibration ring` skips these solves)",
                            o.temperature
                        ))
                    })
                };
                let base = match scd0 {
                    Some(v) => v,
                    None => *scd0.insert(scd_at(&CanalOptions { grade: 0, temperature: 0.0, calibration: None, ..o })?),
                };
                let (t, r, n) =
                    model_secant(grade, target, ring, |t| Ok(base - scd_at(&CanalOptions { temperature: t, ..o })?))?;
                o.temperature = t;
                o.calibration =
                    Some(GradeCalibration { ring_temperature: ring, model_reduction_mm: Some(r), model_solves: n });
            }
        }
        out.push(o);
    }
    Ok(out)
}

/// Secant on T from the exact (0, 0) and the ring's temperature until `reduction(T)` is within
/// [`GRADE_TOLERANCE_MM`] of `target`; returns T, its reduction and the solves spent.
fn model_secant(
    grade: u8,
    target: f64,
    ring: f64,
    mut reduction: impl FnMut(f64) -> Result<f64>,
) -> Result<(f64, f64, usize)> {
    let (mut t0, mut r0) = (0.0, 0.0);
    let (mut t1, mut r1) = (ring, reduction(ring)?);
    let mut solves = 1;
    while (r1 - target).abs() > GRADE_TOLERANCE_MM {
        let next = t1 + (target - r1) * (t1 - t0) / (r1 - r0);
        if solves >= MAX_MODEL_SOLVES || !(next.is_finite() && next > 0.0) {
            return Err(crate::Error::failed(format!(
                "grade {grade} calibration on the whole model: {solves} solves of steps Pressurise and Stenose \
                 without an SCD reduction within {GRADE_TOLERANCE_MM} mm of {target} mm (the last: {r1:.4} mm at \
                 T = {t1:.5}); `--grade-calibration ring` writes the ring alone's T = {ring:.5}"
            )));
        }
        (t0, r0) = (t1, r1);
        t1 = next;
        r1 = reduction(t1)?;
        solves += 1;
    }
    Ok((t1, r1, solves))
}

/// The L4 SCD (the ring's inner-wall pair, `cards::SCD_SETS`) at the end of step Stenose: the whole deck solved
/// with our FE solver through its first two steps.
pub(crate) fn stenosed_scd(deck: &Deck) -> Result<f64> {
    use crate::fe_adapter::{model_and_resolved, DeckOptions};
    let (mut model, resolved) = model_and_resolved(deck, &DeckOptions::default())?;
    let missing =
        |what: &str| crate::Error::failed(format!("grade calibration on the whole model: the deck has no {what}"));
    let k = model
        .steps
        .iter()
        .position(|s| s.name.eq_ignore_ascii_case(STENOSE_STEP))
        .ok_or_else(|| missing("step Stenose"))?;
    model.steps.truncate(k + 1);
    let [p, q] = super::check::canal_nodes(&resolved, &model).scd_pair.ok_or_else(|| missing("SCD node pair"))?;
    let sol = crate::fe::solve(&model, &crate::fe::SolverOptions::default())?;
    let x = |n: usize| nalgebra::Vector3::from(model.nodes[n]) + nalgebra::Vector3::from(sol.displacements[n]);
    Ok((x(p) - x(q)).norm())
}

/// The deck of one grade: `output` itself for a single grade, `<stem>_grade<g>.inp` beside it for several.
pub fn grade_path(output: &Path, grade: u8, several: bool) -> PathBuf {
    if !several {
        return output.to_path_buf();
    }
    let stem = output.file_stem().and_then(|s| s.to_str()).unwrap_or("canal");
    let ext = output.extension().and_then(|s| s.to_str()).unwrap_or("inp");
    output.with_file_name(format!("{stem}_grade{grade}.{ext}"))
}

/// `kdfem translate --tissue canal`: one deck per grade, every grade's temperature found before any is written.
pub fn translate(a: &super::TranslateArgs, run: CanalRun, read: &super::MsdReadArgs) -> Result<String> {
    use std::fmt::Write as _;
    if a.dialect != crate::inp::Dialect::Abaqus {
        return Err(crate::Error::usage(crate::translate::canal::ABAQUS_ONLY));
    }
    let list = run.grades.list();
    let several = list.len() > 1;
    let paths: Vec<PathBuf> = list.iter().map(|&g| grade_path(&a.output, g, several)).collect();
    let inputs: Vec<&Path> =
        std::iter::once(a.input.as_path()).chain(a.mesh.iter().map(PathBuf::as_path)).chain(read.inputs()).collect();
    let outputs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    crate::fsio::check_outputs(&outputs, &inputs)?;
    let read = read.options()?;
    // Read once: every grade's deck, and every calibration solve's, comes from the same history.
    let (h, opts) = super::read_for_translate(a, &read)?;
    let build = |o: &CanalOptions| crate::translate::translate_with_tissue(&h, &opts, &Tissue::Canal(*o)).map(|d| d.0);
    let mut decks = Vec::new();
    for (o, path) in grade_options(run.grades, run.mesh_options(), run.disc_options(), run.calibration, &build)?
        .into_iter()
        .zip(&paths)
    {
        decks.push((o, path, build(&o)?));
    }
    let mut s = String::new();
    for (o, path, deck) in &decks {
        super::write_deck(deck, a.dialect, path)?;
        if !s.is_empty() {
            s.push('\n');
        }
        s.push_str(&super::summary_of(deck, &h, path, a.dialect));
        let _ = write!(s, "\n  canal grade {}: L4 foramen ring at T = {:.5} in step Stenose", o.grade, o.temperature);
    }
    Ok(s)
}

/// What the pipeline's canal stage did: checker errors in the decks, and whether a grade's solve failed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct StageOutcome {
    /// Errors the checker found in the written decks.
    pub check_errors: usize,
    /// A grade's FE solve did not reach the end of the flexion.
    pub solve_failed: bool,
}

/// How the pipeline runs the canal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CanalRun {
    /// The grades.
    pub grades: Grades,
    /// The mesh.
    pub mesh: CanalMesh,
    /// Where the L4 foramen ring is heated.
    pub heating: Heating,
    /// How each grade's temperature is found.
    pub calibration: Calibration,
    /// Whether the nerve roots' sleeves cross the fat to the canal wall (`--root-sleeves`).
    pub root_sleeves: bool,
    /// Whether the ligamentum flavum spans the interlaminar gaps (`--ligamentum-flavum`).
    pub flavum: bool,
    /// Whether the five discs are meshed (`--discs`).
    pub discs: bool,
}

impl CanalRun {
    /// The discs' mesh, when they are asked for.
    pub fn disc_options(&self) -> Option<crate::tissue::disc::mesh::MeshOptions> {
        self.discs.then(|| self.mesh.disc_options())
    }

    /// The mesh options with the ring's heating.
    pub fn mesh_options(&self) -> CanalMeshOptions {
        CanalMeshOptions {
            ring_heating: self.heating,
            root_sleeves: self.root_sleeves,
            flavum: self.flavum,
            ..self.mesh.options()
        }
    }
}

/// `kdfem pipeline --tissue canal`: one abaqus deck per grade from the MSD text, each checked, solved with our
/// FE solver unless `solve` is off, then the grades' measures at the MSD frames against grade 0's start of
/// flexion: a per-frame CSV per grade, `canal_summary.csv` / `.json` (table 4.3's layout) and one SVG per measure
/// with every solved grade on it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pipeline_stage(
    h: &crate::kinematics::VksHistory,
    msd: &Path,
    dir: &Path,
    act: &str,
    run: CanalRun,
    solve: bool,
    s: &mut String,
    json: &mut serde_json::Map<String, serde_json::Value>,
) -> Result<StageOutcome> {
    use crate::tissue::canal::measures::{summary_csv, summary_json, summary_rows, Baseline, GradeHistory};
    use crate::translate::{translate_with_tissue, TranslateOptions};
    use std::fmt::Write as _;
    let mut out = StageOutcome::default();
    let mut histories: Vec<(u8, GradeHistory)> = Vec::new();
    let mut decks_json = Vec::new();
    let opts = TranslateOptions {
        dialect: crate::inp::Dialect::Abaqus,
        source: msd.to_path_buf(),
        endplates: super::default_endplates(),
        ..Default::default()
    };
    let build = |o: &CanalOptions| translate_with_tissue(h, &opts, &Tissue::Canal(*o)).map(|d| d.0);
    // Without the solve (`--no-solve`) nothing is solved: the temperatures are the ring's alone.
    let calibration = if solve { run.calibration } else { Calibration::Ring };
    for o in grade_options(run.grades, run.mesh_options(), run.disc_options(), calibration, &build)? {
        let g = o.grade;
        let deck_path = dir.join(format!("canal_grade{g}_{act}_abaqus.inp"));
        let deck = build(&o)?;
        super::write_deck(&deck, crate::inp::Dialect::Abaqus, &deck_path)?;
        let report =
            crate::check::check_file(&deck_path, &crate::check::Options { dialect: crate::inp::Dialect::Abaqus });
        let errors = report.count(crate::check::Severity::Error);
        out.check_errors += errors;
        let _ = writeln!(
            s,
            "  canal grade {g} deck: {} (ring T = {:.5}); check: {errors} error(s), {} warning(s)",
            deck_path.display(),
            o.temperature,
            report.count(crate::check::Severity::Warning)
        );
        let heading = deck.cards.first().map(crate::inp::writer::heading::notes_of).unwrap_or_default();
        if let Some(l) = heading.iter().find(|l| l.starts_with(crate::translate::canal::ELONGATION_NOTE)) {
            let _ = writeln!(s, "    {l}");
        }
        let mut entry = serde_json::json!({
            "grade": g, "deck": deck_path.display().to_string(), "ring_temperature": o.temperature,
            "check_errors": errors,
        });
        if solve && errors == 0 {
            let (r, secs, reached) = super::check::solve_beside(&deck_path, h, "CSF pressure (kdfem pipeline, canal)")?;
            out.solve_failed |= !reached;
            let last = r.text.lines().rfind(|l| l.starts_with("--solve:")).unwrap_or("").to_string();
            let _ = writeln!(s, "    FE solve ({secs:.1} s): {}", last.trim_start_matches("--solve: "));
            entry["solve_seconds"] = secs.into();
            entry["reached_end"] = reached.into();
            entry["solve"] = last.into();
            if let (true, Some(c)) = (reached, r.canal) {
                histories.push((g, c));
            }
        } else if !solve {
            let _ = writeln!(
                s,
                "    FE solve: not run (--no-solve; `kdfem check {} --solve` runs it)",
                deck_path.display()
            );
        }
        decks_json.push(entry);
    }
    json.insert("canal_grades".into(), decks_json.into());
    let Some(baseline) = histories.iter().find(|(g, _)| *g == 0).map(|(_, h)| Baseline::of_grade0(h)) else {
        if solve && !histories.is_empty() {
            let _ = writeln!(s, "  canal measures: grade 0 did not solve, so no grade has its baseline");
        }
        return Ok(out);
    };
    let scd0 = histories.iter().find(|(g, _)| *g == 0).and_then(|(_, h)| h.scd_mm.first().copied());
    let mut rows = Vec::new();
    for (g, gh) in &histories {
        let frames = dir.join(format!("canal_grade{g}_{act}_frames.csv"));
        crate::fsio::write_atomic(&frames, crate::output::solve::canal_frames_csv(gh, &baseline).as_bytes())?;
        let _ =
            writeln!(s, "  canal grade {g} measures per frame ({} frames): {}", gh.angles_deg.len(), frames.display());
        if let (Some(scd), Some(scd0)) = (gh.scd_mm.first().copied(), scd0) {
            // The grade as solved in the whole model (§7.2): the reduction from grade 0 at the start of flexion.
            let r = crate::tissue::canal::ring::GradeReport::of(scd0, crate::tissue::canal::VBD_MM, scd0 - scd);
            let target = GRADE_REDUCTION_MM.get(*g as usize).copied().unwrap_or(f64::NAN);
            let _ = writeln!(
                s,
                "    SCD at the start of flexion {scd:.3} mm: {:.3} mm below grade 0 (target {target:.2}); Torg-Pavlov \
                 ratio {:.3} on VBD {:.2} mm{}",
                scd0 - scd,
                r.tpr,
                r.vbd_mm,
                if r.stenotic { ", below 0.31: stenotic" } else { "" }
            );
        }
        if let (Some(l0), Some(l1)) = (gh.sac_length_mm.first(), gh.sac_length_mm.last()) {
            // The sac holds a constant volume (the held-mass CSF and the nearly incompressible CE), so its mean
            // area changes as L0/L − 1 (canal-model §10.7).
            let _ = writeln!(
                s,
                "    sac (the cauda equina's axis) {l0:.2} → {l1:.2} mm over the flexion: ΔL/L {:+.2} %, mean area at \
                 constant volume {:+.2} %",
                100.0 * (l1 / l0 - 1.0),
                100.0 * (l0 / l1 - 1.0)
            );
        }
        if let (Some(p0), Some(p1)) = (gh.csf_pressure_mpa.first(), gh.csf_pressure_mpa.last()) {
            let _ = write!(s, "    CSF {:.3} → {:.3} kPa", 1e3 * p0, 1e3 * p1);
            if let Some((f, a)) = gh.dura_ce_contact.last() {
                let _ = write!(s, "; dura-cauda equina contact at the last frame {f:.4} N over {a:.2} mm²");
            }
            s.push('\n');
        }
        rows.extend(summary_rows(gh, &baseline, *g));
    }
    let csv = dir.join("canal_summary.csv");
    crate::fsio::write_atomic(&csv, summary_csv(&rows).as_bytes())?;
    let js = dir.join("canal_summary.json");
    let text = serde_json::to_string_pretty(&summary_json(&rows)).unwrap_or_default();
    crate::fsio::write_atomic(&js, text.as_bytes())?;
    let _ = writeln!(s, "  canal table 4.3 (change −30° minus 0°, R²): {} (and {})", csv.display(), js.display());
    for r in rows.iter().filter(|r| r.grade == 0 && r.level.is_some()) {
        let _ = writeln!(
            s,
            "    grade {} {} {} {}: {:+.3} {}{}",
            r.grade,
            r.level.map_or("", |l| l.as_str()),
            r.tissue.as_str(),
            r.measure.as_str(),
            r.change,
            if r.measure == crate::tissue::canal::measures::Measure::MaxLogStrain { "" } else { "pp" },
            r.r2.map(|v| format!(" (R² {v:.3})")).unwrap_or_default()
        );
    }
    let plots = canal_plots(dir, act, &histories, &baseline)?;
    let _ = writeln!(
        s,
        "  canal plots ({}): {}",
        plots.len(),
        plots.first().map(|p| p.display().to_string()).unwrap_or_default()
    );
    json.insert("canal_summary_csv".into(), csv.display().to_string().into());
    json.insert("canal_summary".into(), summary_json(&rows));
    Ok(out)
}

/// One SVG per level, tissue and section measure (its % curve), and one for the segment strain, every grade
/// on each chart; returns the files written.
fn canal_plots(
    dir: &Path,
    act: &str,
    histories: &[(u8, crate::tissue::canal::measures::GradeHistory)],
    baseline: &crate::tissue::canal::measures::Baseline,
) -> Result<Vec<PathBuf>> {
    use crate::output::svg::{line_chart, Series};
    use crate::tissue::canal::measures::{percent_curve, Level, Measure, Tissue};
    let mut files = Vec::new();
    let x = "thorax-pelvis angle (deg)";
    for level in Level::ALL {
        for tissue in Tissue::ALL {
            for m in Measure::SECTION {
                let series: Vec<Series> = histories
                    .iter()
                    .filter_map(|(g, h)| {
                        let c = percent_curve(h, baseline, level, tissue, m)?;
                        Some(Series {
                            label: format!("grade {g}"),
                            points: h.angles_deg.iter().copied().zip(c).collect(),
                        })
                    })
                    .collect();
                if series.is_empty() {
                    continue;
                }
                let title = format!("{} {} {} (% of grade 0 at 0°)", level.as_str(), tissue.as_str(), m.as_str());
                let path = dir.join(format!("canal_{act}_{}_{}_{}.svg", level.as_str(), tissue.as_str(), m.as_str()));
                crate::fsio::write_atomic(&path, line_chart(&title, x, "change (%)", &series).as_bytes())?;
                files.push(path);
            }
        }
    }
    let series: Vec<Series> = histories
        .iter()
        .flat_map(|(g, h)| {
            h.max_log_strain.iter().map(move |(t, e)| Series {
                label: format!("grade {g} {}", t.as_str()),
                points: h.angles_deg.iter().copied().zip(e.iter().copied()).collect(),
            })
        })
        .collect();
    if !series.is_empty() {
        let path = dir.join(format!("canal_{act}_max_log_strain.svg"));
        let chart = line_chart("max |principal log strain|, L3L4-L4L5 segment", x, "strain", &series);
        crate::fsio::write_atomic(&path, chart.as_bytes())?;
        files.push(path);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The secant on a smooth, saturating reduction (the NLGEOM ring's shape, r = 12 T − 8 T²) reaches 2.80 mm
    /// from a ring guess 5 % low: the root of 8 T² − 12 T + 2.8 = 0 is T = (12 − √(144 − 89.6))/16 = 0.28924.
    #[test]
    fn model_secant_reaches_the_target() {
        let r = |t: f64| 12.0 * t - 8.0 * t * t;
        let exact = (12.0 - (144.0_f64 - 89.6).sqrt()) / 16.0;
        let (t, red, n) = model_secant(2, 2.80, 0.95 * exact, |t| Ok(r(t))).unwrap();
        assert!((red - 2.80).abs() <= GRADE_TOLERANCE_MM, "{red}");
        assert!((t - exact).abs() < 1e-3, "{t} against {exact}");
        assert!(n <= 3, "{n} solves");
    }

    /// A reduction that never reaches the target stops with the last point and the ring's fallback named.
    #[test]
    fn model_secant_names_its_failure() {
        let e = model_secant(1, 1.57, 0.14, |t| Ok(1.0 - (-t).exp())).unwrap_err().to_string();
        assert!(e.contains("grade 1") && e.contains("--grade-calibration ring"), "{e}");
    }
}
