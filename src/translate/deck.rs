//! Building the deck: nodes, rigid vertebrae, local systems, amplitudes, boundary conditions, steps.

use super::chain::rigid_motion;
use super::chain::{Chain, VertebraPose};
use super::mesh::{move_nodes, PrelimMesh};
use super::vertebra_mesh::{vertebral_body, HexMesh};
use super::MM_PER_M;
use crate::anatomy::{Segment, Unit};
use crate::error::Result;
use crate::inp::writer::heading::push_notes;
use crate::inp::writer::num;
use crate::inp::{Card, Deck, Dialect};
use crate::kinematics::{matrix_to_rotvec, Pose, VksHistory};
use crate::tissue::disc::cards::{disc_cards, DiscCards, Master, Masters};
use crate::tissue::disc::{self, DiscModel, DiscOptions};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Duration of the quasi-static step that ramps standing → posture for single-posture inputs (s).
pub const QUASI_STATIC_PERIOD: f64 = 60.0;

/// Default endplate outline (width, depth) in m for the parametric bodies: Jaradat 2022, table 3.1 (L4/L5).
pub const DEFAULT_ENDPLATE: (f64, f64) = (0.045, 0.034);

/// Bone of the parametric bodies (Jaradat 2022, table 4.1); rigid in the deck, but ccx wants a material.
const BONE_E_MPA: f64 = 350.0;
const BONE_NU: f64 = 0.25;

/// How to translate.
#[derive(Debug, Clone)]
pub struct TranslateOptions {
    /// Deck dialect.
    pub dialect: Dialect,
    /// The input file, for messages and the deck header.
    pub source: PathBuf,
    /// Endplate (width, depth) in m per vertebra for the parametric bodies; missing → [`DEFAULT_ENDPLATE`].
    pub endplates: BTreeMap<Segment, (f64, f64)>,
    /// Preliminary vertebra meshes (already adapted to the dialect); vertebrae without one get a parametric body.
    pub mesh: Option<PrelimMesh>,
    /// How the L4L5 unit's axial DOF is driven.
    pub axial: AxialDrive,
}

/// How the translator drives the L4L5 unit's axial DOF (L4's reference point along its standing axis).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum AxialDrive {
    /// By the input's kinematics, like every other DOF.
    #[default]
    Kinematic,
    /// By the input's L4L5 compression force (`*CLOAD` on the free DOF); the other five DOFs stay kinematic.
    Force,
}

/// Name of the amplitude of the L4L5 compression force (N) when the axial DOF is force-driven.
pub const AXIAL_FORCE_AMPLITUDE: &str = "A_L4L5_COMPRESSION";

impl Default for TranslateOptions {
    fn default() -> Self {
        TranslateOptions {
            dialect: Dialect::Abaqus,
            source: PathBuf::from("<input>"),
            endplates: BTreeMap::new(),
            mesh: None,
            axial: AxialDrive::Kinematic,
        }
    }
}

/// Node and element numbers of what the translator adds: stable per segment so decks diff cleanly,
/// above any preliminary mesh's numbers, and small, because ccx sizes its arrays by the largest node
/// number, so a large RP number makes every ccx run slower and larger.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Numbering {
    /// First number of the parametric bodies' nodes and elements.
    pub mesh_base: u64,
    /// First reference-point node number.
    pub rp_base: u64,
}

impl Default for Numbering {
    fn default() -> Self {
        Numbering { mesh_base: 0, rp_base: 90_001 }
    }
}

impl Numbering {
    /// Numbers above `max_node` / `max_element` of a preliminary mesh.
    pub fn above(max_node: u64, max_element: u64) -> Self {
        let top = max_node.max(max_element);
        let mesh_base = top.div_ceil(1000) * 1000;
        Numbering { mesh_base, rp_base: (mesh_base + 10_000).div_ceil(10_000) * 10_000 + 1 }
    }
    /// The reference point of a vertebra (its inferior surface node; the superior one for the base).
    pub fn rp(&self, segment: Segment) -> u64 {
        self.rp_base + 10 * segment_index(segment)
    }
    /// The superior surface node of a vertebra that also has a reference point below it.
    pub fn sup(&self, segment: Segment) -> u64 {
        self.rp(segment) + 1
    }
    /// The ccx rotation node of a rigid body (its DOF 1-3 are the body's rotation vector).
    pub fn rot(&self, segment: Segment) -> u64 {
        self.rp(segment) + 2
    }
    /// First body node / element number of a vertebra's parametric mesh.
    pub fn body(&self, segment: Segment) -> u64 {
        self.mesh_base + 1_000 * (segment_index(segment) + 1)
    }
}

fn segment_index(s: Segment) -> u64 {
    match s {
        Segment::Pelvis => 9,
        Segment::Sacrum => 0,
        Segment::L5 => 1,
        Segment::L4 => 2,
        Segment::L3 => 3,
        Segment::L2 => 4,
        Segment::L1 => 5,
        Segment::Thorax => 6,
    }
}

/// Name of the local system of a vertebra's node (`INF` = reference point, `SUP` = superior node).
pub fn csys_name(segment: Segment, which: &str) -> String {
    format!("CSYS_{}_{which}", segment.label())
}

/// Name of the amplitude of a vertebra's DOF (1-3 translations, 4-6 rotations).
pub fn amplitude_name(segment: Segment, dof: usize) -> String {
    let d = if dof <= 3 { format!("U{dof}") } else { format!("UR{}", dof - 3) };
    format!("A_{}_{d}", segment.label())
}

