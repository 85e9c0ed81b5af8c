//! The element-mean Cauchy stress (`ElementResponse::sigma_mean`) against small-strain closed forms: confined
//! compression of a cube (C3D8 with mean dilatation, C3D8I with its pointwise volume) and of tetrahedra (C3D4,
//! C3D10), and its objectivity.

use kdfem::fe::element::{precompute, respond_into, von_mises, ElementKind, ElementResponse, Thermal};
use kdfem::fe::mesh::brick;
use kdfem::fe::Material;
use nalgebra::{Rotation3, Vector3};

/// The element's mean stress with its reference nodes `x0` carried to `x(p)`.
fn sigma(kind: ElementKind, x0: &[[f64; 3]], x: impl Fn(Vector3<f64>) -> Vector3<f64>) -> ([f64; 6], f64) {
    let mat = Material::linear_elastic(10.0, 0.3);
    let pre = precompute(kind, x0).expect("a valid element");
    // A C3D8I's last three entries are its incompatible modes' (at the centroid): left at zero amplitude.
    let nodes = if kind == ElementKind::Hex8I { 8 } else { x0.len() };
    let xs: Vec<[f64; 3]> =
        x0.iter().enumerate().map(|(i, &p)| if i < nodes { x(Vector3::from(p)).into() } else { p }).collect();
    let mut r = ElementResponse::zero();
    r.want_stress = true;
    respond_into(&pre, &xs, &mat, &[], Thermal::NONE, false, &mut r).expect("not inverted");
    (r.sigma_mean, r.p_mean)
}

fn elements() -> Vec<(ElementKind, Vec<[f64; 3]>)> {
    // One C3D8 of the unit cube, its nodes in the element's order.
    let grid = brick([1, 1, 1], [1.0, 1.0, 1.0], false);
    let cube: Vec<[f64; 3]> = grid.elements[0].iter().map(|&n| grid.nodes[n]).collect();
    let tet: Vec<[f64; 3]> = vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
    let mid = |a: usize, b: usize| std::array::from_fn(|i| 0.5 * (tet[a][i] + tet[b][i]));
    let mut tet10 = tet.clone();
    tet10.extend([mid(0, 1), mid(1, 2), mid(2, 0), mid(0, 3), mid(1, 3), mid(2, 3)]);
    let mut hex8i = cube.clone();
    hex8i.extend([[0.5; 3]; 3]);
    vec![(ElementKind::Hex8, cube), (ElementKind::Hex8I, hex8i), (ElementKind::Tet4, tet), (ElementKind::Tet10, tet10)]
}

#[test]
fn confined_compression_gives_the_small_strain_stresses() {
    // u = (0, 0, ε z): σ_zz = (K + 4μ/3) ε, σ_xx = σ_yy = (K − 2μ/3) ε, so the von Mises stress is 2μ|ε| and the
    // pressure −K ε (E = 10, ν = 0.3: μ = 3.846, K = 8.333 MPa); the neglected terms are O(ε²).
    let (e, nu, eps) = (10.0, 0.3, -1e-5);
    let (mu, k) = (e / (2.0 * (1.0 + nu)), e / (3.0 * (1.0 - 2.0 * nu)));
    for (kind, x0) in elements() {
        let (s, p) = sigma(kind, &x0, |p| p + Vector3::new(0.0, 0.0, eps * p.z));
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * b.abs();
        assert!(close(s[2], (k + 4.0 * mu / 3.0) * eps) && close(s[0], (k - 2.0 * mu / 3.0) * eps), "{kind:?}: {s:?}");
        assert!(close(s[1], s[0]) && s[3].abs() + s[4].abs() + s[5].abs() < 1e-12, "{kind:?}: {s:?}");
        assert!(close(von_mises(&s), 2.0 * mu * eps.abs()), "{kind:?}: Mises {}", von_mises(&s));
        assert!(close(p, -k * eps), "{kind:?}: p {p}");
        assert!((p + (s[0] + s[1] + s[2]) / 3.0).abs() < 1e-12, "the mean pressure is −tr σ/3");
    }
}

#[test]
fn the_stress_rotates_with_the_body() {
    // A finite stretch, then a rigid rotation R: σ becomes R σ Rᵀ, so its invariants (von Mises, pressure) stay.
    let r = *Rotation3::from_euler_angles(0.5, -0.3, 0.9).matrix();
    let stretch = |p: Vector3<f64>| Vector3::new(1.1 * p.x + 0.05 * p.y, 0.95 * p.y, 1.2 * p.z);
    for (kind, x0) in elements() {
        let (s0, p0) = sigma(kind, &x0, stretch);
        let (s1, p1) = sigma(kind, &x0, |p| r * stretch(p) + Vector3::new(3.0, -1.0, 2.0));
        assert!((von_mises(&s1) - von_mises(&s0)).abs() < 1e-9 * von_mises(&s0), "{kind:?}");
        assert!((p1 - p0).abs() < 1e-9 * p0.abs(), "{kind:?}");
        let m = |s: [f64; 6]| nalgebra::Matrix3::new(s[0], s[3], s[5], s[3], s[1], s[4], s[5], s[4], s[2]);
        assert!((r * m(s0) * r.transpose() - m(s1)).abs().max() < 1e-9 * von_mises(&s0), "{kind:?}");
    }
}
