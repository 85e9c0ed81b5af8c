//! The reduced lumbar musculoskeletal model at the standing posture (global upright frame, metres):
//! segments with masses, surface nodes, joints, muscle paths; configurations and the equilibrium equations.
//!
//! [choice]s (docs/theory/esn.md):
//! - **ESN surface nodes** ([`ZeroLoad`]). By default both nodes are the geometric endplate nodes of the
//!   standing skeleton, so R = 0 means parallel endplates (docs/theory/esn.md, ESN) and every disc starts pre-bent by its
//!   wedge; T_y is measured from h0 and the standing skeleton's height difference relaxes in the solve. With
//!   `ZeroLoad::StandingSkeleton` the upper node is placed h0 above the lower node with its axes (no load at
//!   the standing skeleton; not the dissertation's model). The geometric endplate frames are kept for the
//!   pressure (eqs. 2.20-2.23 need the endplate normals).
//! - **Gravity** is −y of the upright standing frame; the thorax's standing frame is that frame (θ_TP = 0).
//! - **Masses** ([`reference_masses`]): L1-L5 from the MyoTorso bodies × mass scale; thorax = de Leva head +
//!   neck + upper trunk + middle trunk − the modelled L1-L3, at the MyoTorso `torso` centre of mass; the arms
//!   (de Leva) are a separate point mass on the thorax whose position is an activity parameter.

use super::activity::BodyPoint;
use super::ZeroLoad;
use crate::anatomy::geometry::{default_build, myotorso_reference_frames, reference_masses, zero_load_height};
use crate::anatomy::muscles::{default_fascicles, Fascicle};
use crate::anatomy::subject::Subject;
use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Location, Result};
use crate::kinematics::{NodePair, Pose, Vks};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::collections::BTreeMap;

/// Movable segments, in equation order (6 equations each: force, moment about the segment's lower node).
pub(crate) const BODIES: [Segment; 6] =
    [Segment::L5, Segment::L4, Segment::L3, Segment::L2, Segment::L1, Segment::Thorax];

/// Gravitational acceleration (m/s²).
pub(crate) const G: f64 = 9.81;

/// Index of a segment in [`BODIES`], `None` for the ground (sacrum, pelvis).
pub(crate) fn body_index(s: Segment) -> Option<usize> {
    BODIES.iter().position(|&b| b == s)
}

/// A rigid displacement from the standing posture (the kinematics type).
pub use crate::kinematics::Rigid;

/// One straight muscle segment joining two segments (standing global coordinates of its end points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strand {
    /// Segment at the first point.
    pub a: Segment,
    /// First point (standing, m).
    pub pa: Vector3<f64>,
    /// Segment at the second point.
    pub b: Segment,
    /// Second point (standing, m).
    pub pb: Vector3<f64>,
}

/// A fascicle of the model: strength and the strands that cross between segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Muscle {
    /// Fascicle name.
    pub name: String,
    /// Group name.
    pub group: String,
    /// Subject-scaled strength N (N).
    pub strength: f64,
    /// The strands joining different segments (a path's strands within one segment exert no net load).
    pub strands: Vec<Strand>,
}

/// The assembled model of one subject at standing.
#[derive(Debug, Clone)]
pub struct MsModel {
    /// ESN surface nodes at standing ([choice] in the module doc).
    pub nodes: BTreeMap<Unit, NodePair>,
    /// Geometric endplate nodes at standing (endplate centres and frames).
    pub endplates: BTreeMap<Unit, NodePair>,
    /// DJR joint (J_lower) at standing.
    pub joints: BTreeMap<Unit, Pose>,
    /// Zero-load disc height per disc unit (m).
    pub h0: BTreeMap<Unit, f64>,
    /// Disc mid cross-section area per disc unit (m²).
    pub area: BTreeMap<Unit, f64>,
    /// Mass (kg) and standing centre of mass per movable segment.
    pub masses: BTreeMap<Segment, (f64, Vector3<f64>)>,
    /// Mass of both arms (kg), carried by the thorax at an activity-given point.
    pub arms_mass: f64,
    /// The T12L1 upper node at standing: origin of activity positions on the thorax.
    pub thorax_origin: Vector3<f64>,
    /// Unit vector of gravity (global).
    pub gravity_dir: Vector3<f64>,
    /// Muscles.
    pub muscles: Vec<Muscle>,
    /// The thorax's standing frame in global (identity: the thorax stands upright at θ_TP = 0).
    pub thorax_standing_rot: Matrix3<f64>,
}

