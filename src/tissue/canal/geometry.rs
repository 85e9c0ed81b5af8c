//! The canal's centreline and cross-section (canal-model §2.2-2.3; docs/theory/canal.md): a canal centre per
//! vertebra behind its body, a centripetal Catmull-Rom curve through them, section frames along it, the
//! elliptic canal boundary, and where the two measurement planes cut the curve.

use crate::anatomy::geometry::SubjectGeometry;
use crate::anatomy::{Segment, Unit};
use crate::kinematics::Pose;
use nalgebra::Vector3;

/// Millimetres per metre: the canal is built in deck units.
const MM: f64 = 1000.0;
/// Extension of the sac below the S1 canal centre (mm; choice).
pub const CAUDAL_EXTENSION_MM: f64 = 10.0;
/// Curve samples per span between two canal centres, for arc length and plane crossings: the chord error
/// of a 35 mm span of 100 mm radius cut in 400 pieces is below 1e-5 mm.
const SAMPLES_PER_SPAN: usize = 400;

/// One bone of the canal: its surface-node poses at standing (mm, axes x anterior, y superior) and its
/// endplate depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanalBone {
    /// L1 … L5 or the sacrum.
    pub segment: Segment,
    /// Inferior endplate node (absent for the sacrum).
    pub inferior: Option<Pose>,
    /// Superior endplate node (absent for a top vertebra without the unit above).
    pub superior: Option<Pose>,
    /// Endplate depth, anterior to posterior (mm).
    pub depth_mm: f64,
}

/// The bones of the canal, cranial to caudal: L1 … L5, sacrum.
pub const CANAL_SEGMENTS: [Segment; 6] =
    [Segment::L1, Segment::L2, Segment::L3, Segment::L4, Segment::L5, Segment::Sacrum];

/// The canal bones of a standing skeleton (the default subject's, or one built like it), in mm; `None` when a
/// lumbar unit's surface nodes or a bone's endplate shape is missing.
pub fn bones_of(g: &SubjectGeometry) -> Option<Vec<CanalBone>> {
    let mm = |p: &Pose| Pose { r: p.r * MM, axes: p.axes };
    CANAL_SEGMENTS
        .iter()
        .map(|&segment| {
            // The unit below a bone carries its inferior node (as upper), the unit above its superior one.
            let below = Unit::DISCS.iter().find(|u| u.upper() == segment && segment != Segment::Sacrum);
            let above = Unit::DISCS.iter().find(|u| u.lower() == segment);
            let inferior = match below {
                Some(u) => Some(mm(&g.surface_nodes.get(u)?.upper)),
                None => None,
            };
            let superior = above.and_then(|u| g.surface_nodes.get(u)).map(|p| mm(&p.lower));
            let depth_mm = g.shapes.get(&segment)?.depth * MM;
            Some(CanalBone { segment, inferior, superior, depth_mm })
        })
        .collect()
}

/// How to place the canal (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanalShape {
    /// AP canal depth, posterior body wall to lamina.
    pub scd_mm: f64,
    /// Canal width.
    pub icd_mm: f64,
}

impl Default for CanalShape {
    fn default() -> Self {
        CanalShape { scd_mm: super::SCD_MM, icd_mm: super::ICD_MM }
    }
}

impl CanalShape {
    /// Distance from the centreline to the canal boundary at section angle θ (rad, 0 = anterior): the ellipse
    /// of semi-axes SCD/2 (AP) and ICD/2 (lateral), star-shaped about the centre.
    pub fn boundary_radius(&self, theta: f64) -> f64 {
        let (a, b) = (self.scd_mm / 2.0, self.icd_mm / 2.0);
        1.0 / ((theta.cos() / a).powi(2) + (theta.sin() / b).powi(2)).sqrt()
    }
}

/// A section frame on the centreline: origin, anterior and lateral unit vectors in the section plane, and the
/// caudal tangent; (anterior, lateral, tangent) is right-handed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionFrame {
    /// Point on the centreline (mm).
    pub origin: Vector3<f64>,
    /// Anterior direction (θ = 0).
    pub anterior: Vector3<f64>,
    /// Lateral direction (θ = 90°).
    pub lateral: Vector3<f64>,
    /// Unit tangent, pointing caudally (arc length grows from the top).
    pub tangent: Vector3<f64>,
}

