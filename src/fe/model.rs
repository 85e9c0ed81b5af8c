//! The solver's own model: nodes, elements, materials, constraints and steps (0-based indices throughout).

use crate::fe::element::ElementKind;
use crate::fe::material::Material;

/// A finite element model the solver can run.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct FeModel {
    /// Reference node positions (mm).
    pub nodes: Vec<[f64; 3]>,
    /// User labels of the nodes (for messages); empty means label = index + 1.
    pub node_labels: Vec<u64>,
    /// Solid elements.
    pub elements: Vec<Element>,
    /// Materials referenced by index from the elements.
    pub materials: Vec<Material>,
    /// Isotropic thermal expansion coefficient per material (empty or 0: none).
    pub expansion: Vec<f64>,
    /// Initial nodal temperatures T₀ (empty: all 0); the thermal strain is α(T − T₀).
    pub initial_temperatures: Vec<f64>,
    /// How the thermal stretch enters the kinematics.
    pub thermal_rule: ThermalRule,
    /// Named element sets (for strain output).
    pub element_sets: Vec<ElementSet>,
    /// Fluid cavities.
    pub cavities: Vec<Cavity>,
    /// Rigid bodies (their slave nodes follow the reference point).
    pub rigid_bodies: Vec<RigidBody>,
    /// Tie constraints, enforced by a penalty.
    pub ties: Vec<Tie>,
    /// Frictionless node-to-surface contact pairs (penalty).
    pub contacts: Vec<ContactPair>,
    /// Load steps, run in order.
    pub steps: Vec<Step>,
    /// What the source deck contains that this model leaves out (one sentence each).
    pub unmodelled: Vec<String>,
    /// The part of [`FeModel::unmodelled`] that drops structure, not a detail: elements, materials or
    /// sections the solver does not model (a solve of the rest answers another question).
    pub left_out: Vec<String>,
    /// Hydrostatic initial stresses (each carried by one of `cavities`).
    pub prestress: Vec<Prestress>,
    /// How many of the last `nodes` are C3D8I internal nodes (incompatible modes), not mesh points.
    pub internal_nodes: usize,
}

/// How a thermal strain ε = α(T − T₀) enters a hyperelastic material under large deformation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub enum ThermalRule {
    /// F = θ F_m with θ = 1 + ε (objective, from the energy θ³ W(C/θ²); ABAQUS's multiplicative split).
    #[default]
    Multiplicative,
    /// CalculiX 2.20: F_m = F − εI (the thermal strain subtracted from the displacement gradient), stress
    /// S(C_m) used with the total F (measured with ccx and read in its `calcmechstrain.f`). Equal to
    /// `Multiplicative` to O(ε²) without rotation; under a rigid rotation φ it changes the mechanical
    /// volume by ≈ 2ε(1 − cos φ).
    Ccx,
}

/// A nodal temperature prescribed in a step.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Temperature {
    /// Node index.
    pub node: usize,
    /// Temperature at the end of the step, or the amplitude's scale.
    pub value: f64,
    /// Optional amplitude: T(t) = value × amplitude(t); without one T ramps from its step-start value.
    pub amplitude: Option<Amplitude>,
}

/// One solid element.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Element {
    /// Topology.
    pub kind: ElementKind,
    /// Node indices (Abaqus order).
    pub nodes: Vec<usize>,
    /// Material index.
    pub material: usize,
    /// User label (for messages).
    pub label: u64,
    /// Fibre directions in the reference configuration (unit vectors; empty if none).
    pub directions: Vec<[f64; 3]>,
}

/// A named group of elements.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ElementSet {
    /// Name.
    pub name: String,
    /// Element indices.
    pub elements: Vec<usize>,
}

/// A fluid cavity bounded by triangles whose normals point out of the fluid.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Cavity {
    /// Name.
    pub name: String,
    /// Boundary faces (3, 4 or 6 node indices each, normals out of the fluid).
    pub faces: Vec<Vec<usize>>,
}

/// A rigid body: its nodes move as x = X_rp + u + R(φ)(X − X_rp).
#[derive(Clone, Debug, serde::Serialize)]
pub struct RigidBody {
    /// Name (the reference node label in decks).
    pub name: String,
    /// Reference point position.
    pub ref_point: [f64; 3],
    /// Slave node indices.
    pub nodes: Vec<usize>,
}

/// Slave node tied to a point of a master face: u_s = Σ w_m u_m.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Tie {
    /// Slave node.
    pub slave: usize,
    /// Master nodes and interpolation weights (sum 1).
    pub masters: Vec<(usize, f64)>,
}

/// Frictionless node-to-surface contact with a linear pressure-overclosure law p = k·d (d > 0 overclosure):
/// each slave node carries the force k·d·A_s along the master normal, A_s its share of the slave faces' area.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ContactPair {
    /// Name (slave/master surface names in decks).
    pub name: String,
    /// Slave nodes and their tributary areas (mm²).
    pub slaves: Vec<(usize, f64)>,
    /// Master triangles, right-hand normal pointing out of the master body (towards the slaves).
    pub master: Vec<[usize; 3]>,
    /// Pressure per overclosure k (MPa/mm).
    pub stiffness: f64,
}

