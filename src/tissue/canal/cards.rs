//! The canal tissues' deck cards in the abaqus dialect (canal-model §4-5; docs/theory/canal.md): mesh, named
//! sets of every part and measurement ring, surfaces, table 4.1's materials, the CSF fluid cavity and the
//! dura-cauda equina contact.

use super::measures::Level;
use super::mesh::{CanalMesh, CanalPart, Face, NodeRing};
use crate::inp::writer::num;
use crate::inp::Card;
use crate::tissue::disc::cards::{nset, surface, PLL_OGDEN};
use crate::tissue::disc::mesh::face_nodes;
use std::collections::BTreeSet;

/// Bulk-to-shear modulus ratio of the ν = 0.5 tissues: finite, so our solver and CalculiX can run them; at
/// K/μ = 1000 the CE's volumetric strain under the CSF pressure stays at 0.18 % (at ν = 0.49 it would be
/// 3.5 %, with the CE softer than the pressure).
pub const BULK_TO_SHEAR: f64 = 1000.0;
/// Poisson's ratio of K/μ = 1000: ν = (3K − 2μ)/(2(3K + μ)).
pub const NEARLY_INCOMPRESSIBLE_NU: f64 = (3.0 * BULK_TO_SHEAR - 2.0) / (2.0 * (3.0 * BULK_TO_SHEAR + 1.0));
/// Young's moduli of table 4.1 (MPa): dura (Zwirner 2019), cauda equina (Bartlett 2020), fat
/// (Gonzalez-Gutierrez 2014).
pub const DURA_E: f64 = 70.0;
/// Cauda equina Young's modulus (MPa).
pub const CE_E: f64 = 0.003;
/// Epidural fat Young's modulus (MPa).
pub const FAT_E: f64 = 0.48;
/// CSF density (t/mm³: 0.001 g/mm³).
pub const CSF_DENSITY: f64 = 1.0e-9;
/// Dura-CE penalty stiffness (MPa/mm; choice): k·h ≥ 100 μ_CE for the CE's 0.001 MPa, far below the dura.
pub const DURA_CE_PENALTY: f64 = 0.1;
/// The dura-cauda equina contact pair: slave (the CE surface) and master (the dura's inner wall) surfaces.
pub const DURA_CE_PAIR: (&str, &str) = ("CE_SURFACE", "DURA_INNER");
/// The one-node sets of the SCD pair: the L4 ring's inner wall at θ = 0° (the posterior body wall) and 180° (the
/// lamina) on the L4 plane.
pub const SCD_SETS: [&str; 2] = ["L4_SCD_ANTERIOR", "L4_SCD_POSTERIOR"];
/// The node set of the cauda equina's axis, cap to cap, in order along the canal (its length in a solve is the
/// sac's, canal-model §10.7).
pub const CE_AXIS_SET: &str = "CE_AXIS";
/// Fat- and PLL-bone penalty stiffness (MPa/mm; choice, as the disc decks' linear contact).
pub const BONE_PENALTY: f64 = 10.0;

/// The cards of the canal tissues, numbered from `base + 1` (the CSF cavity's reference node is `base`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CanalCards {
    /// Nodes, elements, element and node sets.
    pub mesh: Vec<Card>,
    /// Surfaces, sections, materials, the cavity and the contact.
    pub model: Vec<Card>,
    /// Cards of the pressurising step (the CSF cavity to 1.76 kPa).
    pub step1: Vec<Card>,
    /// Mesh nodes (0-based) the bony canal wall holds: the fat and the PLL where they lie on bone outside the
    /// L4 ring.
    pub on_bone: Vec<usize>,
    /// Mesh nodes (0-based) of the L4 ring's outer wall, which belongs to L4.
    pub on_l4: Vec<usize>,
    /// Mesh nodes (0-based) of each bone's canal wall, by the bone's index in the canal's centres.
    pub on_wall: Vec<(usize, Vec<usize>)>,
    /// Each L4 ring node (deck id) and its share of the grade temperature; empty when the whole ring takes it.
    pub ring_heating: Vec<(u64, f64)>,
}

