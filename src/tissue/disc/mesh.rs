//! The structured hexahedral mesh of the L4L5 disc between two endplate poses (mm).
//!
//! Plane layout (in each endplate's x-z plane): an O-grid whose core is an n×n block mapped onto
//! half the nucleus outline (square → disc mapping), then transition rings out to the annulus inner
//! wall, then the annulus rings out to the outer outline. Every ring node sits on a ray from the
//! centre, with n even so that rays exist at 0°, 90°, 180° and 270° (the table 3.1 directions).
//! Through the height a node of plane coordinates p lies on the straight segment from p in the
//! lower pose's frame (L5 superior node) to p in the upper pose's frame (L4 inferior node): the
//! wedge and height come from the relative pose. Levels: inferior endplate, `n_h` middle layers
//! (annulus and, in the calculix dialect, the nucleus surrogate), superior endplate; the outline
//! blends linearly from the L5 to the L4 values over the middle layers.

use super::geometry::{endplate_thickness, Outline};
use crate::kinematics::Pose;
use nalgebra::Vector3;
use std::collections::HashMap;

/// Which tissue an element belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// Inferior (L5) cartilage endplate.
    EndplateInf,
    /// Superior (L4) cartilage endplate.
    EndplateSup,
    /// Annulus fibrosus.
    Annulus,
    /// Nucleus pulposus (solid surrogate; the abaqus dialect models it as a fluid cavity instead).
    Nucleus,
    /// Anterior longitudinal ligament.
    All,
    /// Posterior longitudinal ligament.
    Pll,
}

/// Mesh density: `refine` multiplies every element count (1 = coarse).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshOptions {
    /// Refinement factor ≥ 1.
    pub refine: usize,
    /// Extension of the ligaments onto each vertebral body (mm).
    pub ligament_overlap: f64,
    /// Ligament thickness (mm), docs/theory/disc.md.
    pub ligament_thickness: f64,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions { refine: 2, ligament_overlap: 3.0, ligament_thickness: 1.0 }
    }
}

/// An element face: element index and ABAQUS face id (1-6), outward normal of the element.
pub type Face = (usize, u8);

/// The disc mesh in global coordinates (mm), C3D8 connectivity with positive Jacobians.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DiscMesh {
    /// Node coordinates (mm).
    pub nodes: Vec<Vector3<f64>>,
    /// Eight 0-based node indices per element (C3D8 order).
    pub hexes: Vec<[usize; 8]>,
    /// Tissue of each element.
    pub parts: Vec<Part>,
    /// Nucleus cavity boundary: annulus inner wall and endplate inner faces (element normals point
    /// into the cavity, as ABAQUS's `*FLUID CAVITY` surface wants).
    pub cavity: Vec<Face>,
    /// Faces of the inferior endplate on L5.
    pub on_l5: Vec<Face>,
    /// Faces of the superior endplate on L4.
    pub on_l4: Vec<Face>,
    /// Outer faces of the annulus and endplate rims.
    pub outer: Vec<Face>,
    /// ALL inner faces over the annulus (contact with it).
    pub all_disc: Vec<Face>,
    /// ALL inner faces on the vertebral bodies (tied): (on L5, on L4).
    pub all_bone: (Vec<Face>, Vec<Face>),
    /// PLL inner faces over the annulus (tied to it).
    pub pll_disc: Vec<Face>,
    /// PLL inner faces on the vertebral bodies (contact): (on L5, on L4).
    pub pll_bone: (Vec<Face>, Vec<Face>),
    /// Disc axis: centre (mm) and unit direction (inferior → superior).
    pub axis: (Vector3<f64>, Vector3<f64>),
}

/// Node indices of each ABAQUS C3D8 face (S1…S6), 0-based positions in the element.
pub const HEX_FACES: [[usize; 4]; 6] =
    [[0, 1, 2, 3], [4, 7, 6, 5], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]];

/// The face id (1-6) of `hex` whose nodes are `quad` (any order).
pub fn face_id(hex: &[usize; 8], quad: [usize; 4]) -> Option<u8> {
    let mut q = quad;
    q.sort_unstable();
    HEX_FACES
        .iter()
        .position(|f| {
            let mut g = f.map(|i| hex[i]);
            g.sort_unstable();
            g == q
        })
        .map(|i| i as u8 + 1)
}

