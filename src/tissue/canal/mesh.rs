//! The canal's structured hexahedral mesh (canal-model §2-3; docs/theory/canal.md): an O-grid section swept
//! along the centreline. Every station has the same section template — the cauda equina's core square and its
//! rings out to r = 2 mm, the dura from 2.75 to 3.25 mm, the fat out to the canal boundary, the PLL on the
//! anterior boundary — and the elements between two stations say which tissue the slice is: the 0.5 mm end
//! caps fill the whole disc of the sac (CSF gap included), the tube between them leaves the CSF gap empty (it
//! is the fluid cavity). The deformable L4 foramen ring lines the boundary around L4 on its own nodes.
//!
//! Interfaces the specification ties share nodes (a tie on coincident nodes with no adjustment): dura-fat,
//! fat-PLL, the two fat layers, the CE ends and the caps. Contact interfaces (dura-CE, fat-bone, PLL-bone)
//! keep their own nodes.

use super::geometry::{Canal, SectionFrame};
use crate::tissue::disc::mesh::face_nodes;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// CE radius (mm).
const CE_R: f64 = super::CE_DIAMETER_MM / 2.0;
/// Dura outer radius (mm).
const DURA_OUT: f64 = super::DURA_OD_MM / 2.0;
/// Dura inner radius (mm).
const DURA_IN: f64 = DURA_OUT - super::DURA_WALL_MM;
/// End cap thickness (mm; choice).
pub const CAP_MM: f64 = 0.5;
/// Axial length and width of a nerve root's passage through the CSF (mm; choice: the CE root's diameter).
pub const ROOT_MM: f64 = 2.0;
/// Thickness of the rigid bony canal wall (mm; choice: only its inner face matters, it is rigid).
pub const WALL_MM: f64 = 1.0;
/// Where a root leaves the sac between two canal centres, as a fraction of the way down (choice: the upper
/// third of the disc below the vertebra, canal-model §2.1).
pub const ROOT_FRACTION: f64 = 0.4;
/// Half-size of the CE's core square as a fraction of its radius: near 0.5 keeps the corner elements of
/// the transition rings close to square.
const CORE_FRACTION: f64 = 0.45;

/// Mesh density and the sizes of the parts the specification leaves open (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanalMeshOptions {
    /// Elements per quarter of the circumference (even: the section's axes are node lines).
    pub quadrant: usize,
    /// Radial layers from the CE's core square to its surface.
    pub ce_layers: usize,
    /// Radial layers through the dura wall.
    pub dura_layers: usize,
    /// Radial layers of fat from the dura to the canal boundary.
    pub fat_layers: usize,
    /// Radial layers through the L4 foramen ring.
    pub ring_layers: usize,
    /// Axial element length outside the mechanical segment.
    pub axial_mm: f64,
    /// Axial element length over the L3L4-L4L5 segment.
    pub segment_axial_mm: f64,
    /// PLL width on the posterior bodies (choice, 10 mm).
    pub pll_width_mm: f64,
    /// PLL thickness (seed, 1 mm).
    pub pll_thickness_mm: f64,
    /// Radial width of the L4 foramen ring (choice, 4 mm).
    pub ring_width_mm: f64,
    /// Height of the ring (choice: the L4 pedicle height, `ring::FORAMEN_HEIGHT_MM`; docs/theory/canal.md).
    pub ring_height_mm: f64,
    /// Where the ring is heated in the stenosis step.
    pub ring_heating: super::ring::Heating,
    /// Axial length of each nerve root's passage through the CSF (choice: the CE root's 2 mm diameter; 0 = no
    /// roots).
    pub root_mm: f64,
    /// Thickness of the bony canal wall outside the L4 ring, one layer on each bone's rigid body (choice; 0 = no
    /// wall: the fat is then held where it lies).
    pub wall_mm: f64,
    /// Each root's sleeve across the fat to the canal wall, held there by its vertebra (off by default: with it
    /// the coarse grade-1 flexion stalls at −0.4°, docs/theory/canal.md).
    pub root_sleeves: bool,
    /// The ligamentum flavum: the bony wall's posterior arc over each interlaminar gap made of ligament, held by
    /// the bones above and below only over its attachments (needs the wall; canal-model §2.1, §5.1).
    pub flavum: bool,
    /// The flavum's attachment: how far it overlaps onto each lamina beyond the gap (seed: 2 mm).
    pub flavum_overlap_mm: f64,
    /// The flavum's half-width round the canal, from the posterior midline (choice: 80°).
    pub flavum_half_angle_deg: f64,
    /// Stations at each disc's ends and middle (where the endplate planes cut the centreline), so the PLL over a
    /// disc has nodes of its own to tie to the annulus.
    pub disc_stations: bool,
}

