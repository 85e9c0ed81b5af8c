//! The default subject's skeleton geometry at the standing posture (θ_TP = 0), computed at run time
//! from the embedded MyoTorso body chain and vertebra meshes (`fixtures/subject/`, Apache-2.0), re-posed to
//! published standing alignment (docs/theory/esn.md, standing alignment).
//!
//! Method (deterministic, no fitting randomness):
//! 1. **Reference frames.** The reference configuration is MyoTorso's neutral, expressed in the MyoTorso
//!    `sacrum` body frame (x anterior, y superior, z right). Body poses are composed from `lumbar_bodies.csv`
//!    (pos + quat in the parent); T12's mesh is placed in `torso` at (−0.019, 0.121, 0), 0.4 rad about z,
//!    as in `myotorso_chain.xml` (not in the CSV, so written here).
//! 2. **Endplates** ([`fit_endplate`]). In the vertebra's own frame: keep the vertebral body (triangle
//!    centroids within 30 mm of the most anterior vertex), take triangles whose unit normal is within 40° of
//!    the search direction (±y) and whose centroid lies within 4 mm of the most extreme such centroid along
//!    it; the endplate normal is the area-weighted mean normal, the centre the area-weighted centroid; repeat
//!    five times with the new normal as search direction. **S1** ([`fit_under`]) is the sacrum's upward plate
//!    under L5's inferior endplate: triangles inside L5's outline, within 20 mm below it, facing it.
//! 3. **Surface nodes.** S_upper at the upper vertebra's inferior endplate centre, S_lower at the lower
//!    vertebra's superior endplate centre; y = endplate normal pointing superior (lateral component dropped),
//!    z = the body's z made orthogonal to y, x = y × z (anterior, in the sagittal plane).
//! 4. **Standing skeleton.** Every bone is re-posed rigidly (with its muscle attachments, which move with it
//!    in `msd::model`) so that each disc has its target shape: the upper node sits on the lower node's normal
//!    at the target centre height, turned by the target wedge about z ([`standing_targets`], `target_discs`):
//!    L4L5 is table 3.1's disc (12.2/6.9 mm rims over 33.75 mm: 8.93°, 9.55 mm), L5Sacrum closes the published
//!    L4-S1 lordosis and the four upper discs decrease linearly per level to close the published T12-S1
//!    lordosis, both with the meshes' own body wedges; centre heights follow the Shao regression's level ratios.
//!    The sacrum is then tilted about z until the upper body's centre of mass (thorax, L1-L5, hanging arms)
//!    is over the hip axis, whose position relative to S1 is set by the published pelvic incidence
//!    (`hip_centre`). The global frame is upright: gravity is −y, and θ_TP = 0 is this posture.
//! 5. **DJR joints** at each disc centre (midpoint of the two standing nodes), axes = the normalised mean
//!    of the two node frames; J_upper and J_lower coincide at standing. SacrumPelvis: upright at the sacrum
//!    origin (the pelvis is not modelled; the sacrum is fixed).
//! 6. **Shapes.** Endplate width (extent along the node z) and depth (along the node x) of the body
//!    vertices within 4 mm of each endplate plane, mean of superior and inferior endplates, then scaled by
//!    the subject factors of docs/theory/esn.md, subject (width × 1.00636, depth × 1.06475). Node positions are **not** scaled.
//!    Sacrum: the coarse mesh merges the S1 endplate with the alae, so S1 takes L5's inferior outline.
//!
//! [`SubjectBuild::alignment`] reports what was built (printed by `kdfem esn --activity standing` and the
//! pipeline; asserted by `tests/it/anatomy/geometry.rs`).

use crate::anatomy::subject::{Subject, ARM_COM_DISTANCE, SHOULDER};
use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Location, Result};
use crate::kinematics::rotation::rotvec_to_matrix;
use crate::kinematics::{NodePair, Pose, Rigid, Vks};
use crate::stl::{read_stl, TriMesh};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

/// Endplate outline of a vertebra, for the parametric vertebral bodies of a kinematics-only deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertebraShape {
    /// Lateral width of the endplates (m).
    pub width: f64,
    /// Anterior-posterior depth of the endplates (m).
    pub depth: f64,
}

/// Skeleton geometry of a subject at the standing posture (θ_TP = 0), global frame, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct SubjectGeometry {
    /// Both surface nodes of every disc unit.
    pub surface_nodes: BTreeMap<Unit, NodePair>,
    /// DJR joint node of every unit (J_lower; J_upper coincides at standing).
    pub joints: BTreeMap<Unit, Pose>,
    /// Endplate outline per vertebra.
    pub shapes: BTreeMap<Segment, VertebraShape>,
}

/// Lumbar depth scale factor of the default subject (docs/theory/esn.md, subject), applied to `shapes` depths.
pub(crate) const DEPTH_SCALE: f64 = 1.06475;
/// Lumbar width scale factor of the default subject (docs/theory/esn.md, subject), applied to `shapes` widths.
pub(crate) const WIDTH_SCALE: f64 = 1.00636;

