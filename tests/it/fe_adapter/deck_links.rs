//! Deck adapter on small hand-made decks, against hand-computed values: tie projection weights, slaves of a
//! rigid surface joining the body, cylindrical fibre directions of the annulus materials (ABAQUS
//! UANISOHYPER and ccx ELASTIC_FIBER), *TRANSFORM frames, fluid-cavity pressure steps with OP=NEW, a free block
//! with a hydrostatic initial stress, and a diverging solve through `kdfem check --solve`.

use kdfem::fe::{solve, CavityMode, Dof, FeModel, Material, SolverOptions};
use kdfem::fe_adapter::{model_from_input, DeckOptions};
use std::path::Path;
use std::process::Command;

const CUBE: &str = "*NODE
1, 0, 0, 0
2, 1, 0, 0
3, 1, 1, 0
4, 0, 1, 0
5, 0, 0, 1
6, 1, 0, 1
7, 1, 1, 1
8, 0, 1, 1
*ELEMENT, TYPE=C3D8, ELSET=BLOCK
1, 1, 2, 3, 4, 5, 6, 7, 8
";

fn adapt(text: &str, opts: &DeckOptions) -> FeModel {
    let deck = kdfem::inp::parse_str(text, Path::new("t.inp")).expect("parses");
    model_from_input(&deck, opts).expect("adapts")
}

fn index_of(fe: &FeModel, label: u64) -> usize {
    fe.node_labels.iter().position(|&l| l == label).unwrap()
}

/// A second cube on top of the first with its own nodes, shifted by (0.25, 0.5) in x, y.
fn two_cubes(extra: &str) -> String {
    format!(
        "{CUBE}*NODE
11, 0.25, 0.5, 1
12, 1.25, 0.5, 1
13, 1.25, 1.5, 1
14, 0.25, 1.5, 1
15, 0.25, 0.5, 2
16, 1.25, 0.5, 2
17, 1.25, 1.5, 2
18, 0.25, 1.5, 2
*ELEMENT, TYPE=C3D8, ELSET=TOP
2, 11, 12, 13, 14, 15, 16, 17, 18
*SURFACE, NAME=MASTER, TYPE=ELEMENT
1, S2
*SURFACE, NAME=SLAVE, TYPE=ELEMENT
2, S1
*MATERIAL, NAME=M
*ELASTIC
10., 0.3
{extra}*TIE, NAME=T, ADJUST=NO
SLAVE, MASTER
*STEP
*STATIC
*END STEP
"
    )
}

#[test]
fn tie_projects_slave_nodes_on_the_master_face_with_barycentric_weights() {
    let fe = adapt(
        &two_cubes("*SOLID SECTION, ELSET=BLOCK, MATERIAL=M\n*SOLID SECTION, ELSET=TOP, MATERIAL=M\n"),
        &DeckOptions::default(),
    );
    let s = index_of(&fe, 11);
    let tie = fe.ties.iter().find(|t| t.slave == s).expect("node 11 is tied");
    // Face S2 = 5-8-7-6 splits into (5, 8, 7) and (5, 7, 6); (0.25, 0.5) lies in the first, where
    // x = w7 and y = w8 + w7 give w7 = 0.25, w8 = 0.25, w5 = 0.5.
    let w = |label: u64| tie.masters.iter().find(|m| m.0 == index_of(&fe, label)).map(|m| m.1).unwrap_or(0.0);
    assert!((w(5) - 0.5).abs() < 1e-12 && (w(8) - 0.25).abs() < 1e-12 && (w(7) - 0.25).abs() < 1e-12, "{tie:?}");
    // Node 12 (1.25, 0.5) is off the face: its closest point is the edge point (1, 0.5) of 6-7.
    let t12 = fe.ties.iter().find(|t| t.slave == index_of(&fe, 12)).expect("node 12 is tied");
    let x: f64 = t12.masters.iter().map(|(n, w)| w * fe.nodes[*n][0]).sum();
    let y: f64 = t12.masters.iter().map(|(n, w)| w * fe.nodes[*n][1]).sum();
    assert!((x - 1.0).abs() < 1e-12 && (y - 0.5).abs() < 1e-12, "{t12:?}");
}