impl Default for CanalMeshOptions {
    fn default() -> Self {
        CanalMeshOptions {
            quadrant: 4,
            ce_layers: 2,
            dura_layers: 1,
            fat_layers: 2,
            ring_layers: 2,
            axial_mm: 2.0,
            segment_axial_mm: 1.0,
            pll_width_mm: 10.0,
            pll_thickness_mm: 1.0,
            ring_width_mm: super::RING_WIDTH_MM,
            ring_height_mm: super::ring::FORAMEN_HEIGHT_MM,
            ring_heating: super::ring::Heating::default(),
            root_mm: ROOT_MM,
            wall_mm: WALL_MM,
            root_sleeves: false,
            flavum: false,
            flavum_overlap_mm: 2.0,
            flavum_half_angle_deg: 80.0,
            disc_stations: false,
        }
    }
}

impl CanalMeshOptions {
    /// The coarse mesh of the tests and first looks: 16 elements round, 10 mm stations (5 mm over the
    /// segment), one radial layer per part.
    pub fn coarse() -> Self {
        CanalMeshOptions {
            quadrant: 4,
            ce_layers: 1,
            fat_layers: 1,
            ring_layers: 1,
            axial_mm: 10.0,
            segment_axial_mm: 5.0,
            ..CanalMeshOptions::default()
        }
    }

    /// The options refined by an integer factor (sizes divided, layer counts multiplied).
    pub fn refined(&self, factor: usize) -> Self {
        let f = factor.max(1);
        CanalMeshOptions {
            quadrant: self.quadrant * f,
            ce_layers: self.ce_layers * f,
            dura_layers: self.dura_layers * f,
            fat_layers: self.fat_layers * f,
            ring_layers: self.ring_layers * f,
            axial_mm: self.axial_mm / f as f64,
            segment_axial_mm: self.segment_axial_mm / f as f64,
            ..*self
        }
    }
}

/// Tissue of a canal element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CanalPart {
    /// Cauda equina trunk.
    CaudaEquina,
    /// Dural sac wall.
    Dura,
    /// The sac's end caps (dura material).
    DuraCap,
    /// Epidural fat anterior to the dura's coronal mid-plane.
    FatAnterior,
    /// Epidural fat posterior to it.
    FatPosterior,
    /// Posterior longitudinal ligament.
    Pll,
    /// The deformable L4 foramen ring (bone).
    L4Ring,
    /// A nerve root's passage through the CSF, joining the CE to the dura (CE material).
    Root,
    /// The bony canal wall of one bone outside the L4 ring (rigid with it).
    Wall,
    /// A nerve root's sleeve across the epidural fat, from the dura to the canal wall, where its vertebra holds
    /// it (dura material).
    Sleeve,
    /// The ligamentum flavum: the wall's posterior arc over an interlaminar gap, held by the bones only over its
    /// attachments.
    Flavum,
}

/// An element face: element index and ABAQUS C3D8 face id (1-6).
pub type Face = (usize, u8);

/// Named node rings at a measurement level: the four nodes at θ = 0°, 90°, 180°, 270°.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeRing {
    /// Node indices at 0° (anterior), 90°, 180° (posterior), 270°.
    pub nodes: [usize; 4],
}

/// The measurement node rings of one level.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LevelRings {
    /// Arc length of the level (mm).
    pub arc: f64,
    /// Dura outer surface.
    pub dura_outer: NodeRing,
    /// Dura inner surface.
    pub dura_inner: NodeRing,
    /// CE surface.
    pub ce: NodeRing,
}

