//! Solid elements (C3D8 with mean dilatation, C3D8I with incompatible modes, C3D4, C3D10) in total Lagrangian
//! form.
//!
//! Element energy: Σ_gp θ³W̄(C/θ²) w + V_th·U(v/V_th), with v the current element volume (mean dilatation; for
//! a linear tetrahedron J is constant so this is the plain formulation; C3D8I takes the volumetric energy at
//! each Gauss point instead, as CalculiX does), θ = 1 + ε the thermal stretch at each
//! Gauss point (ε = α(T − T₀) interpolated from the nodes) and V_th = Σ_gp θ³ w the free thermal volume.
//! [`ThermalRule::Ccx`] replaces that by CalculiX 2.20's kinematics (see the rule).

use crate::fe::material::Material;
use crate::fe::model::ThermalRule;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Natural coordinates of a hexahedron's eight corners in ABAQUS node order (C3D8, and the corners of C3D20).
pub(crate) const HEX8_CORNERS: [[f64; 3]; 8] = [
    [-1., -1., -1.],
    [1., -1., -1.],
    [1., 1., -1.],
    [-1., 1., -1.],
    [-1., -1., 1.],
    [1., -1., 1.],
    [1., 1., 1.],
    [-1., 1., 1.],
];

/// Most nodes an element can have (C3D8I: 8 corners and 3 internal nodes carrying its incompatible modes).
pub(crate) const MAX_NODES: usize = 11;

/// Element topology.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum ElementKind {
    /// 8-node hexahedron, Abaqus node order, 2×2×2 Gauss points, mean dilatation.
    Hex8,
    /// C3D8I as CalculiX 2.20 builds it (`shape8hu.f`): the 8 corners plus 3 internal nodes whose
    /// displacements α_k scale the incompatible modes 1 − ξ_k², 2×2×2 Gauss points, the volumetric energy at
    /// each Gauss point. The modes' gradients go through the Jacobian at the element centre, without Taylor's
    /// det J₀/det J factor, so an element that is not a parallelepiped passes the patch test only
    /// approximately (as ccx's does).
    Hex8I,
    /// 4-node tetrahedron, one Gauss point.
    Tet4,
    /// 10-node quadratic tetrahedron (C3D10), Abaqus node order, 4 Gauss points; the volumetric energy on the
    /// element's mean dilatation (a P2/P0 mixed element, so it does not lock when K ≫ μ).
    Tet10,
}