impl MsModel {
    /// Assemble the model of `subject` on the MyoTorso skeleton and muscles (module doc).
    pub fn new(subject: &Subject) -> Result<MsModel> {
        MsModel::with_options(subject, false, ZeroLoad::default())
    }

    /// As [`MsModel::new`]; with `mirror` every left fascicle is replaced by the mirror image (z → −z) of its
    /// right twin. The shipped MyoTorso set is not left-right symmetric (via points differ by up to 56 mm and
    /// strengths by up to 42 N between twins), so only the mirrored set gives an exactly symmetric model.
    pub fn with_symmetry(subject: &Subject, mirror: bool) -> Result<MsModel> {
        MsModel::with_options(subject, mirror, ZeroLoad::default())
    }

    /// As [`MsModel::with_symmetry`], with the discs' zero-load state `zero_load`.
    pub(crate) fn with_options(subject: &Subject, mirror: bool, zero_load: ZeroLoad) -> Result<MsModel> {
        let build = default_build()?;
        let mut fascicles = default_fascicles()?;
        if mirror {
            let rights: BTreeMap<String, Fascicle> = fascicles
                .iter()
                .filter_map(|f| f.name.strip_suffix("_r").map(|b| (b.to_string(), f.clone())))
                .collect();
            for f in fascicles.iter_mut() {
                let Some(r) = f.name.strip_suffix("_l").and_then(|b| rights.get(b)) else { continue };
                f.strength = r.strength;
                f.points = r.points.clone();
                for p in f.points.iter_mut() {
                    p.local.z = -p.local.z;
                }
            }
        }
        let frames = myotorso_reference_frames()?;
        let std_nodes = &build.standing.surface_nodes;
        let err = |m: &str| Error::invalid(Location::new("fixtures/subject", 0, 0), m.to_string());
        // Standing displacement of each bone from the reference configuration.
        let disp = &build.standing_motion;
        let mut nodes = BTreeMap::new();
        let mut h0 = BTreeMap::new();
        let mut area = BTreeMap::new();
        let shape_area = |s: Segment| build.standing.shapes.get(&s).map(|v| v.width * v.depth).unwrap_or(0.0);
        let a45 = 0.5 * (shape_area(Segment::L4) + shape_area(Segment::L5));
        for u in Unit::DISCS {
            let geo = *std_nodes.get(&u).ok_or_else(|| err("node missing"))?;
            let h = zero_load_height(u).ok_or_else(|| err("no h0"))?;
            let pair = match zero_load {
                ZeroLoad::ParallelEndplates => geo,
                ZeroLoad::StandingSkeleton => NodePair {
                    upper: Pose { r: geo.lower.r + geo.lower.axes.column(1) * h, axes: geo.lower.axes },
                    lower: geo.lower,
                },
            };
            nodes.insert(u, pair);
            h0.insert(u, h);
            // Other discs scale the given L4L5 area by their endplates' width × depth (a [choice]).
            let au = 0.5 * (shape_area(u.upper()) + shape_area(u.lower()));
            let ratio = if a45 > 0.0 && au > 0.0 { au / a45 } else { 1.0 };
            area.insert(u, subject.l4l5_disc_area_m2 * ratio);
        }
        let thorax_standing_rot = Matrix3::identity();
        let gravity_dir = -Vector3::y();
        let masses = reference_masses(subject)?
            .into_iter()
            .map(|(s, (m, c))| Ok((s, (m, disp.get(&s).ok_or_else(|| err("bone displacement missing"))?.point(&c)))))
            .collect::<Result<BTreeMap<_, _>>>()?;
        // Muscles: points in standing global, lumbar/thorax attachments scaled in depth (x) and width (z).
        let sf = subject.strength_factor();
        let muscles =
            fascicles.iter().map(|fa| muscle_of(fa, &frames, disp, subject, sf)).collect::<Result<Vec<_>>>()?;
        Ok(MsModel {
            nodes,
            endplates: std_nodes.clone(),
            joints: build.standing.joints.clone(),
            h0,
            area,
            masses,
            arms_mass: subject.arms_mass(),
            thorax_origin: std_nodes[&Unit::T12L1].upper.r,
            gravity_dir,
            muscles,
            thorax_standing_rot,
        })
    }