/// The canal mesh in global coordinates (mm), C3D8 connectivity with positive Jacobians.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CanalMesh {
    /// Node coordinates (mm).
    pub nodes: Vec<Vector3<f64>>,
    /// Eight 0-based node indices per element.
    pub hexes: Vec<[usize; 8]>,
    /// Tissue of each element.
    pub parts: Vec<CanalPart>,
    /// Arc length of each element's centroid along the centreline (mm).
    pub element_arc: Vec<f64>,
    /// CSF cavity boundary: dura inner wall, CE surface, the caps' inner faces over the gap (normals into the
    /// cavity).
    pub csf_cavity: Vec<Face>,
    /// CE surface (the dura-CE contact slave).
    pub ce_surface: Vec<Face>,
    /// Dura inner surface (the dura-CE contact master).
    pub dura_inner: Vec<Face>,
    /// Fat faces on the canal boundary (fat-bone contact slave).
    pub fat_outer: Vec<Face>,
    /// PLL faces on the posterior bodies (PLL-vertebra contact slave).
    pub pll_outer: Vec<Face>,
    /// L4 ring inner wall (fat-bone contact master at L4).
    pub ring_inner: Vec<Face>,
    /// L4 ring outer wall (on L4's rigid body).
    pub ring_outer: Vec<Face>,
    /// Arc length of each nerve root's exit, L1 … L5 (mm).
    pub root_arcs: Vec<f64>,
    /// The bony canal wall's inner faces (the fat-bone contact master).
    pub wall_inner: Vec<Face>,
    /// Nodes of each bone's wall, by the bone's index in the canal's centres (L1 … sacrum).
    pub wall_nodes: Vec<(usize, Vec<usize>)>,
    /// The root sleeves' ends on the canal boundary, by the index of the vertebra that holds them (the one above
    /// the root's exit, canal-model §5.2).
    pub sleeve_ends: Vec<(usize, Vec<usize>)>,
    /// Measurement rings at the L4 foramen plane.
    pub l4: LevelRings,
    /// Measurement rings at the L4L5 mid-disc plane.
    pub ivd: LevelRings,
    /// The L4 ring's inner-wall nodes at θ = 0° and 180° on the L4 plane (the SCD pair).
    pub scd_pair: [usize; 2],
    /// Arc lengths of the mesh's stations (mm).
    pub stations: Vec<f64>,
    /// Arc lengths of the mechanical segment, L3L4 superior to L4L5 inferior plane (mm).
    pub segment_arcs: (f64, f64),
    /// Arc lengths of the L4 ring's cranial and caudal faces (mm).
    pub ring_span: (f64, f64),
    /// Each L4 ring node and its share of the grade temperature (`ring::Heating::weight`).
    pub ring_heating: Vec<(usize, f64)>,
    /// The cauda equina's axis, cap to cap: its centre node at each station, in order along the canal.
    pub ce_axis: Vec<usize>,
}

/// Where a section-template node lies.
#[derive(Debug, Clone, Copy)]
struct Slot {
    u: f64,
    v: f64,
}

/// The section template: node slots and the index of each ring.
struct Template {
    slots: Vec<Slot>,
    q: usize,
    nc: usize,
    /// First slot of each ring after the core; ring r holds nc slots.
    rings: Vec<usize>,
    ce_rings: usize,
    dura_rings: usize,
    fat_rings: usize,
    /// PLL outer ring's slots (only the sector's nodes are ever used).
    pll_ring: usize,
    pll_sector: Vec<bool>,
}