/// A piecewise-linear amplitude over step time (or total time).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Amplitude {
    /// (time, factor) pairs with increasing time.
    pub points: Vec<(f64, f64)>,
    /// Evaluate at total time instead of step time.
    pub total_time: bool,
}

impl Amplitude {
    /// Factor at time t (constant beyond the ends).
    pub fn at(&self, t: f64) -> f64 {
        let p = &self.points;
        match (p.first(), p.last()) {
            (Some(f), _) if t <= f.0 => f.1,
            (_, Some(l)) if t >= l.0 => l.1,
            _ => {
                for w in p.windows(2) {
                    if t <= w[1].0 {
                        let s = if w[1].0 > w[0].0 { (t - w[0].0) / (w[1].0 - w[0].0) } else { 1.0 };
                        return w[0].1 + s * (w[1].1 - w[0].1);
                    }
                }
                0.0
            }
        }
    }
}

/// What a prescribed value acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Dof {
    /// Displacement component `dir` (0..3) of a node.
    Node {
        /// Node index.
        node: usize,
        /// 0 = x, 1 = y, 2 = z.
        dir: usize,
    },
    /// Reference-point DOF of a rigid body: 0..3 translation, 3..6 rotation-vector components (rad).
    Rigid {
        /// Body index.
        body: usize,
        /// 0..6.
        dof: usize,
    },
}

/// A prescribed value; without an amplitude it ramps linearly over the step from the value it had before.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Prescribed {
    /// Target DOF.
    pub dof: Dof,
    /// Magnitude (value at the end of the step, or scale of the amplitude).
    pub value: f64,
    /// Optional amplitude: value(t) = magnitude × amplitude(t).
    pub amplitude: Option<Amplitude>,
}

/// How a cavity is driven in a step.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum CavityMode {
    /// Volume ramps to this value (mm³); the pressure is the Lagrange multiplier.
    Volume(f64),
    /// Volume ramps to this multiple of the reference (undeformed) volume.
    VolumeRatio(f64),
    /// Pressure ramps to this value (MPa); the volume follows.
    Pressure(f64),
    /// The fluid mass (volume, incompressible fluid) is held at its step-start value.
    HoldMass,
}

/// Control of one cavity in a step (a cavity without one holds its fluid mass).
#[derive(Clone, Debug, serde::Serialize)]
pub struct CavityControl {
    /// Cavity index.
    pub cavity: usize,
    /// Mode.
    pub mode: CavityMode,
}

/// Follower pressure on faces (triangles or quads, normals pointing out of the loaded body).
#[derive(Clone, Debug, serde::Serialize)]
pub struct PressureLoad {
    /// Faces.
    pub faces: Vec<Vec<usize>>,
    /// Magnitude (MPa, positive pushes against the normal).
    pub value: f64,
    /// Optional amplitude (the magnitude is `value` × amplitude); without one the load ramps from `start` to
    /// `value` over the step.
    pub amplitude: Option<Amplitude>,
    /// Magnitude at the step's start when there is no amplitude (0 for a new load; a load carried over from an
    /// earlier step starts where it ended there). A step's pressures act in that step only.
    pub start: f64,
}

/// What a concentrated force (`*CLOAD`) acts on.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum LoadTarget {
    /// Force component `dir` (0..3) on a node.
    Node {
        /// Node index.
        node: usize,
        /// 0 = x, 1 = y, 2 = z.
        dir: usize,
    },
    /// Force on a rigid body's reference point along a unit direction; the body is free to translate
    /// along it (on top of any prescribed translation) while the load acts.
    Rigid {
        /// Body index.
        body: usize,
        /// Global unit vector.
        direction: [f64; 3],
    },
}

/// A concentrated force; without an amplitude it ramps over the step from the value it had before.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ConcentratedLoad {
    /// Where it acts.
    pub target: LoadTarget,
    /// Magnitude (N; value at the end of the step, or scale of the amplitude).
    pub value: f64,
    /// Optional amplitude: value(t) = magnitude × amplitude(t).
    pub amplitude: Option<Amplitude>,
}

/// A load step.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Step {
    /// Name.
    pub name: String,
    /// Step time.
    pub duration: f64,
    /// First increment size (step time).
    pub initial_increment: f64,
    /// Smallest increment before giving up.
    pub min_increment: f64,
    /// Largest increment.
    pub max_increment: f64,
    /// Prescribed values (new or changed in this step; earlier ones persist).
    pub prescribed: Vec<Prescribed>,
    /// Cavity controls.
    pub cavities: Vec<CavityControl>,
    /// Pressure loads active in this step.
    pub pressures: Vec<PressureLoad>,
    /// Concentrated forces new or changed in this step; earlier ones persist at their last value.
    pub loads: Vec<ConcentratedLoad>,
    /// Nodal temperatures prescribed in this step; other nodes keep theirs (initially T₀).
    pub temperatures: Vec<Temperature>,
    /// Viscous stabilisation (`*STATIC, STABILIZE`): the fraction of the first increment's strain energy the
    /// damping would dissipate in it, which sets the damping factor.
    pub stabilize: Option<f64>,
}