/// Zero-load disc height h0 of Jaradat 2022, table 2.2 (m); `None` for SacrumPelvis (no disc).
///
/// The ESN measures T_y from it; the standing skeleton's anatomical heights ([`SubjectBuild::alignment`])
/// differ, and the difference relaxes in the ESN solve (docs/theory/esn.md, ESN).
pub fn zero_load_height(unit: Unit) -> Option<f64> {
    match unit {
        Unit::SacrumPelvis => None,
        Unit::L5Sacrum => Some(0.00896),
        Unit::L4L5 => Some(0.00736),
        Unit::L3L4 => Some(0.00906),
        Unit::L2L3 => Some(0.00868),
        Unit::L1L2 => Some(0.00741),
        Unit::T12L1 => Some(0.00671),
    }
}

/// The default subject's geometry (docs/theory/esn.md, subject) at standing; the embedded data are checked by the tests.
pub fn default_geometry() -> SubjectGeometry {
    // The inputs are compiled in, so a failure here is a packaging bug caught by the test suite.
    try_default_geometry().expect("embedded default-subject data (fixtures/subject) is valid")
}

/// [`default_geometry`] with the errors of the embedded data surfaced instead of panicking.
pub(crate) fn try_default_geometry() -> Result<SubjectGeometry> {
    default_build().map(|b| b.standing.clone())
}

/// The default subject's build ([`build_subject`]), made once per process: it depends only on compiled-in data.
pub(crate) fn default_build() -> Result<&'static SubjectBuild> {
    static CACHE: OnceLock<std::result::Result<SubjectBuild, String>> = OnceLock::new();
    CACHE
        .get_or_init(|| build_subject().map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|m| Error::invalid(Location::new("fixtures/subject", 0, 0), m.clone()))
}

/// An endplate fitted on a vertebra mesh (vertebra frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndplateFit {
    /// Area-weighted centroid of the endplate triangles (m).
    pub centre: Vector3<f64>,
    /// Area-weighted mean outward unit normal.
    pub normal: Vector3<f64>,
    /// Number of triangles selected.
    pub triangles: usize,
    /// Their total area (m²).
    pub area: f64,
    /// Lateral extent of the body vertices within 4 mm of the endplate plane (m, unscaled).
    pub width: f64,
    /// Anterior-posterior extent of the same vertices (m, unscaled).
    pub depth: f64,
}

/// Fit the endplate facing `dir` (outward, e.g. −y for an inferior endplate) on `mesh` (method: module doc).
///
/// `body_depth` limits the search to triangles whose centroid is within that distance of the most
/// anterior vertex (the vertebral body). Returns `None` when no triangle qualifies.
pub(crate) fn fit_endplate(mesh: &TriMesh, dir: Vector3<f64>, body_depth: f64) -> Option<EndplateFit> {
    const BAND: f64 = 0.004;
    let cos_max = 40f64.to_radians().cos();
    let x_ant = mesh.vertices.iter().map(|v| v.x).fold(f64::NEG_INFINITY, f64::max);
    let tris: Vec<(Vector3<f64>, Vector3<f64>, f64)> = (0..mesh.triangles.len())
        .filter_map(|i| {
            let an = mesh.area_normal(i);
            let a = an.norm();
            let c = mesh.centroid(i);
            (a > 0.0 && c.x > x_ant - body_depth).then(|| (c, an / a, a))
        })
        .collect();
    let mut d = dir.try_normalize(1e-12)?;
    let mut fit = None;
    for _ in 0..5 {
        let cand: Vec<_> = tris.iter().filter(|(_, n, _)| n.dot(&d) > cos_max).collect();
        let ext = cand.iter().map(|(c, _, _)| c.dot(&d)).fold(f64::NEG_INFINITY, f64::max);
        let sel: Vec<_> = cand.into_iter().filter(|(c, _, _)| c.dot(&d) > ext - BAND).collect();
        let area: f64 = sel.iter().map(|t| t.2).sum();
        if sel.is_empty() || area <= 0.0 {
            return None;
        }
        let n = sel.iter().fold(Vector3::zeros(), |s, (_, n, a)| s + n * *a).try_normalize(1e-12)?;
        let centre = sel.iter().fold(Vector3::zeros(), |s, (c, _, a)| s + c * *a) / area;
        fit = Some((centre, n, sel.len(), area));
        d = n;
    }
    let (centre, normal, triangles, area) = fit?;
    let frame = endplate_axes(normal, &Vector3::z());
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for v in mesh.vertices.iter().filter(|v| v.x > x_ant - body_depth) {
        let q = frame.transpose() * (v - centre);
        if q.y.abs() < BAND {
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
    }
    Some(EndplateFit { centre, normal, triangles, area, width: hi.z - lo.z, depth: hi.x - lo.x })
}

/// Node axes with y along `normal` (sign kept), z = `z_hint` made orthogonal to it, x = y × z.
fn endplate_axes(normal: Vector3<f64>, z_hint: &Vector3<f64>) -> Matrix3<f64> {
    let y = normal.normalize();
    let z = (z_hint - y * y.dot(z_hint)).normalize();
    let x = y.cross(&z);
    Matrix3::from_columns(&[x, y, z])
}

/// Everything measured while building the default subject, for reports and tests.
#[derive(Debug, Clone)]
pub struct SubjectBuild {
    /// The standing geometry returned by [`default_geometry`].
    pub standing: SubjectGeometry,
    /// The same nodes at the skeleton's reference configuration (MyoTorso neutral).
    pub reference: SubjectGeometry,
    /// Endplate fits per segment: (inferior, superior), vertebra frames; the sacrum has only a superior one.
    pub endplates: BTreeMap<Segment, (Option<EndplateFit>, Option<EndplateFit>)>,
    /// Each vertebra's body (mesh) frame in global at the reference configuration.
    pub body_frames: BTreeMap<Segment, Pose>,
    /// Each bone's rigid displacement from the reference configuration to standing; the sacrum's is its tilt.
    pub standing_motion: BTreeMap<Segment, Rigid>,
    /// The standing alignment the skeleton was built to, as measured on it.
    pub alignment: StandingAlignment,
}

/// One disc of the standing skeleton (docs/theory/esn.md, standing alignment).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DiscAlignment {
    /// Wedge between the two endplates (degrees, lordotic = extension = positive).
    pub wedge_deg: f64,
    /// Distance between the endplate centres along the lower endplate's normal (m).
    pub centre_height_m: f64,
    /// Height at the anterior rim (m), over the mean depth of the two endplates.
    pub anterior_height_m: f64,
    /// Height at the posterior rim (m).
    pub posterior_height_m: f64,
}

