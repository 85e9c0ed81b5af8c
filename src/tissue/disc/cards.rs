//! The disc's deck cards in both dialects: mesh, sets, surfaces, orientation, materials (table
//! 3.2), ties, contact, the nucleus (fluid cavity or solid surrogate) and its step cards.

use super::energy::AfParams;
use super::mesh::{DiscMesh, Face, Part};
use super::DiscModel;
use crate::anatomy::Segment;
use crate::inp::writer::num;
use crate::inp::{Card, Dialect};
use nalgebra::Vector3;
use std::collections::BTreeSet;

pub use super::swelling::{swelling_strain, CCX_SWELLING_CALIBRATION};

/// Endplates (Jaradat 2022, table 3.2): E (MPa), ν.
pub const ENDPLATE_E_NU: (f64, f64) = (23.8, 0.4);
/// ALL, Ogden N=3: μ1, α1, μ2, α2, μ3, α3, D1, D2, D3.
pub const ALL_OGDEN: [f64; 9] = [0.177, -3.080, 0.627, -13.86, -0.357, -6.8, 1.0, 1.0, 1.0];
/// PLL, Ogden N=3: μ1, α1, μ2, α2, μ3, α3, D1, D2, D3.
pub const PLL_OGDEN: [f64; 9] = [0.159, -1.126, 0.770, -18.54, -0.390, -9.6, 1.0, 1.0, 1.0];
/// Nucleus fluid density: 0.001 g/mm³ in tonne/mm³.
pub const NP_DENSITY: f64 = 1.0e-9;
/// Fibre angle from the circumferential direction (degrees).
pub const FIBRE_ANGLE_DEG: f64 = 30.0;
/// calculix dialect, annulus neo-Hooke C10 (MPa). Not the Yeoh C10 = 0.0146: with it ccx's annulus
/// loses stability at ≈ −9° of trunk flexion and `umat_elastic_fiber` stops the run ("fiber extension
/// is too large", measured on the default deck with and without the nucleus, even with 0.05 s
/// increments). 0.1 MPa is the Yeoh slope W′(Ī1) at Ī1 = 4 (0.0146 − 2·0.0189 + 3·0.041 = 0.0998).
pub const CCX_AF_C10: f64 = 0.1;
/// calculix dialect, annulus D1 (MPa⁻¹): K = 2/D1 ≈ 29 MPa.
pub const CCX_AF_D1: f64 = 0.0685;
/// calculix dialect, nucleus surrogate: neo-Hooke C10 (MPa), small so it behaves like a fluid.
pub const CCX_NP_C10: f64 = 0.01;
/// calculix dialect, nucleus surrogate D1 (MPa⁻¹): bulk modulus 2/D1 = 20 MPa, K/μ = 1000 (ν ≈ 0.4995).
/// With K/μ = 10⁴ ccx stalled at −8° of trunk flexion ("increment size smaller than minimum", measured).
pub const CCX_NP_D1: f64 = 0.1;
/// calculix dialect, nucleus surrogate expansion coefficient (per unit temperature): the step-1
/// temperature change is then the nucleus's free linear swelling strain.
pub const CCX_NP_ALPHA: f64 = 1.0;
/// Contact pressure-overclosure slope (MPa/mm) and tension at large clearance (MPa) of ccx's LINEAR
/// law: 10 MPa/mm is ≈ 10× the soft tissues' moduli over a 1 mm element; σ∞ ≈ 0.2 % of the nucleus pressure.
pub const CCX_CONTACT_LINEAR: (f64, f64) = (10.0, 1.0e-3);
/// Tie position tolerance (mm): the parametric vertebral bodies are faceted coarser than the disc.
pub const TIE_TOLERANCE: f64 = 1.0;

/// How a vertebra surface the disc attaches to is named in the deck.
#[derive(Debug, Clone, PartialEq)]
pub enum Master {
    /// Element faces (element number, face id) of a parametric body.
    Faces(Vec<(u64, u8)>),
    /// All free faces of an element set (a preliminary mesh).
    Elset(String),
}

/// The vertebra surfaces facing the disc.
#[derive(Debug, Clone, PartialEq)]
pub struct Masters {
    /// L5 superior face, L5 side, L4 inferior face, L4 side.
    pub l5_top: Master,
    /// L5 lateral surface (PLL contact, ALL tie).
    pub l5_side: Master,
    /// L4 inferior face.
    pub l4_bottom: Master,
    /// L4 lateral surface.
    pub l4_side: Master,
}

