//! Solver verification: patch tests, uniaxial Yeoh under a follower traction, thick-sphere inflation
//! (the closed form of the thick incompressible sphere), objectivity under a superposed rigid motion, and a clean divergence error.

#![allow(clippy::needless_range_loop)]

use kdfem::fe::mesh::{brick, sphere_octant, Mesh};
use kdfem::fe::{
    solve, Cavity, CavityControl, CavityMode, Dof, FeError, FeModel, Material, Prescribed, PressureLoad, RigidBody,
    SolverOptions, Step,
};

fn model_of(mesh: &Mesh, mat: Material) -> FeModel {
    FeModel::from_mesh(mesh, mat)
}

fn fix(node: usize, dir: usize, value: f64) -> Prescribed {
    Prescribed { dof: Dof::Node { node, dir }, value, amplitude: None }
}

use crate::common::boundary_faces;

fn patch(tets: bool) {
    let mut mesh = brick([3, 3, 3], [1.0, 1.0, 1.0], tets);
    // Distort the interior so the patch is irregular.
    for (i, x) in mesh.nodes.iter_mut().enumerate() {
        let interior = x.iter().all(|&v| v > 1e-9 && v < 1.0 - 1e-9);
        if interior {
            x[0] += 0.06 * (i as f64).sin();
            x[1] += 0.05 * (1.7 * i as f64).cos();
            x[2] -= 0.04 * (0.3 * i as f64).sin();
        }
    }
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
    for (i, x) in mesh.nodes.iter().enumerate() {
        for d in 0..3 {
            let want: f64 = (0..3).map(|k| h[d][k] * x[k]).sum();
            assert!(
                (sol.displacements[i][d] - want).abs() < 1e-9,
                "node {i} dof {d}: {} vs {want}",
                sol.displacements[i][d]
            );
        }
    }
}

#[test]
fn patch_test_hex8_reproduces_a_homogeneous_finite_strain() {
    patch(false);
}

#[test]
fn patch_test_tet4_reproduces_a_homogeneous_finite_strain() {
    patch(true);
}

#[test]
fn yeoh_uniaxial_follower_traction_gives_the_closed_form_stretch() {
    // Incompressible uniaxial Yeoh: σ = 2 W'(I1)(λ² − 1/λ), I1 = λ² + 2/λ; traction σ applied as a negative
    // follower pressure on x = 1 (Cauchy traction), symmetry on x = 0, y = 0, z = 0.
    let c = [0.0146, -0.0189, 0.041];
    let lam: f64 = 1.5;
    let x = lam * lam + 2.0 / lam - 3.0;
    let sigma = 2.0 * (c[0] + 2.0 * c[1] * x + 3.0 * c[2] * x * x) * (lam * lam - 1.0 / lam);
    let mesh = brick([2, 2, 2], [1.0, 1.0, 1.0], false);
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
    let faces: Vec<Vec<usize>> =
        boundary_faces(&m).into_iter().filter(|f| f.iter().all(|&n| (mesh.nodes[n][0] - 1.0).abs() < 1e-12)).collect();
    assert_eq!(faces.len(), 4);
    st.pressures.push(PressureLoad { faces, value: -sigma, amplitude: None, start: 0.0 });
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("uniaxial solves");
    let corner = mesh.nodes.iter().position(|p| (p[0] - 1.0).abs() < 1e-12 && p[1] > 0.99 && p[2] > 0.99).unwrap();
    let got = 1.0 + sol.displacements[corner][0];
    assert!((got - lam).abs() / lam < 2e-3, "stretch {got} vs {lam}");
    let lat = 1.0 + sol.displacements[corner][1];
    assert!((lat - 1.0 / lam.sqrt()).abs() < 3e-3, "lateral stretch {lat} vs {}", 1.0 / lam.sqrt());
}

/// Octant model of the thick sphere A = 1, B = 2 with symmetry planes and the inner cavity.
fn sphere_model(n: usize, layers: usize, grading: f64) -> FeModel {
    let mesh = sphere_octant(1.0, 2.0, n, layers, grading);
    // Nearly incompressible: K = 2/D1 = 5000 μ0.
    let mut m =
        model_of(&mesh, Material::Yeoh { c: [0.0146, -0.0189, 0.041], d1: 2.0 / (5000.0 * 0.0292), fibre: None });
    m.cavities.push(Cavity { name: "NP".into(), faces: mesh.inner.iter().map(|t| t.to_vec()).collect() });
    m
}

fn symmetry(m: &FeModel) -> Vec<Prescribed> {
    let mut v = Vec::new();
    for (i, p) in m.nodes.iter().enumerate() {
        for d in 0..3 {
            if p[d].abs() < 1e-9 {
                v.push(fix(i, d, 0.0));
            }
        }
    }
    v
}

#[test]
fn thick_sphere_inflation_matches_fe_anchors_1_8() {
    let nl: Vec<f64> =
        std::env::var("FE_SPHERE").unwrap_or("4,12,1.5".into()).split(",").map(|s| s.parse().unwrap()).collect();
    let mut m = sphere_model(nl[0] as usize, nl[1] as usize, nl[2]);
    let targets = [(1.1, 0.00771), (1.3, 0.02260), (1.5, 0.10098)];
    for (k, &(a, _)) in targets.iter().enumerate() {
        let mut st = Step::new(&format!("a={a}"), if k == 0 { 2 } else { 3 });
        if k == 0 {
            st.prescribed = symmetry(&m);
        }
        st.cavities.push(CavityControl { cavity: 0, mode: CavityMode::VolumeRatio(a * a * a) });
        m.steps.push(st);
    }
    let sol = solve(&m, &SolverOptions::default()).expect("sphere solves");
    for (k, &(a, p_ref)) in targets.iter().enumerate() {
        let last = sol.increments.iter().rfind(|r| r.step == k + 1).unwrap();
        let p = last.cavities[0].pressure;
        eprintln!("a = {a}: p = {p:.6} MPa (reference {p_ref})");
        assert!((p - p_ref).abs() / p_ref < 0.01, "a = {a}: p = {p} vs {p_ref}");
    }
}