/// The motion of one reference point: per amplitude time, displacement (mm) and rotation vector (rad).
#[derive(Debug, Clone, PartialEq)]
struct RpMotion {
    segment: Segment,
    disp: Vec<Vector3<f64>>,
    rot: Vec<Vector3<f64>>,
}

/// Soft tissue merged into the deck.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Tissue {
    /// Rigid vertebrae only.
    #[default]
    None,
    /// The L4L5 disc of docs/theory/disc.md.
    L4L5Disc(DiscOptions),
    /// The lumbar canal with one grade of L4 stenosis (docs/theory/canal.md; abaqus dialect).
    Canal(super::canal::CanalOptions),
}

/// Translate a VKS history into a kinematics-driven deck (rigid vertebrae, no soft tissue).
pub fn translate(h: &VksHistory, opts: &TranslateOptions) -> Result<Deck> {
    translate_with_tissue(h, opts, &Tissue::None).map(|(d, _)| d)
}

/// Translate with a soft-tissue model; also returns the disc that was built, if any.
pub fn translate_with_tissue(
    h: &VksHistory,
    opts: &TranslateOptions,
    tissue: &Tissue,
) -> Result<(Deck, Option<DiscModel>)> {
    if let Err(msg) = h.validate() {
        return Err(crate::Error::invalid(crate::Location::new(&opts.source, 0, 0), msg));
    }
    let chain = Chain::from_history(h, &opts.source)?;
    // The reference is standing: a single posture, or a motion whose first frame is not standing, is reached from
    // standing by a quasi-static ramp before its frames; a motion from standing starts at its first frame.
    let single = h.len() == 1;
    let ramp = single || !starts_standing(h);
    let reference = if ramp { chain.place_initial(h) } else { chain.place_frame(h, 0) };
    let motion = h.times.iter().enumerate().map(|(k, t)| (t - h.times[0], chain.place_frame(h, k)));
    let (times, frames): (Vec<f64>, Vec<Vec<VertebraPose>>) = if ramp {
        std::iter::once((0.0, reference.clone())).chain(motion.map(|(t, f)| (t + QUASI_STATIC_PERIOD, f))).unzip()
    } else {
        motion.unzip()
    };
    let local = opts.dialect == Dialect::Abaqus;
    let axial_force = match opts.axial {
        AxialDrive::Kinematic => None,
        AxialDrive::Force => {
            let force = axial_force_series(h, opts, tissue, ramp)?;
            let l4 = chain.vertebrae.iter().position(|v| v.segment == Segment::L4);
            let axis = l4.map(|i| reference[i].reference().axes.column(1).into_owned()).unwrap_or(Vector3::y());
            Some(AxialLoad::new(force, &axis, local))
        }
    };
    let motions: Vec<RpMotion> = chain.vertebrae[1..]
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let r0 = reference[i + 1].reference();
            let mut m = RpMotion { segment: v.segment, disp: Vec::new(), rot: Vec::new() };
            for f in &frames {
                let p = f[i + 1].reference();
                let d = (p.r - r0.r) * MM_PER_M;
                let phi = matrix_to_rotvec(&(p.axes * r0.axes.transpose()));
                // The abaqus dialect gives BCs in the node's local system (*TRANSFORM); ccx gets global
                // components, because its manual forbids per-DOF amplitudes on transformed nodes.
                let (d, phi) = if local { (r0.axes.transpose() * d, r0.axes.transpose() * phi) } else { (d, phi) };
                m.disp.push(d);
                m.rot.push(phi);
            }
            m
        })
        .collect();

    let mut deck = Deck::new();
    header(&mut deck, h, opts, ramp, axial_force.as_ref());
    let ids = opts.mesh.as_ref().map(|m| Numbering::above(m.max_node, m.max_element)).unwrap_or_default();
    let mut with_disc = None;
    let mut opts_here = std::borrow::Cow::Borrowed(opts);
    if let Tissue::L4L5Disc(d) = tissue {
        let (model, cards, o) = disc_for_deck(h, &chain, &reference, opts, &ids, d)?;
        disc_header(&mut deck, h, &model, single, opts.dialect);
        deck.cards.extend(cards.mesh.iter().cloned());
        opts_here = std::borrow::Cow::Owned(o);
        with_disc = Some((model, cards));
    }
    let mut with_canal = None;
    if let Tissue::Canal(o) = tissue {
        if opts.dialect != Dialect::Abaqus {
            return Err(crate::Error::usage(super::canal::ABAQUS_ONLY));
        }
        let mut b = super::canal::canal_for_deck(&chain, &reference, &frames, &opts.endplates, &ids, &opts.source, o)?;
        if let Some(disc_mesh) = &o.discs {
            let used = b.nodes.max(b.elements.values().sum()) as u64;
            let first = (ids.rp_base + 1001 + used).div_ceil(1000) * 1000 + 1000;
            let flexion = if ramp { &times[1..] } else { &times[..] };
            let d = super::canal_discs::discs_for_deck(
                h,
                &chain,
                &reference,
                opts,
                &ids,
                first,
                flexion,
                &b.pll_over_discs,
                disc_mesh,
            )?;
            b.discs = Some(d);
        }
        if let Some(heading) = deck.cards.first_mut() {
            push_notes(heading, super::canal::heading_lines(&b));
        }
        deck.cards.extend(b.cards.mesh.iter().cloned());
        if let Some(d) = &b.discs {
            deck.cards.extend(d.mesh.iter().cloned());
        }
        with_canal = Some(b);
    }
    let mut extra = with_disc.as_ref().map(|(_, c)| c.rigid_nsets.clone()).unwrap_or_default();
    extra.extend(with_canal.iter().flat_map(|b| b.rigid_nsets.iter().cloned()));
    let mesh = opts_here.mesh.as_ref().map(|m| mesh_at_reference(m, &chain, &chain.place_initial(h), &reference));
    geometry(&mut deck, &chain, &reference, &opts_here, mesh.as_ref(), &ids, &extra);
    if let Some((_, cards)) = &with_disc {
        deck.cards.extend(cards.model.iter().cloned());
    }
    if let Some(b) = &with_canal {
        deck.cards.extend(b.cards.model.iter().cloned());
        if let Some(d) = &b.discs {
            deck.cards.extend(d.model.iter().cloned());
        }
    }
    for m in &motions {
        for dof in 1..=6 {
            if axial_force.as_ref().is_some_and(|a| m.segment == Segment::L4 && dof == a.dof) {
                continue;
            }
            let values: Vec<f64> = if dof <= 3 {
                m.disp.iter().map(|d| d[dof - 1]).collect()
            } else {
                m.rot.iter().map(|r| r[dof - 4]).collect()
            };
            deck.push(amplitude(&amplitude_name(m.segment, dof), &times, &values));
        }
    }
    if let Some(a) = &axial_force {
        deck.push(amplitude(AXIAL_FORCE_AMPLITUDE, &times, &a.force));
    }
    let tissue_cards = with_disc.as_ref().map(|(_, c)| c);
    match &with_canal {
        Some(b) => super::canal::steps(&mut deck, &chain, &times, &ids, b),
        None => steps(&mut deck, &chain, &times, opts.dialect, single, &ids, tissue_cards, axial_force.as_ref()),
    }
    Ok((deck, with_disc.map(|(m, _)| m)))
}