impl SectionFrame {
    /// The point at section coordinates (u anterior, v lateral).
    pub fn at(&self, u: f64, v: f64) -> Vector3<f64> {
        self.origin + self.anterior * u + self.lateral * v
    }
}

/// The canal's centreline, sampled densely by arc length from the top of the sac.
#[derive(Debug, Clone, PartialEq)]
pub struct Centreline {
    /// Sample points (mm).
    points: Vec<Vector3<f64>>,
    /// Arc length of each sample (mm).
    arc: Vec<f64>,
    /// Anterior reference direction at each sample (interpolated between the bones' x axes; not yet
    /// orthogonal to the tangent).
    anterior: Vec<Vector3<f64>>,
}

/// The canal placed on a skeleton: its centres, centreline and the arc lengths of its landmarks.
#[derive(Debug, Clone, PartialEq)]
pub struct Canal {
    /// Canal centre of each bone, cranial to caudal (mm).
    pub centres: Vec<(Segment, Vector3<f64>)>,
    /// The centreline from the top of the sac (L1's superior endplate level) to its caudal end.
    pub centreline: Centreline,
    /// Cross-section.
    pub shape: CanalShape,
    /// Arc length of each bone's canal centre (mm).
    pub centre_arcs: Vec<(Segment, f64)>,
    /// Arc length where the L4 measurement plane cuts the centreline (mm).
    pub l4_arc: f64,
    /// Arc length where the L4L5 mid-disc plane cuts it (mm).
    pub ivd_arc: f64,
    /// Arc lengths of the mechanical segment: L3's inferior endplate plane to L5's superior one (mm).
    pub segment_arcs: (f64, f64),
    /// L4 body height between its surface nodes (mm).
    pub l4_height_mm: f64,
    /// Each interlaminar gap: the index (into `centres`) of the bone above it, and the arc lengths where the
    /// upper bone's inferior endplate plane and the lower bone's superior one cut the centreline (mm).
    pub gaps: Vec<(usize, f64, f64)>,
}

/// Why a canal cannot be placed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CanalError {
    /// A bone the canal needs has no surface node.
    #[error("the canal needs {0:?}'s surface nodes")]
    MissingNode(Segment),
    /// A measurement plane does not cut the centreline.
    #[error("the {0} measurement plane does not cut the canal centreline")]
    PlaneMissed(&'static str),
}