impl ElementKind {
    /// Number of nodes.
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::Hex8 => 8,
            ElementKind::Hex8I => 11,
            ElementKind::Tet4 => 4,
            ElementKind::Tet10 => 10,
        }
    }

    /// Nodes that carry the geometry (the first ones of the element; C3D8I's internal nodes come after).
    pub(crate) fn geometry_nodes(self) -> usize {
        match self {
            ElementKind::Hex8I => 8,
            k => k.nodes(),
        }
    }

    /// VTK cell type (VTK_HEXAHEDRON, VTK_TETRA, VTK_QUADRATIC_TETRA; node orders agree with Abaqus).
    pub(crate) fn vtk_type(self) -> u8 {
        match self {
            ElementKind::Hex8 | ElementKind::Hex8I => 12,
            ElementKind::Tet4 => 10,
            ElementKind::Tet10 => 24,
        }
    }

    /// Faces in Abaqus order (S1, S2, ...), node indices local to the element, outward normals; a C3D10 face
    /// lists its three corners, then the mid-side nodes of edges 1-2, 2-3, 3-1 of that face.
    pub fn faces(self) -> &'static [&'static [usize]] {
        match self {
            ElementKind::Hex8 | ElementKind::Hex8I => {
                &[&[0, 3, 2, 1], &[4, 5, 6, 7], &[0, 1, 5, 4], &[1, 2, 6, 5], &[2, 3, 7, 6], &[3, 0, 4, 7]]
            }
            ElementKind::Tet4 => &[&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[2, 0, 3]],
            ElementKind::Tet10 => &[&[0, 2, 1, 6, 5, 4], &[0, 1, 3, 4, 8, 7], &[1, 2, 3, 5, 9, 8], &[2, 0, 3, 6, 7, 9]],
        }
    }

    /// Gauss points: (natural coordinates, weight).
    fn gauss(self) -> Vec<([f64; 3], f64)> {
        match self {
            ElementKind::Hex8 | ElementKind::Hex8I => {
                let g = 1.0 / 3f64.sqrt();
                let mut v = Vec::with_capacity(8);
                for &z in &[-g, g] {
                    for &y in &[-g, g] {
                        for &x in &[-g, g] {
                            v.push(([x, y, z], 1.0));
                        }
                    }
                }
                v
            }
            ElementKind::Tet4 => vec![([0.25, 0.25, 0.25], 1.0 / 6.0)],
            ElementKind::Tet10 => {
                // Degree-2 exact 4-point rule.
                let (a, b) = (0.585_410_196_624_968_5, 0.138_196_601_125_010_5);
                [[b, b, b], [a, b, b], [b, a, b], [b, b, a]].into_iter().map(|p| (p, 1.0 / 24.0)).collect()
            }
        }
    }

    /// Shape function values at natural coordinates p.
    fn shape(self, p: &[f64; 3]) -> Vec<f64> {
        match self {
            ElementKind::Hex8 | ElementKind::Hex8I => {
                let mut n: Vec<f64> = HEX8_CORNERS
                    .iter()
                    .map(|s| 0.125 * (1.0 + s[0] * p[0]) * (1.0 + s[1] * p[1]) * (1.0 + s[2] * p[2]))
                    .collect();
                // The incompatible modes interpolate no nodal field (temperatures).
                n.resize(self.nodes(), 0.0);
                n
            }
            ElementKind::Tet4 => vec![1.0 - p[0] - p[1] - p[2], p[0], p[1], p[2]],
            ElementKind::Tet10 => {
                let l = [1.0 - p[0] - p[1] - p[2], p[0], p[1], p[2]];
                let mut n: Vec<f64> = l.iter().map(|&li| li * (2.0 * li - 1.0)).collect();
                n.extend(TET10_EDGES.iter().map(|&(i, j)| 4.0 * l[i] * l[j]));
                n
            }
        }
    }

    /// Derivatives of the shape functions with respect to the natural coordinates.
    fn dshape(self, p: &[f64; 3]) -> Vec<[f64; 3]> {
        match self {
            ElementKind::Hex8 | ElementKind::Hex8I => {
                let mut d: Vec<[f64; 3]> = HEX8_CORNERS
                    .iter()
                    .map(|s| {
                        let f: [f64; 3] = std::array::from_fn(|k| 1.0 + s[k] * p[k]);
                        [0.125 * s[0] * f[1] * f[2], 0.125 * s[1] * f[0] * f[2], 0.125 * s[2] * f[0] * f[1]]
                    })
                    .collect();
                if self == ElementKind::Hex8I {
                    d.extend([[-2.0 * p[0], 0.0, 0.0], [0.0, -2.0 * p[1], 0.0], [0.0, 0.0, -2.0 * p[2]]]);
                }
                d
            }
            ElementKind::Tet4 => vec![[-1., -1., -1.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
            ElementKind::Tet10 => {
                let l = [1.0 - p[0] - p[1] - p[2], p[0], p[1], p[2]];
                const DL: [[f64; 3]; 4] = [[-1., -1., -1.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
                let mut d: Vec<[f64; 3]> = (0..4).map(|i| DL[i].map(|g| (4.0 * l[i] - 1.0) * g)).collect();
                for (i, j) in TET10_EDGES {
                    d.push(std::array::from_fn(|k| 4.0 * (l[j] * DL[i][k] + l[i] * DL[j][k])));
                }
                d
            }
        }
    }
}

/// Corner pairs of the C3D10 mid-side nodes 5..10 (0-based corners).
pub(crate) const TET10_EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)];

/// Reference-configuration data of one element: shape gradients and weights per Gauss point.
#[derive(Clone, Debug)]
pub struct Precomputed {
    /// Per Gauss point: ∂N_a/∂X for every node.
    pub dndx: Vec<Vec<[f64; 3]>>,
    /// Per Gauss point: weight × det(∂X/∂ξ).
    pub wdet: Vec<f64>,
    /// Per Gauss point: the shape function values (to interpolate nodal temperatures).
    pub shape: Vec<Vec<f64>>,
    /// Reference volume.
    pub v0: f64,
    /// The volumetric energy is taken at each Gauss point (C3D8I) instead of on the element's mean dilatation.
    pub pointwise_volume: bool,
    /// Reference positions of the nodes beyond the geometry nodes (C3D8I's internal nodes): their
    /// displacements, not their positions, scale the incompatible modes.
    pub internal_x0: Vec<[f64; 3]>,
}

/// Shape gradients of an element at its reference nodes `x0`; `None` if the element is inverted or degenerate
/// at a Gauss point (the caller turns that into a located error).
pub fn precompute(kind: ElementKind, x0: &[[f64; 3]]) -> Option<Precomputed> {
    let ng = kind.geometry_nodes();
    if x0.len() != kind.nodes() {
        return None;
    }
    let mut pre = Precomputed {
        dndx: Vec::new(),
        wdet: Vec::new(),
        shape: Vec::new(),
        v0: 0.0,
        pointwise_volume: kind == ElementKind::Hex8I,
        internal_x0: x0[ng..].to_vec(),
    };
    let jacobian = |dn: &[[f64; 3]]| {
        let mut j = [[0.0; 3]; 3];
        for (a, d) in dn.iter().enumerate().take(ng) {
            for i in 0..3 {
                for k in 0..3 {
                    j[i][k] += x0[a][i] * d[k];
                }
            }
        }
        j
    };
    // ccx (shape8hu.f) maps the incompatible modes' derivatives with the centre Jacobian.
    let (_, inv_centre) = inverse3(&jacobian(&kind.dshape(&[0.0; 3])))?;
    for (p, w) in kind.gauss() {
        let dn = kind.dshape(&p);
        pre.shape.push(kind.shape(&p));
        let (det, inv) = inverse3(&jacobian(&dn))?;
        if det <= 0.0 {
            return None;
        }
        // ∂N/∂X = (∂X/∂ξ)^(-T) ∂N/∂ξ.
        let dx: Vec<[f64; 3]> = dn
            .iter()
            .enumerate()
            .map(|(a, d)| {
                let m = if a < ng { &inv } else { &inv_centre };
                std::array::from_fn(|i| m[0][i] * d[0] + m[1][i] * d[1] + m[2][i] * d[2])
            })
            .collect();
        pre.dndx.push(dx);
        pre.wdet.push(w * det);
        pre.v0 += w * det;
    }
    Some(pre)
}

/// Determinant and inverse of a 3×3 matrix; `None` if singular.
pub(crate) fn inverse3(m: &[[f64; 3]; 3]) -> Option<(f64, [[f64; 3]; 3])> {
    let c = |i: usize, j: usize| {
        let (i1, i2, j1, j2) = ((i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3);
        m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    if det.abs() < 1e-300 || !det.is_finite() {
        return None;
    }
    // inv[i][j] = cofactor[j][i] / det.
    Some((det, std::array::from_fn(|i| std::array::from_fn(|j| c(j, i) / det))))
}

/// Element internal force, tangent and energy at current nodal positions.
#[derive(Clone, Debug)]
pub struct ElementResponse {
    /// Internal force, 3 per node.
    pub f: [f64; 3 * MAX_NODES],
    /// Tangent, row-major (3n × 3n, stride 3·MAX_NODES).
    pub k: [[f64; 3 * MAX_NODES]; 3 * MAX_NODES],
    /// Stored energy.
    pub energy: f64,
    /// Volume-averaged right Cauchy-Green tensor (Voigt), for strain output.
    pub c_mean: [f64; 6],
    /// Mean pressure −tr σ/3 over the element's current volume (MPa).
    pub p_mean: f64,
    /// Cauchy stress averaged over the element's current volume (Voigt 11, 22, 33, 12, 23, 13; MPa); computed
    /// only with `want_stress` (the solver's own evaluations do without it).
    pub sigma_mean: [f64; 6],
    /// Whether to compute `sigma_mean` (false in [`ElementResponse::zero`]).
    pub want_stress: bool,
    /// Work space of the tangent, kept with the response so a reused response allocates nothing.
    scratch: Box<Scratch>,
}

/// Per-Gauss-point B, (w/θ) D B and q rows (row length 3n) and the n×n products of q, for the tangent.
#[derive(Clone, Debug)]
struct Scratch {
    bs: [f64; 48 * 3 * MAX_NODES],
    dbs: [f64; 48 * 3 * MAX_NODES],
    qs: [f64; 8 * 3 * MAX_NODES],
    qw: [f64; 8 * 3 * MAX_NODES],
    qq: [f64; 9 * MAX_NODES * MAX_NODES],
    rank: [f64; 9 * MAX_NODES * MAX_NODES],
}

impl ElementResponse {
    /// A zero response.
    pub fn zero() -> Self {
        ElementResponse {
            f: [0.0; 3 * MAX_NODES],
            k: [[0.0; 3 * MAX_NODES]; 3 * MAX_NODES],
            energy: 0.0,
            c_mean: [0.0; 6],
            p_mean: 0.0,
            sigma_mean: [0.0; 6],
            want_stress: false,
            scratch: Box::new(Scratch {
                bs: [0.0; 48 * 3 * MAX_NODES],
                dbs: [0.0; 48 * 3 * MAX_NODES],
                qs: [0.0; 8 * 3 * MAX_NODES],
                qw: [0.0; 8 * 3 * MAX_NODES],
                qq: [0.0; 9 * MAX_NODES * MAX_NODES],
                rank: [0.0; 9 * MAX_NODES * MAX_NODES],
            }),
        }
    }
}

/// F S Fᵀ for a second Piola-Kirchhoff stress S (Voigt 11, 22, 33, 12, 23, 13), F row-major (F[i][k] = ∂x_i/∂X_k).
fn push_forward(f: &[[f64; 3]; 3], s: &[f64; 6]) -> [f64; 6] {
    let sm = [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]];
    // A = F S (27 products), then the six entries of A Fᵀ (18): a few per cent of a Gauss point's force work.
    let a: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|l| f[i][0] * sm[0][l] + f[i][1] * sm[1][l] + f[i][2] * sm[2][l]));
    let t = |i: usize, j: usize| a[i][0] * f[j][0] + a[i][1] * f[j][1] + a[i][2] * f[j][2];
    [t(0, 0), t(1, 1), t(2, 2), t(0, 1), t(1, 2), t(0, 2)]
}