/// Everything the translator inserts for the disc.
#[derive(Debug, Clone, Default)]
pub struct DiscCards {
    /// Nodes, elements and node sets: before the vertebrae (their rigid-body sets may name them).
    pub mesh: Vec<Card>,
    /// Surfaces, orientation, sections, materials, ties, contact, cavity: after the vertebrae.
    pub model: Vec<Card>,
    /// Node sets to add to each vertebra's rigid body (calculix dialect).
    pub rigid_nsets: Vec<(Segment, String)>,
    /// Cards of the initial-configuration step.
    pub step1: Vec<Card>,
    /// Cards of the motion step (after the boundary conditions).
    pub step2: Vec<Card>,
    /// Whether step 2 must start with `*BOUNDARY, OP=NEW` (to release the cavity pressure).
    pub release_in_step2: bool,
}

fn part_name(p: Part) -> &'static str {
    match p {
        Part::EndplateInf => "EP_INF",
        Part::EndplateSup => "EP_SUP",
        Part::Annulus => "AF",
        Part::Nucleus => "NP",
        Part::All => "ALL",
        Part::Pll => "PLL",
    }
}

fn element_type(p: Part, dialect: Dialect) -> &'static str {
    match (dialect, p) {
        // The swelling nucleus: reduced integration does not lock (measured with ccx 2.20, sphere test
        // 1.2956 against 1.3), and C3D8I's incompatible modes over-stretched the annulus fibres in the
        // first iterations of the swelling (`umat_elastic_fiber` abort, measured with 0.1 and 0.01 s).
        (Dialect::Calculix, Part::Nucleus) => "C3D8R",
        // ccx's C3D8 locks volumetrically (measured with ccx 2.20, KD-C116): incompatible modes elsewhere.
        (Dialect::Calculix, _) => "C3D8I",
        // TYPE=INCOMPRESSIBLE needs hybrid elements.
        (Dialect::Abaqus, Part::Annulus) => "C3D8H",
        (Dialect::Abaqus, _) => "C3D8",
    }
}

/// An element-face surface, numbering elements from `base + 1`.
pub(crate) fn surface(name: &str, faces: &[Face], base: u64) -> Card {
    let mut c = Card::new("SURFACE").param("NAME", name).param("TYPE", "ELEMENT");
    for &(e, f) in faces {
        c.push_line([(base + 1 + e as u64).to_string(), format!("S{f}")]);
    }
    c
}

fn master_surface(name: &str, m: &Master) -> Card {
    let mut c = Card::new("SURFACE").param("NAME", name).param("TYPE", "ELEMENT");
    match m {
        Master::Faces(f) => {
            for (e, id) in f {
                c.push_line([e.to_string(), format!("S{id}")]);
            }
        }
        Master::Elset(s) => c.push_line([s.as_str()]),
    }
    c
}

/// A node set, sixteen labels a line.
pub(crate) fn nset(name: &str, ids: impl IntoIterator<Item = u64>) -> Card {
    let mut c = Card::new("NSET").param("NSET", name);
    let v: Vec<u64> = ids.into_iter().collect();
    for chunk in v.chunks(16) {
        c.push_line(chunk);
    }
    c
}

fn face_node_ids(mesh: &DiscMesh, faces: &[Face], base: u64) -> BTreeSet<u64> {
    faces.iter().flat_map(|&(e, f)| super::mesh::face_nodes(&mesh.hexes[e], f)).map(|i| base + 1 + i as u64).collect()
}

fn ogden(name: &str, c: &[f64; 9]) -> Vec<Card> {
    vec![
        Card::new("MATERIAL").param("NAME", name),
        Card::new("HYPERELASTIC").flag("OGDEN").param("N", 3).line(c[..8].iter().map(|v| num(*v))).line([num(c[8])]),
    ]
}

/// The disc's cards for `dialect`, numbering nodes and elements from `base + 1` (the abaqus cavity
/// reference node is `base`).
pub fn disc_cards(model: &DiscModel, dialect: Dialect, base: u64, masters: &Masters) -> DiscCards {
    instance_cards(model, dialect, base, masters, &Instance::default())
}

/// How one of several discs in a deck is written.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// Prefix of every set, surface, material, orientation, constraint and cavity name (`L3L4_`), so discs
    /// at several levels share a deck.
    pub prefix: String,
    /// Whether the disc's own PLL is meshed (the canal deck has its own).
    pub pll: bool,
    /// Whether the nucleus is a fluid cavity (abaqus dialect); without it the caller loads `NP_CAVITY`.
    pub cavity: bool,
}

impl Default for Instance {
    /// The lone L4L5 disc: no prefix, with its PLL.
    fn default() -> Self {
        Instance { prefix: String::new(), pll: true, cavity: true }
    }
}

