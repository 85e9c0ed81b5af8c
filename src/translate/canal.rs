//! `--tissue canal`: the lumbar canal with progressive L4 stenosis in the kinematics-driven deck (canal-model
//! §1, §5-6; docs/theory/canal.md). The canal is placed on the deck's reference vertebrae, its tissues are held
//! by the rigid bodies of the bones they lie on, and the deck runs one grade's three steps: pressurise, stenose,
//! flex.

use super::chain::{rigid_motion, Chain, VertebraPose};
use super::deck::{amplitude_name, Numbering, DEFAULT_ENDPLATE};
use super::MM_PER_M;
use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Location, Result};
use crate::inp::writer::num;
use crate::inp::{Card, Deck};
use crate::kinematics::Pose;
use crate::tissue::canal::cards::{canal_cards, CanalCards};
use crate::tissue::canal::geometry::{Canal, CanalBone, CanalShape, CANAL_SEGMENTS};
use crate::tissue::canal::mesh::{canal_mesh, CanalMeshOptions};
use crate::tissue::canal::ring::{Heating, RingGeometry};
use crate::tissue::canal::{GRADE_REDUCTION_MM, VBD_MM};
use crate::tissue::disc::cards::nset;
use std::collections::BTreeMap;
use std::path::Path;

/// The name of the step that heats the L4 foramen ring (step 2).
pub const STENOSE_STEP: &str = "Stenose";

/// How to build the canal deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanalOptions {
    /// Mesh density and the sizes the specification leaves open.
    pub mesh: CanalMeshOptions,
    /// Canal cross-section (SCD × ICD).
    pub shape: CanalShape,
    /// Stenosis grade (0, 1 or 2).
    pub grade: u8,
    /// Temperature of the L4 foramen ring in step 2 (= its free thermal strain, α = 1).
    pub temperature: f64,
    /// How `temperature` was found, when it was calibrated (the deck heading says so).
    pub calibration: Option<GradeCalibration>,
    /// The five discs L1L2 … L5S1 at this mesh density, or none (the PLL then lies on bone at every level).
    pub discs: Option<crate::tissue::disc::mesh::MeshOptions>,
}

/// How a grade's ring temperature was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradeCalibration {
    /// The temperature the ring alone needs for the grade's reduction.
    pub ring_temperature: f64,
    /// The whole model's SCD reduction from grade 0 at the end of step Stenose, when it was solved (mm).
    pub model_reduction_mm: Option<f64>,
    /// Whole-model solves of steps Pressurise and Stenose spent (grade 0's included).
    pub model_solves: usize,
}

impl Default for CanalOptions {
    /// Grade 0 (the ring stays at T = 0) on the default mesh and section.
    fn default() -> Self {
        CanalOptions {
            mesh: CanalMeshOptions::default(),
            shape: CanalShape::default(),
            grade: 0,
            temperature: 0.0,
            calibration: None,
            discs: None,
        }
    }
}

impl CanalOptions {
    /// The heated ring the grade temperatures are calibrated on: the mesh's ring round the canal's section.
    pub fn ring(&self) -> RingGeometry {
        RingGeometry {
            ap_semi: self.shape.scd_mm / 2.0,
            lat_semi: self.shape.icd_mm / 2.0,
            width: self.mesh.ring_width_mm,
            height: self.mesh.ring_height_mm,
            heating: self.mesh.ring_heating,
        }
    }
}

/// The canal as built into a deck.
#[derive(Debug, Clone)]
pub struct CanalBuild {
    /// The canal placed on the reference vertebrae.
    pub canal: Canal,
    /// Its cards.
    pub cards: CanalCards,
    /// The node set each bone's rigid body holds.
    pub rigid_nsets: Vec<(Segment, String)>,
    /// Elements per part.
    pub elements: BTreeMap<&'static str, usize>,
    /// Nodes of the canal mesh.
    pub nodes: usize,
    /// The options it was built with.
    pub options: CanalOptions,
    /// Relative change of the centreline's length at each amplitude time, the canal centres carried rigidly by
    /// their bones (canal-model §10.7).
    pub elongation: Vec<f64>,
    /// With the discs: the surface of the PLL's faces over each disc (tied to its annulus, not held by bone).
    pub pll_over_discs: Vec<(Unit, String)>,
    /// The discs' cards, when the deck has them.
    pub discs: Option<super::canal_discs::CanalDiscs>,
}

/// Why a calculix canal deck is refused.
pub const ABAQUS_ONLY: &str = "--tissue canal writes the abaqus dialect only (the calculix variant is not built yet)";

/// Prefix of the deck heading's line on the centreline's elongation (the pipeline prints that line).
pub const ELONGATION_NOTE: &str = "canal centreline with the centres carried rigidly by their bones";