/// Sagittal alignment of the standing skeleton (degrees unless named otherwise).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StandingAlignment {
    /// Lordosis between the S1 endplate and T12's inferior endplate.
    pub t12_s1_deg: f64,
    /// Lordosis between the S1 endplate and L1's superior endplate.
    pub l1_s1_deg: f64,
    /// Lordosis between the S1 endplate and L4's superior endplate.
    pub l4_s1_deg: f64,
    /// Sacral slope: the S1 endplate against the horizontal.
    pub sacral_slope_deg: f64,
    /// Pelvic tilt: the line from the hip axis to the S1 centre against the vertical (hips in front positive).
    pub pelvic_tilt_deg: f64,
    /// Pelvic incidence (= sacral slope + pelvic tilt).
    pub pelvic_incidence_deg: f64,
    /// Upper-body (thorax, arms, L1-L5) centre of mass in front of the hip axis (m).
    pub com_ahead_of_hips_m: f64,
    /// Rotation of the sacrum from the MyoTorso sacrum frame to standing (degrees about z).
    pub sacrum_tilt_deg: f64,
    /// Per disc unit.
    pub discs: BTreeMap<Unit, DiscAlignment>,
}

impl StandingAlignment {
    /// A few lines for a terminal summary.
    pub fn summary(&self) -> Vec<String> {
        let mut out = vec![
            format!(
                "standing alignment: lordosis T12-S1 {:.1}°, L1-S1 {:.1}°, L4-S1 {:.1}°; sacral slope {:.1}°, pelvic tilt {:.1}°, pelvic incidence {:.1}°",
                self.t12_s1_deg, self.l1_s1_deg, self.l4_s1_deg, self.sacral_slope_deg, self.pelvic_tilt_deg, self.pelvic_incidence_deg
            ),
            format!("upper-body centre of mass {:+.1} mm in front of the hip axis", self.com_ahead_of_hips_m * 1e3),
        ];
        let discs: Vec<String> = self
            .discs
            .iter()
            .map(|(u, d)| format!("{u} {:.1}° {:.1} mm", d.wedge_deg, d.centre_height_m * 1e3))
            .collect();
        out.push(format!("disc wedge and centre height: {}", discs.join(", ")));
        out
    }
}

/// Published standing alignment the default skeleton is built to (docs/theory/esn.md, standing alignment; sources in
/// fixtures/subject/SOURCE.md).
pub mod standing_targets {
    /// Lordosis T12-S1 of 627 asymptomatic standing adults, mean (deg).
    pub(crate) const T12_S1_DEG: f64 = 49.8;
    /// Local lordosis L4-S1 of the same cohort, mean (deg).
    pub(crate) const L4_S1_DEG: f64 = 34.2;
    /// Pelvic incidence, mean of asymptomatic adults (deg).
    pub(crate) const PELVIC_INCIDENCE_DEG: f64 = 53.0;
    /// Table 3.1: L4L5 disc height at the anterior and posterior periphery (m).
    pub(crate) const L4L5_HEIGHTS_M: (f64, f64) = (0.0122, 0.0069);
    /// Table 3.1: L4 and L5 endplate depths (m).
    pub(crate) const L4L5_DEPTHS_M: (f64, f64) = (0.0345, 0.0330);
    /// Age of the default subject (docs/theory/esn.md, subject), for the disc-height regressions.
    pub(crate) const AGE_YEARS: f64 = 45.0;
    /// Hip joint centre in the pelvis frame of the OpenSim lower-limb model (m): Delp et al. 1990.
    pub(crate) const HIP_IN_PELVIS_M: [f64; 3] = [-0.0707, -0.0661, 0.0];
    /// Pelvis origin above the sacrum origin in Lumbar_C_210 (ground y 0.979 against 0.930, m).
    pub(crate) const PELVIS_ABOVE_SACRUM_M: f64 = 0.049;
}

/// Mean of table 3.1's L4 and L5 endplate depths (m): the depth the L4L5 wedge is measured over.
fn l4l5_depth() -> f64 {
    0.5 * (standing_targets::L4L5_DEPTHS_M.0 + standing_targets::L4L5_DEPTHS_M.1)
}