/// What the deck heading says of a calculix deck with a force-driven axial DOF.
pub const CCX_AXIAL_NOTE: &str = "warning: ccx 2.20 stops this deck at the first increment of step Axial-load \
(umat_elastic_fiber: fiber extension is too large): it drops the released reaction at once instead of ramping it down \
as ABAQUS does (measured on the default flexion); use the abaqus dialect or `kdfem check --solve` for force-driven runs";

/// The L4L5 compression as a load on L4's reference point.
struct AxialLoad {
    /// Compression (N) at each amplitude time.
    force: Vec<f64>,
    /// The RP DOF it acts on and is free in (1-3).
    dof: usize,
    /// Sign of that DOF's axis against L4's superior axis (the load pushes L4 down onto the disc).
    sign: f64,
    /// Angle between that DOF's axis and L4's standing superior axis (deg).
    tilt_deg: f64,
}

impl AxialLoad {
    /// The abaqus dialect loads local DOF 2 of L4's *TRANSFORM, its standing superior axis (docs/theory/esn.md, frames and names). ccx 2.20 fails
    /// at the first iterate with a *TRANSFORM on a rigid body's REF NODE in the disc deck (fibre over-stretch, measured),
    /// so the calculix dialect loads the global axis nearest to L4's superior axis.
    fn new(force: Vec<f64>, axis: &Vector3<f64>, local: bool) -> Self {
        if local {
            return AxialLoad { force, dof: 2, sign: 1.0, tilt_deg: 0.0 };
        }
        let i = axis.iamax();
        let cos = axis[i].abs() / axis.norm().max(1e-300);
        AxialLoad { force, dof: i + 1, sign: axis[i].signum(), tilt_deg: cos.min(1.0).acos().to_degrees() }
    }
}

/// The L4L5 compression force (N) at each amplitude time, for `--axial force`: the y component of the unit's
/// elastic force F_E (Jaradat 2022, eq. 2.4, positive in compression); the ramp from standing carries frame 1's force.
fn axial_force_series(h: &VksHistory, opts: &TranslateOptions, tissue: &Tissue, ramp: bool) -> Result<Vec<f64>> {
    let at = || crate::Location::new(&opts.source, 0, 0);
    if !matches!(tissue, Tissue::L4L5Disc(_)) {
        return Err(crate::Error::usage(
            "--axial force needs a tissue that carries the force: add `--tissue l4l5-disc` (rigid vertebrae alone \
             have nothing to balance it)",
        ));
    }
    let Some(force) = h.units.get(&Unit::L4L5).and_then(|u| u.force.as_ref()) else {
        return Err(crate::Error::invalid(
            at(),
            "--axial force needs the L4L5 compression force, the `L4L5.FE[1]` column (N) of surface-node output; \
             this input has none (joint-angle and AnyBody joint outputs carry no disc force)",
        ));
    };
    let c: Vec<f64> = force.iter().map(|f| f.y).collect();
    if let Some(k) = c.iter().position(|v| !v.is_finite()) {
        return Err(crate::Error::invalid(at(), format!("L4L5.FE[1] of frame {} is not a number", k + 1)));
    }
    Ok(if ramp { std::iter::once(c[0]).chain(c).collect() } else { c })
}