/// ΔL/L of the centreline at each of `frames` against `reference`: every canal centre (and the sac's top and
/// bottom ends, with L1 and the sacrum) moved rigidly with its bone, the curve rebuilt through them. A kinematic
/// figure, no FE: an incompressible tissue stretched with the canal loses about as much section area.
pub fn elongation(canal: &Canal, chain: &Chain, reference: &[VertebraPose], frames: &[Vec<VertebraPose>]) -> Vec<f64> {
    use nalgebra::Vector3;
    let l0 = canal.centreline.length();
    let index = |s: Segment| chain.vertebrae.iter().position(|v| v.segment == s);
    let ends = [(Segment::L1, canal.centreline.point(0.0)), (Segment::Sacrum, canal.centreline.point(l0))];
    frames
        .iter()
        .map(|f| {
            let carry = |s: Segment, p: Vector3<f64>| match index(s) {
                Some(i) => {
                    let (rot, shift) = rigid_motion(&reference[i].reference(), &f[i].reference());
                    rot * p + shift * MM_PER_M
                }
                None => p,
            };
            let mut knots = vec![carry(ends[0].0, ends[0].1)];
            knots.extend(canal.centres.iter().map(|(s, c)| carry(*s, *c)));
            knots.push(carry(ends[1].0, ends[1].1));
            let dirs = vec![Vector3::x(); knots.len()];
            let l = crate::tissue::canal::geometry::Centreline::through(&knots, &dirs).length();
            (l - l0) / l0
        })
        .collect()
}

/// Name of the node set of canal nodes a bone holds (`CANAL_ON_L4`, …).
pub fn on_bone_set(segment: Segment) -> String {
    format!("CANAL_ON_{}", segment.label())
}

/// Place, mesh and write the canal on the deck's reference vertebrae (m), numbering from `ids`'s free range; each
/// bone's rigid body holds its wall, the PLL on it and (L4) the ring's outer wall. `frames` are the vertebrae at
/// each amplitude time (for the elongation).
pub fn canal_for_deck(
    chain: &Chain,
    reference: &[VertebraPose],
    frames: &[Vec<VertebraPose>],
    endplates: &BTreeMap<Segment, (f64, f64)>,
    ids: &Numbering,
    source: &Path,
    o: &CanalOptions,
) -> Result<CanalBuild> {
    let at = || Location::new(source, 0, 0);
    let mm = |p: &Pose| Pose { r: p.r * MM_PER_M, axes: p.axes };
    let bones: Vec<CanalBone> = CANAL_SEGMENTS
        .iter()
        .filter_map(|&segment| {
            let i = chain.vertebrae.iter().position(|v| v.segment == segment)?;
            let pose = &reference[i];
            let depth = endplates.get(&segment).copied().unwrap_or(DEFAULT_ENDPLATE).1;
            Some(CanalBone {
                segment,
                inferior: pose.inferior.as_ref().map(mm),
                superior: pose.superior.as_ref().map(mm),
                depth_mm: depth * MM_PER_M,
            })
        })
        .collect();
    let canal = Canal::place(&bones, o.shape).map_err(|e| {
        Error::invalid(at(), format!("--tissue canal needs the lumbar units L1L2 … L5S1 in the history: {e}"))
    })?;
    let mesh = canal_mesh(&canal, &CanalMeshOptions { disc_stations: o.discs.is_some(), ..o.mesh });
    let mut cards = canal_cards(&mesh, ids.rp_base + 1000);
    let id = |n: usize| ids.rp_base + 1001 + n as u64;
    // Each bone holds the tissue on it in its zone along the canal (`Canal::zone_of`).
    let bone = |z: usize| canal.centre_arcs[z].0;
    // Over a disc (between the endplate planes where they cut the centreline) the PLL lies on the annulus: its
    // faces there are tied to it, and only nodes it shares with faces over bone stay held.
    let mut pll_over_discs = Vec::new();
    if o.discs.is_some() {
        let over =
            |e: usize| canal.gaps.iter().position(|&(_, a, b)| mesh.element_arc[e] > a && mesh.element_arc[e] < b);
        use crate::tissue::canal::mesh::Face;
        let nodes_of = |faces: &[Face]| -> std::collections::BTreeSet<usize> {
            faces.iter().flat_map(|&(e, f)| crate::tissue::disc::mesh::face_nodes(&mesh.hexes[e], f)).collect()
        };
        let (on_discs, on_bone): (Vec<Face>, Vec<Face>) = mesh.pll_outer.iter().partition(|(e, _)| over(*e).is_some());
        let (released, kept) = (nodes_of(&on_discs), nodes_of(&on_bone));
        cards.on_bone.retain(|n| !released.contains(n) || kept.contains(n));
        for (g, &(k, _, _)) in canal.gaps.iter().enumerate() {
            let faces: Vec<Face> = on_discs.iter().copied().filter(|(e, _)| over(*e) == Some(g)).collect();
            // The gap below CANAL_SEGMENTS[k] is the k-th disc.
            let Some(&unit) = super::canal_discs::CANAL_DISCS.get(k) else { continue };
            if faces.is_empty() {
                continue;
            }
            let name = format!("{}CANAL_PLL", super::canal_discs::disc_prefix(unit));
            cards.model.push(crate::tissue::disc::cards::surface(&name, &faces, ids.rp_base + 1000));
            pll_over_discs.push((unit, name));
        }
    }
    let mut held: BTreeMap<Segment, Vec<u64>> = BTreeMap::new();
    for &n in &cards.on_bone {
        held.entry(bone(canal.zone_of(canal.centreline.nearest_arc(&mesh.nodes[n])))).or_default().push(id(n));
    }
    held.entry(Segment::L4).or_default().extend(cards.on_l4.iter().map(|&n| id(n)));
    for (z, nodes) in &cards.on_wall {
        held.entry(bone(*z)).or_default().extend(nodes.iter().map(|&n| id(n)));
    }
    let mut rigid_nsets = Vec::new();
    for (segment, mut nodes) in held {
        nodes.sort_unstable();
        nodes.dedup();
        cards.mesh.push(nset(&on_bone_set(segment), nodes));
        rigid_nsets.push((segment, on_bone_set(segment)));
    }
    let mut elements = BTreeMap::new();
    for p in &mesh.parts {
        *elements.entry(crate::tissue::canal::cards::part_name(*p)).or_insert(0) += 1;
    }
    let elongation = elongation(&canal, chain, reference, frames);
    Ok(CanalBuild {
        canal,
        nodes: mesh.nodes.len(),
        cards,
        rigid_nsets,
        elements,
        options: *o,
        elongation,
        pll_over_discs,
        discs: None,
    })
}