/// Male disc height against age (Shao regression, cm = a + b·age), (Shao et al. regression on male disc height); `None` above L1L2.
fn shao_height(unit: Unit, age: f64) -> Option<f64> {
    let (a, b) = match unit {
        Unit::L1L2 => (0.680, 0.006201),
        Unit::L2L3 => (0.832, 0.006687),
        Unit::L3L4 => (1.105, 0.005455),
        Unit::L4L5 => (1.076, 0.006952),
        Unit::L5Sacrum => (0.973, 0.008630),
        _ => return None,
    };
    Some(a + b * age)
}

/// Target standing wedge (deg) and centre height (m) per disc unit, from the targets and the body wedges
/// `bodies` (deg, superior against inferior endplate of each lumbar vertebra, measured on the meshes).
///
/// L4L5 is table 3.1's disc. L5Sacrum closes the L4-S1 lordosis; the four upper discs fall linearly by
/// the same step per level from L4L5 up, the step closing the T12-S1 lordosis. Centre heights follow the
/// Shao regression's ratios to L4L5 (T12L1, which it does not cover, takes table 2.2's h0 ratio to L1L2).
fn target_discs(bodies: &BTreeMap<Segment, f64>) -> BTreeMap<Unit, (f64, f64)> {
    use standing_targets as t;
    let (ha, hp) = t::L4L5_HEIGHTS_M;
    let depth = l4l5_depth();
    let w45 = ((ha - hp) / depth).atan().to_degrees();
    let h45 = 0.5 * (ha + hp);
    let body = |s: Segment| bodies.get(&s).copied().unwrap_or(0.0);
    let w51 = t::L4_S1_DEG - w45 - body(Segment::L5) - body(Segment::L4);
    let all_bodies: f64 =
        [Segment::L5, Segment::L4, Segment::L3, Segment::L2, Segment::L1].iter().map(|&s| body(s)).sum();
    // T12-S1 = bodies + w51 + w45 + Σ_{k=1..4} (w45 − k·step).
    let step = (all_bodies + w51 + 5.0 * w45 - t::T12_S1_DEG) / 10.0;
    let height = |u: Unit| -> f64 {
        let r = |v: Unit| {
            shao_height(v, t::AGE_YEARS).unwrap_or(0.0) / shao_height(Unit::L4L5, t::AGE_YEARS).unwrap_or(1.0)
        };
        match u {
            Unit::T12L1 => {
                let h0 = |v: Unit| zero_load_height(v).unwrap_or(0.0);
                h45 * r(Unit::L1L2) * h0(Unit::T12L1) / h0(Unit::L1L2)
            }
            _ => h45 * r(u),
        }
    };
    let mut out = BTreeMap::new();
    out.insert(Unit::L5Sacrum, (w51, height(Unit::L5Sacrum)));
    out.insert(Unit::L4L5, (w45, h45));
    for (k, u) in [Unit::L3L4, Unit::L2L3, Unit::L1L2, Unit::T12L1].into_iter().enumerate() {
        out.insert(u, (w45 - (k + 1) as f64 * step, height(u)));
    }
    out
}

/// Segments carrying the disc units, caudal to cranial, and their mesh files.
const MESHES: [(Segment, &str, &[u8]); 7] = [
    (Segment::Sacrum, "sacrum.stl", include_bytes!("../../fixtures/subject/sacrum.stl")),
    (Segment::L5, "lumbar5.stl", include_bytes!("../../fixtures/subject/lumbar5.stl")),
    (Segment::L4, "lumbar4.stl", include_bytes!("../../fixtures/subject/lumbar4.stl")),
    (Segment::L3, "lumbar3.stl", include_bytes!("../../fixtures/subject/lumbar3.stl")),
    (Segment::L2, "lumbar2.stl", include_bytes!("../../fixtures/subject/lumbar2.stl")),
    (Segment::L1, "lumbar1.stl", include_bytes!("../../fixtures/subject/lumbar1.stl")),
    (Segment::Thorax, "thoracic12_s.stl", include_bytes!("../../fixtures/subject/thoracic12_s.stl")),
];

const BODIES_CSV: &str = include_str!("../../fixtures/subject/lumbar_bodies.csv");

/// Placement of `thoracic12_s.stl` in the MyoTorso `torso` body (myotorso_chain.xml geom pos/quat).
const T12_IN_TORSO_POS: [f64; 3] = [-0.019, 0.121, 0.0];
const T12_IN_TORSO_ANGLE_Z: f64 = 0.4;

/// One MyoTorso body of the embedded CSV: parent, pose in the parent, mass (kg) and local centre of mass (m).
#[derive(Debug, Clone)]
struct BodyRow {
    parent: String,
    rel: Rigid,
    mass: f64,
    com: Vector3<f64>,
}