    /// Segment displacements for the VKS of the six disc units (caudal to cranial chain from the sacrum).
    pub(crate) fn config_from_vks(&self, vks: &BTreeMap<Unit, Vks>) -> BTreeMap<Segment, Rigid> {
        let mut g = BTreeMap::new();
        g.insert(Segment::Sacrum, Rigid::identity());
        for u in Unit::DISCS {
            let n = self.nodes[&u];
            let lower = g[&u.lower()].pose(&n.lower);
            let v = vks.get(&u).copied().unwrap_or_default();
            let upper = lower.then(&v);
            g.insert(u.upper(), Rigid::between(&n.upper, &upper));
        }
        g
    }

    /// A point given in the thorax's standing frame relative to the T12L1 upper node, in standing global.
    pub(crate) fn thorax_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.thorax_origin + self.thorax_standing_rot * p
    }

    /// Generalised load vector (36) of gravity and external point loads at configuration `g`.
    pub(crate) fn external_loads(&self, g: &BTreeMap<Segment, Rigid>, loads: &[BodyPoint]) -> DVector<f64> {
        let mut w = DVector::zeros(36);
        for (s, (m, c)) in &self.masses {
            add_force(&mut w, g, &self.nodes, *s, &g[s].point(c), &(self.gravity_dir * (m * G)));
        }
        for l in loads {
            let p = g[&Segment::Thorax].point(&self.thorax_point(&l.position));
            add_force(&mut w, g, &self.nodes, Segment::Thorax, &p, &(self.gravity_dir * (l.mass_kg * G)));
        }
        w
    }

    /// Muscle matrix (36 × muscles): generalised load per unit *activity* (column × strength).
    pub(crate) fn muscle_matrix(&self, g: &BTreeMap<Segment, Rigid>) -> DMatrix<f64> {
        let mut a = DMatrix::zeros(36, self.muscles.len());
        for (i, m) in self.muscles.iter().enumerate() {
            let mut col = DVector::zeros(36);
            for s in &m.strands {
                let pa = g[&s.a].point(&s.pa);
                let pb = g[&s.b].point(&s.pb);
                let Some(e) = (pb - pa).try_normalize(1e-12) else { continue };
                add_force(&mut col, g, &self.nodes, s.a, &pa, &(e * m.strength));
                add_force(&mut col, g, &self.nodes, s.b, &pb, &(-e * m.strength));
            }
            a.set_column(i, &col);
        }
        a
    }

    /// Generalised load of the muscles at activities `act`: `muscle_matrix(g) · act` without forming the matrix
    /// (inactive fascicles are skipped, which is what makes the finite-difference Jacobians cheap).
    pub(crate) fn muscle_load(&self, g: &BTreeMap<Segment, Rigid>, act: &DVector<f64>) -> DVector<f64> {
        let mut w = DVector::zeros(36);
        for (m, &a) in self.muscles.iter().zip(act.iter()) {
            if a == 0.0 {
                continue;
            }
            for s in &m.strands {
                let pa = g[&s.a].point(&s.pa);
                let pb = g[&s.b].point(&s.pb);
                let Some(e) = (pb - pa).try_normalize(1e-12) else { continue };
                add_force(&mut w, g, &self.nodes, s.a, &pa, &(e * (m.strength * a)));
                add_force(&mut w, g, &self.nodes, s.b, &pb, &(-e * (m.strength * a)));
            }
        }
        w
    }

    /// Generalised load of a force pair: `f` on `upper` and −`f` on `lower`, both at `p` (global).
    pub(crate) fn pair_force(
        &self,
        g: &BTreeMap<Segment, Rigid>,
        unit: Unit,
        p: &Vector3<f64>,
        f: &Vector3<f64>,
    ) -> DVector<f64> {
        let mut w = DVector::zeros(36);
        add_force(&mut w, g, &self.nodes, unit.upper(), p, f);
        add_force(&mut w, g, &self.nodes, unit.lower(), p, &-f);
        w
    }

    /// Generalised load of a moment pair: `m` on `upper`, −`m` on `lower`.
    pub(crate) fn pair_moment(&self, unit: Unit, m: &Vector3<f64>) -> DVector<f64> {
        let mut w = DVector::zeros(36);
        for (s, sign) in [(unit.upper(), 1.0), (unit.lower(), -1.0)] {
            if let Some(b) = body_index(s) {
                for k in 0..3 {
                    w[6 * b + 3 + k] += sign * m[k];
                }
            }
        }
        w
    }
}