/// The deck heading's lines on the canal.
pub fn heading_lines(b: &CanalBuild) -> Vec<String> {
    let o = &b.options;
    let total: usize = b.elements.values().sum();
    let parts: Vec<String> = b.elements.iter().map(|(k, v)| format!("{k} {v}")).collect();
    let reduction = GRADE_REDUCTION_MM.get(o.grade as usize).copied().unwrap_or(f64::NAN);
    let report = crate::tissue::canal::ring::GradeReport::of(o.shape.scd_mm, VBD_MM, reduction);
    let mut lines = vec![
        format!(
            "tissue: lumbar canal with progressive L4 stenosis (Jaradat 2022 ch. 4; docs/theory/canal.md) built on \
             the reference vertebrae: {total} hexahedra ({}) on {} nodes; centreline {:.1} mm",
            parts.join(" "),
            b.nodes,
            b.canal.centreline.length()
        ),
        format!(
            "grade {}: L4 foramen ring heated to T = {:.5} in step Stenose (alpha = 1; {}){}; target AP reduction \
             {:.2} mm (SCD {:.2} mm; VBD {:.2} mm; Torg-Pavlov ratio {:.3}{})",
            o.grade,
            o.temperature,
            match o.mesh.ring_heating {
                Heating::ApWalls => "the AP walls: T cos^2 of the angle from anterior, the pedicles unheated",
                Heating::Uniform => "the whole ring",
            },
            calibration_note(o.calibration),
            reduction,
            report.scd_mm,
            report.vbd_mm,
            report.tpr,
            if report.stenotic { "; below 0.31: stenotic" } else { "" }
        ),
        "steps: Pressurise (CSF cavity to 1.76 kPa; vertebrae held at standing); Stenose (CSF holds its mass; ring \
         heated; STABILIZE at its default dissipated-energy fraction); Flexion (the VKS on the reference points; \
         temperature held)"
            .to_string(),
        format!(
            "choices: the bony canal wall is a rigid shell on each bone (zones meet half way between canal centres) \
             on which the fat slides (frictionless; 10 MPa/mm); the PLL is held by the bone under it{}; the L4 \
             ring's outer wall is on L4; the nerve roots cross the CSF; {}; {}; {}",
            if b.discs.is_some() { " and tied to the discs over them" } else { "" },
            if o.mesh.root_sleeves {
                "their sleeves (DURA_SLEEVE, dura material) cross the fat laterally to the wall, where the vertebra \
                 above each root's exit holds them"
            } else {
                "their sleeves outside the sac are not meshed (--root-sleeves)"
            },
            if o.mesh.flavum {
                "the ligamentum flavum (CANAL_LF, the PLL's Ogden law, 1 mm) is the wall's posterior arc (±80°) over \
                 each interlaminar gap, held by the bones above and below over its 2 mm attachments, the fat sliding \
                 on it"
            } else {
                "the ligamentum flavum is not meshed (--ligamentum-flavum)"
            },
            if b.discs.is_some() {
                "the five discs below"
            } else {
                "the discs are not meshed (--discs): the PLL lies on bone at every level"
            }
        ),
    ];
    if let Some(d) = &b.discs {
        lines.extend(d.notes.iter().cloned());
    }
    if let (Some(first), Some(last)) = (b.elongation.first(), b.elongation.last()) {
        lines.push(format!(
            "{ELONGATION_NOTE}: {:.2} mm at the reference; dL/L {:+.3} % at the first amplitude time and {:+.3} % at the last",
            b.canal.centreline.length(),
            100.0 * first,
            100.0 * last
        ));
    }
    lines
}