/// Von Mises equivalent of a stress (Voigt 11, 22, 33, 12, 23, 13).
pub fn von_mises(s: &[f64; 6]) -> f64 {
    let d = (s[0] - s[1]).powi(2) + (s[1] - s[2]).powi(2) + (s[2] - s[0]).powi(2);
    (0.5 * d + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])).sqrt()
}

/// Thermal loading of one element: nodal thermal strains ε_a = α(T_a − T₀,a) (empty: none) and the rule.
#[derive(Clone, Copy, Debug)]
pub struct Thermal<'a> {
    /// Nodal thermal strains (element node order), or empty.
    pub strain: &'a [f64],
    /// How the thermal stretch enters the kinematics.
    pub rule: ThermalRule,
}

impl Thermal<'_> {
    /// No thermal loading.
    pub const NONE: Thermal<'static> = Thermal { strain: &[], rule: ThermalRule::Multiplicative };
}

/// Evaluate an element; `None` if it is inverted at a Gauss point (J ≤ 0).
pub fn respond(
    pre: &Precomputed,
    x: &[[f64; 3]],
    mat: &Material,
    dirs: &[[f64; 3]],
    thermal: Thermal,
    want_k: bool,
) -> Option<ElementResponse> {
    let mut out = ElementResponse::zero();
    respond_into(pre, x, mat, dirs, thermal, want_k, &mut out)?;
    Some(out)
}

