//! Concentrated loads: a force on a rigid plate's reference point (the plate free along the force, every other
//! DOF prescribed) and forces on nodes, checked against the uniaxial closed form and against the same model
//! driven by displacement.

use kdfem::fe::mesh::brick;
use kdfem::fe::{
    solve, Amplitude, ConcentratedLoad, Dof, FeModel, LoadTarget, Material, Prescribed, RigidBody, SolverOptions, Step,
};
use nalgebra::Vector3;

use crate::common;

/// Young's modulus (MPa) and the brick's side (mm): ν = 0 makes the plated brick uniaxial.
const E: f64 = 10.0;
const SIDE: f64 = 1.0;

/// A unit brick between a held bottom plate (body 0) and a top plate (body 1).
fn plated(n: usize) -> FeModel {
    let mesh = brick([n, n, n], [SIDE; 3], false);
    let mut m = FeModel::from_mesh(&mesh, Material::linear_elastic(E, 0.0));
    let on = |z: f64| (0..mesh.nodes.len()).filter(|&i| (mesh.nodes[i][2] - z).abs() < 1e-12).collect::<Vec<_>>();
    m.rigid_bodies.push(RigidBody { name: "BOTTOM".into(), ref_point: [0.5, 0.5, 0.0], nodes: on(0.0) });
    m.rigid_bodies.push(RigidBody { name: "TOP".into(), ref_point: [0.5, 0.5, SIDE], nodes: on(SIDE) });
    m
}

fn held(body: usize, vals: [f64; 6]) -> Vec<Prescribed> {
    (0..6).map(|dof| Prescribed { dof: Dof::Rigid { body, dof }, value: vals[dof], amplitude: None }).collect()
}

fn top_load(direction: [f64; 3], value: f64, amplitude: Option<Amplitude>) -> ConcentratedLoad {
    ConcentratedLoad { target: LoadTarget::Rigid { body: 1, direction }, value, amplitude }
}

#[test]
fn a_force_on_a_free_plate_compresses_the_brick_by_f_l_over_e_a() {
    // σ = F/A with F = −0.01 N on 1 mm²: strain −1e-3, so the neo-Hooke brick is linear to ~1e-3.
    let f = -0.01;
    let mut m = plated(2);
    let mut st = Step::new("load", 4);
    st.prescribed = held(0, [0.0; 6]);
    st.prescribed.extend(held(1, [0.0; 6]));
    st.loads.push(top_load([0.0, 0.0, 1.0], f, None));
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("solves");
    assert_eq!(sol.increments.len(), 4);
    for inc in &sol.increments {
        let applied = f * inc.time;
        let axial = inc.reactions[1].force[2];
        assert!((axial - applied).abs() <= 1e-3 * applied.abs(), "t {}: {axial} vs {applied}", inc.time);
    }
    let top = m.rigid_bodies[1].nodes[0];
    let dz = sol.displacements[top][2];
    let closed = f * SIDE / (E * SIDE * SIDE);
    assert!((dz - closed).abs() <= 2e-3 * closed.abs(), "δ {dz} vs F L/(E A) {closed}");
    // The plate moves along the force only: every top node by the same amount.
    for &n in &m.rigid_bodies[1].nodes {
        let u = sol.displacements[n];
        assert!(u[0].abs() < 1e-12 && u[1].abs() < 1e-12 && (u[2] - dz).abs() < 1e-12, "node {n}: {u:?}");
    }
}

#[test]
fn an_oblique_force_matches_the_displacement_driven_model() {
    // The plate is free along d (40° from the axis, in the y-z plane), with a prescribed tilt and a prescribed
    // sideways shift; the load-driven solve must land where the displacement-driven one needs the same force.
    let a = 40f64.to_radians();
    let d = [0.0, a.sin(), a.cos()];
    let shift = [0.01, 0.0, 0.0];
    let tilt = 0.02;
    let f = -0.02;
    let mut m = plated(2);
    let mut st = Step::new("load", 5);
    st.prescribed = held(0, [0.0; 6]);
    st.prescribed.extend(held(1, [shift[0], shift[1], shift[2], tilt, 0.0, 0.0]));
    st.loads.push(top_load(d, f, None));
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("load-driven solves");
    let last = sol.increments.last().unwrap();
    let fd = Vector3::from(last.reactions[1].force).dot(&Vector3::from(d));
    assert!((fd - f).abs() <= 1e-3 * f.abs(), "force along d {fd} vs {f}");
    // Where the plate went: the prescribed shift plus s·d.
    let top = m.rigid_bodies[1].nodes[0];
    let (x0, u) = (Vector3::from(m.nodes[top]), Vector3::from(sol.displacements[top]));
    let rp = Vector3::from(m.rigid_bodies[1].ref_point);
    let r = kdfem::kinematics::rotvec_to_matrix(&Vector3::new(tilt, 0.0, 0.0));
    let t = x0 + u - rp - r * (x0 - rp) - Vector3::from(shift);
    let s = t.dot(&Vector3::from(d));
    assert!((t - Vector3::from(d) * s).norm() < 1e-10, "translation {t} is not along d");
    // The same motion prescribed: the reaction along d is the force that was applied.
    let mut k = plated(2);
    let mut st = Step::new("move", 5);
    st.prescribed = held(0, [0.0; 6]);
    let v: [f64; 3] = std::array::from_fn(|i| shift[i] + s * d[i]);
    st.prescribed.extend(held(1, [v[0], v[1], v[2], tilt, 0.0, 0.0]));
    k.steps.push(st);
    let kin = solve(&k, &SolverOptions::default()).expect("displacement-driven solves");
    let kl = kin.increments.last().unwrap();
    let fk = Vector3::from(kl.reactions[1].force).dot(&Vector3::from(d));
    assert!((fk - f).abs() <= 2e-3 * f.abs(), "displacement-driven reaction along d {fk} vs {f}");
}