impl Step {
    /// A step of unit duration with `n` equal increments and nothing prescribed.
    pub fn new(name: &str, n: usize) -> Self {
        let dt = 1.0 / n.max(1) as f64;
        Step {
            name: name.into(),
            duration: 1.0,
            initial_increment: dt,
            min_increment: dt * 1e-5,
            max_increment: dt,
            prescribed: Vec::new(),
            cavities: Vec::new(),
            pressures: Vec::new(),
            loads: Vec::new(),
            temperatures: Vec::new(),
            stabilize: None,
        }
    }
}

impl FeModel {
    /// A model of one material on every element of a generated mesh (kind from the mesh, C3D8 if unset),
    /// labelled 1, 2, … in mesh order; no constraints or steps yet.
    pub fn from_mesh(mesh: &crate::fe::mesh::Mesh, material: Material) -> FeModel {
        let kind = mesh.kind.unwrap_or(ElementKind::Hex8);
        let elements = mesh
            .elements
            .iter()
            .enumerate()
            .map(|(i, e)| Element { kind, nodes: e.clone(), material: 0, label: i as u64 + 1, directions: vec![] })
            .collect();
        FeModel { nodes: mesh.nodes.clone(), elements, materials: vec![material], ..FeModel::default() }
    }

    /// Gives every C3D8I element given with its 8 corners its 3 internal nodes (appended after all other
    /// nodes, at the element centre, labelled after the largest label); no-op for elements that have them.
    pub fn add_incompatible_modes(&mut self) {
        let mut next = (0..self.nodes.len()).map(|i| self.node_label(i)).max().unwrap_or(0);
        let labelled = !self.node_labels.is_empty();
        let temperatures = self.initial_temperatures.len() == self.nodes.len();
        for e in self.elements.iter_mut().filter(|e| e.kind == ElementKind::Hex8I && e.nodes.len() == 8) {
            let centre: [f64; 3] =
                std::array::from_fn(|k| e.nodes.iter().map(|&n| self.nodes[n][k]).sum::<f64>() / 8.0);
            for _ in 0..3 {
                e.nodes.push(self.nodes.len());
                self.nodes.push(centre);
                next += 1;
                if labelled {
                    self.node_labels.push(next);
                }
                if temperatures {
                    self.initial_temperatures.push(0.0);
                }
                self.internal_nodes += 1;
            }
        }
    }

    /// Number of mesh nodes (the nodes without C3D8I's internal ones, which come last).
    pub fn mesh_nodes(&self) -> usize {
        self.nodes.len() - self.internal_nodes.min(self.nodes.len())
    }

    /// Label of node `i` for messages.
    pub fn node_label(&self, i: usize) -> u64 {
        self.node_labels.get(i).copied().unwrap_or(i as u64 + 1)
    }

    /// The free boundary of a group of elements: the faces no second element of the group shares, as corner
    /// nodes in the element's face order (outward for a well-formed element), in the order they are first met.
    pub fn boundary_faces(&self, elements: &[usize]) -> Vec<Vec<usize>> {
        // Sorted corner nodes → (how many elements list the face, its index in `faces`).
        let mut count: std::collections::HashMap<Vec<usize>, (usize, usize)> = std::collections::HashMap::new();
        let mut faces = Vec::new();
        for &e in elements {
            let el = &self.elements[e];
            let corners = if el.kind == ElementKind::Tet10 { 3 } else { usize::MAX };
            for f in el.kind.faces() {
                let nodes: Vec<usize> = f.iter().take(corners).map(|&k| el.nodes[k]).collect();
                let mut key = nodes.clone();
                key.sort_unstable();
                let next = faces.len();
                let c = count.entry(key).or_insert((0, next));
                c.0 += 1;
                if c.1 == next {
                    faces.push(nodes);
                }
            }
        }
        let mut free = vec![false; faces.len()];
        for (n, i) in count.into_values() {
            free[i] = n == 1;
        }
        faces.into_iter().zip(free).filter_map(|(f, keep)| keep.then_some(f)).collect()
    }
}

/// A hydrostatic initial stress −p I on a group of elements (`*INITIAL CONDITIONS, TYPE=STRESS`).
///
/// The energy −p ∫(J − 1) dV of that stress equals −p (v − V) of the region, so the solver carries it as a
/// pressure-controlled cavity on the region's boundary (every quad split along both diagonals, at p/2, which is
/// exact for bilinear faces); the region's mean pressure is p − U′(J).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Prestress {
    /// Element set (or a generated name) the stress is given on.
    pub name: String,
    /// Element indices.
    pub elements: Vec<usize>,
    /// p (MPa, positive in compression).
    pub pressure: f64,
    /// Index of the cavity that carries it.
    pub cavity: usize,
}
