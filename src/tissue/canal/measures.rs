//! The stenosis measures of the canal model (canal-model §8; docs/theory/canal.md): diameters from node pairs
//! and from a section caliper, elliptic areas and aspect ratios, % changes from the grade-0 baseline, the
//! linearity R² over the flexion, and the rows of the dissertation's table 4.3.

use nalgebra::Vector3;
use serde::Serialize;

/// Measurement level: the L4 foramen plane or the L4L5 mid-disc plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Level {
    /// The plane through L4's canal centre, normal to L4's superior axis.
    L4,
    /// The plane halfway between the L4L5 surface nodes.
    Ivd,
}

impl Level {
    /// Both levels, in table order.
    pub const ALL: [Level; 2] = [Level::L4, Level::Ivd];

    /// The name in `canal_summary.csv`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Level::L4 => "L4",
            Level::Ivd => "IVD",
        }
    }

    /// The vertebrae the level's plane moves with (§2.3): L4 alone, or L4 and L5 for the mid-disc plane.
    pub const fn bones(self) -> &'static [&'static str] {
        match self {
            Level::L4 => &["L4"],
            Level::Ivd => &["L4", "L5"],
        }
    }
}

/// Measured tissue: the dural sac (outer surface) or the cauda equina.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Tissue {
    /// The dural sac, measured on its outer surface.
    Dura,
    /// The cauda equina.
    CaudaEquina,
}

impl Tissue {
    /// Both tissues, in table order.
    pub const ALL: [Tissue; 2] = [Tissue::Dura, Tissue::CaudaEquina];

    /// The name in `canal_summary.csv`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Tissue::Dura => "dura",
            Tissue::CaudaEquina => "cauda_equina",
        }
    }
}

/// A column of table 4.3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Measure {
    /// AP diameter.
    Ap,
    /// Elliptic area π·AP·lateral/4.
    Area,
    /// AP over lateral diameter.
    AspectRatio,
    /// Largest absolute principal log strain over the L3L4-L4L5 segment (one value per grade, no level).
    MaxLogStrain,
}

impl Measure {
    /// The three section measures, in table order.
    pub const SECTION: [Measure; 3] = [Measure::Ap, Measure::Area, Measure::AspectRatio];

    /// The name in `canal_summary.csv`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Measure::Ap => "ap",
            Measure::Area => "area",
            Measure::AspectRatio => "aspect_ratio",
            Measure::MaxLogStrain => "max_log_strain",
        }
    }
}

/// The two diameters of a tissue's section at one level and frame (mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Section {
    /// AP diameter (mm).
    pub ap: f64,
    /// Lateral diameter (mm).
    pub lat: f64,
}

impl Section {
    /// Diameters from the ring's four surface nodes at θ = 0°, 90°, 180°, 270° (Lagrangian node pairs: the
    /// points an ABAQUS user picks, which is how the dissertation most likely measured).
    pub fn from_nodes(at_0: Vector3<f64>, at_90: Vector3<f64>, at_180: Vector3<f64>, at_270: Vector3<f64>) -> Self {
        Section { ap: (at_0 - at_180).norm(), lat: (at_90 - at_270).norm() }
    }

    /// The ellipse formula π·a·b/4 of table 4.2, not the true section area (mm²).
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.ap * self.lat / 4.0
    }

    /// AP over lateral diameter.
    pub fn aspect_ratio(&self) -> f64 {
        self.ap / self.lat
    }

    /// The value of a section measure; `None` for the strain column.
    pub fn measure(&self, m: Measure) -> Option<f64> {
        match m {
            Measure::Ap => Some(self.ap),
            Measure::Area => Some(self.area()),
            Measure::AspectRatio => Some(self.aspect_ratio()),
            Measure::MaxLogStrain => None,
        }
    }
}

/// The rings a deck names for measuring and the tissue each measures: the dura on its outer surface (table
/// 4.3), the cauda equina on its surface.
pub const MEASURED_RINGS: [(&str, Tissue); 2] = [("DURA_OUTER", Tissue::Dura), ("CE", Tissue::CaudaEquina)];