/// The four nodes of a face in ABAQUS's order, whose right-hand normal points into the element.
pub fn face_nodes(hex: &[usize; 8], id: u8) -> [usize; 4] {
    HEX_FACES[(id as usize).clamp(1, 6) - 1].map(|i| hex[i])
}

/// Jacobian determinant of a trilinear hexahedron at natural coordinates (ξ, η, ζ).
pub fn hex_jacobian(x: &[Vector3<f64>; 8], xi: f64, eta: f64, zeta: f64) -> f64 {
    const S: [[f64; 3]; 8] = crate::fe::element::HEX8_CORNERS;
    let mut d = [Vector3::zeros(); 3];
    for (k, p) in x.iter().enumerate() {
        let s = S[k];
        let n = [(1.0 + s[0] * xi), (1.0 + s[1] * eta), (1.0 + s[2] * zeta)];
        d[0] += p * (s[0] * n[1] * n[2] / 8.0);
        d[1] += p * (s[1] * n[0] * n[2] / 8.0);
        d[2] += p * (s[2] * n[0] * n[1] / 8.0);
    }
    d[0].cross(&d[1]).dot(&d[2])
}

/// Volume of a trilinear hexahedron (2×2×2 Gauss, exact for the trilinear map).
pub fn hex_volume(x: &[Vector3<f64>; 8]) -> f64 {
    let g = 1.0 / 3f64.sqrt();
    let mut v = 0.0;
    for a in [-g, g] {
        for b in [-g, g] {
            for c in [-g, g] {
                v += hex_jacobian(x, a, b, c);
            }
        }
    }
    v
}

/// Where a plane node sits: a core grid point or a ring point.
#[derive(Debug, Clone, Copy)]
enum PlaneNode {
    /// Unit-disc coordinates (u along x, v along z) of a core point.
    Core(f64, f64),
    /// Ring `k` (0 = core boundary) on ray `m`.
    Ring(usize, usize),
}

struct Plane {
    nodes: Vec<PlaneNode>,
    /// Cells as four plane-node indices, and whether the cell is in the annulus footprint.
    cells: Vec<([usize; 4], Cell)>,
    /// Ray angles (rad from anterior, towards +z).
    phi: Vec<f64>,
    /// Plane node index of ring k, ray m.
    ring: Vec<Vec<usize>>,
    n_t: usize,
    n_r: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cell {
    Nucleus,
    /// Annulus cell with its ring index (n_t = innermost).
    Annulus(usize),
}

/// Fraction of the nucleus outline covered by the core block.
const CORE: f64 = 0.5;

fn plane(n: usize, n_t: usize, n_r: usize) -> Plane {
    let mut nodes = Vec::new();
    let mut core_id = vec![vec![0usize; n + 1]; n + 1];
    for (i, row) in core_id.iter_mut().enumerate() {
        for (j, id) in row.iter_mut().enumerate() {
            let s = -1.0 + 2.0 * i as f64 / n as f64;
            let t = -1.0 + 2.0 * j as f64 / n as f64;
            *id = nodes.len();
            nodes.push(PlaneNode::Core(s * (1.0 - t * t / 2.0).sqrt(), t * (1.0 - s * s / 2.0).sqrt()));
        }
    }
    // The core boundary, sorted by angle from anterior: ring 0.
    let mut boundary: Vec<(f64, usize)> = Vec::new();
    for (i, row) in core_id.iter().enumerate() {
        for (j, &id) in row.iter().enumerate() {
            if i == 0 || j == 0 || i == n || j == n {
                if let PlaneNode::Core(u, v) = nodes[id] {
                    boundary.push((v.atan2(u).rem_euclid(std::f64::consts::TAU), id));
                }
            }
        }
    }
    boundary.sort_by(|a, b| a.0.total_cmp(&b.0));
    let phi: Vec<f64> = boundary.iter().map(|b| b.0).collect();
    let nc = phi.len();
    let mut ring = vec![boundary.iter().map(|b| b.1).collect::<Vec<_>>()];
    for k in 1..=n_t + n_r {
        ring.push(
            (0..nc)
                .map(|m| {
                    nodes.push(PlaneNode::Ring(k, m));
                    nodes.len() - 1
                })
                .collect(),
        );
    }
    let mut cells = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let q = [core_id[i][j], core_id[i + 1][j], core_id[i + 1][j + 1], core_id[i][j + 1]];
            cells.push((q, Cell::Nucleus));
        }
    }
    for k in 0..n_t + n_r {
        for m in 0..nc {
            let m1 = (m + 1) % nc;
            let q = [ring[k][m], ring[k][m1], ring[k + 1][m1], ring[k + 1][m]];
            cells.push((q, if k < n_t { Cell::Nucleus } else { Cell::Annulus(k) }));
        }
    }
    Plane { nodes, cells, phi, ring, n_t, n_r }
}