/// [`disc_cards`] for one disc among several: its names prefixed, its PLL and its fluid cavity optional.
pub fn instance_cards(model: &DiscModel, dialect: Dialect, base: u64, masters: &Masters, inst: &Instance) -> DiscCards {
    let n = |name: &str| format!("{}{name}", inst.prefix);
    let ccx = dialect == Dialect::Calculix;
    let mesh = &model.mesh;
    let id = |i: usize| base + 1 + i as u64;
    let written = |p: Part| (ccx || p != Part::Nucleus) && (inst.pll || p != Part::Pll);
    let mut out = DiscCards { release_in_step2: !ccx, ..Default::default() };

    // Mesh.
    let used: BTreeSet<usize> =
        mesh.hexes.iter().zip(&mesh.parts).filter(|(_, p)| written(**p)).flat_map(|(h, _)| h.iter().copied()).collect();
    let mut nodes = Card::new("NODE").param("NSET", n("DISC_NODES"));
    for &i in &used {
        let p = mesh.nodes[i];
        nodes.push_line([id(i).to_string(), num(p.x), num(p.y), num(p.z)]);
    }
    out.mesh.push(nodes);
    for part in [Part::EndplateInf, Part::EndplateSup, Part::Annulus, Part::Nucleus, Part::All, Part::Pll] {
        if !written(part) {
            continue;
        }
        let mut c = Card::new("ELEMENT").param("TYPE", element_type(part, dialect)).param("ELSET", n(part_name(part)));
        for (e, h) in mesh.hexes.iter().enumerate().filter(|(e, _)| mesh.parts[*e] == part) {
            c.push_line(std::iter::once(id(e).to_string()).chain(h.iter().map(|&n| id(n).to_string())));
        }
        out.mesh.push(c);
    }
    let on_l5: Vec<Face> = mesh.on_l5.iter().chain(&mesh.all_bone.0).copied().collect();
    let on_l4: Vec<Face> = mesh.on_l4.iter().chain(&mesh.all_bone.1).copied().collect();
    if ccx {
        // ccx: the tissue nodes on the bone move with the rigid bodies exactly (no tie needed).
        out.mesh.push(nset(&n("DISC_ON_L5"), face_node_ids(mesh, &on_l5, base)));
        out.mesh.push(nset(&n("DISC_ON_L4"), face_node_ids(mesh, &on_l4, base)));
        out.rigid_nsets = vec![(Segment::L5, n("DISC_ON_L5")), (Segment::L4, n("DISC_ON_L4"))];
        let np = mesh.hexes.iter().zip(&mesh.parts).filter(|(_, p)| **p == Part::Nucleus);
        out.mesh.push(nset(&n("NP_NODES"), np.flat_map(|(h, _)| h.iter().map(|&n| id(n))).collect::<BTreeSet<_>>()));
    } else if inst.cavity {
        let (c, _) = mesh.axis;
        out.mesh.push(Card::new("NODE").param("NSET", n("NP_REF")).line([
            base.to_string(),
            num(c.x),
            num(c.y),
            num(c.z),
        ]));
    }

    // Surfaces.
    let m = &mut out.model;
    m.push(surface(&n("DISC_OUTER"), &mesh.outer, base));
    m.push(surface(&n("ALL_DISC"), &mesh.all_disc, base));
    if inst.pll {
        m.push(surface(&n("PLL_DISC"), &mesh.pll_disc, base));
        m.push(surface(&n("PLL_ON_L5"), &mesh.pll_bone.0, base));
        m.push(surface(&n("PLL_ON_L4"), &mesh.pll_bone.1, base));
    }
    m.push(master_surface(&n("L5_SIDE"), &masters.l5_side));
    m.push(master_surface(&n("L4_SIDE"), &masters.l4_side));
    if !ccx {
        m.push(surface(&n("NP_CAVITY"), &mesh.cavity, base));
        m.push(surface(&n("EP_ON_L5"), &mesh.on_l5, base));
        m.push(surface(&n("EP_ON_L4"), &mesh.on_l4, base));
        m.push(surface(&n("ALL_ON_L5"), &mesh.all_bone.0, base));
        m.push(surface(&n("ALL_ON_L4"), &mesh.all_bone.1, base));
        m.push(master_surface(&n("L5_TOP"), &masters.l5_top));
        m.push(master_surface(&n("L4_BOTTOM"), &masters.l4_bottom));
    }

    // Annulus orientation: cylindrical about the disc axis (1 radial, 2 circumferential, 3 axial).
    let (c, ax) = mesh.axis;
    let a: Vector3<f64> = c - ax * 10.0;
    let b: Vector3<f64> = c + ax * 10.0;
    let mut o = Card::new("ORIENTATION").param("NAME", n("AF_CYL")).param("SYSTEM", "CYLINDRICAL");
    if !ccx {
        o = o.param("LOCAL DIRECTIONS", 2);
    }
    o.push_line([a.x, a.y, a.z, b.x, b.y, b.z].map(num));
    let (cs, sn) = (FIBRE_ANGLE_DEG.to_radians().cos(), FIBRE_ANGLE_DEG.to_radians().sin());
    if !ccx {
        // ABAQUS wants the rotation line before the local directions; ccx rejects it (b6).
        o.push_line(["3", "0."]);
        o.push_line([num(0.0), num(cs), num(sn)]);
        o.push_line([num(0.0), num(cs), num(-sn)]);
    }
    m.push(o);

    // Sections and materials.
    let af_mat = n(if ccx { "ELASTIC_FIBER_AF" } else { "AF" });
    m.push(
        Card::new("SOLID SECTION").param("ELSET", n("AF")).param("MATERIAL", af_mat).param("ORIENTATION", n("AF_CYL")),
    );
    let sections = [("EP_INF", "EP"), ("EP_SUP", "EP"), ("ALL", "ALL"), ("PLL", "PLL")];
    for (set, mat) in sections.into_iter().filter(|(set, _)| inst.pll || *set != "PLL") {
        m.push(Card::new("SOLID SECTION").param("ELSET", n(set)).param("MATERIAL", n(mat)));
    }
    m.push(Card::new("MATERIAL").param("NAME", n("EP")));
    m.push(Card::new("ELASTIC").line([num(ENDPLATE_E_NU.0), num(ENDPLATE_E_NU.1)]));
    m.extend(ogden(&n("ALL"), &ALL_OGDEN));
    if inst.pll {
        m.extend(ogden(&n("PLL"), &PLL_OGDEN));
    }
    m.extend(annulus_material(&model.af, dialect, &inst.prefix));
    if ccx {
        m.push(Card::new("SOLID SECTION").param("ELSET", "NP").param("MATERIAL", "NP"));
        m.push(Card::new("MATERIAL").param("NAME", "NP"));
        m.push(Card::new("HYPERELASTIC").flag("NEO HOOKE").line([num(CCX_NP_C10), num(CCX_NP_D1)]));
        m.push(Card::new("EXPANSION").param("ZERO", "0.").line([num(CCX_NP_ALPHA)]));
    }

    // Constraints and contact.
    let tie = |name: &str, slave: &str, master: &str| {
        let t = Card::new("TIE").param("NAME", n(name)).param("POSITION TOLERANCE", num(TIE_TOLERANCE));
        // ccx warns on TYPE (c3b); ABAQUS's SURFACE TO SURFACE is its Standard default anyway.
        t.param("ADJUST", "NO").line([n(slave), n(master)])
    };
    if !ccx {
        m.push(tie("EP_L5", "EP_ON_L5", "L5_TOP"));
        m.push(tie("EP_L4", "EP_ON_L4", "L4_BOTTOM"));
        m.push(tie("ALL_L5", "ALL_ON_L5", "L5_SIDE"));
        m.push(tie("ALL_L4", "ALL_ON_L4", "L4_SIDE"));
    }
    if inst.pll {
        m.push(tie("PLL_DISC", "PLL_DISC", "DISC_OUTER"));
    }
    m.push(Card::new("SURFACE INTERACTION").param("NAME", n("FRICTIONLESS")));
    // Frictionless = no *FRICTION card (ccx rejects `*FRICTION` / `0.`, c4b).
    if ccx {
        // ccx reduces HARD to a linear penalty anyway (c4a); say which one.
        let (k, sigma) = CCX_CONTACT_LINEAR;
        m.push(Card::new("SURFACE BEHAVIOR").param("PRESSURE-OVERCLOSURE", "LINEAR").line([num(k), num(sigma)]));
    } else {
        m.push(Card::new("SURFACE BEHAVIOR").param("PRESSURE-OVERCLOSURE", "HARD"));
    }
    // ccx 2.20's SURFACE TO SURFACE stops with "*ERROR in add_sm_st: coefficient should be 0" on these
    // pairs, either way round (measured); NODE TO SURFACE runs.
    let kind = if ccx { "NODE TO SURFACE" } else { "SURFACE TO SURFACE" };
    let pair = |slave: &str, master: &str| {
        Card::new("CONTACT PAIR")
            .param("INTERACTION", n("FRICTIONLESS"))
            .param("TYPE", kind)
            .line([n(slave), n(master)])
    };
    m.push(pair("ALL_DISC", "DISC_OUTER"));
    let pll_ends = [("PLL_ON_L5", "L5_SIDE"), ("PLL_ON_L4", "L4_SIDE")];
    for (slave, master) in pll_ends.into_iter().filter(|_| inst.pll) {
        // The PLL's ends slide little over their vertebrae. With pairing redone every iteration a PLL node
        // at a facet edge of the coarse vertebral body flips in and out of contact until ccx's increment
        // falls below the minimum (−25° of DJR flexion on the default disc, measured); SMALL SLIDING pairs
        // once per increment.
        let c = pair(slave, master);
        m.push(if ccx { c.flag("SMALL SLIDING") } else { c });
    }

    // Nucleus.
    let p0 = model.pressure_mpa;
    if ccx {
        // ccx 2.20 ignores *INITIAL CONDITIONS, TYPE=STRESS on *HYPERELASTIC materials (measured), and a
        // linear-elastic nucleus that takes it is unbalanced at once and aborts. So the nucleus swells
        // thermally over step 1, by the strain that ccx's confinement turns into p0; the temperature
        // stays in step 2, so the nucleus keeps its swelling and its pressure follows.
        m.push(Card::new("INITIAL CONDITIONS").param("TYPE", "TEMPERATURE").line([n("DISC_NODES"), "0.".into()]));
        let dt = swelling_strain(p0) / CCX_NP_ALPHA;
        out.step1.push(Card::new("TEMPERATURE").line([n("NP_NODES"), num(dt)]));
        for s in [&mut out.step1, &mut out.step2] {
            s.push(Card::new("EL PRINT").param("ELSET", n("NP")).line(["S"]));
        }
    } else if inst.cavity {
        m.push(Card::new("FLUID BEHAVIOR").param("NAME", n("NP_FLUID")));
        m.push(Card::new("FLUID DENSITY").line([num(NP_DENSITY)]));
        m.push(
            Card::new("FLUID CAVITY")
                .param("NAME", n("NP"))
                .param("REF NODE", n("NP_REF"))
                .param("SURFACE", n("NP_CAVITY"))
                .param("BEHAVIOR", n("NP_FLUID")),
        );
        out.step1.push(Card::new("BOUNDARY").line([n("NP_REF"), "8".into(), "8".into(), num(p0)]));
        for s in [&mut out.step1, &mut out.step2] {
            s.push(Card::new("OUTPUT").flag("HISTORY").param("FREQUENCY", 1));
            s.push(Card::new("NODE OUTPUT").param("NSET", n("NP_REF")).line(["PCAV", "CVOL"]));
        }
    }
    out
}