/// A measurement ring found in a deck: its level, tissue and the four nodes at 0°, 90°, 180° and 270°.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeasuredRing {
    /// The level.
    pub level: Level,
    /// The tissue.
    pub tissue: Tissue,
    /// The nodes (the caller's numbering) at 0°, 90°, 180°, 270°.
    pub nodes: [usize; 4],
}

impl MeasuredRing {
    /// The section's diameters, with `x` the (deformed) position of a node.
    pub fn section(&self, x: impl Fn(usize) -> Vector3<f64>) -> Section {
        let [a, b, c, d] = self.nodes.map(x);
        Section::from_nodes(a, b, c, d)
    }
}

/// Every ring of [`MEASURED_RINGS`] at both levels whose four one-node sets `<LEVEL>_<RING>_<ANGLE>`
/// (`super::cards::ring_node_set`) `node_of_set` finds, in table order; a ring with a missing set is left out.
pub fn measured_rings(node_of_set: impl Fn(&str) -> Option<usize>) -> Vec<MeasuredRing> {
    let mut out = Vec::new();
    for level in Level::ALL {
        for (ring, tissue) in MEASURED_RINGS {
            let nodes: Option<Vec<usize>> = super::cards::RING_ANGLES
                .iter()
                .map(|a| node_of_set(&super::cards::ring_node_set(level.as_str(), ring, a)))
                .collect();
            if let Some(n) = nodes {
                out.push(MeasuredRing { level, tissue, nodes: [n[0], n[1], n[2], n[3]] });
            }
        }
    }
    out
}

/// The section caliper, a diagnostic beside the node pairs: the chords of a closed contour (the deformed
/// outer surface cut by the measurement plane, in plane coordinates u along AP and v lateral) along the two
/// axes through the contour's area centroid. `None` for a degenerate contour (fewer than 3 points, no area,
/// or an axis that misses it).
pub fn caliper(contour: &[[f64; 2]]) -> Option<Section> {
    let c = polygon_centroid(contour)?;
    let ap = chord(contour, c, [1.0, 0.0])?;
    let lat = chord(contour, c, [0.0, 1.0])?;
    Some(Section { ap, lat })
}

/// Area centroid of a simple polygon (shoelace).
fn polygon_centroid(p: &[[f64; 2]]) -> Option<[f64; 2]> {
    if p.len() < 3 {
        return None;
    }
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for (i, q) in p.iter().enumerate() {
        let r = p[(i + 1) % p.len()];
        let w = q[0] * r[1] - r[0] * q[1];
        a += w;
        cx += (q[0] + r[0]) * w;
        cy += (q[1] + r[1]) * w;
    }
    if a.abs() < 1e-300 {
        return None;
    }
    Some([cx / (3.0 * a), cy / (3.0 * a)])
}

