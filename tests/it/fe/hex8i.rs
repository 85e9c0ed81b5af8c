//! The incompatible-modes hexahedron (C3D8I as CalculiX builds it): its tangent and force against finite
//! differences, a patch test on a parallelepiped mesh, pure bending against beam theory (where the
//! fully integrated C3D8 locks in shear), objectivity, and the deck adapter giving each C3D8I its 3 internal
//! nodes.

#![allow(clippy::needless_range_loop)]

use kdfem::fe::element::{precompute, respond, Thermal};
use kdfem::fe::mesh::brick;
use kdfem::fe::{
    solve, Dof, ElementKind, FeModel, FibreLaw, Material, Prescribed, RigidBody, SolverOptions, Step, ThermalRule,
};
use kdfem::fe_adapter::{model_from_input, DeckOptions};

fn fix(node: usize, dir: usize, value: f64) -> Prescribed {
    Prescribed { dof: Dof::Node { node, dir }, value, amplitude: None }
}

/// A distorted (not parallelepiped) element with its 3 internal nodes at the centre, and a deformed state
/// with nonzero incompatible-mode displacements.
fn distorted() -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let mut x0: Vec<[f64; 3]> = vec![
        [0.0, 0.0, 0.0],
        [1.1, 0.1, 0.0],
        [1.0, 0.9, 0.1],
        [-0.1, 1.0, 0.0],
        [0.1, 0.0, 1.0],
        [1.0, 0.0, 1.2],
        [1.2, 1.1, 1.0],
        [0.0, 0.9, 0.9],
    ];
    let c: [f64; 3] = std::array::from_fn(|k| x0.iter().map(|x| x[k]).sum::<f64>() / 8.0);
    x0.extend([c, c, c]);
    let x = x0
        .iter()
        .enumerate()
        .map(|(a, p)| {
            let s = a as f64;
            [
                p[0] + 0.08 * p[1] + 0.03 * (1.3 * s).sin(),
                p[1] - 0.05 * p[2] + 0.02 * (0.7 * s).cos(),
                p[2] * 0.93 + 0.04 * p[0] + 0.025 * (2.1 * s).sin(),
            ]
        })
        .collect();
    (x0, x)
}

/// Largest difference between the analytic tangent and central differences of the internal force,
/// relative to the largest tangent entry, and between the force and central differences of the energy.
fn fd_errors(mat: &Material, dirs: &[[f64; 3]], strain: &[f64], rule: ThermalRule) -> (f64, f64) {
    fd_errors_of(ElementKind::Hex8I, mat, dirs, strain, rule)
}