/// Geometry of the disc between `lower` (L5 superior node) and `upper` (L4 inferior node), mm.
struct Frame {
    lower: Pose,
    upper: Pose,
    bottom: Outline,
    top: Outline,
}

impl Frame {
    fn point(&self, x: f64, z: f64, f: f64) -> Vector3<f64> {
        let p = Vector3::new(x, 0.0, z);
        let b = self.lower.r + self.lower.axes * p;
        let t = self.upper.r + self.upper.axes * p;
        b * (1.0 - f) + t * f
    }
    fn height(&self, x: f64, z: f64) -> f64 {
        (self.point(x, z, 1.0) - self.point(x, z, 0.0)).norm()
    }
    fn outline(&self, g: f64) -> Outline {
        self.bottom.lerp(&self.top, g)
    }
}

impl Plane {
    /// Plane (x, z) of a node with the outline at fraction g, and its normalised radius r/R_outer.
    fn xz(&self, id: usize, o: &Outline) -> (f64, f64, f64) {
        let (phi, r) = match self.nodes[id] {
            PlaneNode::Core(u, v) => {
                let phi = v.atan2(u);
                let rho = (u * u + v * v).sqrt();
                (phi, rho * CORE * o.inner_radius(phi))
            }
            PlaneNode::Ring(k, m) => {
                let phi = self.phi[m];
                let ri = o.inner_radius(phi);
                let r = if k <= self.n_t {
                    (CORE + (1.0 - CORE) * k as f64 / self.n_t as f64) * ri
                } else {
                    ri + (o.outer_radius(phi) - ri) * (k - self.n_t) as f64 / self.n_r as f64
                };
                (phi, r)
            }
        };
        (r * phi.cos(), r * phi.sin(), r / o.outer_radius(phi))
    }
}