/// Brick between two rigid plates (bottom RP 0, top RP 1) whose whole boundary is a held-volume cavity.
fn plated_brick() -> FeModel {
    let mesh = brick([2, 2, 2], [1.0, 1.0, 1.0], false);
    let mut m = model_of(&mesh, Material::linear_elastic(1.0, 0.3));
    let faces = boundary_faces(&m);
    m.cavities.push(Cavity { name: "C".into(), faces: faces.clone() });
    let on = |z: f64| (0..mesh.nodes.len()).filter(|&i| (mesh.nodes[i][2] - z).abs() < 1e-12).collect::<Vec<_>>();
    m.rigid_bodies.push(RigidBody { name: "L5".into(), ref_point: [0.5, 0.5, 0.0], nodes: on(0.0) });
    m.rigid_bodies.push(RigidBody { name: "L4".into(), ref_point: [0.5, 0.5, 1.0], nodes: on(1.0) });
    m
}

fn rigid(body: usize, vals: [f64; 6]) -> Vec<Prescribed> {
    (0..6).map(|dof| Prescribed { dof: Dof::Rigid { body, dof }, value: vals[dof], amplitude: None }).collect()
}

#[test]
fn superposed_rigid_motion_leaves_pressure_strain_and_reaction_unchanged() {
    use kdfem::kinematics::{compose, rotvec_to_matrix};
    use nalgebra::Vector3;
    let u1 = Vector3::new(0.05, 0.0, -0.15);
    let phi1 = Vector3::new(0.15, 0.0, 0.0);
    let mut a = plated_brick();
    let mut st = Step::new("move", 6);
    st.prescribed = rigid(0, [0.0; 6]);
    st.prescribed.extend(rigid(1, [u1.x, u1.y, u1.z, phi1.x, phi1.y, phi1.z]));
    a.steps.push(st);
    // Same motion followed by a rigid rotation Q (about the origin) and a translation t of everything.
    let q = Vector3::new(0.3, -0.5, 0.7);
    let qm = rotvec_to_matrix(&q);
    let t = Vector3::new(1.0, 2.0, 3.0);
    let mut b = plated_brick();
    let r0 = Vector3::new(0.5, 0.5, 0.0);
    let r1 = Vector3::new(0.5, 0.5, 1.0);
    let v0 = qm * r0 + t - r0;
    let v1 = qm * (r1 + u1) + t - r1;
    let p1 = compose(&q, &phi1);
    let mut st = Step::new("move", 6);
    st.prescribed = rigid(0, [v0.x, v0.y, v0.z, q.x, q.y, q.z]);
    st.prescribed.extend(rigid(1, [v1.x, v1.y, v1.z, p1.x, p1.y, p1.z]));
    b.steps.push(st);
    let opts = SolverOptions::default();
    let (sa, sb) = (solve(&a, &opts).expect("A solves"), solve(&b, &opts).expect("B solves"));
    let (la, lb) = (sa.increments.last().unwrap(), sb.increments.last().unwrap());
    let (pa, pb) = (la.cavities[0].pressure, lb.cavities[0].pressure);
    assert!(pa.abs() > 1e-3, "the held volume must build a pressure: {pa}");
    assert!((pa - pb).abs() < 1e-6 * pa.abs(), "pressure {pa} vs {pb}");
    assert!((la.cavities[0].volume - lb.cavities[0].volume).abs() < 1e-9);
    let (ea, eb) = (la.strains[0].max_principal_log_strain, lb.strains[0].max_principal_log_strain);
    assert!((ea - eb).abs() < 1e-6 * ea.abs(), "strain {ea} vs {eb}");
    let fa = Vector3::from(la.reactions[1].force);
    let fb = Vector3::from(lb.reactions[1].force);
    assert!((qm * fa - fb).norm() < 1e-6 * fa.norm(), "reaction {fa} rotated vs {fb}");
    let (ma, mb) = (Vector3::from(la.reactions[1].moment), Vector3::from(lb.reactions[1].moment));
    assert!((qm * ma - mb).norm() < 1e-6 * ma.norm().max(1e-9), "moment {ma} rotated vs {mb}");
    // Equilibrium: the two plates carry equal and opposite forces.
    let f0 = Vector3::from(la.reactions[0].force);
    assert!((f0 + fa).norm() < 1e-6 * fa.norm(), "plates {f0} + {fa}");
}

#[test]
fn crushing_a_brick_ends_with_a_typed_divergence_error() {
    let mesh = brick([2, 2, 2], [1.0, 1.0, 1.0], false);
    let mut m = model_of(&mesh, Material::linear_elastic(1.0, 0.3));
    let mut st = Step::new("crush", 1);
    st.min_increment = 0.3;
    for (i, p) in mesh.nodes.iter().enumerate() {
        if p[2].abs() < 1e-12 {
            st.prescribed.extend((0..3).map(|d| fix(i, d, 0.0)));
        }
        if (p[2] - 1.0).abs() < 1e-12 {
            st.prescribed.push(fix(i, 2, -1.5));
        }
    }
    m.steps.push(st);
    match solve(&m, &SolverOptions::default()) {
        Err(e @ FeError::Diverged { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("increment") && msg.contains("node") && msg.contains("element"), "{msg}");
        }
        other => panic!("expected a divergence error, got {other:?}"),
    }
}
