//! The parametric L4L5 disc of docs/theory/disc.md (dissertation chapter 3): endplates, annulus (AF),
//! nucleus (NP), ALL and PLL between the L4 and L5 surface nodes, with its deck cards.
//!
//! - [`geometry`]: table 3.1 outline and thickness; [`mesh`]: the structured hexahedral mesh;
//! - [`energy`]: the annulus strain energy in `UANISOHYPER_INV` form ([`energy::af_energy`]);
//! - [`fortran`]: the filled `UANISOHYPER_INV` source; [`cards`]: the deck cards per dialect;
//! - [`pressure`]: the ccx nucleus pressure per increment from the `.dat`;
//! - [`swelling`]: the calculix nucleus's swelling strain for a pressure, and its measurement with ccx.

pub mod cards;
pub mod energy;
pub mod fortran;
pub mod geometry;
pub mod mesh;
pub mod nucleus;
pub mod pressure;
pub mod swelling;

use crate::anatomy::Unit;
use crate::kinematics::{Pose, VksHistory};
use energy::AfParams;
use geometry::Outline;
use mesh::{disc_mesh, DiscMesh, MeshOptions};

/// Smallest sagittal wedge of a disc the builder accepts (degrees; negative = kyphotic, anterior lower).
pub const MIN_WEDGE_DEG: f64 = -5.0;
/// Largest sagittal wedge of a disc the builder accepts (degrees, lordotic).
pub const MAX_WEDGE_DEG: f64 = 20.0;
/// Smallest centre height of a disc the builder accepts (mm).
pub const MIN_HEIGHT_MM: f64 = 4.0;
/// Largest centre height of a disc the builder accepts (mm).
pub const MAX_HEIGHT_MM: f64 = 16.0;

/// Refuse a disc whose centre height or wedge lies outside adult lumbar discs (docs/reference/msd-inputs.md): a
/// shape like that comes from kinematics read in the wrong units, not from a spine. The wedge is signed
/// by the sagittal component of the standing (initial) L4L5 rotation (lordotic positive, docs/theory/esn.md, frames and names).
pub fn check_shape(d: &DiscModel, h: &VksHistory, source: &std::path::Path) -> crate::error::Result<()> {
    let (height, wedge) = d.height_wedge;
    let kyphotic = h.initial_vks(Unit::L4L5).is_some_and(|v| v.r.z < 0.0);
    let signed = if kyphotic { -wedge } else { wedge };
    let bad_wedge = !(MIN_WEDGE_DEG..=MAX_WEDGE_DEG).contains(&signed);
    let bad_height = !(MIN_HEIGHT_MM..=MAX_HEIGHT_MM).contains(&height);
    if !bad_wedge && !bad_height {
        return Ok(());
    }
    let what = match (bad_wedge, bad_height) {
        (true, true) => format!("a {signed:.1}° wedge and a {height:.1} mm centre height"),
        (true, false) => format!("a {signed:.1}° wedge"),
        _ => format!("a {height:.1} mm centre height"),
    };
    Err(crate::Error::invalid(
        crate::Location::new(source, 0, 0),
        format!(
            "the L4L5 disc built on the input's standing L4-L5 geometry (its initial surface-node poses, \
             `L4L5.Upper/Lower.r0` and `.Axes0`) would have {what}, outside adult lumbar discs \
             (wedge {MIN_WEDGE_DEG}°…{MAX_WEDGE_DEG}°, centre height {MIN_HEIGHT_MM}…{MAX_HEIGHT_MM} mm; \
             docs/reference/msd-inputs.md): expected the endplate nodes of a standing adult (positions in m, axes as rotation \
             matrices)"
        ),
    ))
}

/// Nucleus pressure used when the MSD output carries none: Wilke et al. 1999, standing, L4L5 (MPa).
pub const WILKE_STANDING_MPA: f64 = 0.5;

/// Millimetres per metre (the disc is built in deck units).
const MM: f64 = 1000.0;

/// How to build the disc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscOptions {
    /// Mesh density and ligament layers.
    pub mesh: MeshOptions,
    /// Outline at the L5 (inferior) endplate.
    pub bottom: Outline,
    /// Outline at the L4 (superior) endplate.
    pub top: Outline,
    /// Annulus material.
    pub af: AfParams,
    /// Initial nucleus pressure (MPa); `None` = from the history (standing frame), else the default.
    pub pressure_mpa: Option<f64>,
}

impl Default for DiscOptions {
    fn default() -> Self {
        DiscOptions {
            mesh: MeshOptions::default(),
            bottom: Outline::L5,
            top: Outline::L4,
            af: AfParams::default(),
            pressure_mpa: None,
        }
    }
}