/// Build the disc mesh. Poses in mm (positions) with orthonormal axes.
pub fn disc_mesh(lower: &Pose, upper: &Pose, bottom: &Outline, top: &Outline, opts: &MeshOptions) -> DiscMesh {
    let r = opts.refine.max(1);
    let (n, n_t, n_r, n_h, n_e) = (4 * r, r, 2 * r, 2 * r, 1);
    let pl = plane(n, n_t, n_r);
    let fr = Frame { lower: *lower, upper: *upper, bottom: *bottom, top: *top };
    let np = pl.nodes.len();
    let levels = n_e + n_h + n_e + 1;
    let mut mesh = DiscMesh::default();
    for l in 0..levels {
        for id in 0..np {
            mesh.nodes.push(disc_node(&pl, &fr, id, l, n_e, n_h));
        }
    }
    let at = |l: usize, id: usize| l * np + id;
    // Elements, layer by layer; each plane cell becomes a hex oriented by its Jacobian.
    for l in 0..levels - 1 {
        for (q, cell) in &pl.cells {
            let part = if l < n_e {
                Part::EndplateInf
            } else if l >= n_e + n_h {
                Part::EndplateSup
            } else if *cell == Cell::Nucleus {
                Part::Nucleus
            } else {
                Part::Annulus
            };
            let bot = q.map(|i| at(l, i));
            let topq = q.map(|i| at(l + 1, i));
            let e = push_hex(&mut mesh, bot, topq, part);
            if l == 0 {
                let f = face_id(&mesh.hexes[e], bot);
                mesh.on_l5.extend(f.map(|f| (e, f)));
            }
            if l + 1 == levels - 1 {
                let f = face_id(&mesh.hexes[e], topq);
                mesh.on_l4.extend(f.map(|f| (e, f)));
            }
            if *cell == Cell::Nucleus && (l + 1 == n_e || l == n_e + n_h) {
                let f = face_id(&mesh.hexes[e], if l + 1 == n_e { topq } else { bot });
                mesh.cavity.extend(f.map(|f| (e, f)));
            }
            if let Cell::Annulus(k) = cell {
                // Edges of the cell on its inner (ring k) and outer (ring k+1) side.
                let inner: Vec<usize> = q.iter().copied().filter(|i| pl.ring[*k].contains(i)).collect();
                let outer: Vec<usize> = q.iter().copied().filter(|i| pl.ring[k + 1].contains(i)).collect();
                if *k == n_t && part == Part::Annulus {
                    let f = face_id(
                        &mesh.hexes[e],
                        [at(l, inner[0]), at(l, inner[1]), at(l + 1, inner[1]), at(l + 1, inner[0])],
                    );
                    mesh.cavity.extend(f.map(|f| (e, f)));
                }
                if *k == n_t + n_r - 1 {
                    let f = face_id(
                        &mesh.hexes[e],
                        [at(l, outer[0]), at(l, outer[1]), at(l + 1, outer[1]), at(l + 1, outer[0])],
                    );
                    mesh.outer.extend(f.map(|f| (e, f)));
                }
            }
        }
    }
    ligaments(&mut mesh, &pl, &fr, n, n_e, n_h, opts);
    let axis = (lower.axes.column(1) + upper.axes.column(1)).normalize();
    mesh.axis = ((lower.r + upper.r) / 2.0, axis);
    mesh
}

fn disc_node(pl: &Plane, fr: &Frame, id: usize, l: usize, n_e: usize, n_h: usize) -> Vector3<f64> {
    let g = if l <= n_e {
        0.0
    } else if l >= n_e + n_h {
        1.0
    } else {
        (l - n_e) as f64 / n_h as f64
    };
    let (x, z, q) = pl.xz(id, &fr.outline(g));
    let h = fr.height(x, z);
    let t = endplate_thickness(q) / h;
    let f = if l <= n_e {
        t * l as f64 / n_e as f64
    } else if l >= n_e + n_h {
        1.0 - t * (1.0 - (l - n_e - n_h) as f64 / n_e as f64)
    } else {
        t + (1.0 - 2.0 * t) * g
    };
    fr.point(x, z, f)
}

/// Push a hex from its bottom and top quads, flipped if needed so its Jacobian is positive.
fn push_hex(mesh: &mut DiscMesh, bot: [usize; 4], top: [usize; 4], part: Part) -> usize {
    let mut h = [bot[0], bot[1], bot[2], bot[3], top[0], top[1], top[2], top[3]];
    let x = h.map(|i| mesh.nodes[i]);
    if hex_jacobian(&x, 0.0, 0.0, 0.0) < 0.0 {
        h = [bot[0], bot[3], bot[2], bot[1], top[0], top[3], top[2], top[1]];
    }
    mesh.hexes.push(h);
    mesh.parts.push(part);
    mesh.hexes.len() - 1
}