/// [`respond`] into a caller-owned response (overwritten), so a hot loop reuses one buffer; `None` if inverted.
pub fn respond_into(
    pre: &Precomputed,
    x: &[[f64; 3]],
    mat: &Material,
    dirs: &[[f64; 3]],
    thermal: Thermal,
    want_k: bool,
    out: &mut ElementResponse,
) -> Option<()> {
    // A fixed node count lets the compiler unroll the small dense loops.
    match x.len() {
        8 => kernel::<8>(pre, x, mat, dirs, thermal, want_k, out),
        4 => kernel::<4>(pre, x, mat, dirs, thermal, want_k, out),
        10 => kernel::<10>(pre, x, mat, dirs, thermal, want_k, out),
        11 => kernel::<11>(pre, x, mat, dirs, thermal, want_k, out),
        _ => None,
    }
}

#[allow(clippy::too_many_arguments)]
fn kernel<const N: usize>(
    pre: &Precomputed,
    x: &[[f64; 3]],
    mat: &Material,
    dirs: &[[f64; 3]],
    thermal: Thermal,
    want_k: bool,
    out: &mut ElementResponse,
) -> Option<()> {
    let nd = 3 * N;
    out.energy = 0.0;
    out.c_mean = [0.0; 6];
    out.f[..nd].iter_mut().for_each(|v| *v = 0.0);
    if want_k {
        for row in out.k[..nd].iter_mut() {
            row[..nd].iter_mut().for_each(|v| *v = 0.0);
        }
    }
    // Deformation gradient and thermal strain at each Gauss point (at most 8).
    let ng = pre.dndx.len();
    if ng > 8 {
        return None;
    }
    let mut fs = [[[0.0; 3]; 3]; 8];
    let mut eps = [0.0; 8];
    for g in 0..ng {
        let dn: &[[f64; 3]; N] = pre.dndx[g].as_slice().try_into().ok()?;
        let f = &mut fs[g];
        let ni = N - pre.internal_x0.len();
        for a in 0..N {
            // Σ X_a ⊗ ∇N_a = I over the geometry nodes only: the internal nodes add their displacement.
            let xa = if a < ni { x[a] } else { std::array::from_fn(|i| x[a][i] - pre.internal_x0[a - ni][i]) };
            for i in 0..3 {
                for k in 0..3 {
                    f[i][k] += xa[i] * dn[a][k];
                }
            }
        }
        if thermal.strain.len() == N {
            eps[g] = pre.shape[g].iter().zip(thermal.strain).map(|(n, e)| n * e).sum();
        }
    }
    let ccx = thermal.rule == ThermalRule::Ccx && eps[..ng].iter().any(|e| *e != 0.0);
    // CalculiX rule: the mechanical gradient F_m = F − εI with its determinant and inverse at each Gauss
    // point; the mean mechanical volume ratio J̄_m = Σ w det F_m / V0 carries the volumetric energy, as v/V0
    // does in the mean dilatation (to which it reduces for ε = 0), unless it is taken pointwise (C3D8I).
    let mut fms = [([[0.0; 3]; 3], 0.0, [[0.0; 3]; 3]); 8];
    // (U, U′, U″) of J̄_m.
    let mut vol_ccx = (0.0, 0.0, 0.0);
    if ccx {
        let mut vm = 0.0;
        for g in 0..ng {
            let fm: [[f64; 3]; 3] =
                std::array::from_fn(|i| std::array::from_fn(|k| fs[g][i][k] - if i == k { eps[g] } else { 0.0 }));
            let (jm, fminv) = inverse3(&fm)?;
            if jm <= 0.0 {
                return None;
            }
            fms[g] = (fm, jm, fminv);
            vm += pre.wdet[g] * jm;
        }
        if !pre.pointwise_volume {
            vol_ccx = mat.vol(vm / pre.v0);
        }
    }
    let mut v = 0.0;
    let mut v_th = 0.0;
    let mut s_dot_c = 0.0;
    let mut tau = [0.0; 6];
    let mut gvol = [0.0; 3 * MAX_NODES];
    // Per Gauss point B, (w/θ) D B and q in the caller's scratch; the weights of q qᵀ (see the loop's end) and
    // the geometric term's node matrix.
    let sc = &mut *out.scratch;
    let (mut q_anti, mut q_rank) = ([0.0; 8], [0.0; 8]);
    let mut geo = [[0.0; MAX_NODES]; MAX_NODES];
    // CalculiX rule: ∂J̄_m/∂x·V0 and Σ w Bᵀ(F) C_m⁻¹ (the two factors of the volumetric rank-one tangent).
    let mut gvol_m = [0.0; 3 * MAX_NODES];
    let mut h_ci = [0.0; 3 * MAX_NODES];
    for g in 0..ng {
        let dn: &[[f64; 3]; N] = pre.dndx[g].as_slice().try_into().ok()?;
        let w = pre.wdet[g];
        let f = fs[g];
        let (jac, finv) = inverse3(&f)?;
        if jac <= 0.0 {
            return None;
        }
        let cfull: [[f64; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|k| f[0][i] * f[0][k] + f[1][i] * f[1][k] + f[2][i] * f[2][k]));
        let c = [cfull[0][0], cfull[1][1], cfull[2][2], cfull[0][1], cfull[1][2], cfull[0][2]];
        for q in 0..6 {
            out.c_mean[q] += c[q] * w / pre.v0;
        }
        let mut ccx_gp = None;
        // Pointwise volumetric energy (C3D8I): U″ of this Gauss point (CalculiX rule), or (U′, U″/(θ³w)).
        let mut pw_u2 = 0.0;
        let mut pw = None;
        let (r, s, wt) = if ccx {
            // CalculiX 2.20 (calcmechstrain): the thermal strain comes off the displacement gradient,
            // F_m = F − εI, S = S(C_m) and the internal force is ∫ Bᵀ(F) S: not objective, and not the
            // derivative of an energy (its exact, non-symmetric tangent is `ccx_tangent`).
            let (fm, jm, _) = fms[g];
            let cm: [[f64; 3]; 3] = std::array::from_fn(|i| {
                std::array::from_fn(|k| fm[0][i] * fm[0][k] + fm[1][i] * fm[1][k] + fm[2][i] * fm[2][k])
            });
            let ce = [cm[0][0], cm[1][1], cm[2][2], cm[0][1], cm[1][2], cm[0][2]];
            let r = mat.iso(&ce, dirs);
            let (_, ci) = inverse3(&cm)?;
            // S_vol = U′(J̄_m) J_m C_m⁻¹ per Gauss point: for ε = 0 exactly the mean-dilatation force U′ ∂v/∂x.
            let u1 = if pre.pointwise_volume {
                let (u, u1, u2) = mat.vol(jm);
                out.energy += u * w;
                pw_u2 = u2;
                u1
            } else {
                vol_ccx.1
            };
            let sv = u1 * jm;
            let s: [f64; 6] = [
                r.s[0] + sv * ci[0][0],
                r.s[1] + sv * ci[1][1],
                r.s[2] + sv * ci[2][2],
                r.s[3] + sv * ci[0][1],
                r.s[4] + sv * ci[1][2],
                r.s[5] + sv * ci[0][2],
            ];
            out.energy += r.w * w;
            ccx_gp = Some((ci, sv));
            (r, s, w)
        } else {
            // Thermal stretch: W = θ³ W̄(C/θ²) ⇒ S = θ S̄, D = D̄/θ.
            let theta = 1.0 + eps[g];
            let t2 = theta * theta;
            let ce: [f64; 6] = std::array::from_fn(|q| c[q] / t2);
            let r = mat.iso(&ce, dirs);
            let s: [f64; 6] = std::array::from_fn(|q| r.s[q] * theta);
            out.energy += r.w * theta * t2 * w;
            v_th += theta * t2 * w;
            if pre.pointwise_volume {
                let th3 = theta * t2;
                let (u, u1, u2) = mat.vol(jac / th3);
                out.energy += th3 * w * u;
                pw = Some((u1, u2 / (th3 * w)));
            }
            (r, s, w / theta)
        };
        s_dot_c += w * (s[0] * c[0] + s[1] * c[1] + s[2] * c[2] + 2.0 * (s[3] * c[3] + s[4] * c[4] + s[5] * c[5]));
        // ∫ σ dv = ∫ F S Fᵀ dV0 (J σ = F S Fᵀ): the Kirchhoff stress of the point, weighted by its reference volume.
        if out.want_stress {
            let kirchhoff = push_forward(&f, &s);
            for q in 0..6 {
                tau[q] += w * kirchhoff[q];
            }
        }
        if let Some((u1, _)) = pw {
            s_dot_c += 3.0 * u1 * jac * w;
            if out.want_stress {
                tau[..3].iter_mut().for_each(|t| *t += u1 * jac * w);
            }
        }
        // B of this Gauss point, row-major: rows δE11, δE22, δE33, 2δE12, 2δE23, 2δE13, columns x, y, z per node.
        let bg = &mut sc.bs[6 * g * nd..6 * (g + 1) * nd];
        b_matrix::<N>(&f, dn, bg);
        // q_a = F^(-T) ∂N_a/∂X: ∂J/∂x_a = J q_a.
        let qg = &mut sc.qs[g * nd..(g + 1) * nd];
        for (a, d) in dn.iter().enumerate() {
            for i in 0..3 {
                qg[3 * a + i] = finv[0][i] * d[0] + finv[1][i] * d[1] + finv[2][i] * d[2];
            }
        }
        v += jac * w;
        let wj = w * jac;
        for c in 0..nd {
            let fi = (0..6).map(|m| sc.bs[(6 * g + m) * nd + c] * s[m]).sum::<f64>();
            match pw {
                Some((u1, _)) => out.f[c] += w * fi + u1 * wj * qg[c],
                None => {
                    out.f[c] += w * fi;
                    gvol[c] += wj * qg[c];
                }
            }
        }
        if let Some((ci, sv)) = ccx_gp {
            // B(F) of this point, row-major (built above for the force).
            let b = &sc.bs[6 * g * nd..6 * (g + 1) * nd];
            let (fm, jm, fminv) = fms[g];
            let bm = b_rows::<N>(&fm, dn);
            let mut gg = [0.0; 3 * MAX_NODES];
            let mut hg = [0.0; 3 * MAX_NODES];
            let civ = [ci[0][0], ci[1][1], ci[2][2], ci[0][1], ci[1][2], ci[0][2]];
            for (a, d) in dn.iter().enumerate() {
                for i in 0..3 {
                    let qm = fminv[0][i] * d[0] + fminv[1][i] * d[1] + fminv[2][i] * d[2];
                    gg[3 * a + i] = w * jm * qm;
                    hg[3 * a + i] = w * jm * (0..6).map(|m| b[m * nd + 3 * a + i] * civ[m]).sum::<f64>();
                    gvol_m[3 * a + i] += gg[3 * a + i];
                    h_ci[3 * a + i] += hg[3 * a + i];
                }
            }
            if want_k {
                ccx_tangent::<N>(&mut out.k, dn, b, &bm, &r.d, &ci, sv, &s, w);
                if pre.pointwise_volume {
                    // dU′ = U″ dJ_m at this point: the pointwise form of the element's rank-one term below.
                    let c = pw_u2 / w;
                    for r in 0..nd {
                        for cc in 0..nd {
                            out.k[r][cc] += c * hg[r] * gg[cc];
                        }
                    }
                }
            }
            continue;
        }
        if !want_k {
            continue;
        }
        // (w/θ)·D·B of this Gauss point (rows as B's); Σ_gp Bᵀ (w/θ) D B is one product after the loop.
        let dg = MatMut::from_row_major_slice_mut(&mut sc.dbs[6 * g * nd..6 * (g + 1) * nd], 6, nd);
        let bgm = MatRef::from_row_major_slice(&sc.bs[6 * g * nd..6 * (g + 1) * nd], 6, nd);
        matmul(dg, Accum::Replace, MatRef::from_row_major_slice(r.d.as_flattened(), 6, 6), bgm, wt, Par::Seq);
        // Geometric term (∇N_a · S ∇N_b) I, upper node triangle.
        for a in 0..N {
            let sa = [
                w * (s[0] * dn[a][0] + s[3] * dn[a][1] + s[5] * dn[a][2]),
                w * (s[3] * dn[a][0] + s[1] * dn[a][1] + s[4] * dn[a][2]),
                w * (s[5] * dn[a][0] + s[4] * dn[a][1] + s[2] * dn[a][2]),
            ];
            for bb in a..N {
                geo[a][bb] += sa[0] * dn[bb][0] + sa[1] * dn[bb][1] + sa[2] * dn[bb][2];
            }
        }
        // Weights of q qᵀ: the antisymmetric part carries U′ (per point for C3D8I, per element otherwise),
        // the rank-one part U″ (C3D8I; per element it is gvol gvolᵀ).
        match pw {
            Some((u1, c2)) => {
                q_anti[g] = u1 * wj;
                q_rank[g] = c2 * wj * wj;
            }
            None => q_anti[g] = wj,
        }
    }
    if ccx {
        out.p_mean = -s_dot_c / (3.0 * v);
        out.sigma_mean = if out.want_stress { tau.map(|t| t / v) } else { [0.0; 6] };
        if pre.pointwise_volume {
            return Some(());
        }
        let (u, _, u2) = vol_ccx;
        out.energy += pre.v0 * u;
        if want_k {
            // dU′ = U″ dJ̄_m with dJ̄_m = gvol_m·dx / V0: a rank-one, non-symmetric term.
            let c = u2 / pre.v0;
            for r in 0..nd {
                for cc in 0..nd {
                    out.k[r][cc] += c * h_ci[r] * gvol_m[cc];
                }
            }
        }
        return Some(());
    }
    let (c2, u1) = if pre.pointwise_volume {
        (0.0, 0.0)
    } else {
        let (u, u1, u2) = mat.vol(v / v_th);
        out.energy += v_th * u;
        for i in 0..nd {
            out.f[i] += u1 * gvol[i];
        }
        // The volumetric S_gp = U′ J_gp C⁻¹ has S:C = 3 U′ J_gp, and F S Fᵀ = U′ J_gp I.
        s_dot_c += 3.0 * u1 * v;
        if out.want_stress {
            tau[..3].iter_mut().for_each(|t| *t += u1 * v);
        }
        (u2 / v_th, u1)
    };
    out.p_mean = -s_dot_c / (3.0 * v);
    out.sigma_mean = if out.want_stress { tau.map(|t| t / v) } else { [0.0; 6] };
    if want_k {
        // Σ_gp Bᵀ (w/θ) D B as one product (faer's kernels, vectorised for the CPU at run time).
        let rows = 6 * ng;
        let bmat = MatRef::from_row_major_slice(&sc.bs[..rows * nd], rows, nd);
        let dmat = MatRef::from_row_major_slice(&sc.dbs[..rows * nd], rows, nd);
        let k = MatMut::from_row_major_slice_with_stride_mut(out.k.as_flattened_mut(), nd, nd, 3 * MAX_NODES);
        matmul(k, Accum::Replace, bmat.transpose(), dmat, 1.0, Par::Seq);
        // Σ w J q qᵀ weighted: the volumetric geometric term is its block-wise antisymmetric part,
        // H[(a,i),(b,j)] = Σ w J (q_ai q_bj − q_aj q_bi); C3D8I adds the pointwise rank-one Σ U″ (wJ)² q qᵀ.
        let q_product = |weights: &[f64; 8], qw: &mut [f64], into: &mut [f64]| {
            for g in 0..ng {
                for c in 0..nd {
                    qw[g * nd + c] = weights[g] * sc.qs[g * nd + c];
                }
            }
            let (lhs, rhs) = (
                MatRef::from_row_major_slice(&qw[..ng * nd], ng, nd),
                MatRef::from_row_major_slice(&sc.qs[..ng * nd], ng, nd),
            );
            matmul(
                MatMut::from_row_major_slice_mut(&mut into[..nd * nd], nd, nd),
                Accum::Replace,
                lhs.transpose(),
                rhs,
                1.0,
                Par::Seq,
            );
        };
        q_product(&q_anti, &mut sc.qw, &mut sc.qq);
        let pointwise = pre.pointwise_volume;
        if pointwise {
            q_product(&q_rank, &mut sc.qw, &mut sc.rank);
        }
        let (anti, qq, rank) = (if pointwise { 1.0 } else { u1 }, &sc.qq, &sc.rank);
        for r in 0..nd {
            for c in r..nd {
                let (i, j) = (r % 3, c % 3);
                let h = qq[r * nd + c] - qq[(r - i + j) * nd + c - j + i];
                let vol = if pointwise { rank[r * nd + c] } else { c2 * gvol[r] * gvol[c] };
                let g = if i == j { geo[r / 3][c / 3] } else { 0.0 };
                let kij = out.k[r][c] + g + anti * h + vol;
                out.k[r][c] = kij;
                out.k[c][r] = kij;
            }
        }
    }
    Some(())
}