/// Add force `f` at point `p` on segment `s` to the generalised vector (moment about the segment's lower node).
fn add_force(
    w: &mut DVector<f64>,
    g: &BTreeMap<Segment, Rigid>,
    nodes: &BTreeMap<Unit, NodePair>,
    s: Segment,
    p: &Vector3<f64>,
    f: &Vector3<f64>,
) {
    let Some(b) = body_index(s) else { return };
    let o = reference_point(g, nodes, s);
    let m = (p - o).cross(f);
    for k in 0..3 {
        w[6 * b + k] += f[k];
        w[6 * b + 3 + k] += m[k];
    }
}

/// The moment reference point of a movable segment: its S_upper node of the unit below (current position).
pub(crate) fn reference_point(
    g: &BTreeMap<Segment, Rigid>,
    nodes: &BTreeMap<Unit, NodePair>,
    s: Segment,
) -> Vector3<f64> {
    let u = match s {
        Segment::L5 => Unit::L5Sacrum,
        Segment::L4 => Unit::L4L5,
        Segment::L3 => Unit::L3L4,
        Segment::L2 => Unit::L2L3,
        Segment::L1 => Unit::L1L2,
        _ => Unit::T12L1,
    };
    g.get(&s).map(|r| r.point(&nodes[&u].upper.r)).unwrap_or_else(Vector3::zeros)
}

/// Build one model muscle: via points to standing global, subject scaling, strands between segments.
fn muscle_of(
    fa: &Fascicle,
    frames: &BTreeMap<String, Pose>,
    disp: &BTreeMap<Segment, Rigid>,
    subject: &Subject,
    sf: f64,
) -> Result<Muscle> {
    let mut pts = Vec::new();
    for p in &fa.points {
        let f = frames.get(&p.body).ok_or_else(|| {
            Error::invalid(
                Location::new("fixtures/subject/lumbar_muscles.csv", 0, 0),
                format!("no frame for body `{}`", p.body),
            )
        })?;
        let (dx, dz) = if p.body == "sacrum" {
            (subject.depth_width_scale(), subject.depth_width_scale())
        } else {
            (subject.lumbar_depth_scale, subject.lumbar_width_scale)
        };
        let local = Vector3::new(p.local.x * dx, p.local.y, p.local.z * dz);
        let d = disp.get(&p.segment).copied().unwrap_or_else(Rigid::identity);
        pts.push((p.segment, d.point(&(f.r + f.axes * local))));
    }
    let strands = pts
        .windows(2)
        .filter(|w| w[0].0 != w[1].0)
        .map(|w| Strand { a: w[0].0, pa: w[0].1, b: w[1].0, pb: w[1].1 })
        .collect();
    Ok(Muscle { name: fa.name.clone(), group: fa.group.clone(), strength: fa.strength * sf, strands })
}
