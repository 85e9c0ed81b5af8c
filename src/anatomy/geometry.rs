//! The default subject's skeleton geometry at the standing posture (θ_TP = 0), computed at run time
//! from the embedded MyoTorso body chain and vertebra meshes (`fixtures/subject/`, Apache-2.0).
//!
//! Method (deterministic, no fitting randomness):
//! 1. **Frames.** Global frame = the MyoTorso `sacrum` body frame (x anterior, y superior, z right,
//!    SPEC §1), so MJCF's z-up world never enters. Body poses are composed from `lumbar_bodies.csv`
//!    (pos + quat in the parent); T12's mesh is placed in `torso` at (−0.019, 0.121, 0), 0.4 rad about z,
//!    as in `myotorso_chain.xml` (not in the CSV, so written here).
//! 2. **Endplates** ([`fit_endplate`]). In the vertebra's own frame: keep the vertebral body (triangle
//!    centroids within 30 mm of the most anterior vertex — excludes pedicles and posterior elements;
//!    60 mm for the sacrum, whose top is its most cranial part anyway), take triangles whose unit normal is
//!    within 40° of the search direction (±y) and whose centroid lies within 4 mm of the most extreme such
//!    centroid along it; the endplate normal is the area-weighted mean normal, the centre the
//!    area-weighted centroid. Repeat five times with the new normal as search direction (converges in 2-3).
//!    T12's mesh has ≈14 triangles on its inferior endplate, enough: no fallback was needed.
//! 3. **Surface nodes.** S_upper at the upper vertebra's inferior endplate centre, S_lower at the lower
//!    vertebra's superior endplate centre; y = endplate normal pointing superior (its lateral component,
//!    < 2e-4 from mesh asymmetry, dropped), z = the body's z made
//!    orthogonal to y, x = y × z (anterior, in the sagittal plane).
//! 4. **DJR joints** at the disc centre (midpoint of the two nodes), axes = the normalised mean of the two
//!    node frames (y = mean of the y axes, z orthogonalised, x = y × z). SacrumPelvis: the sacrum origin,
//!    global axes (the pelvis is not modelled; the sacrum is fixed).
//! 5. **Standing.** From the sacrum up, each disc joint turns by c_unit·(−0.2530727) rad about its z axis
//!    through its centre (SPEC §2.2, eq. 2.9 at θ_TP = 0), composed up the chain; the sacrum stays fixed.
//!    J_lower moves with the lower bone; J_upper's standing axes are J_lower's turned by the same angle
//!    ([`joint_upper_standing`]).
//! 6. **Shapes.** Endplate width (extent along the node z) and depth (along the node x) of the body
//!    vertices within 4 mm of each endplate plane, mean of superior and inferior endplates, then scaled by
//!    the subject factors of SPEC §5 (width × 1.00636, depth × 1.06475). Node positions are **not** scaled.
//!    Sacrum: the coarse mesh merges the S1 endplate with the alae, so S1 takes L5's inferior outline.
//!
//! Measured (see `tests/anatomy_geometry.rs`, printed with `--nocapture`): skeleton reference lordosis
//! T12-S1 = 29.49°, standing lordosis 15.25° (the rhythm's standing offset flexes the six disc joints by
//! Σ c·0.2530727 = 14.24°): well below the ≈50° of fe-anchors §5.2. This is MyoTorso's geometry and
//! the SPEC's constants, reported, not corrected. Note also that in the sacrum frame the S1 endplate
//! is tilted only 5° (its normal is (0.087, 0.996)), far from an upright sacral slope of ≈40°: the
//! global frame is the sacrum's, not an upright anatomical frame. Standing disc wedges (VKS R_z):
//! L5Sacrum −10.8° (kyphotic: MyoTorso's −0.3 rad L5 placement), L4L5 +2.1°, L3L4 +8.6°, L2L3 −2.1°,
//! L1L2 +6.2°, T12L1 +4.8°; the rest of the 15.25° is the vertebral bodies' own wedging.

use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Location, Result};
use crate::kinematics::djr;
use crate::kinematics::rotation::rotvec_to_matrix;
use crate::kinematics::{NodePair, Pose};
use crate::tissue::{read_stl, TriMesh};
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

/// Lumbar depth scale factor of the default subject (SPEC §5), applied to `shapes` depths.
pub const DEPTH_SCALE: f64 = 1.06475;
/// Lumbar width scale factor of the default subject (SPEC §5), applied to `shapes` widths.
pub const WIDTH_SCALE: f64 = 1.00636;