impl Template {
    fn build(canal: &Canal, o: &CanalMeshOptions) -> Template {
        let q = o.quadrant.max(2) & !1;
        let nc = 4 * q;
        let theta = |j: usize| 2.0 * PI * j as f64 / nc as f64;
        let h = CORE_FRACTION * CE_R;
        let mut slots = Vec::new();
        for a in 0..=q {
            for b in 0..=q {
                let (u, v) = slots_uv(h, q, a, b);
                slots.push(Slot { u, v });
            }
        }
        let square = |j: usize| {
            let (a, b) = square_grid(q, j);
            slots_uv(h, q, a, b)
        };
        let mut rings = Vec::new();
        let mut ring = |slots: &mut Vec<Slot>, f: &dyn Fn(usize) -> (f64, f64)| {
            rings.push(slots.len());
            for j in 0..nc {
                let (u, v) = f(j);
                slots.push(Slot { u, v });
            }
        };
        let ce_rings = o.ce_layers.max(1);
        for i in 1..=ce_rings {
            let f = i as f64 / ce_rings as f64;
            ring(&mut slots, &|j| {
                let (su, sv) = square(j);
                let (cu, cv) = (CE_R * theta(j).cos(), CE_R * theta(j).sin());
                (su + (cu - su) * f, sv + (cv - sv) * f)
            });
        }
        let dura_rings = o.dura_layers.max(1) + 1;
        for i in 0..dura_rings {
            let r = DURA_IN + (DURA_OUT - DURA_IN) * i as f64 / (dura_rings - 1) as f64;
            ring(&mut slots, &|j| (r * theta(j).cos(), r * theta(j).sin()));
        }
        let rb = |j: usize| canal.shape.boundary_radius(theta(j));
        let pll_sector: Vec<bool> = (0..nc)
            .map(|j| {
                let (r, t) = (rb(j), theta(j));
                t.cos() > 0.0 && (r * t.sin()).abs() <= o.pll_width_mm / 2.0 + 1e-9
            })
            .collect();
        let fat_outer = |j: usize| if pll_sector[j] { rb(j) - o.pll_thickness_mm } else { rb(j) };
        let fat_rings = o.fat_layers.max(1);
        for i in 1..=fat_rings {
            let f = i as f64 / fat_rings as f64;
            ring(&mut slots, &|j| {
                let r = DURA_OUT + (fat_outer(j) - DURA_OUT) * f;
                (r * theta(j).cos(), r * theta(j).sin())
            });
        }
        ring(&mut slots, &|j| (rb(j) * theta(j).cos(), rb(j) * theta(j).sin()));
        let pll_ring = rings.len() - 1;
        Template { slots, q, nc, rings, ce_rings, dura_rings, fat_rings, pll_ring, pll_sector }
    }

    fn core(&self, a: usize, b: usize) -> usize {
        a * (self.q + 1) + b
    }

    /// Slot of ring `r` (0 = the core square's perimeter) at angle index `j` (wrapped).
    fn at(&self, r: usize, j: usize) -> usize {
        let j = j % self.nc;
        if r == 0 {
            let (a, b) = square_grid(self.q, j);
            self.core(a, b)
        } else {
            self.rings[r - 1] + j
        }
    }

    /// Ring index (as in [`Template::at`]) of the CE surface, the dura's inner and outer walls, the fat's outer
    /// boundary and the PLL's outer ring.
    fn ce_surface(&self) -> usize {
        self.ce_rings
    }
    fn dura_inner(&self) -> usize {
        self.ce_rings + 1
    }
    fn dura_outer(&self) -> usize {
        self.ce_rings + self.dura_rings
    }
    fn fat_outer(&self) -> usize {
        self.dura_outer() + self.fat_rings
    }
    fn pll_outer(&self) -> usize {
        self.pll_ring + 1
    }
}

/// The core grid cell (a, b) on the square's perimeter at angle index j; corners sit at 45° + k·90°.
fn square_grid(q: usize, j: usize) -> (usize, usize) {
    let nc = 4 * q;
    let shifted = (j + q / 2) % nc;
    let (side, t) = (shifted / q, shifted % q);
    match side {
        0 => (q, t),
        1 => (q - t, q),
        2 => (0, q - t),
        _ => (t, 0),
    }
}

fn slots_uv(h: f64, q: usize, a: usize, b: usize) -> (f64, f64) {
    (h * (-1.0 + 2.0 * a as f64 / q as f64), h * (-1.0 + 2.0 * b as f64 / q as f64))
}

/// Stations: the mandatory arc lengths, and between two of them equal pieces no longer than the local size.
fn stations(mandatory: &mut Vec<f64>, segment: (f64, f64), o: &CanalMeshOptions) -> Vec<f64> {
    mandatory.sort_by(f64::total_cmp);
    mandatory.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    let mut out = vec![mandatory[0]];
    for w in mandatory.windows(2) {
        let mid = 0.5 * (w[0] + w[1]);
        let size = if mid > segment.0 && mid < segment.1 { o.segment_axial_mm } else { o.axial_mm };
        let n = ((w[1] - w[0]) / size).ceil().max(1.0) as usize;
        for i in 1..=n {
            out.push(w[0] + (w[1] - w[0]) * i as f64 / n as f64);
        }
    }
    out
}