/// [`fd_errors`] for `kind`: Hex8I on the 11 nodes, Hex8 (mean dilatation) on the 8 corners.
fn fd_errors_of(kind: ElementKind, mat: &Material, dirs: &[[f64; 3]], strain: &[f64], rule: ThermalRule) -> (f64, f64) {
    let (mut x0, mut x) = distorted();
    if kind == ElementKind::Hex8 {
        x0.truncate(8);
        x.truncate(8);
    }
    let pre = precompute(kind, &x0).expect("a valid element");
    let th = Thermal { strain, rule };
    let r = respond(&pre, &x, mat, dirs, th, true).expect("not inverted");
    let n = 3 * x.len();
    let h = 1e-6;
    let (mut kerr, mut kmax, mut ferr, mut fmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for c in 0..n {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[c / 3][c % 3] += h;
        xm[c / 3][c % 3] -= h;
        let rp = respond(&pre, &xp, mat, dirs, th, false).unwrap();
        let rm = respond(&pre, &xm, mat, dirs, th, false).unwrap();
        for rr in 0..n {
            let fd = (rp.f[rr] - rm.f[rr]) / (2.0 * h);
            kerr = kerr.max((fd - r.k[rr][c]).abs());
            kmax = kmax.max(r.k[rr][c].abs());
        }
        let fd = (rp.energy - rm.energy) / (2.0 * h);
        ferr = ferr.max((fd - r.f[c]).abs());
        fmax = fmax.max(r.f[c].abs());
    }
    (kerr / kmax, ferr / fmax)
}

#[test]
fn tangent_and_force_match_finite_differences() {
    let nh = Material::NeoHooke { mu: 0.2, kappa: 29.2 };
    let (k, f) = fd_errors(&nh, &[], &[], ThermalRule::Multiplicative);
    assert!(k < 1e-6 && f < 1e-6, "neo-Hooke: tangent {k:e}, force {f:e}");
    let s = 0.5f64.sqrt();
    let dirs = [[s, s, 0.0], [s, -s, 0.0]];
    let af = Material::Yeoh { c: [0.1, 0.0, 0.0], d1: 0.0685, fibre: Some(FibreLaw { k1: 0.06, k2: 120.0 }) };
    let (k, f) = fd_errors(&af, &dirs, &[], ThermalRule::Multiplicative);
    assert!(k < 1e-6 && f < 1e-6, "neo-Hooke + fibres: tangent {k:e}, force {f:e}");
    // Thermal strains on the corners (the internal nodes carry none).
    let eps = [0.01, 0.02, 0.015, 0.0, 0.03, 0.01, 0.02, 0.025, 0.0, 0.0, 0.0];
    let (k, f) = fd_errors(&nh, &[], &eps, ThermalRule::Multiplicative);
    assert!(k < 1e-6 && f < 1e-6, "multiplicative thermal: tangent {k:e}, force {f:e}");
    // CalculiX's rule is not the gradient of an energy: only its (non-symmetric) tangent is checked.
    let (k, _) = fd_errors(&nh, &[], &eps, ThermalRule::Ccx);
    assert!(k < 1e-6, "ccx thermal rule: tangent {k:e}");
}

#[test]
fn mean_dilatation_hex8_tangent_and_force_match_finite_differences() {
    // The C3D8 the disc benchmark runs (`FE_DISC_MODES=0`): its volumetric geometric term is formed from
    // Σ w J q qᵀ after the Gauss loop.
    let s = 0.5f64.sqrt();
    let dirs = [[s, s, 0.0], [s, -s, 0.0]];
    let af = Material::Yeoh { c: [0.1, 0.02, 0.001], d1: 0.0685, fibre: Some(FibreLaw { k1: 0.06, k2: 120.0 }) };
    let (k, f) = fd_errors_of(ElementKind::Hex8, &af, &dirs, &[], ThermalRule::Multiplicative);
    assert!(k < 1e-6 && f < 1e-6, "Yeoh + fibres: tangent {k:e}, force {f:e}");
    let nh = Material::NeoHooke { mu: 0.2, kappa: 29.2 };
    let eps = [0.01, 0.02, 0.015, 0.0, 0.03, 0.01, 0.02, 0.025];
    let (k, f) = fd_errors_of(ElementKind::Hex8, &nh, &[], &eps, ThermalRule::Multiplicative);
    assert!(k < 1e-6 && f < 1e-6, "neo-Hooke, multiplicative thermal: tangent {k:e}, force {f:e}");
}

/// A model of Hex8I elements on a generated brick mesh.
fn hex8i_model(mesh: &kdfem::fe::mesh::Mesh, mat: Material) -> FeModel {
    let mut m = FeModel::from_mesh(mesh, mat);
    m.elements.iter_mut().for_each(|e| e.kind = ElementKind::Hex8I);
    m.add_incompatible_modes();
    m
}

#[test]
fn patch_test_on_a_parallelepiped_mesh_is_exact() {
    // A sheared (parallelepiped) mesh: the centre Jacobian equals the Gauss-point ones, so the modes
    // integrate to zero over each element and a homogeneous deformation is reproduced exactly.
    let grid = brick([3, 2, 2], [1.5, 1.0, 1.0], false);
    let mut mesh = grid.clone();
    for x in mesh.nodes.iter_mut() {
        x[0] += 0.3 * x[1] + 0.2 * x[2];
        x[1] += 0.1 * x[2];
    }
    let mut m = hex8i_model(&mesh, Material::NeoHooke { mu: 3.8, kappa: 8.3 });
    let nm = m.mesh_nodes();
    assert_eq!(m.nodes.len(), nm + 3 * m.elements.len());
    let h = [[0.10, 0.05, -0.02], [0.03, -0.08, 0.04], [-0.05, 0.02, 0.12]];
    let mut st = Step::new("affine", 2);
    for (i, x) in mesh.nodes.iter().enumerate() {
        // Every node on the mesh boundary (the faces of the sheared box) is driven.
        let g = grid.nodes[i];
        let on = (0..3).any(|k| g[k].abs() < 1e-9 || (g[k] - [1.5, 1.0, 1.0][k]).abs() < 1e-9);
        if on {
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
            assert!((sol.displacements[i][d] - want).abs() < 1e-9, "node {i} dof {d}");
        }
    }
    for i in nm..m.nodes.len() {
        let a = sol.displacements[i];
        assert!(a.iter().all(|v| v.abs() < 1e-9), "incompatible mode {i} should stay zero: {a:?}");
    }
}

/// End moment of a beam (length 10, height 1, width 1, `nx` elements along it, one through the height)
/// clamped at x = 0 and whose end x = L is moved as a rigid face the way pure bending moves it (turned by θ,
/// lifted by θL/2): beam theory gives M = E I θ / L with ν = 0 (no anticlastic curvature), and the exact
/// displacement field (u_x linear in y times x, u_y quadratic in x) is in the C3D8I element's span.
fn bending_moment(kind: ElementKind, nx: usize, theta: f64) -> f64 {
    let (l, hgt, e) = (10.0, 1.0, 1000.0);
    let mesh = brick([nx, 1, 1], [l, hgt, 1.0], false);
    let mut m = FeModel::from_mesh(&mesh, Material::linear_elastic(e, 0.0));
    if kind == ElementKind::Hex8I {
        m = hex8i_model(&mesh, Material::linear_elastic(e, 0.0));
    }
    let end: Vec<usize> = (0..mesh.nodes.len()).filter(|&i| (mesh.nodes[i][0] - l).abs() < 1e-9).collect();
    m.rigid_bodies.push(RigidBody { name: "END".into(), ref_point: [l, 0.5 * hgt, 0.5], nodes: end });
    let mut st = Step::new("bend", 1);
    for (i, x) in mesh.nodes.iter().enumerate() {
        if x[0].abs() < 1e-9 {
            st.prescribed.extend((0..3).map(|d| fix(i, d, 0.0)));
        }
    }
    // The end face moves as beam theory's pure bending moves it: turned by θ about z, lifted by θL/2 (the
    // reference point's other DOFs are held).
    for (dof, v) in [(1, 0.5 * theta * l), (5, theta)] {
        st.prescribed.push(Prescribed { dof: Dof::Rigid { body: 0, dof }, value: v, amplitude: None });
    }
    m.steps.push(st);
    let sol = solve(&m, &SolverOptions::default()).expect("bending solves");
    sol.increments.last().unwrap().reactions[0].moment[2]
}

#[test]
fn pure_bending_matches_beam_theory_where_c3d8_locks() {
    let theta = 1e-4;
    let exact = 1000.0 * (1.0 / 12.0) * theta / 10.0;
    let mi = bending_moment(ElementKind::Hex8I, 4, theta);
    assert!((mi - exact).abs() < 0.01 * exact, "C3D8I moment {mi:e} vs E I θ / L = {exact:e}");
    // The fully integrated hexahedron on the same mesh (elements 2.5 long, 1 high) is far too stiff.
    let m8 = bending_moment(ElementKind::Hex8, 4, theta);
    assert!(m8 > 1.5 * exact, "C3D8 moment {m8:e} should show shear locking against {exact:e}");
}

#[test]
fn superposed_rigid_rotation_leaves_the_reaction_objective() {
    use kdfem::kinematics::rotvec_to_matrix;
    use nalgebra::Vector3;
    // A Hex8I block clamped to a fixed plate at z = 0 and a driven plate at z = 1; case B adds a rigid
    // rotation Q of both plates about the origin.
    let mesh = brick([2, 2, 2], [1.0, 1.0, 1.0], false);
    let build = || {
        let mut m = hex8i_model(&mesh, Material::NeoHooke { mu: 1.0, kappa: 20.0 });
        let on = |z: f64| (0..mesh.nodes.len()).filter(|&i| (mesh.nodes[i][2] - z).abs() < 1e-12).collect();
        m.rigid_bodies.push(RigidBody { name: "B".into(), ref_point: [0.5, 0.5, 0.0], nodes: on(0.0) });
        m.rigid_bodies.push(RigidBody { name: "T".into(), ref_point: [0.5, 0.5, 1.0], nodes: on(1.0) });
        m
    };
    let rigid = |body: usize, v: [f64; 6]| -> Vec<Prescribed> {
        (0..6).map(|dof| Prescribed { dof: Dof::Rigid { body, dof }, value: v[dof], amplitude: None }).collect()
    };
    let u1 = Vector3::new(0.1, 0.0, -0.2);
    let phi1 = Vector3::new(0.2, 0.0, 0.0);
    let mut a = build();
    let mut st = Step::new("move", 5);
    st.prescribed = rigid(0, [0.0; 6]);
    st.prescribed.extend(rigid(1, [u1.x, u1.y, u1.z, phi1.x, phi1.y, phi1.z]));
    a.steps.push(st);
    let q = Vector3::new(0.3, -0.5, 0.7);
    let qm = rotvec_to_matrix(&q);
    let (r0, r1) = (Vector3::new(0.5, 0.5, 0.0), Vector3::new(0.5, 0.5, 1.0));
    let v0 = qm * r0 - r0;
    let v1 = qm * (r1 + u1) - r1;
    let p1 = kdfem::kinematics::compose(&q, &phi1);
    let mut b = build();
    let mut st = Step::new("move", 5);
    st.prescribed = rigid(0, [v0.x, v0.y, v0.z, q.x, q.y, q.z]);
    st.prescribed.extend(rigid(1, [v1.x, v1.y, v1.z, p1.x, p1.y, p1.z]));
    b.steps.push(st);
    let opts = SolverOptions::default();
    let (sa, sb) = (solve(&a, &opts).expect("A solves"), solve(&b, &opts).expect("B solves"));
    let (la, lb) = (sa.increments.last().unwrap(), sb.increments.last().unwrap());
    let (fa, fb) = (Vector3::from(la.reactions[1].force), Vector3::from(lb.reactions[1].force));
    assert!(fa.norm() > 1e-3, "the driven plate carries a force: {fa}");
    assert!((qm * fa - fb).norm() < 1e-6 * fa.norm(), "reaction {fa} rotated vs {fb}");
    let (ea, eb) = (la.strains[0].max_principal_log_strain, lb.strains[0].max_principal_log_strain);
    assert!((ea - eb).abs() < 1e-6 * ea.abs(), "strain {ea} vs {eb}");
}

#[test]
fn the_deck_adapter_gives_each_c3d8i_three_internal_nodes() {
    let deck = "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n\
        *ELEMENT, TYPE=C3D8I, ELSET=B\n1,1,2,3,4,5,6,7,8\n*MATERIAL, NAME=M\n*ELASTIC\n10.0, 0.3\n\
        *SOLID SECTION, ELSET=B, MATERIAL=M\n*STEP, NLGEOM\n*STATIC\n0.5, 1.0\n*BOUNDARY\n1, 1, 3\n*END STEP\n";
    let parsed = kdfem::inp::parse_str(deck, std::path::Path::new("c3d8i.inp")).expect("parses");
    let m = model_from_input(&parsed, &DeckOptions::default()).expect("adapts");
    assert_eq!(m.elements[0].kind, ElementKind::Hex8I);
    assert_eq!(m.elements[0].nodes.len(), 11);
    assert_eq!((m.mesh_nodes(), m.nodes.len(), m.internal_nodes), (8, 11, 3));
    assert!(m.unmodelled.iter().all(|u| !u.contains("C3D8I")), "{:?}", m.unmodelled);
    // The internal nodes sit at the element centre and carry labels beyond the deck's.
    assert_eq!(m.nodes[8], [0.5, 0.5, 0.5]);
    assert_eq!((m.node_label(8), m.node_label(10)), (9, 11));
}

#[test]
fn c3d8i_can_be_solved_as_mean_dilatation_c3d8_and_the_report_says_so() {
    let deck = "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n\
        *ELEMENT, TYPE=C3D8I, ELSET=B\n1,1,2,3,4,5,6,7,8\n*MATERIAL, NAME=M\n*ELASTIC\n10.0, 0.3\n\
        *SOLID SECTION, ELSET=B, MATERIAL=M\n*STEP, NLGEOM\n*STATIC\n0.5, 1.0\n*BOUNDARY\n1, 1, 3\n*END STEP\n";
    let parsed = kdfem::inp::parse_str(deck, std::path::Path::new("c3d8i.inp")).expect("parses");
    let m =
        model_from_input(&parsed, &DeckOptions { incompatible_modes: false, ..Default::default() }).expect("adapts");
    assert_eq!(m.elements[0].kind, ElementKind::Hex8);
    assert_eq!((m.mesh_nodes(), m.nodes.len(), m.internal_nodes), (8, 8, 0));
    assert_eq!(m.unmodelled, vec!["1 C3D8I element(s) solved as mean-dilatation C3D8".to_string()]);
}

#[test]
fn condensing_the_modes_matches_the_full_element_system() {
    use kdfem::fe::condense::{condense, recover, CORNERS, MODES, RECOVERY};
    use kdfem::fe::element::ElementResponse;
    use nalgebra::{DMatrix, DVector};
    // A deformed C3D8I's 33 × 33 tangent and force: solving the full system K Δ = −f by dense LU must give
    // the corners that the condensed system K* Δu_c = −(f_c + corr) gives, and the modes `recover` gives.
    let (x0, x) = distorted();
    let pre = precompute(ElementKind::Hex8I, &x0).expect("valid element");
    let mat = Material::NeoHooke { mu: 2.0, kappa: 30.0 };
    let th = Thermal { strain: &[], rule: ThermalRule::Multiplicative };
    let mut out: ElementResponse = respond(&pre, &x, &mat, &[], th, true).expect("not inverted");
    let n = CORNERS + MODES;
    // Regularise the rigid-body modes so the full system is solvable (the same shift on both sides).
    for i in 0..CORNERS {
        out.k[i][i] += 5.0;
    }
    let k = DMatrix::from_fn(n, n, |i, j| out.k[i][j]);
    let f = DVector::from_fn(n, |i, _| out.f[i]);
    let full = k.lu().solve(&(-&f)).expect("full system solves");
    let mut rec = vec![0.0; RECOVERY];
    let corr = condense(&mut out, &mut rec).expect("K_ii invertible");
    let ks = DMatrix::from_fn(CORNERS, CORNERS, |i, j| out.k[i][j]);
    let rs = DVector::from_fn(CORNERS, |i, _| -(f[i] + corr[i]));
    let uc = ks.lu().solve(&rs).expect("condensed system solves");
    let du: [f64; CORNERS] = std::array::from_fn(|i| uc[i]);
    let modes = recover(&rec, &du, 1.0);
    let scale = full.amax();
    for i in 0..CORNERS {
        assert!((uc[i] - full[i]).abs() < 1e-10 * scale, "corner dof {i}: {} vs {}", uc[i], full[i]);
    }
    for m in 0..MODES {
        assert!(
            (modes[m] - full[CORNERS + m]).abs() < 1e-10 * scale,
            "mode {m}: {} vs {}",
            modes[m],
            full[CORNERS + m]
        );
    }
}

#[test]
fn condensed_and_global_modes_give_the_same_nonlinear_solution() {
    // A block sheared and compressed through large strain by two rigid plates: Newton on the condensed system
    // is Gaussian elimination of the full one, so both runs take the same iterations to the same answer.
    let mesh = brick([2, 2, 2], [1.0, 1.0, 1.0], false);
    let mut m = hex8i_model(&mesh, Material::NeoHooke { mu: 1.0, kappa: 20.0 });
    let on = |z: f64| (0..mesh.nodes.len()).filter(|&i| (mesh.nodes[i][2] - z).abs() < 1e-12).collect();
    m.rigid_bodies.push(RigidBody { name: "B".into(), ref_point: [0.5, 0.5, 0.0], nodes: on(0.0) });
    m.rigid_bodies.push(RigidBody { name: "T".into(), ref_point: [0.5, 0.5, 1.0], nodes: on(1.0) });
    let mut st = Step::new("move", 4);
    let top = [0.3, 0.0, -0.25, 0.0, 0.3, 0.0];
    for (body, v) in [(0, [0.0; 6]), (1, top)] {
        st.prescribed.extend((0..6).map(|dof| Prescribed {
            dof: Dof::Rigid { body, dof },
            value: v[dof],
            amplitude: None,
        }));
    }
    m.steps.push(st);
    let run = |condense_modes: bool| {
        let opts = SolverOptions { condense_modes, ..Default::default() };
        solve(&m, &opts).expect("block solves")
    };
    let (a, b) = (run(true), run(false));
    let its = |s: &kdfem::fe::Solution| s.increments.iter().map(|r| r.iterations).collect::<Vec<_>>();
    assert_eq!(its(&a), its(&b), "iterations per increment");
    let scale = b.displacements.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (p, q)) in a.displacements.iter().zip(&b.displacements).enumerate() {
        for d in 0..3 {
            assert!((p[d] - q[d]).abs() < 1e-8 * scale, "node {i} dof {d}: {} vs {}", p[d], q[d]);
        }
    }
    let (fa, fb) = (a.increments.last().unwrap().reactions[1].force, b.increments.last().unwrap().reactions[1].force);
    assert!((0..3).all(|d| (fa[d] - fb[d]).abs() < 1e-8 * (fb[0].abs() + fb[2].abs())), "{fa:?} vs {fb:?}");
}
