//! The study file (TOML): axes crossed into cases, extra `[[case]]` entries, run options, what to collect and the
//! SLURM resources; every value is checked against what the single commands accept, with its file:line:column.

use crate::commands::TissueName;
use crate::error::{Error, Location, Result};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The axes a study may cross, in the order of the manifest and results columns.
pub const AXES: [&str; 7] = ["subject", "activity", "model", "criterion", "tissue", "grade", "refine"];

/// Activities a case may name (those of `kdfem esn --activity`, without activity files).
pub const ACTIVITIES: [&str; 5] = crate::msd::activity::NAMED;

/// The most cases one study may expand into (a guard against a product that would not fit in memory).
pub const MAX_CASES: usize = 100_000;

/// Tissue values; `canal` is accepted by the study and fails per case, as `kdfem translate` refuses it.
pub const TISSUES: [&str; 3] = [TissueName::None.as_str(), TissueName::L4L5Disc.as_str(), TissueName::Canal.as_str()];

/// Who solves the FE deck of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// No FE solve: the musculoskeletal output only.
    None,
    /// The reduced FE solver of `kdfem check --solve` on the abaqus deck.
    Kdfem,
    /// CalculiX on the calculix deck.
    Ccx,
}

impl Solver {
    /// The name the study file uses.
    pub fn name(self) -> &'static str {
        match self {
            Solver::None => "none",
            Solver::Kdfem => "kdfem",
            Solver::Ccx => "ccx",
        }
    }
}

/// How every case of the study runs (the `[run]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOptions {
    /// The FE solve after the musculoskeletal one (cases without a disc have nothing to solve).
    pub solve: Solver,
    /// First thorax-pelvis angle of `flexion` (degrees).
    pub from: f64,
    /// Last thorax-pelvis angle of `flexion`, and the squat's angle (degrees).
    pub to: f64,
    /// Angle step of `flexion` (degrees, > 0).
    pub step: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { solve: Solver::None, from: 0.0, to: -30.0, step: 1.0 }
    }
}

/// SLURM resources per array task (the `[slurm]` table; command-line options override them).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SlurmOptions {
    /// CPUs per task (`--cpus-per-task`).
    pub cpus: Option<u32>,
    /// Memory per task (`--mem`, e.g. `2G`).
    pub mem: Option<String>,
    /// Wall time per task (`--time`).
    pub time: Option<String>,
    /// Partition (`--partition`).
    pub partition: Option<String>,
    /// Most tasks running at once (the `%M` of `--array`).
    pub max_parallel: Option<u32>,
}

/// One case: a value for every axis (the default where the study leaves an axis out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseParams {
    /// Subject file as the study names it (relative to the study file); `None` the embedded default subject.
    pub subject: Option<String>,
    /// Activity name.
    pub activity: String,
    /// Musculoskeletal model (`esn`, `djr`).
    pub model: String,
    /// Recruitment criterion.
    pub criterion: String,
    /// Tissue model.
    pub tissue: String,
    /// Stenosis grade 0, 1 or 2 (canal only); `None` where the study names none.
    pub grade: Option<f64>,
    /// Disc mesh refinement (l4l5-disc; the abaqus deck's, the calculix deck stays at 1).
    pub refine: u32,
}

impl Default for CaseParams {
    fn default() -> Self {
        CaseParams {
            subject: None,
            activity: "flexion".into(),
            model: "esn".into(),
            criterion: "cubic".into(),
            tissue: "none".into(),
            grade: None,
            refine: 2,
        }
    }
}

impl CaseParams {
    /// The value of each axis of [`AXES`], as the manifest writes it (empty for a default subject or no grade).
    pub fn axis_values(&self) -> [String; 7] {
        [
            self.subject.clone().unwrap_or_default(),
            self.activity.clone(),
            self.model.clone(),
            self.criterion.clone(),
            self.tissue.clone(),
            self.grade.map(|g| g.to_string()).unwrap_or_default(),
            self.refine.to_string(),
        ]
    }

    /// The canonical text the case id hashes: one `axis=value` line per axis after a format tag, `/` as the
    /// path separator, numbers in Rust's shortest round-trip form, so the id is the same on every platform.
    pub fn canonical(&self) -> String {
        let mut s = String::from("kdfem-sweep-case-v1\n");
        for (axis, v) in AXES.iter().zip(self.axis_values()) {
            s.push_str(axis);
            s.push('=');
            s.push_str(&v.replace('\\', "/"));
            s.push('\n');
        }
        s
    }

    /// The case id: FNV-1a (64 bit) of [`Self::canonical`], as 16 lowercase hex digits.
    pub fn id(&self) -> String {
        format!("{:016x}", fnv1a64(self.canonical().as_bytes()))
    }
}