/// Largest difference between a first frame and standing that still counts as standing (m, rad): far below
/// any posture, above the round-off of composing VKS.
const STANDING_TOLERANCE: (f64, f64) = (1e-5, 1.75e-4);

/// Whether the first frame is the standing posture: the deck's VKS of every unit at frame 1 equal the initial
/// (standing) poses', which holds when frame 1 is the history's standing frame or repeats the initial poses.
pub fn starts_standing(h: &VksHistory) -> bool {
    h.units.keys().all(|&u| match (h.deck_vks(u, 0), h.initial_vks(u)) {
        (Some(v), Some(s)) => (v.t - s.t).norm() <= STANDING_TOLERANCE.0 && (v.r - s.r).norm() <= STANDING_TOLERANCE.1,
        _ => true,
    })
}

/// Build the disc between L5's superior node and L4 in the reference configuration, its cards, and
/// the options with the L4/L5 parametric bodies given the disc's outline (so the ties conform).
fn disc_for_deck(
    h: &VksHistory,
    chain: &Chain,
    reference: &[VertebraPose],
    opts: &TranslateOptions,
    ids: &Numbering,
    d: &DiscOptions,
) -> Result<(DiscModel, DiscCards, TranslateOptions)> {
    let at = crate::Location::new(&opts.source, 0, 0);
    let pos = |s: Segment| chain.vertebrae.iter().position(|v| v.segment == s);
    let (Some(i5), Some(i4)) = (pos(Segment::L5), pos(Segment::L4)) else {
        return Err(crate::Error::invalid(at, "--tissue l4l5-disc needs the L4L5 unit in the history"));
    };
    let Some(lower) = reference[i5].superior else {
        return Err(crate::Error::invalid(at, "--tissue l4l5-disc: L5 has no superior surface node"));
    };
    // The reference configuration is the first frame for a motion (not the initial poses): build the disc
    // between the nodes as placed there, so its endplates meet the vertebral bodies the ties join it to.
    let built = match reference[i4].inferior {
        Some(upper) => disc::build_between(h, &lower, &upper, d),
        None => disc::build(h, &lower, d),
    };
    let Some(model) = built else {
        return Err(crate::Error::invalid(at, "--tissue l4l5-disc: unit L4L5 has no initial surface-node poses"));
    };
    let mut o = opts.clone();
    o.endplates.insert(Segment::L5, (d.bottom.width / MM_PER_M, d.bottom.depth / MM_PER_M));
    o.endplates.insert(Segment::L4, (d.top.width / MM_PER_M, d.top.depth / MM_PER_M));
    let axis = model.mesh.axis.1;
    let (l5_top, l5_side) = facing_faces(&o, reference, ids, Segment::L5, i5, &axis, 1.0);
    let (l4_bottom, l4_side) = facing_faces(&o, reference, ids, Segment::L4, i4, &axis, -1.0);
    let masters = Masters { l5_top, l5_side, l4_bottom, l4_side };
    let cards = disc_cards(&model, opts.dialect, ids.rp_base + 1000, &masters);
    Ok((model, cards, o))
}

/// The faces of vertebra `s` (chain index `i`) that face a disc along `axis` (`towards` = +1 for the bone
/// below it, −1 above), and its side faces: the parametric body's element faces, or a preliminary mesh's
/// whole element set.
pub(super) fn facing_faces(
    o: &TranslateOptions,
    reference: &[VertebraPose],
    ids: &Numbering,
    s: Segment,
    i: usize,
    axis: &Vector3<f64>,
    towards: f64,
) -> (Master, Master) {
    let has_prelim = o.mesh.as_ref().is_some_and(|m| m.elsets.contains_key(&s));
    let surface_only =
        o.mesh.as_ref().is_some_and(|m| m.surface_only.get(&s) == Some(&true)) && o.dialect == Dialect::Calculix;
    if has_prelim && !surface_only {
        let n = format!("VERT_{}", s.label());
        return (Master::Elset(n.clone()), Master::Elset(n));
    }
    let pose = &reference[i];
    let (w, dd) = o.endplates.get(&s).copied().unwrap_or(DEFAULT_ENDPLATE);
    let body = vertebral_body(pose.inferior.as_ref(), pose.superior.as_ref(), w, dd);
    let base = ids.body(s) + 1;
    let (mut end, mut side) = (Vec::new(), Vec::new());
    for (e, f, n) in free_faces(&body) {
        let c = n.dot(axis) * towards;
        if c > 0.7 {
            end.push((base + e as u64, f));
        } else if c.abs() < 0.7 {
            side.push((base + e as u64, f));
        }
    }
    (Master::Faces(end), Master::Faces(side))
}

/// Free faces of a hexahedral mesh: (element, face id, outward unit normal).
fn free_faces(m: &HexMesh) -> Vec<(usize, u8, Vector3<f64>)> {
    use crate::tissue::disc::mesh::HEX_FACES;
    let mut count: BTreeMap<[usize; 4], usize> = BTreeMap::new();
    let key = |h: &[usize; 8], f: &[usize; 4]| {
        let mut k = f.map(|i| h[i]);
        k.sort_unstable();
        k
    };
    for h in &m.hexes {
        for f in &HEX_FACES {
            *count.entry(key(h, f)).or_insert(0) += 1;
        }
    }
    let mut out = Vec::new();
    for (e, h) in m.hexes.iter().enumerate() {
        for (k, f) in HEX_FACES.iter().enumerate() {
            if count.get(&key(h, f)) == Some(&1) {
                let p = f.map(|i| m.nodes[h[i]]);
                // ABAQUS's face order turns into the element: the outward normal is the opposite.
                let n = -(p[2] - p[0]).cross(&(p[3] - p[1]));
                out.push((e, k as u8 + 1, n.normalize()));
            }
        }
    }
    out
}