/// The three steps of one grade: pressurise and stenose with every vertebra held, then flex along the VKS
/// amplitudes (step time = amplitude time).
pub fn steps(deck: &mut Deck, chain: &Chain, times: &[f64], ids: &Numbering, b: &CanalBuild) {
    let period = times.last().copied().unwrap_or(1.0).max(1e-9);
    let dt = times.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min).min(period);
    let step = |name: &str| Card::new("STEP").param("NAME", name).param("NLGEOM", "YES").param("INC", 10000);
    let held = |op_new: bool| {
        let mut c = Card::new("BOUNDARY");
        if op_new {
            c = c.param("OP", "NEW");
        }
        for v in &chain.vertebrae {
            c.push_line([ids.rp(v.segment).to_string(), "1".into(), "6".into(), "0.".into()]);
        }
        c
    };
    let temperature = |t: f64| b.cards.ring_temperature(t);
    let outputs = |deck: &mut Deck| {
        deck.push(
            Card::new("NODE PRINT").param("NSET", "SURFACE_NODES").param("GLOBAL", "YES").line(["U", "UR", "RF", "RM"]),
        );
        deck.push(Card::new("OUTPUT").flag("FIELD").param("VARIABLE", "PRESELECT"));
        deck.push(Card::new("OUTPUT").flag("HISTORY").param("VARIABLE", "PRESELECT"));
    };
    deck.push(step("Pressurise"));
    deck.push(Card::new("STATIC").line(["0.25", "1.", "1.e-5", "0.25"]));
    deck.push(held(false));
    deck.cards.extend(b.cards.step1.iter().cloned());
    if let Some(d) = &b.discs {
        deck.cards.extend(d.step1.iter().cloned());
    }
    outputs(deck);
    deck.push(Card::new("END STEP"));
    // OP=NEW without the cavity's DOF 8: the CSF keeps its mass from here on.
    deck.push(step(STENOSE_STEP));
    // ABAQUS's default viscous stabilisation (a dissipated-energy fraction of 2e-4): without it grade 2's
    // squeezed cauda equina inverts an element before the ring reaches its temperature (docs/theory/canal.md).
    deck.push(Card::new("STATIC").flag("STABILIZE").line(["0.1", "1.", "1.e-5", "0.25"]));
    deck.push(held(true));
    deck.push(temperature(b.options.temperature));
    outputs(deck);
    deck.push(Card::new("END STEP"));
    deck.push(step("Flexion"));
    deck.push(Card::new("STATIC").line([num(dt / 10.0), num(period), num(dt * 1e-5), num(dt / 4.0)]));
    let mut base = Card::new("BOUNDARY").param("OP", "NEW");
    if let Some(v) = chain.vertebrae.first() {
        base.push_line([ids.rp(v.segment).to_string(), "1".into(), "6".into(), "0.".into()]);
    }
    deck.push(base);
    for v in &chain.vertebrae[1..] {
        for dof in 1..=6 {
            deck.push(Card::new("BOUNDARY").param("AMPLITUDE", amplitude_name(v.segment, dof)).line([
                ids.rp(v.segment).to_string(),
                dof.to_string(),
                dof.to_string(),
                "1.".into(),
            ]));
        }
    }
    deck.push(temperature(b.options.temperature));
    if let Some(d) = &b.discs {
        deck.cards.extend(d.flexion.iter().cloned());
    }
    outputs(deck);
    deck.push(Card::new("END STEP"));
}

/// The heading's words on how the grade's temperature was found.
fn calibration_note(c: Option<GradeCalibration>) -> String {
    match c {
        None => String::new(),
        Some(GradeCalibration { model_reduction_mm: Some(r), model_solves, ring_temperature }) => format!(
            "; found on the whole model: SCD {r:.4} mm below grade 0 at the end of step Stenose ({model_solves} \
             {}; the ring alone needs T = {ring_temperature:.5})",
            if model_solves == 1 { "solve of the first two steps" } else { "solves of the first two steps" }
        ),
        Some(GradeCalibration { model_reduction_mm: None, .. }) => "; found on the ring alone".to_string(),
    }
}
