//! C3D10: patch test on an irregular mesh and uniaxial Yeoh under a follower traction (quadratic faces).

#![allow(clippy::needless_range_loop)]

use kdfem::fe::mesh::{brick, to_tet10, Mesh};
use kdfem::fe::{solve, Dof, ElementKind, FeModel, Material, Prescribed, PressureLoad, SolverOptions, Step};

fn model_of(mesh: &Mesh, mat: Material) -> FeModel {
    FeModel::from_mesh(mesh, mat)
}

fn fix(node: usize, dir: usize, value: f64) -> Prescribed {
    Prescribed { dof: Dof::Node { node, dir }, value, amplitude: None }
}

#[test]
fn patch_test_tet10_reproduces_a_homogeneous_finite_strain() {
    let mut lin = brick([2, 2, 2], [1.0, 1.0, 1.0], true);
    for (i, x) in lin.nodes.iter_mut().enumerate() {
        if x.iter().all(|&v| v > 1e-9 && v < 1.0 - 1e-9) {
            x[0] += 0.07 * (i as f64).sin();
            x[1] += 0.05 * (1.7 * i as f64).cos();
            x[2] -= 0.06 * (0.3 * i as f64).sin();
        }
    }
    let mesh = to_tet10(&lin);
    assert_eq!(mesh.elements.len(), 48);
    // 27 corners + one node per edge of the Kuhn-split 2×2×2 grid.
    assert_eq!(mesh.nodes.len(), 125);
    let mut m = model_of(&mesh, Material::linear_elastic(10.0, 0.3));
    let h = [[0.10, 0.05, -0.02], [0.03, -0.08, 0.04], [-0.05, 0.02, 0.12]];
    let mut st = Step::new("affine", 2);
    for (i, x) in mesh.nodes.iter().enumerate() {
        if x.iter().any(|&v| v.abs() < 1e-9 || (v - 1.0).abs() < 1e-9) {
            for d in 0..3 {
                st.prescribed.push(fix(i, d, (0..3).map(|k| h[d][k] * x[k]).sum()));
            }
        }
    }
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("patch test solves");
    let mut free = 0;
    for (i, x) in mesh.nodes.iter().enumerate() {
        if x.iter().all(|&v| v > 1e-9 && v < 1.0 - 1e-9) {
            free += 1;
        }
        for d in 0..3 {
            let want: f64 = (0..3).map(|k| h[d][k] * x[k]).sum();
            let got = sol.displacements[i][d];
            assert!((got - want).abs() < 1e-9, "node {i} dof {d}: {got} vs {want}");
        }
    }
    assert!(free > 20, "the patch has free interior nodes ({free})");
}

#[test]
fn tet10_yeoh_uniaxial_follower_traction_gives_the_closed_form_stretch() {
    // Incompressible uniaxial Yeoh: σ = 2 W'(I1)(λ² − 1/λ), I1 = λ² + 2/λ, applied as a negative follower
    // pressure on the 6-node faces of x = 1; symmetry on x = 0, y = 0, z = 0.
    let c = [0.0146, -0.0189, 0.041];
    let lam: f64 = 1.5;
    let x = lam * lam + 2.0 / lam - 3.0;
    let sigma = 2.0 * (c[0] + 2.0 * c[1] * x + 3.0 * c[2] * x * x) * (lam * lam - 1.0 / lam);
    let mesh = to_tet10(&brick([1, 1, 1], [1.0, 1.0, 1.0], true));
    // K = 2/D1 = 2000 μ0: the compressible answer is within ~0.1 % of the incompressible one.
    let mut m = model_of(&mesh, Material::Yeoh { c, d1: 2.0 / (2000.0 * 0.0292), fibre: None });
    let mut st = Step::new("pull", 10);
    for (i, p) in mesh.nodes.iter().enumerate() {
        for d in 0..3 {
            if p[d].abs() < 1e-12 {
                st.prescribed.push(fix(i, d, 0.0));
            }
        }
    }
    let mut faces = Vec::new();
    for e in &m.elements {
        for f in ElementKind::Tet10.faces() {
            let face: Vec<usize> = f.iter().map(|&k| e.nodes[k]).collect();
            if face.iter().all(|&n| (mesh.nodes[n][0] - 1.0).abs() < 1e-12) {
                faces.push(face);
            }
        }
    }
    assert_eq!(faces.len(), 2);
    st.pressures.push(PressureLoad { faces, value: -sigma, amplitude: None, start: 0.0 });
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("uniaxial solves");
    for (i, p) in mesh.nodes.iter().enumerate() {
        // Homogeneous: every node moves as x = diag(λ, 1/√λ, 1/√λ) X.
        let want = [(lam - 1.0) * p[0], (1.0 / lam.sqrt() - 1.0) * p[1], (1.0 / lam.sqrt() - 1.0) * p[2]];
        for d in 0..3 {
            let got = sol.displacements[i][d];
            assert!((got - want[d]).abs() < 3e-3, "node {i} dof {d}: {got} vs {}", want[d]);
        }
    }
}