/// Exact (non-symmetric) tangent of one Gauss point under CalculiX's thermal rule: f_a = w Bᵀ_a(F) S(C_m),
/// C_m = F_mᵀF_m, F_m = F − εI, S = S_iso + U′ J_m C_m⁻¹ (U′ held; its variation is added per element):
/// K_ab = w [Bᵀ_a(F) (D_iso + D_vol) B_b(F_m) + (∇N_a · S ∇N_b) I], D_vol = U′J_m (C⁻¹⊗C⁻¹ − C⁻¹ ⊙ C⁻¹);
/// `sv` = U′J_m; `b` is B(F) row-major (6 rows of 3N, as [`b_matrix`] builds it), `bm` B(F_m) per node.
#[allow(clippy::too_many_arguments)]
fn ccx_tangent<const N: usize>(
    k: &mut [[f64; 3 * MAX_NODES]; 3 * MAX_NODES],
    dn: &[[f64; 3]; N],
    b: &[f64],
    bm: &[[[f64; 3]; 6]; N],
    d_iso: &[[f64; 6]; 6],
    ci: &[[f64; 3]; 3],
    sv: f64,
    s: &[f64; 6],
    w: f64,
) {
    const IJ: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)];
    let mut d = *d_iso;
    for (m, &(i, j)) in IJ.iter().enumerate() {
        for (l, &(k, q)) in IJ.iter().enumerate() {
            d[m][l] += sv * (ci[i][j] * ci[k][q] - ci[i][k] * ci[j][q] - ci[i][q] * ci[j][k]);
        }
    }
    let mut db = [[[0.0; 3]; 6]; N];
    for bb in 0..N {
        for m in 0..6 {
            for j in 0..3 {
                db[bb][m][j] = w * (0..6).map(|l| d[m][l] * bm[bb][l][j]).sum::<f64>();
            }
        }
    }
    for a in 0..N {
        let sa = [
            s[0] * dn[a][0] + s[3] * dn[a][1] + s[5] * dn[a][2],
            s[3] * dn[a][0] + s[1] * dn[a][1] + s[4] * dn[a][2],
            s[5] * dn[a][0] + s[4] * dn[a][1] + s[2] * dn[a][2],
        ];
        for bb in 0..N {
            let geo = w * (sa[0] * dn[bb][0] + sa[1] * dn[bb][1] + sa[2] * dn[bb][2]);
            for i in 0..3 {
                for j in 0..3 {
                    let mut kij = 0.0;
                    for m in 0..6 {
                        kij += b[m * 3 * N + 3 * a + i] * db[bb][m][j];
                    }
                    if i == j {
                        kij += geo;
                    }
                    k[3 * a + i][3 * bb + j] += kij;
                }
            }
        }
    }
}