/// How the note begins that names the units whose initial poses are the default subject's (not the input's).
pub const DEFAULT_POSES_NOTE: &str = "initial surface-node poses of";

fn disc_header(deck: &mut Deck, h: &VksHistory, model: &DiscModel, single: bool, dialect: Dialect) {
    let Some(heading) = deck.cards.first_mut() else { return };
    let (height, wedge) = model.height_wedge;
    let defaulted = h.notes.iter().any(|n| n.starts_with(DEFAULT_POSES_NOTE) && n.contains(Unit::L4L5.name()));
    let geometry = if defaulted {
        "the default subject's standing L4L5 poses (the input has none)"
    } else {
        "the input's initial L4L5 poses (its standing geometry)"
    };
    let mut lines = vec![
        format!(
            "tissue: L4L5 disc (annulus, endplates, ligaments, fluid-cavity nucleus; Jaradat 2022) built on {geometry}: centre height {height:.3} mm; wedge {wedge:.3} deg; {} elements",
            model.deck_elements(dialect)
        ),
        model.pressure_source.clone(),
    ];
    if dialect == Dialect::Calculix {
        let strain = crate::tissue::disc::swelling::swelling_strain(model.pressure_mpa);
        lines.push(crate::tissue::disc::swelling::heading_line(strain, false, height, wedge, model.refine));
    }
    if !single {
        let same = |u: crate::anatomy::Unit| {
            let (Some(p), Some(v)) = (h.initial.get(&u), h.vks(u, 0)) else { return true };
            let r = p.lower.relative(&p.upper);
            (r.t - v.t).norm() < 1e-9 && (r.r - v.r).norm() < 1e-9
        };
        if !same(crate::anatomy::Unit::L4L5) {
            lines.push("note: the first frame's L4L5 VKS differs from the initial pose: the disc is stress-free at the initial shape".into());
        }
    }
    push_notes(heading, lines);
}

fn header(deck: &mut Deck, h: &VksHistory, opts: &TranslateOptions, ramp: bool, axial: Option<&AxialLoad>) {
    let dialect = if opts.dialect == Dialect::Abaqus { "abaqus" } else { "calculix" };
    let mut lines = vec![
        format!(
            "kdfem {} kinematics-driven lumbar deck ({dialect} dialect) from {}",
            env!("CARGO_PKG_VERSION"),
            opts.source.display()
        ),
        "units: mm N MPa s; rotations are total rotation vectors (rad)".to_string(),
        match (h.len(), ramp) {
            (1, _) => {
                format!("single posture: quasi-static ramp from standing to the posture over {QUASI_STATIC_PERIOD} s")
            }
            (n, true) => format!(
                "motion: {n} frames; the first frame is not the standing posture: quasi-static ramp from standing \
                 (the initial surface-node poses) to it over {QUASI_STATIC_PERIOD} s; then the frames"
            ),
            (n, false) => format!("motion: {n} frames; reference configuration = first frame (standing)"),
        },
    ];
    if let Some(a) = axial {
        let along = if opts.dialect == Dialect::Abaqus {
            "along L4's standing superior axis (local DOF 2)".to_string()
        } else {
            format!("along global axis {} ({:.2}° from L4's standing superior axis)", a.dof, a.tilt_deg)
        };
        lines.push(format!(
            "L4L5 axial DOF: force-driven by the input's L4L5 compression (L4L5.FE[1]) as a *CLOAD on L4's reference \
             point {along}; the other five DOFs follow the kinematics; step Axial-load moves L4 from its held \
             reaction to the first frame's force"
        ));
        if opts.dialect == Dialect::Calculix {
            lines.push(CCX_AXIAL_NOTE.to_string());
        }
    }
    for (k, v) in &h.meta {
        lines.push(format!("{k} = {v}"));
    }
    lines.extend(h.notes.iter().map(|n| format!("note: {n}")));
    let mut heading = Card::new("HEADING");
    push_notes(&mut heading, lines);
    deck.push(heading);
}

/// Coordinates of a point in mm, formatted.
fn mm(p: &Vector3<f64>) -> [String; 3] {
    [num(p.x * MM_PER_M), num(p.y * MM_PER_M), num(p.z * MM_PER_M)]
}

/// The two direction points (local x axis, a point in the x-y plane) of a frame, as written by
/// `*ORIENTATION` and `*TRANSFORM` (directions from the global origin).
fn frame_points(axes: &Matrix3<f64>) -> Vec<String> {
    let x = axes.column(0);
    let y = axes.column(1);
    [x[0], x[1], x[2], y[0], y[1], y[2]].iter().map(|v| num(*v)).collect()
}