/// ALL (anterior, ±45°) and PLL (posterior, ±22.5°) strips: one element through the thickness,
/// over the disc height and `ligament_overlap` onto each vertebral body.
#[allow(clippy::too_many_arguments)]
fn ligaments(mesh: &mut DiscMesh, pl: &Plane, fr: &Frame, n: usize, n_e: usize, n_h: usize, opts: &MeshOptions) {
    let nc = pl.phi.len();
    let outer_ring = pl.ring.len() - 1;
    let levels = n_e + n_h + n_e + 1;
    for (part, rays) in [
        (Part::All, (0..=n).map(|i| (nc + i - n / 2) % nc).collect::<Vec<_>>()),
        (Part::Pll, (0..=n / 2).map(|i| 2 * n + i - n / 4).collect()),
    ] {
        // Column per ray: [below, disc levels…, above] × [inner, outer].
        let mut col: Vec<[Vec<usize>; 2]> = Vec::new();
        for &m in &rays {
            let id = pl.ring[outer_ring][m];
            let mut c = [Vec::new(), Vec::new()];
            for l in 0..levels + 2 {
                let ll = l.saturating_sub(1).min(levels - 1);
                let g = if ll <= n_e {
                    0.0
                } else if ll >= n_e + n_h {
                    1.0
                } else {
                    (ll - n_e) as f64 / n_h as f64
                };
                let o = fr.outline(g);
                let (x, z, _) = pl.xz(id, &o);
                let (nx, nz) = o.outer_normal(pl.phi[m]);
                for (side, off) in [0.0, opts.ligament_thickness].into_iter().enumerate() {
                    let (px, pz) = (x + nx * off, z + nz * off);
                    let p = if l == 0 {
                        fr.lower.r + fr.lower.axes * Vector3::new(px, -opts.ligament_overlap, pz)
                    } else if l == levels + 1 {
                        fr.upper.r + fr.upper.axes * Vector3::new(px, opts.ligament_overlap, pz)
                    } else {
                        let base = disc_node(pl, fr, id, ll, n_e, n_h);
                        // Shift the disc's rim node outward in the plane by `off`.
                        let a = fr.point(x, z, 0.0);
                        let b = fr.point(px, pz, 0.0);
                        base + (b - a)
                    };
                    mesh.nodes.push(p);
                    c[side].push(mesh.nodes.len() - 1);
                }
            }
            col.push(c);
        }
        for w in col.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            for l in 0..levels + 1 {
                let inner = [a[0][l], b[0][l], b[0][l + 1], a[0][l + 1]];
                let outer = [a[1][l], b[1][l], b[1][l + 1], a[1][l + 1]];
                let e = push_hex(mesh, inner, outer, part);
                let Some(f) = face_id(&mesh.hexes[e], inner) else { continue };
                let on_bone = l == 0 || l == levels;
                // Faces over the endplate rims stay free: their nodes touch the bone-level nodes,
                // and a node may not be both a contact/tie slave and part of a rigid body (ccx).
                let on_rim = !on_bone && (l - 1 < n_e || l > n_e + n_h);
                let lists = match part {
                    Part::All => (&mut mesh.all_disc, &mut mesh.all_bone),
                    _ => (&mut mesh.pll_disc, &mut mesh.pll_bone),
                };
                if on_rim {
                    continue;
                } else if !on_bone {
                    lists.0.push((e, f));
                } else if l == 0 {
                    lists.1 .0.push((e, f));
                } else {
                    lists.1 .1.push((e, f));
                }
            }
        }
    }
}

/// Triangles of the cavity surface oriented out of the fluid.
pub fn cavity_triangles(mesh: &DiscMesh) -> Vec<[usize; 3]> {
    let mut t = Vec::with_capacity(2 * mesh.cavity.len());
    for &(e, f) in &mesh.cavity {
        // The face order's normal points into the tissue element, i.e. out of the fluid.
        let q = face_nodes(&mesh.hexes[e], f);
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    t
}

/// Volume enclosed by closed triangles (positive when they face outward).
pub fn enclosed_volume(nodes: &[Vector3<f64>], tris: &[[usize; 3]]) -> f64 {
    tris.iter().map(|t| nodes[t[0]].dot(&nodes[t[1]].cross(&nodes[t[2]])) / 6.0).sum()
}

/// Edges of a face set with the number of faces using each (a closed surface has 2 everywhere).
pub fn edge_use(mesh: &DiscMesh, faces: &[Face]) -> HashMap<(usize, usize), usize> {
    let mut m = HashMap::new();
    for &(e, f) in faces {
        let q = face_nodes(&mesh.hexes[e], f);
        for k in 0..4 {
            let (a, b) = (q[k], q[(k + 1) % 4]);
            *m.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    m
}