/// Section coordinates of slot `s` (ring `s / nc`, angle `s % nc`) of a layer grown outward from the canal
/// boundary along the ellipse's normal, `layer_mm` per ring.
fn offset_slot(shape: &super::geometry::CanalShape, nc: usize, s: usize, layer_mm: f64) -> (f64, f64) {
    let (sa, sb) = (shape.scd_mm / 2.0, shape.icd_mm / 2.0);
    let (r, j) = (s / nc, s % nc);
    let th = 2.0 * PI * j as f64 / nc as f64;
    let rb = shape.boundary_radius(th);
    let (u, v) = (rb * th.cos(), rb * th.sin());
    let n = nalgebra::Vector2::new(u / (sa * sa), v / (sb * sb)).normalize();
    let d = layer_mm * r as f64;
    (u + d * n.x, v + d * n.y)
}

/// Nodes created on first use, per station and template slot.
struct Nodes<'a> {
    frames: &'a [SectionFrame],
    ids: Vec<Vec<usize>>,
    coords: Vec<Vector3<f64>>,
}

impl Nodes<'_> {
    fn get(&mut self, k: usize, slot: usize, uv: (f64, f64)) -> usize {
        if self.ids[k][slot] == usize::MAX {
            self.ids[k][slot] = self.coords.len();
            self.coords.push(self.frames[k].at(uv.0, uv.1));
        }
        self.ids[k][slot]
    }
}