#[test]
fn slaves_on_a_rigid_surface_join_the_rigid_body() {
    let fe = adapt(
        &two_cubes(
            "*SOLID SECTION, ELSET=TOP, MATERIAL=M\n*NODE\n100, 0, 0, 0\n*RIGID BODY, REF NODE=100, ELSET=BLOCK\n",
        ),
        &DeckOptions::default(),
    );
    assert!(fe.ties.is_empty(), "{:?}", fe.ties);
    let body = &fe.rigid_bodies[0];
    for label in [11, 12, 13, 14] {
        assert!(body.nodes.contains(&index_of(&fe, label)), "node {label} should follow the rigid body");
    }
}

fn annulus_deck(material: &str, orientation_extra: &str) -> String {
    format!(
        "*NODE
1, 9.5, -0.5, 0
2, 10.5, -0.5, 0
3, 10.5, 0.5, 0
4, 9.5, 0.5, 0
5, 9.5, -0.5, 1
6, 10.5, -0.5, 1
7, 10.5, 0.5, 1
8, 9.5, 0.5, 1
*ELEMENT, TYPE=C3D8H, ELSET=AF
1, 1, 2, 3, 4, 5, 6, 7, 8
*ORIENTATION, NAME=CYL, SYSTEM=CYLINDRICAL{orientation_extra}
*SOLID SECTION, ELSET=AF, MATERIAL={material}, ORIENTATION=CYL
*STEP
*STATIC
*END STEP
"
    )
}

#[test]
fn annulus_materials_get_cylindrical_fibres_at_plus_minus_30_degrees() {
    // Axis along z through the origin; the element's centroid (10, 0, 0.5) has e_r = x, e_θ = z × x = y, e_z = z.
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let abaqus = annulus_deck("AF", &format!(
        ", LOCAL DIRECTIONS=2\n0, 0, 0, 0, 0, 1\n3, 0.\n0., {c}, {s}\n0., {c}, {}\n*MATERIAL, NAME=AF\n\
         *ANISOTROPIC HYPERELASTIC, USER, FORMULATION=INVARIANT, TYPE=INCOMPRESSIBLE, LOCAL DIRECTIONS=2, PROPERTIES=6\n\
         0.0146, -0.0189, 0.041, 0.03, 120., 0.",
        -s
    ));
    let fe = adapt(&abaqus, &DeckOptions::default());
    let d = &fe.elements[0].directions;
    assert_eq!(d.len(), 2);
    for (got, want) in d.iter().zip([[0.0, c, s], [0.0, c, -s]]) {
        assert!(got.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12), "{got:?} vs {want:?}");
    }
    let Material::Yeoh { c: k, d1, fibre: Some(f) } = &fe.materials[0] else { panic!("{:?}", fe.materials[0]) };
    assert_eq!(*k, [0.0146, -0.0189, 0.041]);
    assert_eq!((f.k1, f.k2), (0.03, 120.0));
    // Incompressible in the deck: K = 1000 μ0 = 1000 · 2 · 0.0146 MPa, D1 = 2/K.
    assert!((d1 - 2.0 / (1000.0 * 0.0292)).abs() < 1e-15, "{d1}");

    // ccx's ELASTIC_FIBER: k = 2 a3 in the deck, read back as the same fibre law.
    let ccx = annulus_deck(
        "ELASTIC_FIBER_AF",
        &format!(
            "\n0, 0, 0, 0, 0, 1\n*MATERIAL, NAME=ELASTIC_FIBER_AF\n*USER MATERIAL, CONSTANTS=10\n\
             0.1, 0.0685, 0., {c}, 0.06, 120., 0., -{c}\n0.06, 120."
        ),
    );
    let fe = adapt(&ccx, &DeckOptions::default());
    let Material::Yeoh { c: k, d1, fibre: Some(f) } = &fe.materials[0] else { panic!("{:?}", fe.materials[0]) };
    assert_eq!((*k, *d1, f.k1, f.k2), ([0.1, 0.0, 0.0], 0.0685, 0.03, 120.0));
    // n3 = +√(1 − n1² − n2²) = sin 30°; the second family is (0, −cos 30°, sin 30°) = −(0, cos 30°, −sin 30°).
    let d = &fe.elements[0].directions;
    assert!((d[0][1] - c).abs() < 1e-9 && (d[0][2] - s).abs() < 1e-9, "{d:?}");
    assert!((d[1][1] + c).abs() < 1e-9 && (d[1][2] - s).abs() < 1e-9, "{d:?}");
}