/// Distance between the farthest two crossings of the line c + t·d with the polygon's edges.
fn chord(p: &[[f64; 2]], c: [f64; 2], d: [f64; 2]) -> Option<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, q) in p.iter().enumerate() {
        let r = p[(i + 1) % p.len()];
        let e = [r[0] - q[0], r[1] - q[1]];
        let den = d[0] * e[1] - d[1] * e[0];
        if den.abs() < 1e-300 {
            continue;
        }
        let w = [q[0] - c[0], q[1] - c[1]];
        // c + t d = q + s e  →  t = (w × e)/(d × e), s = (w × d)/(d × e).
        let t = (w[0] * e[1] - w[1] * e[0]) / den;
        let s = (w[0] * d[1] - w[1] * d[0]) / den;
        if (0.0..=1.0).contains(&s) {
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    (hi > lo).then_some(hi - lo)
}

/// Eq. 4.5-4.7: the % change of `x` from the baseline `x0`.
pub fn percent_change(x: f64, x0: f64) -> f64 {
    100.0 * (x - x0) / x0
}

/// Square of Pearson's correlation of `y` with `x` (the dissertation's "degree of linearity"); `None` when the
/// lengths differ, there are fewer than two points, or either series is constant (no correlation is defined).
pub fn pearson_r2(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    // A series constant to rounding has no direction to correlate with.
    let flat = |s: f64, v: &[f64]| s <= 1e-24 * v.iter().map(|a| a * a).sum::<f64>();
    if sxx == 0.0 || syy == 0.0 || flat(sxx, x) || flat(syy, y) {
        return None;
    }
    Some((sxy * sxy / (sxx * syy)).min(1.0))
}

/// One grade's measured history over the flexion step, frame by frame (0°, −1°, …).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GradeHistory {
    /// Thorax-pelvis angle of each frame (degrees).
    pub angles_deg: Vec<f64>,
    /// Sections per level and tissue, one per frame.
    pub sections: Vec<((Level, Tissue), Vec<Section>)>,
    /// The section caliper's diameters per level and tissue, one per frame (the diagnostic beside the node
    /// pairs); a level and tissue whose cut failed at a frame is left out.
    pub calipers: Vec<((Level, Tissue), Vec<Section>)>,
    /// Largest absolute principal log strain over the segment, per tissue, one per frame.
    pub max_log_strain: Vec<(Tissue, Vec<f64>)>,
    /// Its 99th percentile over the segment's elements, per tissue, one per frame (§8.6).
    pub p99_log_strain: Vec<(Tissue, Vec<f64>)>,
    /// Largest von Mises stress (element-mean Cauchy) over the segment, per tissue, one per frame (MPa; §8.7).
    pub max_mises_mpa: Vec<(Tissue, Vec<f64>)>,
    /// Largest pressure stress −tr σ/3 over the segment, per tissue, one per frame (MPa; §8.7).
    pub max_pressure_mpa: Vec<(Tissue, Vec<f64>)>,
    /// CSF cavity pressure (MPa), one per frame; empty when the deck has no CSF cavity.
    pub csf_pressure_mpa: Vec<f64>,
    /// Dura-cauda equina contact, one per frame: the closed slaves' normal force (N) and area (mm²); empty when
    /// the deck has no such pair.
    pub dura_ce_contact: Vec<(f64, f64)>,
    /// The canal's AP depth at L4 (SCD, mm; the ring's inner-wall node pair), one per frame; empty when the deck
    /// does not name the pair.
    pub scd_mm: Vec<f64>,
    /// Length of the cauda equina's axis, cap to cap (mm), one per frame: the sac's length (canal-model §10.7);
    /// empty when the deck does not name the axis.
    pub sac_length_mm: Vec<f64>,
}

impl GradeHistory {
    /// The sections of one level and tissue, if measured.
    pub fn sections_of(&self, level: Level, tissue: Tissue) -> Option<&[Section]> {
        self.sections.iter().find(|(k, _)| *k == (level, tissue)).map(|(_, s)| s.as_slice())
    }

    /// The strain curve of one tissue, if measured.
    pub fn strain_of(&self, tissue: Tissue) -> Option<&[f64]> {
        self.max_log_strain.iter().find(|(t, _)| *t == tissue).map(|(_, s)| s.as_slice())
    }
}

/// The grade-0 values at the start of flexion (after pressurisation and the empty stenosis step), the common
/// baseline X₀ of every grade's % curves (§8.3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Baseline {
    /// Sections per level and tissue at grade 0, frame 0.
    pub sections: Vec<((Level, Tissue), Section)>,
    /// The caliper's sections at grade 0, frame 0 (the baseline of the caliper's % curves).
    pub calipers: Vec<((Level, Tissue), Section)>,
}

impl Baseline {
    /// The baseline of a grade-0 history: its first frame.
    pub fn of_grade0(h: &GradeHistory) -> Self {
        let first =
            |v: &[((Level, Tissue), Vec<Section>)]| v.iter().filter_map(|(k, s)| s.first().map(|f| (*k, *f))).collect();
        Baseline { sections: first(&h.sections), calipers: first(&h.calipers) }
    }