/// The annulus material: `*ANISOTROPIC HYPERELASTIC, USER` (abaqus) or ccx's `ELASTIC_FIBER`.
fn annulus_material(af: &AfParams, dialect: Dialect, prefix: &str) -> Vec<Card> {
    if dialect == Dialect::Abaqus {
        let props = af.props();
        return vec![
            Card::new("MATERIAL").param("NAME", format!("{prefix}AF")),
            Card::new("ANISOTROPIC HYPERELASTIC")
                .flag("USER")
                .param("FORMULATION", "INVARIANT")
                .param("TYPE", "INCOMPRESSIBLE")
                .param("LOCAL DIRECTIONS", 2)
                .param("PROPERTIES", props.len())
                .line(props.map(num)),
        ];
    }
    // ELASTIC_FIBER constants: C10, D1, then per fibre (n1, n2, k1, k2) with n3 = +sqrt(1−n1²−n2²)
    // in the cylindrical frame; the second family's (0, −cos30, +sin30) is the same line as
    // (0, cos30, −sin30). k1 = 2·a3 and k2 = b3 map the dissertation's fibre energy exactly.
    let cs = FIBRE_ANGLE_DEG.to_radians().cos();
    let (k1, k2) = (2.0 * af.a3, af.b3);
    let c = [CCX_AF_C10, CCX_AF_D1, 0.0, cs, k1, k2, 0.0, -cs, k1, k2];
    vec![
        Card::new("MATERIAL").param("NAME", format!("{prefix}ELASTIC_FIBER_AF")),
        Card::new("USER MATERIAL")
            .param("CONSTANTS", c.len())
            .line(c[..8].iter().map(|v| num(*v)))
            .line(c[8..].iter().map(|v| num(*v))),
    ]
}