impl Canal {
    /// Place the canal on the standing bones (L1 … L5 and the sacrum, any order).
    pub fn place(bones: &[CanalBone], shape: CanalShape) -> Result<Canal, CanalError> {
        let bone = |s: Segment| bones.iter().find(|b| b.segment == s).ok_or(CanalError::MissingNode(s));
        // Body heights between each vertebra's surface nodes; a top vertebra without the unit above takes the
        // mean of the others.
        let measured: Vec<(Segment, Option<f64>)> = CANAL_SEGMENTS[..5]
            .iter()
            .map(|&s| {
                let b = bone(s)?;
                let inf = b.inferior.ok_or(CanalError::MissingNode(s))?;
                Ok((s, b.superior.map(|p| (p.r - inf.r).norm())))
            })
            .collect::<Result<_, CanalError>>()?;
        let known: Vec<f64> = measured.iter().filter_map(|(_, h)| *h).collect();
        let mean_h = known.iter().sum::<f64>() / known.len().max(1) as f64;
        let height_of = |s: Segment| measured.iter().find(|(t, _)| *t == s).and_then(|(_, h)| *h).unwrap_or(mean_h);
        let mut centres = Vec::new();
        let mut axes = Vec::new();
        for s in CANAL_SEGMENTS {
            let b = bone(s)?;
            // The sacral point sits on the S1 node, a vertebra's at mid-body above its inferior node.
            let (node, up) = if s == Segment::Sacrum {
                (b.superior.ok_or(CanalError::MissingNode(s))?, 0.0)
            } else {
                (b.inferior.ok_or(CanalError::MissingNode(s))?, height_of(s) / 2.0)
            };
            let behind = -b.depth_mm / 2.0 - shape.scd_mm / 2.0;
            centres.push((s, node.r + node.axes * Vector3::new(behind, up, 0.0)));
            axes.push(node.axes.column(0).into_owned());
        }

        // The sac starts at L1's superior endplate level and ends 10 mm below the S1 centre.
        let l1 = bone(Segment::L1)?.inferior.ok_or(CanalError::MissingNode(Segment::L1))?;
        let top = centres[0].1 + l1.axes.column(1) * (height_of(Segment::L1) / 2.0);
        let n = centres.len();
        let down = (centres[n - 1].1 - centres[n - 2].1).normalize();
        let bottom = centres[n - 1].1 + down * CAUDAL_EXTENSION_MM;
        let mut knots = vec![top];
        knots.extend(centres.iter().map(|(_, c)| *c));
        knots.push(bottom);
        let mut dirs = vec![axes[0]];
        dirs.extend(axes.iter().copied());
        dirs.push(axes[n - 1]);
        let centreline = Centreline::through(&knots, &dirs);
        let centre_arcs: Vec<(Segment, f64)> =
            centres.iter().enumerate().map(|(k, (s, _))| (*s, centreline.knot_arc(k + 1))).collect();

        let l4 = bone(Segment::L4)?;
        let l4_inf = l4.inferior.ok_or(CanalError::MissingNode(Segment::L4))?;
        let c_l4 = centres[3].1;
        let l4_arc = centreline
            .plane_crossing(&c_l4, &l4_inf.axes.column(1).into_owned())
            .ok_or(CanalError::PlaneMissed("L4"))?;
        let l5_sup = bone(Segment::L5)?.superior.ok_or(CanalError::MissingNode(Segment::L5))?;
        let mid = (l4_inf.r + l5_sup.r) / 2.0;
        let normal = (l4_inf.axes.column(1) + l5_sup.axes.column(1)).normalize();
        let ivd_arc = centreline.plane_crossing(&mid, &normal).ok_or(CanalError::PlaneMissed("IVD"))?;
        let l3_inf = bone(Segment::L3)?.inferior.ok_or(CanalError::MissingNode(Segment::L3))?;
        let seg_top = centreline
            .plane_crossing(&l3_inf.r, &l3_inf.axes.column(1).into_owned())
            .ok_or(CanalError::PlaneMissed("L3L4 superior"))?;
        let seg_bottom = centreline
            .plane_crossing(&l5_sup.r, &l5_sup.axes.column(1).into_owned())
            .ok_or(CanalError::PlaneMissed("L4L5 inferior"))?;
        // Between two bones the laminae leave a gap about as long as the disc between their bodies (choice).
        let gaps = CANAL_SEGMENTS
            .windows(2)
            .enumerate()
            .filter_map(|(k, w)| {
                let lower = bone(w[1]).ok()?.superior?;
                let upper = bone(w[0]).ok()?.inferior?;
                let a = centreline.plane_crossing(&upper.r, &upper.axes.column(1).into_owned())?;
                let b = centreline.plane_crossing(&lower.r, &lower.axes.column(1).into_owned())?;
                Some((k, a.min(b), a.max(b)))
            })
            .collect();
        Ok(Canal {
            gaps,
            centres,
            centreline,
            shape,
            centre_arcs,
            l4_arc,
            ivd_arc,
            segment_arcs: (seg_top.min(seg_bottom), seg_top.max(seg_bottom)),
            l4_height_mm: height_of(Segment::L4),
        })
    }

    /// Index (into `centres`) of the bone whose zone holds arc length `s`: the zones meet half way between two
    /// canal centres, about mid-disc.
    pub fn zone_of(&self, s: f64) -> usize {
        let arcs = &self.centre_arcs;
        arcs.windows(2).position(|w| s < 0.5 * (w[0].1 + w[1].1)).unwrap_or(arcs.len().saturating_sub(1))
    }
}

impl Centreline {
    /// A centripetal Catmull-Rom curve through `knots` (at least two), with an anterior reference direction
    /// per knot; the end spans use reflected ghost points.
    pub fn through(knots: &[Vector3<f64>], anterior: &[Vector3<f64>]) -> Centreline {
        let n = knots.len();
        let mut points = Vec::new();
        let mut ant = Vec::new();
        for k in 0..n.saturating_sub(1) {
            let p1 = knots[k];
            let p2 = knots[k + 1];
            let p0 = if k > 0 { knots[k - 1] } else { p1 * 2.0 - p2 };
            let p3 = if k + 2 < n { knots[k + 2] } else { p2 * 2.0 - p1 };
            let first = if k == 0 { 0 } else { 1 };
            for i in first..=SAMPLES_PER_SPAN {
                let f = i as f64 / SAMPLES_PER_SPAN as f64;
                points.push(catmull_rom(p0, p1, p2, p3, f));
                ant.push(anterior[k] * (1.0 - f) + anterior[k + 1] * f);
            }
        }
        let mut arc = vec![0.0; points.len()];
        for i in 1..points.len() {
            arc[i] = arc[i - 1] + (points[i] - points[i - 1]).norm();
        }
        Centreline { points, arc, anterior: ant }
    }