    /// The baseline section of one level and tissue.
    pub fn section(&self, level: Level, tissue: Tissue) -> Option<Section> {
        self.sections.iter().find(|(k, _)| *k == (level, tissue)).map(|(_, s)| *s)
    }

    /// The caliper's baseline section of one level and tissue.
    pub fn caliper(&self, level: Level, tissue: Tissue) -> Option<Section> {
        self.calipers.iter().find(|(k, _)| *k == (level, tissue)).map(|(_, s)| *s)
    }

    /// X₀ of one section measure.
    pub fn value(&self, level: Level, tissue: Tissue, m: Measure) -> Option<f64> {
        self.section(level, tissue).and_then(|s| s.measure(m))
    }
}

/// One row of `canal_summary.csv`, the layout of the dissertation's table 4.3.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// `L4` or `IVD`; empty for the segment strain.
    pub level: Option<Level>,
    /// The tissue.
    pub tissue: Tissue,
    /// The column.
    pub measure: Measure,
    /// Stenosis grade 0, 1 or 2.
    pub grade: u8,
    /// Value at the last frame minus value at the first: in percentage points of X₀ for the section
    /// measures, in strain for `max_log_strain`.
    pub change: f64,
    /// Pearson R² of the curve against the thorax-pelvis angle; none for the strain.
    pub r2: Option<f64>,
}

/// The % curve of one section measure of a history against the common baseline.
pub fn percent_curve(h: &GradeHistory, b: &Baseline, level: Level, tissue: Tissue, m: Measure) -> Option<Vec<f64>> {
    let x0 = b.value(level, tissue, m)?;
    let s = h.sections_of(level, tissue)?;
    s.iter().map(|sec| sec.measure(m).map(|x| percent_change(x, x0))).collect()
}

/// Table 4.3's rows for one grade: Δ%X = %X(last) − %X(first) and R² for every level, tissue and section
/// measure, then the segment strain's change per tissue. Rows whose data are missing are left out.
pub fn summary_rows(h: &GradeHistory, b: &Baseline, grade: u8) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for level in Level::ALL {
        for tissue in Tissue::ALL {
            for m in Measure::SECTION {
                let Some(curve) = percent_curve(h, b, level, tissue, m) else { continue };
                let (Some(first), Some(last)) = (curve.first(), curve.last()) else { continue };
                rows.push(SummaryRow {
                    level: Some(level),
                    tissue,
                    measure: m,
                    grade,
                    change: last - first,
                    r2: pearson_r2(&h.angles_deg, &curve),
                });
            }
        }
    }
    for tissue in Tissue::ALL {
        let Some(e) = h.strain_of(tissue) else { continue };
        let (Some(first), Some(last)) = (e.first(), e.last()) else { continue };
        rows.push(SummaryRow {
            level: None,
            tissue,
            measure: Measure::MaxLogStrain,
            grade,
            change: last - first,
            r2: None,
        });
    }
    rows
}

/// The header of `canal_summary.csv`.
pub const SUMMARY_HEADER: &str = "level,tissue,measure,grade,change,r2";

/// `canal_summary.csv`: the header and one line per row (shortest round-trip numbers; empty `r2` and, for
/// the segment strain, empty `level`).
pub fn summary_csv(rows: &[SummaryRow]) -> String {
    let mut out = format!("{SUMMARY_HEADER}\n");
    for r in rows {
        let level = r.level.map_or("", Level::as_str);
        let r2 = r.r2.map_or(String::new(), |v| v.to_string());
        out.push_str(&format!("{level},{},{},{},{},{r2}\n", r.tissue.as_str(), r.measure.as_str(), r.grade, r.change));
    }
    out
}

/// The same rows as a JSON array (names as in the CSV).
pub fn summary_json(rows: &[SummaryRow]) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|r| {
                serde_json::json!({
                    "level": r.level.map(Level::as_str),
                    "tissue": r.tissue.as_str(),
                    "measure": r.measure.as_str(),
                    "grade": r.grade,
                    "change": r.change,
                    "r2": r.r2,
                })
            })
            .collect(),
    )
}