/// A preliminary mesh is given at the standing (initial) posture; a motion that starts elsewhere
/// needs each vertebra's mesh moved rigidly with its reference point.
fn mesh_at_reference(
    m: &PrelimMesh,
    chain: &Chain,
    initial: &[VertebraPose],
    reference: &[VertebraPose],
) -> PrelimMesh {
    let motions: BTreeMap<Segment, (Matrix3<f64>, Vector3<f64>)> = chain
        .vertebrae
        .iter()
        .zip(initial.iter().zip(reference))
        .filter_map(|(v, (a, b))| {
            let (rot, shift) = rigid_motion(&a.reference(), &b.reference());
            let moved = (rot - Matrix3::identity()).norm() > 1e-12 || shift.norm() > 1e-12;
            moved.then_some((v.segment, (rot, shift)))
        })
        .collect();
    let mut out = m.clone();
    if !motions.is_empty() {
        move_nodes(&mut out, &motions);
    }
    out
}

fn geometry(
    deck: &mut Deck,
    chain: &Chain,
    reference: &[VertebraPose],
    opts: &TranslateOptions,
    prelim: Option<&PrelimMesh>,
    ids: &Numbering,
    extra: &[(Segment, String)],
) {
    let ccx = opts.dialect == Dialect::Calculix;
    if let Some(m) = prelim {
        deck.cards.extend(m.cards.iter().cloned());
    }
    // Reference points and surface nodes before any card that refers to them.
    let mut rp = Card::new("NODE").param("NSET", "SURFACE_NODES");
    let mut rots = Card::new("NODE").param("NSET", "ROT_NODES");
    for (v, pose) in chain.vertebrae.iter().zip(reference) {
        let r = pose.reference();
        rp.push_line(std::iter::once(ids.rp(v.segment).to_string()).chain(mm(&r.r)));
        if let (Some(_), Some(s)) = (pose.inferior, pose.superior) {
            rp.push_line(std::iter::once(ids.sup(v.segment).to_string()).chain(mm(&s.r)));
        }
        if ccx {
            rots.push_line(std::iter::once(ids.rot(v.segment).to_string()).chain(mm(&r.r)));
        }
    }
    deck.push(rp);
    if ccx {
        deck.push(rots);
    }
    let mut bone_sections = Vec::new();
    let mut bodies: Vec<(Segment, String, Option<String>)> = Vec::new();
    for (v, pose) in chain.vertebrae.iter().zip(reference) {
        let lbl = v.segment.label();
        let given = prelim.and_then(|m| m.elsets.get(&v.segment).map(|e| (m, e)));
        // ccx cannot hold surface elements in a rigid body; their nodes stay bare, and a parametric
        // body is added so the model has elements (ccx stops on a model without any).
        let surface_only = ccx && given.map(|(m, _)| m.surface_only.get(&v.segment) == Some(&true)).unwrap_or(false);
        let mut node_sets = Vec::new();
        let mut elset = None;
        if let Some((m, names)) = given {
            let name = format!("VERT_{lbl}");
            if !surface_only {
                let mut c = Card::new("ELSET").param("ELSET", &name);
                for chunk in names.chunks(8) {
                    c.push_line(chunk);
                }
                deck.push(c);
                if m.solid.get(&v.segment) == Some(&true) && !names.iter().any(|n| m.sectioned.contains(n)) {
                    bone_sections.push(name.clone());
                }
                elset = Some(name.clone());
            }
            let mut ns = Card::new("NSET").param("NSET", format!("{name}_NODES"));
            let ids_of: Vec<u64> = m.nodes.get(&v.segment).map(|s| s.iter().copied().collect()).unwrap_or_default();
            for chunk in ids_of.chunks(16) {
                ns.push_line(chunk);
            }
            deck.push(ns);
            node_sets.push(format!("{name}_NODES"));
        }
        if given.is_none() || surface_only {
            let (w, d) = opts.endplates.get(&v.segment).copied().unwrap_or(DEFAULT_ENDPLATE);
            let mesh = vertebral_body(pose.inferior.as_ref(), pose.superior.as_ref(), w, d);
            let base = ids.body(v.segment);
            let mut nodes = Card::new("NODE").param("NSET", format!("VB_{lbl}_NODES"));
            for (i, p) in mesh.nodes.iter().enumerate() {
                nodes.push_line(std::iter::once((base + 1 + i as u64).to_string()).chain(mm(p)));
            }
            deck.push(nodes);
            let mut elems = Card::new("ELEMENT").param("TYPE", "C3D8").param("ELSET", format!("VB_{lbl}"));
            for (e, hex) in mesh.hexes.iter().enumerate() {
                elems.push_line(
                    std::iter::once((base + 1 + e as u64).to_string())
                        .chain(hex.iter().map(|&i| (base + 1 + i as u64).to_string())),
                );
            }
            deck.push(elems);
            bone_sections.push(format!("VB_{lbl}"));
            elset.get_or_insert(format!("VB_{lbl}"));
            node_sets.push(format!("VB_{lbl}_NODES"));
        }
        deck.push(Card::new("NSET").param("NSET", format!("RP_{lbl}")).line([ids.rp(v.segment)]));
        let has_sup = pose.inferior.is_some() && pose.superior.is_some();
        if has_sup {
            deck.push(Card::new("NSET").param("NSET", format!("SN_{lbl}_SUP")).line([ids.sup(v.segment)]));
        }
        // Local systems of the surface nodes (the RP's is its node's frame, docs/guide/translate.md item 2).
        let r = pose.reference();
        let which = if pose.inferior.is_some() { "INF" } else { "SUP" };
        deck.push(
            Card::new("ORIENTATION")
                .param("NAME", csys_name(v.segment, which))
                .param("SYSTEM", "RECTANGULAR")
                .line(frame_points(&r.axes)),
        );
        if let (true, Some(s)) = (has_sup, pose.superior) {
            deck.push(
                Card::new("ORIENTATION")
                    .param("NAME", csys_name(v.segment, "SUP"))
                    .param("SYSTEM", "RECTANGULAR")
                    .line(frame_points(&s.axes)),
            );
        }
        if !ccx && v.below.is_some() {
            deck.push(
                Card::new("TRANSFORM")
                    .param("NSET", format!("RP_{lbl}"))
                    .param("TYPE", "R")
                    .line(frame_points(&r.axes)),
            );
        }
        if ccx {
            // ccx's rigid body takes one node set: the body's nodes plus its superior surface node.
            let mut all = Card::new("NSET").param("NSET", format!("N_{lbl}"));
            for n in &node_sets {
                all.push_line([n]);
            }
            if has_sup {
                all.push_line([format!("SN_{lbl}_SUP")]);
            }
            for (_, n) in extra.iter().filter(|(s, _)| *s == v.segment) {
                all.push_line([n]);
            }
            deck.push(all);
        }
        bodies.push((v.segment, elset.unwrap_or_default(), has_sup.then(|| format!("SN_{lbl}_SUP"))));
    }
    if !bone_sections.is_empty() {
        deck.push(Card::new("MATERIAL").param("NAME", "KDFEM_BONE"));
        deck.push(Card::new("ELASTIC").line([num(BONE_E_MPA), num(BONE_NU)]));
        for e in &bone_sections {
            deck.push(Card::new("SOLID SECTION").param("ELSET", e).param("MATERIAL", "KDFEM_BONE"));
        }
    }
    for (seg, elset, sup) in bodies {
        let lbl = seg.label();
        let card = if ccx {
            Card::new("RIGID BODY")
                .param("NSET", format!("N_{lbl}"))
                .param("REF NODE", ids.rp(seg))
                .param("ROT NODE", ids.rot(seg))
        } else {
            let c = Card::new("RIGID BODY").param("REF NODE", ids.rp(seg)).param("ELSET", elset);
            // TIE NSET takes one set: the superior surface node and the tissue nodes the body holds.
            let held: Vec<&String> =
                sup.iter().chain(extra.iter().filter(|(s, _)| *s == seg).map(|(_, n)| n)).collect();
            match held.as_slice() {
                [] => c,
                [one] => c.param("TIE NSET", one.as_str()),
                many => {
                    let name = format!("TIE_{lbl}");
                    let mut set = Card::new("NSET").param("NSET", &name);
                    for n in many {
                        set.push_line([n.as_str()]);
                    }
                    deck.push(set);
                    c.param("TIE NSET", name)
                }
            }
        };
        deck.push(card);
    }
}