/// Every MyoTorso body of the embedded CSV by name.
fn read_bodies() -> Result<BTreeMap<String, BodyRow>> {
    let file = Path::new("fixtures/subject/lumbar_bodies.csv");
    let mut rdr = csv::Reader::from_reader(BODIES_CSV.as_bytes());
    let headers = rdr.headers().map_err(|e| Error::syntax(Location::new(file, 1, 0), e.to_string()))?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| Error::syntax(Location::new(file, 1, 0), format!("missing column `{name}`")))
    };
    let names = [
        "loc_in_parent_x",
        "loc_in_parent_y",
        "loc_in_parent_z",
        "quat_in_parent_w",
        "quat_in_parent_x",
        "quat_in_parent_y",
        "quat_in_parent_z",
        "mass_kg",
        "com_x",
        "com_y",
        "com_z",
    ];
    let idx = names.iter().map(|c| col(c)).collect::<Result<Vec<_>>>()?;
    let (ib, ip) = (col("body")?, col("parent")?);
    let mut out = BTreeMap::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| Error::syntax(Location::new(file, line, 0), e.to_string()))?;
        let num = |k: usize| -> Result<f64> {
            let s = rec.get(idx[k]).unwrap_or("");
            s.trim().parse().map_err(|_| Error::syntax(Location::new(file, line, 0), format!("`{s}` is not a number")))
        };
        let t = Vector3::new(num(0)?, num(1)?, num(2)?);
        let q = UnitQuaternion::from_quaternion(Quaternion::new(num(3)?, num(4)?, num(5)?, num(6)?));
        let body = rec.get(ib).unwrap_or("").to_string();
        let parent = rec.get(ip).unwrap_or("").to_string();
        let row = BodyRow {
            parent,
            rel: Rigid { rot: q.to_rotation_matrix().into_inner(), t },
            mass: num(7)?,
            com: Vector3::new(num(8)?, num(9)?, num(10)?),
        };
        out.insert(body, row);
    }
    Ok(out)
}

/// MyoTorso body name of a movable segment (the thorax is the `torso` body).
fn body_name(s: Segment) -> &'static str {
    match s {
        Segment::Sacrum | Segment::Pelvis => "sacrum",
        Segment::L5 => "lumbar5",
        Segment::L4 => "lumbar4",
        Segment::L3 => "lumbar3",
        Segment::L2 => "lumbar2",
        Segment::L1 => "lumbar1",
        Segment::Thorax => "torso",
    }
}

/// Masses of the movable segments of `subject` and their centres of mass in the reference configuration
/// (global, m): L1-L5 are the MyoTorso bodies × the mass scale; the thorax carries de Leva's head, neck,
/// upper and middle trunk less the modelled L1-L3 (which lie in the middle trunk), at the `torso` centre of mass.
pub(crate) fn reference_masses(subject: &Subject) -> Result<BTreeMap<Segment, (f64, Vector3<f64>)>> {
    let bodies = read_bodies()?;
    masses_of(&bodies, &frames_of(&bodies)?, subject)
}

/// [`reference_masses`] from the bodies already read and their reference frames.
fn masses_of(
    bodies: &BTreeMap<String, BodyRow>,
    frames: &BTreeMap<String, Pose>,
    subject: &Subject,
) -> Result<BTreeMap<Segment, (f64, Vector3<f64>)>> {
    let file = Path::new("fixtures/subject/lumbar_bodies.csv");
    let ms = subject.mass_scale();
    let mut out = BTreeMap::new();
    let mut l1_l3 = 0.0;
    for s in [Segment::L5, Segment::L4, Segment::L3, Segment::L2, Segment::L1, Segment::Thorax] {
        let name = body_name(s);
        let (Some(b), Some(f)) = (bodies.get(name), frames.get(name)) else {
            return Err(Error::invalid(Location::new(file, 0, 0), format!("body `{name}` missing")));
        };
        let mass = if s == Segment::Thorax { 0.0 } else { b.mass * ms };
        if matches!(s, Segment::L1 | Segment::L2 | Segment::L3) {
            l1_l3 += mass;
        }
        out.insert(s, (mass, f.r + f.axes * b.com));
    }
    if let Some(t) = out.get_mut(&Segment::Thorax) {
        t.0 = subject.head_trunk_mass() - l1_l3;
    }
    Ok(out)
}

/// Sagittal angle (deg) of a node's y axis: the z rotation that takes global y onto it.
fn tilt_deg(p: &Pose) -> f64 {
    sagittal_angle(&p.axes).to_degrees()
}

