//! Solid elements (C3D8 with mean dilatation, C3D4) in total Lagrangian form.
//!
//! Element energy: Σ_gp W̄(C) w + θ³V0·U(v/(θ³V0)), with v the current element volume (mean dilatation; for a
//! linear tetrahedron J is constant so this is the plain formulation) and θ = 1 + αΔT the thermal stretch.

use crate::fe::material::Material;

/// Most nodes an element can have (C3D8).
pub const MAX_NODES: usize = 8;

/// Element topology.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum ElementKind {
    /// 8-node hexahedron, Abaqus node order, 2×2×2 Gauss points, mean dilatation.
    Hex8,
    /// 4-node tetrahedron, one Gauss point.
    Tet4,
}

impl ElementKind {
    /// Number of nodes.
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::Hex8 => 8,
            ElementKind::Tet4 => 4,
        }
    }

    /// Faces in Abaqus order (S1, S2, ...), node indices local to the element, outward normals.
    pub fn faces(self) -> &'static [&'static [usize]] {
        match self {
            ElementKind::Hex8 => {
                &[&[0, 3, 2, 1], &[4, 5, 6, 7], &[0, 1, 5, 4], &[1, 2, 6, 5], &[2, 3, 7, 6], &[3, 0, 4, 7]]
            }
            ElementKind::Tet4 => &[&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[2, 0, 3]],
        }
    }

    /// Gauss points: (natural coordinates, weight).
    fn gauss(self) -> Vec<([f64; 3], f64)> {
        match self {
            ElementKind::Hex8 => {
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
        }
    }

    /// Derivatives of the shape functions with respect to the natural coordinates.
    fn dshape(self, p: &[f64; 3]) -> Vec<[f64; 3]> {
        match self {
            ElementKind::Hex8 => {
                const S: [[f64; 3]; 8] = [
                    [-1., -1., -1.],
                    [1., -1., -1.],
                    [1., 1., -1.],
                    [-1., 1., -1.],
                    [-1., -1., 1.],
                    [1., -1., 1.],
                    [1., 1., 1.],
                    [-1., 1., 1.],
                ];
                S.iter()
                    .map(|s| {
                        let f: [f64; 3] = std::array::from_fn(|k| 1.0 + s[k] * p[k]);
                        [0.125 * s[0] * f[1] * f[2], 0.125 * s[1] * f[0] * f[2], 0.125 * s[2] * f[0] * f[1]]
                    })
                    .collect()
            }
            ElementKind::Tet4 => vec![[-1., -1., -1.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
        }
    }
}

/// Reference-configuration data of one element: shape gradients and weights per Gauss point.
#[derive(Clone, Debug)]
pub struct Precomputed {
    /// Per Gauss point: ∂N_a/∂X for every node.
    pub dndx: Vec<Vec<[f64; 3]>>,
    /// Per Gauss point: weight × det(∂X/∂ξ).
    pub wdet: Vec<f64>,
    /// Reference volume.
    pub v0: f64,
}

/// Shape gradients of an element at its reference nodes `x0`; `None` if the element is inverted or degenerate
/// at a Gauss point (the caller turns that into a located error).
pub fn precompute(kind: ElementKind, x0: &[[f64; 3]]) -> Option<Precomputed> {
    let mut pre = Precomputed { dndx: Vec::new(), wdet: Vec::new(), v0: 0.0 };
    for (p, w) in kind.gauss() {
        let dn = kind.dshape(&p);
        let mut j = [[0.0; 3]; 3];
        for (a, d) in dn.iter().enumerate() {
            for i in 0..3 {
                for k in 0..3 {
                    j[i][k] += x0[a][i] * d[k];
                }
            }
        }
        let (det, inv) = inverse3(&j)?;
        if det <= 0.0 {
            return None;
        }
        // ∂N/∂X = (∂X/∂ξ)^(-T) ∂N/∂ξ.
        let dx: Vec<[f64; 3]> = dn
            .iter()
            .map(|d| std::array::from_fn(|i| inv[0][i] * d[0] + inv[1][i] * d[1] + inv[2][i] * d[2]))
            .collect();
        pre.dndx.push(dx);
        pre.wdet.push(w * det);
        pre.v0 += w * det;
    }
    Some(pre)
}

/// Determinant and inverse of a 3×3 matrix; `None` if singular.
pub fn inverse3(m: &[[f64; 3]; 3]) -> Option<(f64, [[f64; 3]; 3])> {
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
}

/// Evaluate an element; `None` if it is inverted at a Gauss point (J ≤ 0).
pub fn respond(
    pre: &Precomputed,
    x: &[[f64; 3]],
    mat: &Material,
    dirs: &[[f64; 3]],
    theta: f64,
    want_k: bool,
) -> Option<ElementResponse> {
    let n = x.len();
    let nd = 3 * n;
    let mut out = ElementResponse {
        f: [0.0; 3 * MAX_NODES],
        k: [[0.0; 3 * MAX_NODES]; 3 * MAX_NODES],
        energy: 0.0,
        c_mean: [0.0; 6],
    };
    let mut v = 0.0;
    let mut gvol = [0.0; 3 * MAX_NODES];
    let mut hvol = [[0.0; 3 * MAX_NODES]; 3 * MAX_NODES];
    let t2 = theta * theta;
    for (dn, &w) in pre.dndx.iter().zip(&pre.wdet) {
        let mut f = [[0.0; 3]; 3];
        for (a, d) in dn.iter().enumerate() {
            for i in 0..3 {
                for k in 0..3 {
                    f[i][k] += x[a][i] * d[k];
                }
            }
        }
        let (jac, finv) = inverse3(&f)?;
        if jac <= 0.0 {
            return None;
        }
        let cfull: [[f64; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|k| (0..3).map(|m| f[m][i] * f[m][k]).sum::<f64>()));
        let c = [cfull[0][0], cfull[1][1], cfull[2][2], cfull[0][1], cfull[1][2], cfull[0][2]];
        for q in 0..6 {
            out.c_mean[q] += c[q] * w / pre.v0;
        }
        // Thermal stretch: W = θ³ W̄(C/θ²) ⇒ S = θ S̄, D = D̄/θ.
        let ce: [f64; 6] = std::array::from_fn(|q| c[q] / t2);
        let r = mat.iso(&ce, dirs);
        let s: [f64; 6] = std::array::from_fn(|q| r.s[q] * theta);
        out.energy += r.w * theta * t2 * w;
        // B matrix rows per node (E11, E22, E33, 2E12, 2E23, 2E13) × (x, y, z).
        let mut b = [[[0.0; 3]; 6]; MAX_NODES];
        for (a, d) in dn.iter().enumerate() {
            for i in 0..3 {
                b[a][0][i] = f[i][0] * d[0];
                b[a][1][i] = f[i][1] * d[1];
                b[a][2][i] = f[i][2] * d[2];
                b[a][3][i] = f[i][0] * d[1] + f[i][1] * d[0];
                b[a][4][i] = f[i][1] * d[2] + f[i][2] * d[1];
                b[a][5][i] = f[i][0] * d[2] + f[i][2] * d[0];
            }
        }
        // q_a = F^(-T) ∂N_a/∂X: ∂J/∂x_a = J q_a.
        let mut q = [[0.0; 3]; MAX_NODES];
        for (a, d) in dn.iter().enumerate() {
            for i in 0..3 {
                q[a][i] = finv[0][i] * d[0] + finv[1][i] * d[1] + finv[2][i] * d[2];
            }
        }
        v += jac * w;
        for a in 0..n {
            for i in 0..3 {
                out.f[3 * a + i] += w * (0..6).map(|m| b[a][m][i] * s[m]).sum::<f64>();
                gvol[3 * a + i] += w * jac * q[a][i];
            }
        }
        if !want_k {
            continue;
        }
        // D·B per node, then Bᵀ D B + geometric term (∇N_a · S ∇N_b) I.
        let mut db = [[[0.0; 3]; 6]; MAX_NODES];
        for a in 0..n {
            for m in 0..6 {
                for i in 0..3 {
                    db[a][m][i] = (0..6).map(|l| r.d[m][l] * b[a][l][i]).sum::<f64>() / theta;
                }
            }
        }
        let sm = [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]];
        for a in 0..n {
            for bb in 0..n {
                let mut geo = 0.0;
                for k in 0..3 {
                    for l in 0..3 {
                        geo += dn[a][k] * sm[k][l] * dn[bb][l];
                    }
                }
                for i in 0..3 {
                    for j in 0..3 {
                        let mut kij = (0..6).map(|m| b[a][m][i] * db[bb][m][j]).sum::<f64>();
                        if i == j {
                            kij += geo;
                        }
                        out.k[3 * a + i][3 * bb + j] += w * kij;
                        hvol[3 * a + i][3 * bb + j] += w * jac * (q[a][i] * q[bb][j] - q[a][j] * q[bb][i]);
                    }
                }
            }
        }
    }
    let v0t = pre.v0 * theta * t2;
    let (u, u1, u2) = mat.vol(v / v0t);
    out.energy += v0t * u;
    for i in 0..nd {
        out.f[i] += u1 * gvol[i];
        if want_k {
            for j in 0..nd {
                out.k[i][j] += u2 / v0t * gvol[i] * gvol[j] + u1 * hvol[i][j];
            }
        }
    }
    Some(out)
}