    /// Total arc length (mm).
    pub fn length(&self) -> f64 {
        self.arc.last().copied().unwrap_or(0.0)
    }

    /// Arc length of knot `k`.
    fn knot_arc(&self, k: usize) -> f64 {
        self.arc[(k * SAMPLES_PER_SPAN).min(self.arc.len() - 1)]
    }

    /// Sample index below `s` and the fraction to the next.
    fn locate(&self, s: f64) -> (usize, f64) {
        let last = self.arc.len().saturating_sub(2);
        let i = self.arc.partition_point(|&a| a <= s).saturating_sub(1).min(last);
        let span = self.arc[i + 1] - self.arc[i];
        (i, if span > 0.0 { ((s - self.arc[i]) / span).clamp(0.0, 1.0) } else { 0.0 })
    }

    /// The point at arc length `s` (clamped to the curve).
    pub fn point(&self, s: f64) -> Vector3<f64> {
        let (i, f) = self.locate(s);
        self.points[i] * (1.0 - f) + self.points[i + 1] * f
    }

    /// The section frame at arc length `s`.
    pub fn frame(&self, s: f64) -> SectionFrame {
        let (i, f) = self.locate(s);
        let tangent = (self.points[i + 1] - self.points[i]).normalize();
        let reference = self.anterior[i] * (1.0 - f) + self.anterior[i + 1] * f;
        let anterior = (reference - tangent * tangent.dot(&reference)).normalize();
        let lateral = tangent.cross(&anterior);
        SectionFrame { origin: self.point(s), anterior, lateral, tangent }
    }

    /// Arc length of the curve sample nearest to `p` (to the 400-per-span sampling).
    pub fn nearest_arc(&self, p: &Vector3<f64>) -> f64 {
        let d = |i: usize| (self.points[i] - p).norm_squared();
        let i = (0..self.points.len()).min_by(|&a, &b| d(a).total_cmp(&d(b))).unwrap_or(0);
        self.arc[i]
    }

    /// Arc length of the first crossing of the plane through `p` with normal `n`, if the curve crosses it.
    pub fn plane_crossing(&self, p: &Vector3<f64>, n: &Vector3<f64>) -> Option<f64> {
        let side = |q: &Vector3<f64>| (q - p).dot(n);
        (0..self.points.len() - 1).find_map(|i| {
            let (a, b) = (side(&self.points[i]), side(&self.points[i + 1]));
            (a == 0.0 || a * b < 0.0).then(|| self.arc[i] + (self.arc[i + 1] - self.arc[i]) * a / (a - b))
        })
    }
}

/// Centripetal (α = ½) Catmull-Rom point between p1 and p2 at fraction f (Barry-Goldman pyramid).
fn catmull_rom(p0: Vector3<f64>, p1: Vector3<f64>, p2: Vector3<f64>, p3: Vector3<f64>, f: f64) -> Vector3<f64> {
    let knot = |a: &Vector3<f64>, b: &Vector3<f64>| (b - a).norm().sqrt().max(1e-12);
    let t0 = 0.0;
    let t1 = t0 + knot(&p0, &p1);
    let t2 = t1 + knot(&p1, &p2);
    let t3 = t2 + knot(&p2, &p3);
    let t = t1 + (t2 - t1) * f;
    let lerp =
        |a: Vector3<f64>, b: Vector3<f64>, ta: f64, tb: f64| a * ((tb - t) / (tb - ta)) + b * ((t - ta) / (tb - ta));
    let a1 = lerp(p0, p1, t0, t1);
    let a2 = lerp(p1, p2, t1, t2);
    let a3 = lerp(p2, p3, t2, t3);
    let b1 = lerp(a1, a2, t0, t2);
    let b2 = lerp(a2, a3, t1, t3);
    lerp(b1, b2, t1, t2)
}