/// Build the canal mesh on a placed canal.
pub fn canal_mesh(canal: &Canal, o: &CanalMeshOptions) -> CanalMesh {
    let t = Template::build(canal, o);
    let length = canal.centreline.length();
    let ring_h = o.ring_height_mm;
    let ring_span = (canal.l4_arc - ring_h / 2.0, canal.l4_arc + ring_h / 2.0);
    let mut mandatory = vec![
        0.0,
        CAP_MM,
        length - CAP_MM,
        length,
        canal.l4_arc,
        canal.ivd_arc,
        canal.segment_arcs.0,
        canal.segment_arcs.1,
        ring_span.0,
        ring_span.1,
    ];
    // One left and one right root below each vertebra L1 … L5, on their own slices.
    let root_arcs: Vec<f64> = if o.root_mm > 0.0 {
        canal.centre_arcs.windows(2).map(|w| w[0].1 + ROOT_FRACTION * (w[1].1 - w[0].1)).collect()
    } else {
        Vec::new()
    };
    for &r in &root_arcs {
        mandatory.extend([r - o.root_mm / 2.0, r + o.root_mm / 2.0]);
    }
    // Each gap's ends (and, for the discs, its middle) become stations, unless a station already lies within
    // 1 mm (a sliver slice otherwise).
    let gaps: &[(usize, f64, f64)] = if o.flavum && o.wall_mm > 0.0 { &canal.gaps } else { &[] };
    let disc_gaps: &[(usize, f64, f64)] = if o.disc_stations { &canal.gaps } else { &[] };
    let middles = disc_gaps.iter().map(|&(_, a, b)| 0.5 * (a + b));
    for end in middles.chain(gaps.iter().chain(disc_gaps).flat_map(|&(_, a, b)| [a, b])) {
        if mandatory.iter().all(|&m| (m - end).abs() > 1.0) {
            mandatory.push(end);
        }
    }
    let st = stations(&mut mandatory, canal.segment_arcs, o);
    let nearest = |s: f64| st.iter().copied().min_by(|x, y| (x - s).abs().total_cmp(&(y - s).abs())).unwrap_or(s);
    let flavum_gaps: Vec<(usize, f64, f64)> = gaps.iter().map(|&(b, a, c)| (b, nearest(a), nearest(c))).collect();
    let frames: Vec<SectionFrame> = st.iter().map(|&s| canal.centreline.frame(s)).collect();
    let index_of = |s: f64| st.iter().position(|&x| (x - s).abs() < 1e-6).unwrap_or(0);

    let mut nodes = Nodes { frames: &frames, ids: vec![vec![usize::MAX; t.slots.len()]; st.len()], coords: Vec::new() };
    let mut m = CanalMesh { stations: st.clone(), segment_arcs: canal.segment_arcs, ..Default::default() };
    let last = st.len() - 1;
    let root_slice = |k: usize| {
        k < last
            && root_arcs.iter().any(|&r| st[k] >= r - o.root_mm / 2.0 - 1e-6 && st[k + 1] <= r + o.root_mm / 2.0 + 1e-6)
    };
    // The root's sectors: the elements within half the root's width of ±90°, at least one each side.
    let half = ((o.root_mm / 2.0) / (2.0 * PI * (CE_R + DURA_IN) / 2.0 / t.nc as f64)).round().max(1.0) as usize;
    let root_sector = |j: usize| {
        let j = j % t.nc;
        [t.q, 3 * t.q].iter().any(|&c| (j + t.nc - c) % t.nc < half || (c + t.nc - 1 - j) % t.nc < half)
    };
    m.root_arcs.clone_from(&root_arcs);
    // A section quad of the CSF gap, CE surface to dura inner wall (the caps and the roots fill it).
    let gap_quad = |j: usize| {
        let (ri, ro) = (t.ce_surface(), t.dura_inner());
        [t.at(ri, j), t.at(ro, j), t.at(ro, j + 1), t.at(ri, j + 1)]
    };
    let slot_uv = |s: usize| (t.slots[s].u, t.slots[s].v);
    // One hex from a ccw section quad (slots) between stations k and k + 1.
    let hex = |m: &mut CanalMesh, nodes: &mut Nodes, k: usize, quad: [usize; 4], part: CanalPart| -> usize {
        let mut e = [0usize; 8];
        for (i, &s) in quad.iter().enumerate() {
            e[i] = nodes.get(k, s, slot_uv(s));
            e[i + 4] = nodes.get(k + 1, s, slot_uv(s));
        }
        m.hexes.push(e);
        m.parts.push(part);
        m.element_arc.push(0.5 * (st[k] + st[k + 1]));
        m.hexes.len() - 1
    };
    let (cap_top, cap_bottom) = (index_of(CAP_MM), index_of(length - CAP_MM));
    let mut sleeve_ends: std::collections::BTreeMap<usize, std::collections::BTreeSet<usize>> = Default::default();
    for k in 0..last {
        let in_cap = k < cap_top || k >= cap_bottom;
        let (ce_part, gap) = if in_cap { (CanalPart::DuraCap, true) } else { (CanalPart::CaudaEquina, false) };
        // CE core and rings (the caps' centre over the same template).
        for a in 0..t.q {
            for b in 0..t.q {
                hex(
                    &mut m,
                    &mut nodes,
                    k,
                    [t.core(a, b), t.core(a + 1, b), t.core(a + 1, b + 1), t.core(a, b + 1)],
                    ce_part,
                );
            }
        }
        for r in 0..t.ce_surface() {
            for j in 0..t.nc {
                let e = hex(
                    &mut m,
                    &mut nodes,
                    k,
                    [t.at(r, j), t.at(r + 1, j), t.at(r + 1, j + 1), t.at(r, j + 1)],
                    ce_part,
                );
                if !in_cap && r + 1 == t.ce_surface() {
                    m.ce_surface.push((e, 4));
                    if !(root_slice(k) && root_sector(j)) {
                        m.csf_cavity.push((e, 4));
                    }
                }
            }
        }
        if gap {
            for j in 0..t.nc {
                let e = hex(&mut m, &mut nodes, k, gap_quad(j), CanalPart::DuraCap);
                // The cap faces that look into the tube bound the CSF.
                if k + 1 == cap_top {
                    m.csf_cavity.push((e, 2));
                } else if k == cap_bottom {
                    m.csf_cavity.push((e, 1));
                }
            }
        }
        if !in_cap && root_slice(k) {
            // The roots cross the CSF: their faces that look into it bound the cavity.
            for j in (0..t.nc).filter(|&j| root_sector(j)) {
                let e = hex(&mut m, &mut nodes, k, gap_quad(j), CanalPart::Root);
                if k == 0 || !root_slice(k - 1) {
                    m.csf_cavity.push((e, 1));
                }
                if !root_slice(k + 1) {
                    m.csf_cavity.push((e, 2));
                }
                if !root_sector(j + t.nc - 1) {
                    m.csf_cavity.push((e, 3));
                }
                if !root_sector(j + 1) {
                    m.csf_cavity.push((e, 5));
                }
            }
        }
        let dura_part = if in_cap { CanalPart::DuraCap } else { CanalPart::Dura };
        for r in t.dura_inner()..t.dura_outer() {
            for j in 0..t.nc {
                let e = hex(
                    &mut m,
                    &mut nodes,
                    k,
                    [t.at(r, j), t.at(r + 1, j), t.at(r + 1, j + 1), t.at(r, j + 1)],
                    dura_part,
                );
                if !in_cap && r == t.dura_inner() {
                    m.dura_inner.push((e, 6));
                    if !(root_slice(k) && root_sector(j)) {
                        m.csf_cavity.push((e, 6));
                    }
                }
            }
        }
        for r in t.dura_outer()..t.fat_outer() {
            for j in 0..t.nc {
                let th = 2.0 * PI * (j as f64 + 0.5) / t.nc as f64;
                let sleeve = o.root_sleeves && !in_cap && root_slice(k) && root_sector(j);
                let part = match (sleeve, th.cos() > 0.0) {
                    (true, _) => CanalPart::Sleeve,
                    (false, true) => CanalPart::FatAnterior,
                    (false, false) => CanalPart::FatPosterior,
                };
                let e =
                    hex(&mut m, &mut nodes, k, [t.at(r, j), t.at(r + 1, j), t.at(r + 1, j + 1), t.at(r, j + 1)], part);
                if r + 1 == t.fat_outer() && sleeve {
                    sleeve_ends.entry(canal.zone_of(m.element_arc[e])).or_default().extend(face_nodes(&m.hexes[e], 4));
                } else if r + 1 == t.fat_outer() && !(t.pll_sector[j] && t.pll_sector[(j + 1) % t.nc]) {
                    m.fat_outer.push((e, 4));
                }
            }
        }
        for j in 0..t.nc {
            if t.pll_sector[j] && t.pll_sector[(j + 1) % t.nc] {
                let (ri, ro) = (t.fat_outer(), t.pll_outer());
                let e = hex(
                    &mut m,
                    &mut nodes,
                    k,
                    [t.at(ri, j), t.at(ro, j), t.at(ro, j + 1), t.at(ri, j + 1)],
                    CanalPart::Pll,
                );
                m.pll_outer.push((e, 4));
            }
        }
    }

    // The L4 foramen ring on its own nodes: rings from the boundary out by its width.
    let nc = t.nc;
    let layers = o.ring_layers.max(1);
    let ring_slot = |r: usize, j: usize| r * nc + j % nc;
    // The outer wall is the boundary offset along its normal, so the width is the same all round (as the
    // ring the grade temperatures are calibrated on, `ring`).
    let ring_uv = |s: usize| offset_slot(&canal.shape, nc, s, o.ring_width_mm / layers as f64);
    let (k0, k1) = (index_of(ring_span.0), index_of(ring_span.1));
    // The tube's nodes are all numbered by now, so the ring's follow them.
    let mut coords = std::mem::take(&mut nodes.coords);
    let mut ring_ids = vec![vec![usize::MAX; (layers + 1) * nc]; st.len()];
    let mut heating = Vec::new();
    let mut ring_node = |k: usize, s: usize| {
        if ring_ids[k][s] == usize::MAX {
            ring_ids[k][s] = coords.len();
            let (u, v) = ring_uv(s);
            heating.push((coords.len(), o.ring_heating.weight(u, v)));
            coords.push(frames[k].at(u, v));
        }
        ring_ids[k][s]
    };
    for k in k0..k1 {
        for r in 0..layers {
            for j in 0..nc {
                let quad = [ring_slot(r, j), ring_slot(r + 1, j), ring_slot(r + 1, j + 1), ring_slot(r, j + 1)];
                let mut e = [0usize; 8];
                for (i, &s) in quad.iter().enumerate() {
                    e[i] = ring_node(k, s);
                    e[i + 4] = ring_node(k + 1, s);
                }
                m.hexes.push(e);
                m.parts.push(CanalPart::L4Ring);
                m.element_arc.push(0.5 * (st[k] + st[k + 1]));
                let id = m.hexes.len() - 1;
                if r == 0 {
                    m.ring_inner.push((id, 6));
                }
                if r + 1 == layers {
                    m.ring_outer.push((id, 4));
                }
            }
        }
    }
    let kl4 = index_of(canal.l4_arc);
    let scd_pair = [ring_node(kl4, ring_slot(0, 0)), ring_node(kl4, ring_slot(0, 2 * t.q))];
    // The bony wall outside the ring: each slice belongs to the bone whose zone holds its middle (the zones meet
    // half way between two canal centres), each bone's wall on its own nodes.
    if o.wall_mm > 0.0 {
        let wall_uv = |s: usize| offset_slot(&canal.shape, nc, s, o.wall_mm);
        let mut ids: std::collections::HashMap<(usize, usize, usize), usize> = std::collections::HashMap::new();
        let mut per_zone: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
        // The flavum over gap g (bone above: b): its nodes above the gap's top are b's, below its bottom b + 1's,
        // between them its own (keyed past every bone index, so no body holds them).
        let tol = 1e-6;
        let flavum_of = |k: usize, j: usize| {
            let angle = (j as f64 + 0.5) * 360.0 / nc as f64;
            let posterior = (angle - 180.0).abs() <= o.flavum_half_angle_deg;
            flavum_gaps.iter().position(|&(_, a, b)| {
                posterior && st[k + 1] > a - o.flavum_overlap_mm + tol && st[k] < b + o.flavum_overlap_mm - tol
            })
        };
        let free_key = canal.centres.len();
        for k in (0..last).filter(|&k| k < k0 || k >= k1) {
            let z = canal.zone_of(0.5 * (st[k] + st[k + 1]));
            for j in 0..nc {
                let quad = [ring_slot(0, j), ring_slot(1, j), ring_slot(1, j + 1), ring_slot(0, j + 1)];
                let flavum = flavum_of(k, j);
                let mut e = [0usize; 8];
                for (i, &sl) in quad.iter().enumerate() {
                    for (off, kk) in [(0, k), (4, k + 1)] {
                        let key = match flavum.map(|g| (g, flavum_gaps[g])) {
                            Some((_, (b, a, _))) if st[kk] <= a + tol => b,
                            Some((_, (b, _, c))) if st[kk] >= c - tol => b + 1,
                            Some((g, _)) => free_key + g,
                            None => z,
                        };
                        e[i + off] = *ids.entry((key, kk, sl)).or_insert_with(|| {
                            coords.push(frames[kk].at(wall_uv(sl).0, wall_uv(sl).1));
                            if key < free_key {
                                per_zone.entry(key).or_default().push(coords.len() - 1);
                            }
                            coords.len() - 1
                        });
                    }
                }
                m.hexes.push(e);
                m.parts.push(if flavum.is_some() { CanalPart::Flavum } else { CanalPart::Wall });
                m.element_arc.push(0.5 * (st[k] + st[k + 1]));
                m.wall_inner.push((m.hexes.len() - 1, 6));
            }
        }
        m.wall_nodes = per_zone.into_iter().collect();
    }
    m.sleeve_ends = sleeve_ends.into_iter().map(|(z, v)| (z, v.into_iter().collect())).collect();
    m.nodes = coords;
    m.ring_heating = heating;
    m.scd_pair = scd_pair;
    m.ring_span = ring_span;

    let centre = t.core(t.q / 2, t.q / 2);
    m.ce_axis = (cap_top..=cap_bottom).map(|k| nodes.ids[k][centre]).collect();
    let rings_at =
        |ids: &Vec<Vec<usize>>, k: usize, r: usize| NodeRing { nodes: [0, 1, 2, 3].map(|i| ids[k][t.at(r, i * t.q)]) };
    for (level, s) in [(0, canal.l4_arc), (1, canal.ivd_arc)] {
        let k = index_of(s);
        let rings = LevelRings {
            arc: s,
            dura_outer: rings_at(&nodes.ids, k, t.dura_outer()),
            dura_inner: rings_at(&nodes.ids, k, t.dura_inner()),
            ce: rings_at(&nodes.ids, k, t.ce_surface()),
        };
        if level == 0 {
            m.l4 = rings;
        } else {
            m.ivd = rings;
        }
    }
    m
}