#[test]
fn an_amplitude_drives_the_load_and_a_later_step_keeps_it() {
    let f = -0.01;
    let amp = Amplitude { points: vec![(0.0, 0.0), (0.5, 1.0), (1.0, 0.5)], total_time: false };
    let mut m = plated(1);
    let mut s1 = Step::new("load", 8);
    s1.prescribed = held(0, [0.0; 6]);
    s1.prescribed.extend(held(1, [0.0; 6]));
    s1.loads.push(top_load([0.0, 0.0, 1.0], f, Some(amp.clone())));
    m.steps.push(s1);
    m.steps.push(Step::new("hold", 2));
    let sol = solve(&m, &SolverOptions::default()).expect("solves");
    for inc in &sol.increments {
        let want = if inc.step == 1 { f * amp.at(inc.time) } else { f * 0.5 };
        let got = inc.reactions[1].force[2];
        assert!((got - want).abs() <= 1e-3 * want.abs().max(1e-6), "step {} t {}: {got} vs {want}", inc.step, inc.time);
    }
}

#[test]
fn nodal_forces_with_consistent_weights_stretch_the_brick_uniformly() {
    // A 2×2 top face under a uniform traction: corner, edge and centre nodes carry 1/16, 1/8 and 1/4 of it.
    let total = 0.01;
    let mesh = brick([2, 2, 2], [SIDE; 3], false);
    let mut m = FeModel::from_mesh(&mesh, Material::linear_elastic(E, 0.0));
    let mut st = Step::new("pull", 4);
    for (i, x) in mesh.nodes.iter().enumerate() {
        if x[2].abs() < 1e-12 {
            st.prescribed.extend((0..3).map(|dir| Prescribed {
                dof: Dof::Node { node: i, dir },
                value: 0.0,
                amplitude: None,
            }));
        }
        if (x[2] - SIDE).abs() < 1e-12 {
            let inner = |v: f64| (v - 0.5 * SIDE).abs() < 1e-12;
            let w = match (inner(x[0]), inner(x[1])) {
                (true, true) => 0.25,
                (false, false) => 1.0 / 16.0,
                _ => 0.125,
            };
            st.loads.push(ConcentratedLoad {
                target: LoadTarget::Node { node: i, dir: 2 },
                value: w * total,
                amplitude: None,
            });
        }
    }
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("solves");
    let closed = total * SIDE / (E * SIDE * SIDE);
    for (i, x) in mesh.nodes.iter().enumerate() {
        if (x[2] - SIDE).abs() < 1e-12 {
            let uz = sol.displacements[i][2];
            assert!((uz - closed).abs() <= 2e-3 * closed, "node {i}: {uz} vs {closed}");
        }
    }
}

#[test]
fn a_loaded_plate_on_a_held_volume_converges_quadratically() {
    use kdfem::fe::{Cavity, CavityControl, CavityMode};
    let mut m = plated(2);
    let faces = common::boundary_faces(&m);
    m.cavities.push(Cavity { name: "C".into(), faces: faces.clone() });
    let mut st = Step::new("load", 4);
    st.prescribed = held(0, [0.0; 6]);
    st.prescribed.extend(held(1, [0.01, 0.0, 0.0, 0.05, 0.0, 0.0]));
    st.loads.push(top_load([0.0, 0.3f64.sin(), 0.3f64.cos()], -0.5, None));
    st.cavities.push(CavityControl { cavity: 0, mode: CavityMode::HoldMass });
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("solves");
    let its: Vec<usize> = sol.increments.iter().map(|i| i.iterations).collect();
    eprintln!("iterations {its:?}");
    assert!(its.iter().all(|&i| i <= 6), "{its:?}");
}

#[test]
fn a_released_plate_goes_from_its_held_reaction_to_the_load() {
    // Step 1 squeezes the brick by 1e-3 (held reaction R = −E A ε = −0.01 N); step 2 loads the plate with
    // F = −0.02 N: the force on the plate runs linearly from R to F over the step, as ABAQUS ramps a released
    // reaction down while a new load ramps up.
    let (r_held, f) = (-E * 1e-3, -0.02);
    let mut m = plated(2);
    let mut s1 = Step::new("squeeze", 2);
    s1.prescribed = held(0, [0.0; 6]);
    s1.prescribed.extend(held(1, [0.0, 0.0, -1e-3, 0.0, 0.0, 0.0]));
    m.steps.push(s1);
    let mut s2 = Step::new("load", 4);
    s2.loads.push(top_load([0.0, 0.0, 1.0], f, None));
    m.steps.push(s2);
    let sol = solve(&m, &SolverOptions::default()).expect("solves");
    let end1 = sol.increments.iter().rfind(|i| i.step == 1).unwrap().reactions[1].force[2];
    assert!((end1 - r_held).abs() <= 2e-3 * r_held.abs(), "held reaction {end1} vs {r_held}");
    for inc in sol.increments.iter().filter(|i| i.step == 2) {
        let want = end1 + (f - end1) * inc.time;
        let got = inc.reactions[1].force[2];
        assert!((got - want).abs() <= 1e-3 * want.abs(), "t {}: {got} vs {want}", inc.time);
    }
}