/// FNV-1a, 64 bit: a fixed, seedless hash (the same bytes give the same value on every run and platform).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A study read from its file and expanded into cases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The study's name (`[study] name`, else the file stem).
    pub name: String,
    /// The study file (subject paths are relative to its folder).
    pub file: PathBuf,
    /// Every case, in expansion order (the product first, then `[[case]]`), without repeats.
    pub cases: Vec<CaseParams>,
    /// How the cases run.
    pub run: RunOptions,
    /// Units whose rows `collect` writes (default: every disc).
    pub units: Vec<String>,
    /// SLURM resources.
    pub slurm: SlurmOptions,
}

impl Study {
    /// The subject file of a case, resolved against the study file's folder.
    pub fn subject_path(&self, c: &CaseParams) -> Option<PathBuf> {
        let dir = self.file.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        c.subject.as_ref().map(|s| dir.join(s))
    }
}

type List<T> = Option<Spanned<Vec<Spanned<T>>>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    study: Option<StudyTable>,
    axes: Option<AxesTable>,
    run: Option<RunTable>,
    case: Option<Vec<Spanned<CaseTable>>>,
    collect: Option<CollectTable>,
    slurm: Option<SlurmOptions>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyTable {
    name: Option<String>,
    #[allow(dead_code)]
    description: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AxesTable {
    subject: List<String>,
    activity: List<String>,
    model: List<String>,
    criterion: List<String>,
    tissue: List<String>,
    grade: List<f64>,
    refine: List<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseTable {
    subject: Option<Spanned<String>>,
    activity: Option<Spanned<String>>,
    model: Option<Spanned<String>>,
    criterion: Option<Spanned<String>>,
    tissue: Option<Spanned<String>>,
    grade: Option<Spanned<f64>>,
    refine: Option<Spanned<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RunTable {
    solve: Option<Spanned<String>>,
    from: Option<Spanned<f64>>,
    to: Option<Spanned<f64>>,
    step: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CollectTable {
    units: List<String>,
}

/// 1-based line and column of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Reads one study file, keeping its text for locations.
struct Reader<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Reader<'_> {
    fn at(&self, span: &Range<usize>) -> Location {
        let (l, c) = line_col(self.text, span.start);
        Location::new(self.file, l, c)
    }
    fn invalid(&self, span: &Range<usize>, message: impl Into<String>) -> Error {
        Error::invalid(self.at(span), message)
    }
    /// The values of a string axis, each checked by `ok` (an error message naming what is expected on failure).
    fn strings(
        &self,
        axis: &str,
        list: &List<String>,
        ok: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Option<Vec<String>>> {
        let Some(l) = list else { return Ok(None) };
        if l.get_ref().is_empty() {
            return Err(self.invalid(
                &l.span(),
                format!(
                    "axis `{axis}` is empty, so the study has no case; list at least one value or leave the axis out"
                ),
            ));
        }
        let mut out = Vec::new();
        for v in l.get_ref() {
            if let Some(m) = ok(v.get_ref()) {
                return Err(self.invalid(&v.span(), m));
            }
            out.push(v.get_ref().clone());
        }
        Ok(Some(out))
    }
}

fn check_activity(v: &str) -> Option<String> {
    (!ACTIVITIES.contains(&v)).then(|| format!("unknown activity `{v}`; expected one of {}", ACTIVITIES.join(", ")))
}
fn check_model(v: &str) -> Option<String> {
    v.parse::<crate::msd::Model>().err()
}
fn check_criterion(v: &str) -> Option<String> {
    v.parse::<crate::msd::Criterion>().err()
}
fn check_tissue(v: &str) -> Option<String> {
    (!TISSUES.contains(&v)).then(|| format!("unknown tissue `{v}`; expected one of {}", TISSUES.join(", ")))
}
fn check_unit(v: &str) -> Option<String> {
    v.parse::<crate::spine::Unit>().err().map(|_| {
        let names: Vec<&str> = crate::spine::Unit::DISCS.iter().map(|u| u.name()).collect();
        format!("unknown unit `{v}`; expected one of {}", names.join(", "))
    })
}
fn check_grade(g: f64) -> Option<String> {
    (![0.0, 1.0, 2.0].contains(&g)).then(|| {
        format!("grade {g} is not a stenosis grade; expected 0, 1 or 2 (`kdfem translate --tissue canal --grade`)")
    })
}
fn check_refine(r: i64) -> Option<String> {
    (!(1..=8).contains(&r)).then(|| format!("refine {r} is out of range; expected an integer from 1 to 8"))
}

/// Lower-case names as the commands take them (`kdfem esn --model ESN` is accepted too).
fn canon(axis: &str, v: &str) -> String {
    match axis {
        "model" | "criterion" => {
            let v = v.to_ascii_lowercase();
            if v == "min/max" {
                "minmax".into()
            } else {
                v
            }
        }
        _ => v.to_string(),
    }
}

/// Read and expand the study file at `path`.
pub fn read(path: &Path) -> Result<Study> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, path)
}

/// Parse and expand study text (`file` names it in errors and anchors relative subject paths).
pub fn parse(text: &str, file: &Path) -> Result<Study> {
    let r = Reader { file, text };
    let f: File = toml::from_str(text).map_err(|e| {
        let at = e.span().map(|s| r.at(&s)).unwrap_or_else(|| Location::new(file, 0, 0));
        // serde's message names the keys the table takes ("unknown field `x`, expected one of …").
        Error::syntax(at, e.message().trim().to_string())
    })?;
    let mut run = RunOptions::default();
    if let Some(t) = &f.run {
        if let Some(s) = &t.solve {
            run.solve = match s.get_ref().as_str() {
                "none" => Solver::None,
                "kdfem" => Solver::Kdfem,
                "ccx" | "calculix" => Solver::Ccx,
                v => return Err(r.invalid(&s.span(), format!("unknown solve `{v}`; expected none, kdfem or ccx"))),
            };
        }
        for (slot, v, name) in
            [(&mut run.from, &t.from, "from"), (&mut run.to, &t.to, "to"), (&mut run.step, &t.step, "step")]
        {
            if let Some(v) = v {
                let x = *v.get_ref();
                if !x.is_finite() || (name == "step" && x <= 0.0) {
                    return Err(r.invalid(
                        &v.span(),
                        format!(
                            "`{name}` = {x}: expected a finite number of degrees{}",
                            if name == "step" { " > 0" } else { "" }
                        ),
                    ));
                }
                *slot = x;
            }
        }
        if ((run.to - run.from).abs() / run.step) > 100_000.0 {
            let span = t.step.as_ref().map(|s| s.span()).unwrap_or(0..0);
            return Err(r.invalid(&span, "more than 100000 frames: choose a larger step"));
        }
    }
    let base = CaseParams::default();
    let mut product: Vec<CaseParams> = vec![base.clone()];
    let mut grade_span = None;
    let mut tissues_named: Vec<String> = vec![];
    if let Some(a) = &f.axes {
        let lens = [
            a.subject.as_ref().map(|l| (l.get_ref().len(), l.span())),
            a.activity.as_ref().map(|l| (l.get_ref().len(), l.span())),
            a.model.as_ref().map(|l| (l.get_ref().len(), l.span())),
            a.criterion.as_ref().map(|l| (l.get_ref().len(), l.span())),
            a.tissue.as_ref().map(|l| (l.get_ref().len(), l.span())),
            a.grade.as_ref().map(|l| (l.get_ref().len(), l.span())),
            a.refine.as_ref().map(|l| (l.get_ref().len(), l.span())),
        ];
        let size = lens.iter().flatten().fold(1usize, |n, (k, _)| n.saturating_mul(*k));
        if size > MAX_CASES {
            let span = lens.iter().flatten().max_by_key(|(k, _)| *k).map(|x| x.1.clone()).unwrap_or(0..0);
            return Err(
                r.invalid(&span, format!("the axes cross into {size} cases, more than {MAX_CASES}; split the study"))
            );
        }
        let mut cross = |vals: Vec<String>, set: &dyn Fn(&mut CaseParams, &str)| {
            product = product
                .iter()
                .flat_map(|c| {
                    vals.iter().map(move |v| {
                        let mut c = c.clone();
                        set(&mut c, v);
                        c
                    })
                })
                .collect();
        };
        if let Some(v) = r.strings("subject", &a.subject, &|_| None)? {
            cross(v, &|c, v| c.subject = Some(v.to_string()));
        }
        if let Some(v) = r.strings("activity", &a.activity, &check_activity)? {
            cross(v, &|c, v| c.activity = v.to_string());
        }
        if let Some(v) = r.strings("model", &a.model, &check_model)? {
            cross(v, &|c, v| c.model = canon("model", v));
        }
        if let Some(v) = r.strings("criterion", &a.criterion, &check_criterion)? {
            cross(v, &|c, v| c.criterion = canon("criterion", v));
        }
        if let Some(v) = r.strings("tissue", &a.tissue, &check_tissue)? {
            tissues_named.clone_from(&v);
            cross(v, &|c, v| c.tissue = v.to_string());
        }
        if let Some(l) = &a.grade {
            if l.get_ref().is_empty() {
                return Err(r.invalid(
                    &l.span(),
                    "axis `grade` is empty, so the study has no case; list at least one value or leave the axis out",
                ));
            }
            for g in l.get_ref() {
                if let Some(m) = check_grade(*g.get_ref()) {
                    return Err(r.invalid(&g.span(), m));
                }
            }
            grade_span = Some(l.span());
            let vals: Vec<String> = l.get_ref().iter().map(|g| g.get_ref().to_string()).collect();
            cross(vals, &|c, v| c.grade = v.parse().ok());
        }
        if let Some(l) = &a.refine {
            if l.get_ref().is_empty() {
                return Err(r.invalid(
                    &l.span(),
                    "axis `refine` is empty, so the study has no case; list at least one value or leave the axis out",
                ));
            }
            for v in l.get_ref() {
                if let Some(m) = check_refine(*v.get_ref()) {
                    return Err(r.invalid(&v.span(), m));
                }
            }
            let vals: Vec<String> = l.get_ref().iter().map(|g| g.get_ref().to_string()).collect();
            cross(vals, &|c, v| c.refine = v.parse().unwrap_or(2));
        }
    }
    if let Some(span) = &grade_span {
        if !tissues_named.iter().any(|t| t == "canal") {
            return Err(r.invalid(span, "axis `grade` (stenosis grade) applies to tissue `canal` only; add \"canal\" to the tissue axis or leave grade out"));
        }
        // A grade means nothing without the canal: those cases keep no grade, so they are not repeated.
        for c in &mut product {
            if c.tissue != "canal" {
                c.grade = None;
            }
        }
    }
    // Refinement is the disc mesh's: cases without the disc keep the default, so they are not repeated.
    for c in &mut product {
        if c.tissue != "l4l5-disc" {
            c.refine = base.refine;
        }
    }
    let extra = f.case.as_deref().unwrap_or_default();
    if f.axes.is_none() && !extra.is_empty() {
        product.clear();
    }
    for c in extra {
        let t = c.get_ref();
        let mut p = base.clone();
        let pick =
            |v: &Option<Spanned<String>>, axis: &str, ok: &dyn Fn(&str) -> Option<String>| -> Result<Option<String>> {
                match v {
                    Some(s) => match ok(s.get_ref()) {
                        Some(m) => Err(r.invalid(&s.span(), m)),
                        None => Ok(Some(canon(axis, s.get_ref()))),
                    },
                    None => Ok(None),
                }
            };
        if let Some(v) = pick(&t.subject, "subject", &|_| None)? {
            p.subject = Some(v);
        }
        if let Some(v) = pick(&t.activity, "activity", &check_activity)? {
            p.activity = v;
        }
        if let Some(v) = pick(&t.model, "model", &check_model)? {
            p.model = v;
        }
        if let Some(v) = pick(&t.criterion, "criterion", &check_criterion)? {
            p.criterion = v;
        }
        if let Some(v) = pick(&t.tissue, "tissue", &check_tissue)? {
            p.tissue = v;
        }
        if let Some(g) = &t.grade {
            if let Some(m) = check_grade(*g.get_ref()) {
                return Err(r.invalid(&g.span(), m));
            }
            if p.tissue != "canal" {
                return Err(r.invalid(&g.span(), "`grade` (stenosis grade) applies to tissue `canal` only"));
            }
            p.grade = Some(*g.get_ref());
        }
        if let Some(v) = &t.refine {
            if let Some(m) = check_refine(*v.get_ref()) {
                return Err(r.invalid(&v.span(), m));
            }
            if p.tissue != "l4l5-disc" {
                return Err(r.invalid(&v.span(), "`refine` (disc mesh refinement) applies to tissue `l4l5-disc` only"));
            }
            p.refine = *v.get_ref() as u32;
        }
        product.push(p);
    }
    let mut seen = std::collections::BTreeSet::new();
    product.retain(|c| seen.insert(c.id()));
    if product.is_empty() {
        return Err(Error::invalid(
            Location::new(file, 1, 1),
            "the study has no case: give [axes] or [[case]] entries",
        ));
    }
    let units = match f.collect.as_ref().map(|c| r.strings("units", &c.units, &check_unit)) {
        Some(u) => u?.unwrap_or_default(),
        None => vec![],
    };
    let units =
        if units.is_empty() { crate::spine::Unit::DISCS.iter().map(|u| u.name().to_string()).collect() } else { units };
    let name = f.study.as_ref().and_then(|s| s.name.clone()).unwrap_or_else(|| {
        file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "study".into())
    });
    Ok(Study { name, file: file.to_path_buf(), cases: product, run, units, slurm: f.slurm.unwrap_or_default() })
}