/// Zero-load disc height h0 of SPEC table 2.2 (m); `None` for SacrumPelvis (no disc).
///
/// Standing disc heights of the default geometry (T_y of the standing VKS / |T|, mm) vs h0:
/// L5Sacrum 7.83 / 8.63 vs 8.96; L4L5 5.79 / 5.79 vs 7.36; L3L4 7.15 / 7.20 vs 9.06;
/// L2L3 5.62 / 6.20 vs 8.68; L1L2 5.87 / 6.36 vs 7.41; T12L1 6.64 / 6.71 vs 6.71. MyoTorso's discs are
/// thinner than h0, so an ESN started from this geometry sees T_y − h0 < 0 (pre-compression) at standing.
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

/// The default subject's geometry (SPEC §5) at standing; the embedded data are checked by the tests.
pub fn default_geometry() -> SubjectGeometry {
    // The inputs are compiled in, so a failure here is a packaging bug caught by the test suite.
    try_default_geometry().expect("embedded default-subject data (fixtures/subject) is valid")
}

/// [`default_geometry`] with the errors of the embedded data surfaced instead of panicking.
pub fn try_default_geometry() -> Result<SubjectGeometry> {
    // Built once per process: the result depends only on compiled-in data.
    static CACHE: OnceLock<std::result::Result<SubjectGeometry, String>> = OnceLock::new();
    let file = Path::new("fixtures/subject");
    CACHE
        .get_or_init(|| build_subject().map(|b| b.standing).map_err(|e| e.to_string()))
        .clone()
        .map_err(|m| Error::invalid(Location::new(file, 0, 0), m))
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
pub fn fit_endplate(mesh: &TriMesh, dir: Vector3<f64>, body_depth: f64) -> Option<EndplateFit> {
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

/// A rigid transform `v ↦ rot·v + t`.
#[derive(Debug, Clone, Copy)]
struct Rigid {
    rot: Matrix3<f64>,
    t: Vector3<f64>,
}

impl Rigid {
    fn identity() -> Self {
        Rigid { rot: Matrix3::identity(), t: Vector3::zeros() }
    }
    fn then(&self, o: &Rigid) -> Rigid {
        Rigid { rot: self.rot * o.rot, t: self.rot * o.t + self.t }
    }
    fn pose(&self, p: &Pose) -> Pose {
        Pose { r: self.rot * p.r + self.t, axes: self.rot * p.axes }
    }
    /// Rotation by `angle` about `axis` through the point `c`.
    fn about(c: &Vector3<f64>, axis: &Vector3<f64>, angle: f64) -> Rigid {
        let rot = rotvec_to_matrix(&(axis.normalize() * angle));
        Rigid { rot, t: c - rot * c }
    }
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

/// Parent-relative pose of each MyoTorso body from the embedded CSV.
fn read_bodies() -> Result<BTreeMap<String, (String, Rigid)>> {
    let file = Path::new("fixtures/subject/lumbar_bodies.csv");
    let mut rdr = csv::Reader::from_reader(BODIES_CSV.as_bytes());
    let headers = rdr.headers().map_err(|e| Error::syntax(Location::new(file, 1, 0), e.to_string()))?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| Error::syntax(Location::new(file, 1, 0), format!("missing column `{name}`")))
    };
    let cols = ["loc_in_parent_x", "loc_in_parent_y", "loc_in_parent_z", "quat_in_parent_w", "quat_in_parent_x"];
    let mut idx = Vec::new();
    for c in cols.iter().chain(["quat_in_parent_y", "quat_in_parent_z", "body", "parent"].iter()) {
        idx.push(col(c)?);
    }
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
        let body = rec.get(idx[7]).unwrap_or("").to_string();
        let parent = rec.get(idx[8]).unwrap_or("").to_string();
        out.insert(body, (parent, Rigid { rot: q.to_rotation_matrix().into_inner(), t }));
    }
    Ok(out)
}