impl CanalCards {
    /// The `*TEMPERATURE` card that heats the L4 ring to grade temperature `t`.
    pub fn ring_temperature(&self, t: f64) -> Card {
        let mut c = Card::new("TEMPERATURE");
        if self.ring_heating.is_empty() {
            c.push_line(["L4_RING_NODES".to_string(), num(t)]);
        }
        for &(n, w) in &self.ring_heating {
            c.push_line([n.to_string(), num(t * w)]);
        }
        c
    }
}

/// Element set name of a part.
pub fn part_name(p: CanalPart) -> &'static str {
    match p {
        CanalPart::CaudaEquina => "CE",
        CanalPart::Dura => "DURA",
        CanalPart::DuraCap => "DURA_CAP",
        CanalPart::FatAnterior => "FAT_ANT",
        CanalPart::FatPosterior => "FAT_POST",
        CanalPart::Pll => "CANAL_PLL",
        CanalPart::L4Ring => "L4_RING",
        CanalPart::Root => "CE_ROOT",
        CanalPart::Wall => "CANAL_WALL",
        CanalPart::Sleeve => "DURA_SLEEVE",
        CanalPart::Flavum => "CANAL_LF",
    }
}

/// Element type: hybrid for the nearly incompressible tissues (ABAQUS needs it at ν → 0.5).
fn element_type(p: CanalPart) -> &'static str {
    match p {
        CanalPart::Pll | CanalPart::Flavum | CanalPart::L4Ring | CanalPart::Wall => "C3D8",
        _ => "C3D8H",
    }
}

/// Material name of a part.
fn material(p: CanalPart) -> &'static str {
    match p {
        CanalPart::CaudaEquina | CanalPart::Root => "CE",
        CanalPart::Dura | CanalPart::DuraCap | CanalPart::Sleeve => "DURA",
        CanalPart::FatAnterior | CanalPart::FatPosterior => "FAT",
        CanalPart::Pll | CanalPart::Flavum => "CANAL_PLL",
        CanalPart::L4Ring => "L4_BONE",
        CanalPart::Wall => "CANAL_WALL_BONE",
    }
}

/// Every part, in deck order.
pub const PARTS: [CanalPart; 11] = [
    CanalPart::CaudaEquina,
    CanalPart::Root,
    CanalPart::Dura,
    CanalPart::DuraCap,
    CanalPart::Sleeve,
    CanalPart::FatAnterior,
    CanalPart::FatPosterior,
    CanalPart::Pll,
    CanalPart::Flavum,
    CanalPart::L4Ring,
    CanalPart::Wall,
];

/// Name suffixes of a ring's four nodes, by section angle.
pub const RING_ANGLES: [&str; 4] = ["0", "90", "180", "270"];

fn elset(name: &str, ids: impl IntoIterator<Item = u64>) -> Card {
    let mut c = Card::new("ELSET").param("ELSET", name);
    let v: Vec<u64> = ids.into_iter().collect();
    for chunk in v.chunks(16) {
        c.push_line(chunk);
    }
    c
}

fn elastic(name: &str, e: f64, nu: f64) -> [Card; 2] {
    [Card::new("MATERIAL").param("NAME", name), Card::new("ELASTIC").line([num(e), num(nu)])]
}

/// Node set name of one measurement-ring node: `<LEVEL>_<RING>_<ANGLE>` (e.g. `L4_DURA_OUTER_90`).
pub fn ring_node_set(level: &str, ring: &str, angle: &str) -> String {
    format!("{level}_{ring}_{angle}")
}