#[test]
fn transformed_reference_point_motion_is_rotated_into_global_components() {
    // Local axes: e1 = y, e2 = −x (a 90° turn about z). Local U1 = 2·A(t), local UR3 = 0.1.
    let text = format!(
        "{CUBE}*NODE, NSET=RP\n100, 0, 0, 0\n*TRANSFORM, NSET=RP, TYPE=R\n0, 1, 0, -1, 0, 0\n\
         *RIGID BODY, REF NODE=100, ELSET=BLOCK\n*AMPLITUDE, NAME=A\n0., 0., 1., 1.\n*STEP\n*STATIC\n\
         *BOUNDARY, AMPLITUDE=A\n100, 1, 1, 2.\n*BOUNDARY\n100, 2, 2, 0.\n100, 3, 3, 0.\n100, 4, 5, 0.\n\
         100, 6, 6, 0.1\n*END STEP\n"
    );
    let fe = adapt(&text, &DeckOptions::default());
    let st = &fe.steps[0];
    let value_at = |dof: usize, t: f64| {
        let p = st.prescribed.iter().find(|p| p.dof == Dof::Rigid { body: 0, dof }).expect("prescribed");
        p.value * p.amplitude.as_ref().map(|a| a.at(t)).unwrap_or(1.0)
    };
    assert!((value_at(0, 0.5) - 0.0).abs() < 1e-12, "u_x");
    assert!((value_at(1, 0.5) - 1.0).abs() < 1e-12, "u_y = 2 · A(0.5)");
    assert!((value_at(1, 1.0) - 2.0).abs() < 1e-12);
    assert!((value_at(5, 1.0) - 0.1).abs() < 1e-12, "φ_z (the local 3 axis is z)");
}

#[test]
fn fluid_cavity_pressure_is_prescribed_then_held_after_op_new() {
    let text = format!(
        "{CUBE}*SURFACE, NAME=CAV, TYPE=ELEMENT\n1, S1\n1, S2\n1, S3\n1, S4\n1, S5\n1, S6\n\
         *MATERIAL, NAME=M\n*ELASTIC\n10., 0.3\n*SOLID SECTION, ELSET=BLOCK, MATERIAL=M\n\
         *NODE, NSET=REF\n100, 0.5, 0.5, 0.5\n*FLUID BEHAVIOR, NAME=F\n*FLUID DENSITY\n1e-9\n\
         *FLUID CAVITY, NAME=NP, REF NODE=REF, SURFACE=CAV, BEHAVIOR=F\n*CONTACT PAIR, INTERACTION=I\nCAV, CAV\n\
         *STEP\n*STATIC\n*BOUNDARY\nREF, 8, 8, 0.2\n1, 1, 3\n*END STEP\n\
         *STEP\n*STATIC\n*BOUNDARY\n2, 2, 3\n*END STEP\n\
         *STEP\n*STATIC\n*BOUNDARY, OP=NEW\n1, 1, 3\n*END STEP\n"
    );
    let fe = adapt(&text, &DeckOptions::default());
    assert_eq!(fe.cavities.len(), 1);
    // The unit cube's faces enclose 1 mm³ once oriented out of the fluid.
    let v = kdfem::fe::cavity::volume(&fe.nodes, &fe.cavities[0].faces);
    assert!((v - 1.0).abs() < 1e-12, "{v}");
    let modes: Vec<Vec<CavityMode>> =
        fe.steps.iter().map(|s| s.cavities.iter().map(|c| c.mode.clone()).collect()).collect();
    assert_eq!(modes, vec![vec![CavityMode::Pressure(0.2)], vec![CavityMode::Pressure(0.2)], vec![]]);
    assert!(fe.unmodelled.iter().any(|n| n.contains("contact")), "{:?}", fe.unmodelled);
}