/// An `*AMPLITUDE` card, four pairs per line (the documented limit; ccx drops the rest silently).
fn amplitude(name: &str, times: &[f64], values: &[f64]) -> Card {
    let mut c = Card::new("AMPLITUDE").param("NAME", name);
    let pairs: Vec<(f64, f64)> = times.iter().copied().zip(values.iter().copied()).collect();
    for chunk in pairs.chunks(4) {
        c.push_line(chunk.iter().flat_map(|(t, v)| [num(*t), num(*v)]));
    }
    c
}

#[allow(clippy::too_many_arguments)]
fn steps(
    deck: &mut Deck,
    chain: &Chain,
    times: &[f64],
    dialect: Dialect,
    single: bool,
    ids: &Numbering,
    tissue: Option<&DiscCards>,
    axial: Option<&AxialLoad>,
) {
    let ccx = dialect == Dialect::Calculix;
    let period = times.last().copied().unwrap_or(1.0).max(1e-9);
    let dt = times.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min).min(period);
    let dt = if single { period / 10.0 } else { dt };
    // Every vertebra held at the reference; with `free_axial`, all but L4's force-driven axial DOF.
    let hold_all = |b: &mut Card, free_axial: bool| {
        for v in &chain.vertebrae {
            let last = if ccx { 3 } else { 6 };
            let free = axial.filter(|_| free_axial && v.segment == Segment::L4).map(|a| a.dof);
            let ranges = match free {
                Some(f) => vec![(1, f - 1), (f + 1, last)],
                None => vec![(1, last)],
            };
            for (a, b_) in ranges.into_iter().filter(|(a, b_)| a <= b_) {
                b.push_line([ids.rp(v.segment).to_string(), a.to_string(), b_.to_string(), "0.".into()]);
            }
            if ccx {
                b.push_line([ids.rot(v.segment).to_string(), "1".into(), "3".into(), "0.".into()]);
            }
        }
    };
    let step = |name: &str| {
        let c = Card::new("STEP");
        // ccx warns on NAME ("parameter not recognized"), so only the abaqus dialect names steps.
        let c = if ccx { c } else { c.param("NAME", name) };
        c.param("NLGEOM", "YES").param("INC", 10000)
    };
    // Step 1: the initial configuration, every vertebra held (soft tissues settle / pressurise here).
    deck.push(step("Initial-configuration"));
    if tissue.is_some() {
        // The nucleus is pressurised over this step (swelling in ccx, the cavity BC in ABAQUS): ramp it.
        // ccx aborts (fibres over-stretched) at 0.25 s increments for p0 = 1 MPa; 0.1 s runs (measured).
        deck.push(Card::new("STATIC").line(["0.1", "1.", "1.e-5", "0.1"]));
    } else {
        deck.push(Card::new("STATIC").line(["1.", "1.", "1.e-5", "1."]));
    }
    let mut hold = Card::new("BOUNDARY");
    hold_all(&mut hold, false);
    deck.push(hold);
    if let Some(t) = tissue {
        deck.cards.extend(t.step1.iter().cloned());
    }
    deck.push(Card::new("END STEP"));
    let outputs = |deck: &mut Deck| {
        let mut print = Card::new("NODE PRINT").param("NSET", "SURFACE_NODES").param("GLOBAL", "YES");
        print.push_line(if ccx { vec!["U", "RF"] } else { vec!["U", "UR", "RF", "RM"] });
        deck.push(print);
        if ccx {
            deck.push(Card::new("NODE PRINT").param("NSET", "ROT_NODES").param("GLOBAL", "YES").line(["U", "RF"]));
        } else {
            deck.push(Card::new("OUTPUT").flag("FIELD").param("VARIABLE", "PRESELECT"));
            deck.push(Card::new("OUTPUT").flag("HISTORY").param("VARIABLE", "PRESELECT"));
        }
        if let Some(t) = tissue {
            deck.cards.extend(t.step2.iter().cloned());
        }
    };
    if let Some(a) = axial {
        // The axial load step: L4's axial DOF is released and loaded by the first frame's force, the rest held.
        // ABAQUS ramps the released reaction down over the step while the load ramps up, so the force on L4 goes
        // smoothly from the held reaction to the input's; the motion step then follows the force amplitude.
        deck.push(step("Axial-load"));
        deck.push(Card::new("STATIC").line(["0.1", "1.", "1.e-5", "0.1"]));
        let mut b = Card::new("BOUNDARY").param("OP", "NEW");
        hold_all(&mut b, true);
        deck.push(b);
        let first = a.force.first().copied().unwrap_or(0.0);
        deck.push(Card::new("CLOAD").line([ids.rp(Segment::L4).to_string(), a.dof.to_string(), num(-a.sign * first)]));
        outputs(deck);
        deck.push(Card::new("END STEP"));
    }
    // Step 2: the motion (or the quasi-static ramp to a posture).
    deck.push(step(if single { "Quasi-static-posture" } else { "Motion" }));
    if tissue.is_some() {
        // Soft tissue needs a gentler start than rigid bodies alone; ccx aborts (no cutback) when a
        // trial iterate over-stretches a fibre. On the pressurised default disc its first motion iterate
        // did so at dt/10 and not at dt/100, and the default pipeline's ESN flexion stopped at -27° with
        // increments up to dt/4 and dt/10 and ran to the end with dt/20 (measured).
        let (first, max) = if ccx { (dt / 100.0, dt / 20.0) } else { (dt / 10.0, dt / 4.0) };
        deck.push(Card::new("STATIC").line([num(first), num(period), num(dt * 1e-5), num(max)]));
    } else {
        deck.push(Card::new("STATIC").line([num(dt), num(period), num(dt * 1e-4), num(dt)]));
    }
    if let (Some(t), Some(base)) = (tissue, chain.vertebrae.first()) {
        // With a force-driven axial DOF the axial load step already released the cavity.
        if t.release_in_step2 && axial.is_none() {
            // OP=NEW drops the cavity-pressure BC of step 1, so the cavity keeps its fluid and its
            // pressure follows; the base vertebra's hold is restated, the others get their amplitudes.
            let mut b = Card::new("BOUNDARY").param("OP", "NEW");
            b.push_line([ids.rp(base.segment).to_string(), "1".into(), "6".into(), "0.".into()]);
            deck.push(b);
        }
    }
    for v in &chain.vertebrae[1..] {
        let load = axial.filter(|_| v.segment == Segment::L4);
        if let Some(a) = load {
            // The compression pushes L4 down its axis onto the disc: magnitude −1 × the force amplitude.
            deck.push(Card::new("CLOAD").param("AMPLITUDE", AXIAL_FORCE_AMPLITUDE).line([
                ids.rp(v.segment).to_string(),
                a.dof.to_string(),
                num(-a.sign),
            ]));
        }
        for dof in 1..=6 {
            if load.is_some_and(|a| dof == a.dof) {
                continue;
            }
            let (node, d) = if ccx && dof > 3 { (ids.rot(v.segment), dof - 3) } else { (ids.rp(v.segment), dof) };
            deck.push(Card::new("BOUNDARY").param("AMPLITUDE", amplitude_name(v.segment, dof)).line([
                node.to_string(),
                d.to_string(),
                d.to_string(),
                "1.".into(),
            ]));
        }
    }
    outputs(deck);
    deck.push(Card::new("END STEP"));
}

/// The reference pose of every vertebra's RP node in the reference configuration (m), for replay tests.
pub fn reference_poses(h: &VksHistory, opts: &TranslateOptions) -> Result<Vec<(Segment, Pose)>> {
    let chain = Chain::from_history(h, &opts.source)?;
    let reference = if h.len() == 1 { chain.place_initial(h) } else { chain.place_frame(h, 0) };
    Ok(chain.vertebrae.iter().zip(&reference).map(|(v, p)| (v.segment, p.reference())).collect())
}