/// The canal's cards (abaqus dialect), numbering from `base + 1`.
pub fn canal_cards(mesh: &CanalMesh, base: u64) -> CanalCards {
    let id = |i: usize| base + 1 + i as u64;
    let mut out = CanalCards::default();
    let mut nodes = Card::new("NODE").param("NSET", "CANAL_NODES");
    for (i, p) in mesh.nodes.iter().enumerate() {
        nodes.push_line([id(i).to_string(), num(p.x), num(p.y), num(p.z)]);
    }
    out.mesh.push(nodes);
    // The cavity's reference node sits on the centreline, at the middle of the L4 ring.
    let rc = mesh.scd_pair.map(|n| mesh.nodes[n]);
    let c = (rc[0] + rc[1]) / 2.0;
    out.mesh.push(Card::new("NODE").param("NSET", "CSF_REF").line([base.to_string(), num(c.x), num(c.y), num(c.z)]));
    // Only the parts the mesh has (no roots, no wall, no sleeves leave theirs empty): ABAQUS rejects a section
    // on an empty set.
    let present: Vec<CanalPart> = PARTS.into_iter().filter(|p| mesh.parts.contains(p)).collect();
    for &part in &present {
        let mut card = Card::new("ELEMENT").param("TYPE", element_type(part)).param("ELSET", part_name(part));
        for (e, h) in mesh.hexes.iter().enumerate().filter(|(e, _)| mesh.parts[*e] == part) {
            card.push_line(std::iter::once(id(e).to_string()).chain(h.iter().map(|&n| id(n).to_string())));
        }
        out.mesh.push(card);
    }
    // The mechanical segment: the sac and the CE trunk between the L3L4 superior and L4L5 inferior planes.
    let (lo, hi) = mesh.segment_arcs;
    let segment = |p: CanalPart| {
        (0..mesh.hexes.len()).filter(move |&e| mesh.parts[e] == p && (lo..=hi).contains(&mesh.element_arc[e])).map(id)
    };
    out.mesh.push(elset("DURA_SEG", segment(CanalPart::Dura)));
    out.mesh.push(elset("CE_SEG", segment(CanalPart::CaudaEquina)));
    for (level, rings) in [(Level::L4.as_str(), &mesh.l4), (Level::Ivd.as_str(), &mesh.ivd)] {
        for (ring, r) in [("DURA_OUTER", &rings.dura_outer), ("DURA_INNER", &rings.dura_inner), ("CE", &rings.ce)] {
            out.mesh.extend(ring_sets(level, ring, r, base));
        }
    }
    out.mesh.push(nset(CE_AXIS_SET, mesh.ce_axis.iter().map(|&n| id(n))));
    for (set, n) in SCD_SETS.iter().zip(mesh.scd_pair) {
        out.mesh.push(nset(set, [id(n)]));
    }
    let ring_nodes: BTreeSet<usize> =
        mesh.ring_outer.iter().flat_map(|&(e, f)| face_nodes(&mesh.hexes[e], f)).collect();
    out.mesh.push(nset("L4_RING_ON_L4", ring_nodes.iter().map(|&n| id(n))));
    out.on_l4 = ring_nodes.into_iter().collect();
    let ring_all: BTreeSet<u64> = mesh
        .hexes
        .iter()
        .zip(&mesh.parts)
        .filter(|(_, p)| **p == CanalPart::L4Ring)
        .flat_map(|(h, _)| h.iter().map(|&n| id(n)))
        .collect();
    out.mesh.push(nset("L4_RING_NODES", ring_all));
    if mesh.ring_heating.iter().any(|&(_, w)| w != 1.0) {
        out.ring_heating = mesh.ring_heating.iter().map(|&(n, w)| (id(n), w)).collect();
    }

    // The fat on the canal wall: against the L4 ring's inner wall over the ring's height, on the other
    // bones' canal walls elsewhere.
    let at_ring = |&(e, _): &Face| (mesh.ring_span.0..=mesh.ring_span.1).contains(&mesh.element_arc[e]);
    let (fat_ring, fat_bone): (Vec<Face>, Vec<Face>) = mesh.fat_outer.iter().partition(|f| at_ring(f));
    let nodes_of = |faces: &[Face]| -> BTreeSet<usize> {
        faces.iter().flat_map(|&(e, f)| face_nodes(&mesh.hexes[e], f)).collect()
    };
    // The sleeves' ends are held by their vertebrae; the fat beside them shares the nodes of their edges.
    let held: BTreeSet<usize> = mesh.sleeve_ends.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    let fat_nodes: BTreeSet<usize> = nodes_of(&fat_bone).difference(&held).copied().collect();
    let pll_nodes = nodes_of(&mesh.pll_outer);
    out.mesh.push(nset("FAT_ON_BONE_NODES", fat_nodes.iter().map(|&n| id(n))));
    out.mesh.push(nset("CANAL_PLL_ON_BONE_NODES", pll_nodes.iter().map(|&n| id(n))));
    // With the bony wall meshed, the fat slides on it (contact); without, the bones hold it where it lies.
    let walled = !mesh.wall_inner.is_empty();
    out.on_bone =
        if walled { pll_nodes.iter().copied().collect() } else { fat_nodes.union(&pll_nodes).copied().collect() };
    out.on_wall.clone_from(&mesh.wall_nodes);
    for (zone, ends) in &mesh.sleeve_ends {
        match out.on_wall.iter_mut().find(|(z, _)| z == zone) {
            Some((_, v)) => v.extend(ends.iter().copied()),
            None => out.on_wall.push((*zone, ends.clone())),
        }
    }

    let m = &mut out.model;
    m.push(surface("FAT_AT_L4_RING", &fat_ring, base));
    m.push(surface("FAT_ON_BONE", &fat_bone, base));
    for (name, faces) in [
        ("CSF_CAVITY", &mesh.csf_cavity),
        (DURA_CE_PAIR.0, &mesh.ce_surface),
        (DURA_CE_PAIR.1, &mesh.dura_inner),
        ("FAT_OUTER", &mesh.fat_outer),
        ("CANAL_PLL_OUTER", &mesh.pll_outer),
        ("L4_RING_INNER", &mesh.ring_inner),
        ("L4_RING_OUTER", &mesh.ring_outer),
        ("CANAL_WALL_INNER", &mesh.wall_inner),
    ] {
        if faces.is_empty() {
            continue;
        }
        m.push(surface(name, faces, base));
    }
    for &part in &present {
        m.push(Card::new("SOLID SECTION").param("ELSET", part_name(part)).param("MATERIAL", material(part)));
    }
    let nu = NEARLY_INCOMPRESSIBLE_NU;
    m.extend(elastic("DURA", DURA_E, nu));
    m.extend(elastic("CE", CE_E, nu));
    m.extend(elastic("FAT", FAT_E, nu));
    m.push(Card::new("MATERIAL").param("NAME", "CANAL_PLL"));
    m.push(
        Card::new("HYPERELASTIC")
            .flag("OGDEN")
            .param("N", 3)
            .line(PLL_OGDEN[..8].iter().map(|v| num(*v)))
            .line([num(PLL_OGDEN[8])]),
    );
    m.extend(elastic("CANAL_WALL_BONE", super::BONE_E_MPA, super::BONE_NU));
    m.extend(elastic("L4_BONE", super::BONE_E_MPA, super::BONE_NU));
    m.push(Card::new("EXPANSION").param("ZERO", "0.").line([num(super::BONE_ALPHA)]));
    m.push(Card::new("INITIAL CONDITIONS").param("TYPE", "TEMPERATURE").line(["L4_RING_NODES", "0."]));
    m.push(Card::new("FLUID BEHAVIOR").param("NAME", "CSF_FLUID"));
    m.push(Card::new("FLUID DENSITY").line([num(CSF_DENSITY)]));
    m.push(
        Card::new("FLUID CAVITY")
            .param("NAME", crate::tissue::disc::nucleus::CSF_CAVITY)
            .param("REF NODE", "CSF_REF")
            .param("SURFACE", "CSF_CAVITY")
            .param("BEHAVIOR", "CSF_FLUID"),
    );
    let mut pairs = vec![
        ("DURA_CE", DURA_CE_PENALTY, DURA_CE_PAIR.0, DURA_CE_PAIR.1),
        ("CANAL_BONE", BONE_PENALTY, "FAT_AT_L4_RING", "L4_RING_INNER"),
    ];
    if walled {
        pairs.push(("CANAL_WALL", BONE_PENALTY, "FAT_ON_BONE", "CANAL_WALL_INNER"));
    }
    for (interaction, penalty, slave, master) in pairs {
        m.push(Card::new("SURFACE INTERACTION").param("NAME", interaction));
        m.push(Card::new("SURFACE BEHAVIOR").param("PRESSURE-OVERCLOSURE", "LINEAR").line([num(penalty)]));
        m.push(
            Card::new("CONTACT PAIR")
                .param("INTERACTION", interaction)
                .param("TYPE", "NODE TO SURFACE")
                .line([slave, master]),
        );
    }
    out.step1.push(Card::new("BOUNDARY").line([
        "CSF_REF".to_string(),
        "8".into(),
        "8".into(),
        num(super::CSF_PRESSURE_MPA),
    ]));
    out
}

fn ring_sets(level: &str, ring: &str, r: &NodeRing, base: u64) -> Vec<Card> {
    r.nodes.iter().zip(RING_ANGLES).map(|(&n, a)| nset(&ring_node_set(level, ring, a), [base + 1 + n as u64])).collect()
}