/// A built disc: its mesh, materials and initial nucleus pressure with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscModel {
    /// The mesh (mm, global).
    pub mesh: DiscMesh,
    /// Annulus material.
    pub af: AfParams,
    /// Initial nucleus pressure (MPa).
    pub pressure_mpa: f64,
    /// Where the pressure came from (a sentence for the deck header and the summary).
    pub pressure_source: String,
    /// Disc height at the centre (mm) and wedge angle (degrees) of the initial relative pose.
    pub height_wedge: (f64, f64),
    /// Mesh refinement factor it was built with.
    pub refine: usize,
}

impl DiscModel {
    /// Elements the deck holds for the disc: the abaqus dialect's nucleus is a fluid cavity, not elements.
    pub fn deck_elements(&self, dialect: crate::inp::Dialect) -> usize {
        match dialect {
            crate::inp::Dialect::Abaqus => self.mesh.parts.iter().filter(|p| **p != mesh::Part::Nucleus).count(),
            crate::inp::Dialect::Calculix => self.mesh.hexes.len(),
        }
    }
}

/// The initial nucleus pressure (MPa) and its provenance: the L4L5 pressure of the history's standing
/// frame (input angle 0, else the first frame of a motion), or [`WILKE_STANDING_MPA`].
pub fn standing_pressure(h: &VksHistory) -> (f64, String) {
    let series = h.units.get(&Unit::L4L5).and_then(|s| s.pressure.as_ref());
    let standing = standing_frame(h);
    match (series, standing) {
        (Some(p), Some(k)) if p.get(k).is_some_and(|v| v.is_finite() && *v > 0.0) => {
            let mpa = p[k] * 1e-6;
            (mpa, format!("nucleus pressure {mpa} MPa = the MSD output's L4L5 pressure at frame {} (standing)", k + 1))
        }
        _ => (
            WILKE_STANDING_MPA,
            format!(
                "nucleus pressure {WILKE_STANDING_MPA} MPa = default (Wilke et al. 1999 in vivo standing L4L5): the MSD output has no L4L5 pressure at a standing frame"
            ),
        ),
    }
}

/// The history's standing frame: input angle 0, else the first frame of a motion.
pub fn standing_frame(h: &VksHistory) -> Option<usize> {
    match &h.input_angle_deg {
        Some(a) => a.iter().position(|x| x.abs() < 1e-9),
        None if h.len() > 1 => Some(0),
        None => None,
    }
}

/// A unit's disc pressure (MPa) at the standing frame and at the last frame, when the history has both.
pub fn standing_and_last_pressure(h: &VksHistory, unit: Unit) -> Option<(f64, f64)> {
    let p = h.units.get(&unit)?.pressure.as_ref()?;
    let (first, last) = (*p.get(standing_frame(h)?)?, *p.last()?);
    (first.is_finite() && last.is_finite() && first > 0.0 && last > 0.0).then_some((first * 1e-6, last * 1e-6))
}

/// Build the disc on `lower` (L5 superior node pose in the deck's reference configuration, m) with
/// the shape of the history's initial L4L5 relative pose, so wedge and height come from the VKS.
pub fn build(h: &VksHistory, lower: &Pose, opts: &DiscOptions) -> Option<DiscModel> {
    let init = h.initial.get(&Unit::L4L5)?;
    build_between(h, lower, &lower.then(&init.lower.relative(&init.upper)), opts)
}

/// Build the disc between `lower` (L5 superior node) and `upper` (L4 inferior node), both in the deck's
/// reference configuration (m), so the endplates lie on the vertebral bodies placed at those nodes.
pub fn build_between(h: &VksHistory, lower: &Pose, upper: &Pose, opts: &DiscOptions) -> Option<DiscModel> {
    let rel = lower.relative(upper);
    let upper = *upper;
    let mm = |p: &Pose| Pose { r: p.r * MM, axes: p.axes };
    let mesh = disc_mesh(&mm(lower), &mm(&upper), &opts.bottom, &opts.top, &opts.mesh);
    let (pressure_mpa, pressure_source) = match opts.pressure_mpa {
        Some(p) => (p, format!("nucleus pressure {p} MPa (given)")),
        None => standing_pressure(h),
    };
    let wedge = rel.r.norm().to_degrees();
    Some(DiscModel {
        mesh,
        af: opts.af,
        pressure_mpa,
        pressure_source,
        height_wedge: (rel.t.y * MM, wedge),
        refine: opts.mesh.refine,
    })
}