/// Build the default subject: reference configuration, endplates, standing posture (module doc).
pub fn build_subject() -> Result<SubjectBuild> {
    let bodies = read_bodies()?;
    let file = Path::new("fixtures/subject/lumbar_bodies.csv");
    let rel = |name: &str, parent: &str| -> Result<Rigid> {
        match bodies.get(name) {
            Some((p, r)) if p == parent => Ok(*r),
            _ => {
                Err(Error::invalid(Location::new(file, 0, 0), format!("body `{name}` with parent `{parent}` missing")))
            }
        }
    };
    // Body frames in the sacrum (global) frame, chain order.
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
        let sup = if *seg == Segment::Thorax {
            None
        } else {
            Some(fit_endplate(&mesh, Vector3::y(), depth).ok_or_else(|| missing("superior"))?)
        };
        let f = frames[k];
        // Node frames: y superior (the inferior endplate's outward normal flipped), z = body z.
        // The model is sagittally symmetric: the normal's small lateral component (f32 mesh asymmetry,
        // < 2e-4) is dropped so that x stays in the sagittal plane.
        let to_pose = |e: &EndplateFit, sign: f64| {
            let n = Vector3::new(e.normal.x, e.normal.y, 0.0) * sign;
            let local = Pose { r: e.centre, axes: endplate_axes(n, &Vector3::z()) };
            f.pose(&local)
        };
        global_ep.insert(*seg, (inf.as_ref().map(|e| to_pose(e, -1.0)), sup.as_ref().map(|e| to_pose(e, 1.0))));
        endplates.insert(*seg, (inf, sup));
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
        let y = upper.axes.column(1) + lower.axes.column(1);
        let z = upper.axes.column(2) + lower.axes.column(2);
        let axes = endplate_axes(y, &z);
        reference.joints.insert(u, Pose { r: (upper.r + lower.r) * 0.5, axes });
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

    // Standing: turn each disc joint by its standing angle about its z axis, composed from the sacrum up.
    let mut bone: BTreeMap<Segment, Rigid> = BTreeMap::new();
    bone.insert(Segment::Sacrum, Rigid::identity());
    let mut acc = Rigid::identity();
    for u in Unit::DISCS {
        let j = reference.joints[&u];
        acc = acc.then(&Rigid::about(&j.r, &j.axes.column(2).into(), djr::standing_joint_angle(u)));
        bone.insert(u.upper(), acc);
    }
    let mut standing =
        SubjectGeometry { surface_nodes: BTreeMap::new(), joints: BTreeMap::new(), shapes: reference.shapes.clone() };
    for u in Unit::DISCS {
        let p = reference.surface_nodes[&u];
        let (bu, bl) = (bone[&u.upper()], bone[&u.lower()]);
        standing.surface_nodes.insert(u, NodePair { upper: bu.pose(&p.upper), lower: bl.pose(&p.lower) });
        standing.joints.insert(u, bl.pose(&reference.joints[&u]));
    }
    // SacrumPelvis: the sacrum is fixed, so its standing angle turns the (unmodelled) pelvis the other way.
    let sp = Rigid::about(&Vector3::zeros(), &Vector3::z(), -djr::standing_joint_angle(Unit::SacrumPelvis));
    standing.joints.insert(Unit::SacrumPelvis, sp.pose(&Pose::identity()));
    let body_frames =
        MESHES.iter().zip(frames.iter()).map(|((seg, _, _), f)| (*seg, f.pose(&Pose::identity()))).collect();
    Ok(SubjectBuild { standing, reference, endplates, body_frames })
}

/// J_upper's standing pose: J_lower (from `g.joints`) turned by the unit's standing angle about its z.
///
/// Both nodes coincide in position at standing; their axes differ by c·(−0.2530727) rad about z
/// because they coincided at the skeleton's reference configuration.
pub fn joint_upper_standing(g: &SubjectGeometry, unit: Unit) -> Option<Pose> {
    let j = g.joints.get(&unit)?;
    let turn = rotvec_to_matrix(&(Vector3::z() * djr::standing_joint_angle(unit)));
    Some(Pose { r: j.r, axes: j.axes * turn })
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
pub fn myotorso_reference_frames() -> Result<BTreeMap<String, Pose>> {
    let bodies = read_bodies()?;
    let file = Path::new("fixtures/subject/lumbar_bodies.csv");
    let mut out = BTreeMap::new();
    for name in ["sacrum", "lumbar5", "lumbar4", "lumbar3", "lumbar2", "lumbar1", "torso", "Abdomen"] {
        // Walk up to the sacrum; the chain is short and acyclic in the shipped data (guarded anyway).
        let mut acc = Rigid::identity();
        let mut cur = name.to_string();
        let mut steps = 0;
        while cur != "sacrum" {
            let Some((parent, rel)) = bodies.get(&cur) else {
                return Err(Error::invalid(Location::new(file, 0, 0), format!("body `{cur}` missing")));
            };
            acc = rel.then(&acc);
            cur = parent.clone();
            steps += 1;
            if steps > 16 {
                return Err(Error::invalid(Location::new(file, 0, 0), format!("body chain of `{name}` loops")));
            }
        }
        out.insert(name.to_string(), acc.pose(&Pose::identity()));
    }
    Ok(out)
}