#[test]
fn free_block_with_hydrostatic_initial_stress_expands_to_j_1_plus_p0_over_k() {
    // Neo-Hooke C10 = 5, D1 = 0.1: μ = 10, K = 2/D1 = 20 MPa. A stress −p0·I with p0 = 1 in a block held
    // only against rigid motion relaxes to U′(J) = K(J − 1) = p0: J = 1.05, edge stretch 1.05^(1/3).
    let text = format!(
        "{CUBE}*MATERIAL, NAME=M\n*HYPERELASTIC, NEO HOOKE\n5., 0.1\n*SOLID SECTION, ELSET=BLOCK, MATERIAL=M\n\
         *INITIAL CONDITIONS, TYPE=STRESS\n1, -1., -1., -1., 0., 0., 0.\n\
         *STEP, NLGEOM\n*STATIC\n0.25, 1.\n*BOUNDARY\n1, 1, 3\n2, 2, 3\n4, 3, 3\n*END STEP\n"
    );
    let fe = adapt(&text, &DeckOptions::default());
    assert_eq!(fe.prestress.len(), 1);
    // The closed form is checked to 1e-8 mm (6e-7 of the displacement): solve tighter than the default 1e-5.
    let sol = solve(&fe, &SolverOptions { keep_fields: true, force_tol: 1e-8, ..Default::default() }).expect("solves");
    let stretch = 1.05f64.cbrt();
    let u7 = sol.displacements[index_of(&fe, 7)];
    for u in u7 {
        assert!((u - (stretch - 1.0)).abs() < 1e-8, "{u7:?} vs {}", stretch - 1.0);
    }
    let set = &fe.element_sets.iter().find(|s| s.name == "BLOCK").unwrap().elements;
    let p = kdfem::tissue::disc::nucleus::solid_mean_pressure(&fe, &sol.displacements, &[], set);
    assert!(p.abs() < 1e-8, "relaxed mean pressure {p}");
    // Without the initial stress the block stays put.
    let fe = adapt(&text, &DeckOptions { initial_stress: false, ..Default::default() });
    assert!(fe.prestress.is_empty() && fe.unmodelled.iter().any(|n| n.contains("INITIAL CONDITIONS")));
}

/// `kdfem check DIR/crush.inp --solve`: the unit cube's top driven 1.5 mm down (lateral motion held) with
/// `*STATIC` data `incs`; its exit code and its log.
fn crush(dir: &std::path::Path, incs: &str) -> (Option<i32>, String) {
    let deck = dir.join("crush.inp");
    let text = format!(
        "{CUBE}*NSET, NSET=BASE\n1, 2, 3, 4\n*NSET, NSET=TOPN\n5, 6, 7, 8\n*MATERIAL, NAME=M\n*ELASTIC\n10., 0.3\n\
         *SOLID SECTION, ELSET=BLOCK, MATERIAL=M\n*STEP, NLGEOM\n*STATIC\n{incs}\n*BOUNDARY\nBASE, 1, 3\n\
         TOPN, 1, 2\nTOPN, 3, 3, -1.5\n*END STEP\n"
    );
    std::fs::write(&deck, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem"))
        .args(["check", deck.to_str().unwrap(), "--solve", "-o", dir.to_str().unwrap()])
        .output()
        .unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr))
}

#[test]
fn diverging_solve_exits_3_with_the_increment_and_keeps_what_converged() {
    let dir = tempfile::tempdir().unwrap();
    let (code, log) = crush(dir.path(), "0.5, 1., 0.01, 0.5");
    assert_eq!(code, Some(3), "{log}");
    assert!(log.contains("no convergence in step 1") && log.contains("increment"), "{log}");
    assert!(log.contains("converged increments") && log.contains("the result files hold those increments"), "{log}");
    // The increments before the element inverts (at t = 2/3, where the cube is flat): the prescribed field is
    // homogeneous, λ_z = 1 − 1.5 t, so each one's largest absolute log strain is −ln(1 − 1.5 t).
    let csv = std::fs::read_to_string(dir.path().join("crush.increments.csv")).unwrap();
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|f| f.parse().unwrap_or(f64::NAN)).collect()).collect();
    assert!(!rows.is_empty(), "{csv}");
    for r in &rows {
        let t = r[2];
        assert!(t < 2.0 / 3.0, "{r:?}");
        assert!((r[8] + (1.0 - 1.5 * t).ln()).abs() < 1e-8, "{r:?}");
    }
    assert!(dir.path().join("crush.solve.json").exists() && dir.path().join("crush.cavity.csv").exists());
}

#[test]
fn a_solve_stopped_at_its_first_increment_writes_no_result_file() {
    let dir = tempfile::tempdir().unwrap();
    // One increment of the whole step, no cutback allowed: the cube is driven inside out at once.
    let (code, log) = crush(dir.path(), "1., 1., 1., 1.");
    assert_eq!(code, Some(3), "{log}");
    assert!(log.contains("no increment converged, no result files written"), "{log}");
    let written: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(written.len(), 1, "only the deck: {written:?}");
}