/// Build the default subject: reference configuration, endplates, standing skeleton (module doc).
pub fn build_subject() -> Result<SubjectBuild> {
    let bodies = read_bodies()?;
    let file = Path::new("fixtures/subject/lumbar_bodies.csv");
    let rel = |name: &str, parent: &str| -> Result<Rigid> {
        match bodies.get(name) {
            Some(b) if b.parent == parent => Ok(b.rel),
            _ => {
                Err(Error::invalid(Location::new(file, 0, 0), format!("body `{name}` with parent `{parent}` missing")))
            }
        }
    };
    // Body frames in the sacrum (reference global) frame, chain order.
    let l5 = Rigid::identity().then(&rel("lumbar5", "sacrum")?);
    let l4 = l5.then(&rel("lumbar4", "lumbar5")?);
    let l3 = l4.then(&rel("lumbar3", "lumbar4")?);
    let l2 = l3.then(&rel("lumbar2", "lumbar3")?);
    let l1 = l2.then(&rel("lumbar1", "lumbar2")?);
    let torso = l1.then(&rel("torso", "lumbar1")?);
    let t12 = torso.then(&Rigid {
        rot: rotvec_to_matrix(&Vector3::new(0.0, 0.0, T12_IN_TORSO_ANGLE_Z)),
        t: Vector3::from(T12_IN_TORSO_POS),
    });
    let frames = [Rigid::identity(), l5, l4, l3, l2, l1, t12];

    // Endplates in each vertebra frame, then in global (reference configuration).
    let mut endplates = BTreeMap::new();
    let mut global_ep: BTreeMap<Segment, (Option<Pose>, Option<Pose>)> = BTreeMap::new();
    let mut sacrum_mesh = None;
    for (k, (seg, fname, bytes)) in MESHES.iter().enumerate() {
        let mesh = read_stl(bytes, Path::new(fname))?;
        let depth = if *seg == Segment::Sacrum { 0.060 } else { 0.030 };
        let missing =
            |which: &str| Error::invalid(Location::new(*fname, 0, 0), format!("no {which} endplate found on {fname}"));
        let inf = if *seg == Segment::Sacrum {
            None
        } else {
            Some(fit_endplate(&mesh, -Vector3::y(), depth).ok_or_else(|| missing("inferior"))?)
        };
        // The sacrum's superior endplate is fitted under L5 once L5's is known (below).
        let sup = if matches!(seg, Segment::Thorax | Segment::Sacrum) {
            None
        } else {
            Some(fit_endplate(&mesh, Vector3::y(), depth).ok_or_else(|| missing("superior"))?)
        };
        let f = frames[k];
        global_ep
            .insert(*seg, (inf.as_ref().map(|e| node_pose(&f, e, -1.0)), sup.as_ref().map(|e| node_pose(&f, e, 1.0))));
        endplates.insert(*seg, (inf, sup));
        if *seg == Segment::Sacrum {
            sacrum_mesh = Some(mesh);
        }
    }
    // S1: the plate under L5's inferior endplate (docs/theory/esn.md, standing alignment), in the sacrum frame (= reference global).
    let l5_inf = global_ep.get(&Segment::L5).and_then(|e| e.0);
    let l5_fit = endplates.get(&Segment::L5).and_then(|e| e.0);
    if let (Some(mesh), Some(above), Some(l5f)) = (sacrum_mesh.as_ref(), l5_inf, l5_fit) {
        let s1 = fit_under(mesh, &above, 0.5 * l5f.depth, 0.5 * l5f.width).ok_or_else(|| {
            Error::invalid(Location::new("sacrum.stl", 0, 0), "no S1 endplate under L5 on sacrum.stl")
        })?;
        global_ep.insert(Segment::Sacrum, (None, Some(node_pose(&Rigid::identity(), &s1, 1.0))));
        endplates.insert(Segment::Sacrum, (None, Some(s1)));
    }

    // Reference configuration: nodes, joints at disc centres.
    let mut reference =
        SubjectGeometry { surface_nodes: BTreeMap::new(), joints: BTreeMap::new(), shapes: BTreeMap::new() };
    for u in Unit::DISCS {
        let upper = global_ep.get(&u.upper()).and_then(|p| p.0);
        let lower = global_ep.get(&u.lower()).and_then(|p| p.1);
        let (Some(upper), Some(lower)) = (upper, lower) else {
            return Err(Error::invalid(Location::new(file, 0, 0), format!("unit {u} lacks an endplate")));
        };
        reference.surface_nodes.insert(u, NodePair { upper, lower });
        reference.joints.insert(u, disc_joint(&upper, &lower));
    }
    reference.joints.insert(Unit::SacrumPelvis, Pose::identity());

    // Shapes: mean of the two endplates of each vertebra, subject-scaled; S1 uses L5's inferior outline.
    for (seg, (inf, sup)) in &endplates {
        let fits: Vec<&EndplateFit> = if *seg == Segment::Sacrum {
            endplates.get(&Segment::L5).and_then(|e| e.0.as_ref()).into_iter().collect()
        } else {
            inf.iter().chain(sup.iter()).collect()
        };
        let n = fits.len() as f64;
        if n > 0.0 {
            let width = fits.iter().map(|e| e.width).sum::<f64>() / n * WIDTH_SCALE;
            let depth = fits.iter().map(|e| e.depth).sum::<f64>() / n * DEPTH_SCALE;
            reference.shapes.insert(*seg, VertebraShape { width, depth });
        }
    }

    // Standing: every bone re-posed rigidly onto the target discs, the sacrum tilted so that the upper body
    // stands balanced over the hips (module doc).
    let nodes = &reference.surface_nodes;
    let mut bodies_wedge = BTreeMap::new();
    for s in [Segment::L5, Segment::L4, Segment::L3, Segment::L2, Segment::L1] {
        let (below, above) = (Unit::DISCS.iter().find(|u| u.upper() == s), Unit::DISCS.iter().find(|u| u.lower() == s));
        if let (Some(b), Some(a)) = (below, above) {
            bodies_wedge.insert(s, tilt_deg(&nodes[a].lower) - tilt_deg(&nodes[b].upper));
        }
    }
    let discs = target_discs(&bodies_wedge);
    // The balance is that of the default subject's mass distribution (every subject stands on this skeleton).
    let subject = Subject::default_subject();
    let masses = masses_of(&bodies, &frames_of(&bodies)?, &subject)?;
    let arms = subject.arms_mass();
    let s1_ref = nodes[&Unit::L5Sacrum].lower;
    let hip_ref = hip_centre(&s1_ref);
    let stack = |beta_deg: f64| -> BTreeMap<Segment, Rigid> {
        let mut disp = BTreeMap::new();
        disp.insert(Segment::Sacrum, Rigid::about(&Vector3::zeros(), &Vector3::z(), beta_deg.to_radians()));
        for u in Unit::DISCS {
            let p = nodes[&u];
            let lower = disp[&u.lower()].pose(&p.lower);
            let (w, h) = discs[&u];
            let target = lower.then(&Vks { t: Vector3::new(0.0, h, 0.0), r: Vector3::new(0.0, 0.0, w.to_radians()) });
            disp.insert(u.upper(), Rigid::between(&p.upper, &target));
        }
        disp
    };
    // Upper-body centre of mass (arms hanging from the shoulders) ahead of the hip axis, at sacrum tilt β.
    let com_ahead = |disp: &BTreeMap<Segment, Rigid>| -> f64 {
        let (mut m, mut mx) = (0.0, 0.0);
        for (s, (mass, c)) in &masses {
            m += mass;
            mx += mass * disp[s].point(c).x;
        }
        let t12 = disp[&Segment::Thorax].pose(&nodes[&Unit::T12L1].upper);
        let arms_at = t12.r + Vector3::from(SHOULDER) - Vector3::y() * ARM_COM_DISTANCE;
        m += arms;
        mx += arms * arms_at.x;
        mx / m - disp[&Segment::Sacrum].point(&hip_ref).x
    };
    // Bisection: tilting the sacrum forward (β < 0) moves the trunk forward of the hips, monotonically.
    let (mut lo, mut hi) = (-70.0f64, 40.0f64);
    let (f_lo, f_hi) = (com_ahead(&stack(lo)), com_ahead(&stack(hi)));
    if !(f_lo > 0.0 && f_hi < 0.0) {
        return Err(Error::invalid(Location::new(file, 0, 0), "no sacrum tilt balances the upper body over the hips"));
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if com_ahead(&stack(mid)) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let beta = 0.5 * (lo + hi);
    let disp = stack(beta);
    let mut standing =
        SubjectGeometry { surface_nodes: BTreeMap::new(), joints: BTreeMap::new(), shapes: reference.shapes.clone() };
    for u in Unit::DISCS {
        let p = nodes[&u];
        let pair = NodePair { upper: disp[&u.upper()].pose(&p.upper), lower: disp[&u.lower()].pose(&p.lower) };
        standing.joints.insert(u, disc_joint(&pair.upper, &pair.lower));
        standing.surface_nodes.insert(u, pair);
    }
    // The pelvis joint frame is upright at the sacrum origin: θ_TP = 0 is this posture.
    standing.joints.insert(Unit::SacrumPelvis, Pose::identity());

    let s1 = standing.surface_nodes[&Unit::L5Sacrum].lower;
    let hip = disp[&Segment::Sacrum].point(&hip_ref);
    let to_hip = hip - s1.r;
    let sacral_slope = -tilt_deg(&s1);
    let pelvic_tilt = to_hip.x.atan2(-to_hip.y).to_degrees();
    let lordosis = |p: &Pose| tilt_deg(p) - tilt_deg(&s1);
    let mut disc_report = BTreeMap::new();
    for u in Unit::DISCS {
        let (w, h) = discs[&u];
        let depth = if u == Unit::L4L5 {
            l4l5_depth()
        } else {
            let d = |s: Segment| standing.shapes.get(&s).map_or(0.0, |v| v.depth);
            0.5 * (d(u.upper()) + d(u.lower()))
        };
        let rim = 0.5 * depth * w.to_radians().tan();
        disc_report.insert(
            u,
            DiscAlignment { wedge_deg: w, centre_height_m: h, anterior_height_m: h + rim, posterior_height_m: h - rim },
        );
    }
    let alignment = StandingAlignment {
        t12_s1_deg: lordosis(&standing.surface_nodes[&Unit::T12L1].upper),
        l1_s1_deg: lordosis(&standing.surface_nodes[&Unit::T12L1].lower),
        l4_s1_deg: lordosis(&standing.surface_nodes[&Unit::L3L4].lower),
        sacral_slope_deg: sacral_slope,
        pelvic_tilt_deg: pelvic_tilt,
        pelvic_incidence_deg: sacral_slope + pelvic_tilt,
        com_ahead_of_hips_m: com_ahead(&disp),
        sacrum_tilt_deg: beta,
        discs: disc_report,
    };
    let body_frames =
        MESHES.iter().zip(frames.iter()).map(|((seg, _, _), f)| (*seg, f.pose(&Pose::identity()))).collect();
    Ok(SubjectBuild { standing, reference, endplates, body_frames, standing_motion: disp, alignment })
}

/// A surface node's pose from an endplate fit in the bone frame `f`: y = the normal (× `sign`, so that it
/// points superior), z = the body's z. The model is sagittally symmetric: the lateral components of the
/// normal and of the centre (f32 mesh asymmetry, < 2e-4 and a few µm) are dropped, so the node and its x
/// axis lie in the sagittal plane.
fn node_pose(f: &Rigid, e: &EndplateFit, sign: f64) -> Pose {
    let n = Vector3::new(e.normal.x, e.normal.y, 0.0) * sign;
    let local = Pose { r: Vector3::new(e.centre.x, e.centre.y, 0.0), axes: endplate_axes(n, &Vector3::z()) };
    f.pose(&local)
}

/// The DJR joint of a disc: at the midpoint of its two nodes, axes the normalised mean of their frames.
fn disc_joint(upper: &Pose, lower: &Pose) -> Pose {
    let y = upper.axes.column(1) + lower.axes.column(1);
    let z = upper.axes.column(2) + lower.axes.column(2);
    Pose { r: (upper.r + lower.r) * 0.5, axes: endplate_axes(y, &z) }
}

/// The hip axis midpoint in the sacrum frame: at Delp's distance from the S1 endplate centre, in the direction
/// that makes the pelvic incidence the published mean (the coarse MyoTorso sacrum is not registered to a pelvis,
/// so only the distance is taken from the OpenSim pelvis).
fn hip_centre(s1: &Pose) -> Vector3<f64> {
    use standing_targets as t;
    let delp = Vector3::new(t::HIP_IN_PELVIS_M[0], t::HIP_IN_PELVIS_M[1] + t::PELVIS_ABOVE_SACRUM_M, 0.0);
    let r = (delp - s1.r).norm();
    let down = -s1.axes.column(1).into_owned();
    let dir = rotvec_to_matrix(&(Vector3::z() * t::PELVIC_INCIDENCE_DEG.to_radians())) * down;
    s1.r + dir * r
}

/// Fit the upward-facing plate of `mesh` under the endplate `above` (a node pose, y pointing away from the
/// plate): triangles whose centroid lies within its outline (± `half_depth` along x, ± `half_width` along z of
/// `above`) and less than 20 mm below it, with normals within 50° of its y axis.
pub(crate) fn fit_under(mesh: &TriMesh, above: &Pose, half_depth: f64, half_width: f64) -> Option<EndplateFit> {
    let (x, y, z) = (above.axes.column(0), above.axes.column(1), above.axes.column(2));
    let cos_max = 50f64.to_radians().cos();
    let (mut area, mut n, mut c, mut count) = (0.0, Vector3::zeros(), Vector3::zeros(), 0usize);
    for i in 0..mesh.triangles.len() {
        let an = mesh.area_normal(i);
        let a = an.norm();
        if a <= 0.0 {
            continue;
        }
        let q = mesh.centroid(i) - above.r;
        let inside = q.dot(&x).abs() < half_depth && q.dot(&z).abs() < half_width && q.dot(&y) > -0.020;
        if inside && (an / a).dot(&y) > cos_max {
            area += a;
            n += an;
            c += mesh.centroid(i) * a;
            count += 1;
        }
    }
    if area <= 0.0 {
        return None;
    }
    let normal = n.try_normalize(1e-12)?;
    Some(EndplateFit {
        centre: c / area,
        normal,
        triangles: count,
        area,
        width: 2.0 * half_width,
        depth: 2.0 * half_depth,
    })
}

/// J_upper's standing pose: it coincides with J_lower (`g.joints`) at standing, where the DJR joint
/// angles are zero (θ_TP = 0 is the standing skeleton).
pub fn joint_upper_standing(g: &SubjectGeometry, unit: Unit) -> Option<Pose> {
    g.joints.get(&unit).copied()
}

/// Sagittal angle (rad) of a node's y axis: the z rotation that takes global y onto it.
fn sagittal_angle(axes: &Matrix3<f64>) -> f64 {
    let y = axes.column(1);
    (-y.x).atan2(y.y)
}

/// Lordosis T12-S1 (rad, positive = lordotic): angle between the S1 endplate normal (L5Sacrum S_lower y)
/// and the T12 inferior endplate normal (T12L1 S_upper y), in the sagittal plane.
pub fn lordosis_t12_s1(g: &SubjectGeometry) -> Option<f64> {
    let s1 = g.surface_nodes.get(&Unit::L5Sacrum)?.lower;
    let t12 = g.surface_nodes.get(&Unit::T12L1)?.upper;
    Some(sagittal_angle(&t12.axes) - sagittal_angle(&s1.axes))
}

/// Every MyoTorso body frame (`sacrum`, `lumbar5` … `lumbar1`, `torso`, `Abdomen`) in global coordinates at
/// the skeleton's reference configuration (the sacrum frame is global), composed from the embedded body chain.
///
/// The muscle via points of `lumbar_muscles.csv` are given in these frames.
pub(crate) fn myotorso_reference_frames() -> Result<BTreeMap<String, Pose>> {
    frames_of(&read_bodies()?)
}

/// [`myotorso_reference_frames`] from the bodies already read.
fn frames_of(bodies: &BTreeMap<String, BodyRow>) -> Result<BTreeMap<String, Pose>> {
    let file = Path::new("fixtures/subject/lumbar_bodies.csv");
    let mut out = BTreeMap::new();
    for name in ["sacrum", "lumbar5", "lumbar4", "lumbar3", "lumbar2", "lumbar1", "torso", "Abdomen"] {
        // Walk up to the sacrum; the chain is short and acyclic in the shipped data (guarded anyway).
        let mut acc = Rigid::identity();
        let mut cur = name.to_string();
        let mut steps = 0;
        while cur != "sacrum" {
            let Some(b) = bodies.get(&cur) else {
                return Err(Error::invalid(Location::new(file, 0, 0), format!("body `{cur}` missing")));
            };
            acc = b.rel.then(&acc);
            cur = b.parent.clone();
            steps += 1;
            if steps > 16 {
                return Err(Error::invalid(Location::new(file, 0, 0), format!("body chain of `{name}` loops")));
            }
        }
        out.insert(name.to_string(), acc.pose(&Pose::identity()));
    }
    Ok(out)
}