/// The nonlinear B matrix row-major into `out` (6 rows of 3n: δE11, δE22, δE33, 2δE12, 2δE23, 2δE13 per unit
/// δx, δy, δz of each node) for the deformation gradient `f` and the shape-function gradients `dn`.
fn b_matrix<const N: usize>(f: &[[f64; 3]; 3], dn: &[[f64; 3]; N], out: &mut [f64]) {
    let nd = 3 * N;
    for (a, d) in dn.iter().enumerate() {
        for i in 0..3 {
            let c = 3 * a + i;
            out[c] = f[i][0] * d[0];
            out[nd + c] = f[i][1] * d[1];
            out[2 * nd + c] = f[i][2] * d[2];
            out[3 * nd + c] = f[i][0] * d[1] + f[i][1] * d[0];
            out[4 * nd + c] = f[i][1] * d[2] + f[i][2] * d[1];
            out[5 * nd + c] = f[i][0] * d[2] + f[i][2] * d[0];
        }
    }
}

/// Rows of the nonlinear B matrix per node (δE11, δE22, δE33, 2δE12, 2δE23, 2δE13 per unit δx, δy, δz) for the
/// deformation gradient `f` and the shape-function gradients `dn`.
fn b_rows<const N: usize>(f: &[[f64; 3]; 3], dn: &[[f64; 3]]) -> [[[f64; 3]; 6]; N] {
    let mut b = [[[0.0; 3]; 6]; N];
    for (a, d) in dn.iter().enumerate().take(N) {
        for i in 0..3 {
            b[a][0][i] = f[i][0] * d[0];
            b[a][1][i] = f[i][1] * d[1];
            b[a][2][i] = f[i][2] * d[2];
            b[a][3][i] = f[i][0] * d[1] + f[i][1] * d[0];
            b[a][4][i] = f[i][1] * d[2] + f[i][2] * d[1];
            b[a][5][i] = f[i][0] * d[2] + f[i][2] * d[0];
        }
    }
    b
}
