//! The heated L4 foramen ring (canal-model §7.3, §10.4) against the Lamé annulus, solved by kdfem's own solver.
//!
//! Hand derivation (small strain, axisymmetric): u = C₁r + C₂/r, ε_r = C₁ − C₂/r², ε_θ = C₁ + C₂/r². The outer
//! edge held, u(b) = 0, gives C₂ = −C₁b². The inner edge free, σ_r(a) = 0:
//! - plane stress, σ_r = E/(1−ν²)·[ε_r + νε_θ − (1+ν)ε] = E/(1−ν²)·[(1+ν)C₁ − (1−ν)C₂/r² − (1+ν)ε], so
//!   C₁ = (1+ν)ε / [(1+ν) + (1−ν)(b/a)²];
//! - plane strain, σ_r = E/((1+ν)(1−2ν))·[ν(ε_r+ε_θ) + (1−2ν)ε_r − (1+ν)ε] = …·[C₁(1 + (1−2ν)(b/a)²) − (1+ν)ε],
//!   so C₁ = (1+ν)ε / [1 + (1−2ν)(b/a)²].
//!
//! Then Δ(2a) = 2u(a) = 2C₁(a² − b²)/a. For a = 6.375, b = 10.375, ν = 0.25 (python, by hand): (b/a)² =
//! 2.648597, 2(a² − b²)/a = −21.019608; plane stress C₁/ε = 1.25/3.236447 = 0.386226, Δ(2a)/ε = −8.118318;
//! plane strain C₁/ε = 1.25/2.324298 = 0.537797, Δ(2a)/ε = −11.304276. A free ring scales with its hole:
//! Δ(2a) = 2aε = 12.75ε. The grade strains of the closed forms: 1.57/8.118 = 0.1934 and 1.57/11.304 = 0.1389.

use kdfem::tissue::canal::ring::{
    annulus_change, calibrate_grade, free_change, ring_deck, solve_ring, solve_ring_with, GradeReport, Heating, Plane,
    RingElement, RingGeometry, RingMesh, Support, INNER_SETS,
};
use kdfem::tissue::canal::{GRADE_REDUCTION_MM, GRADE_TOLERANCE_MM};
use kdfem::Error;

const A: f64 = 6.375;
const W: f64 = 4.0;
const EPS: f64 = 1e-3;
/// Δ(2a)/ε by hand (header): plane stress, plane strain, free.
const PLANE_STRESS: f64 = -8.118318;
const PLANE_STRAIN: f64 = -11.304276;
const FREE: f64 = 12.75;

fn mesh(around: usize, through: usize, along: usize) -> RingMesh {
    RingMesh { around, through, along, element: RingElement::C3d8 }
}

fn rel(x: f64, want: f64) -> f64 {
    (x - want).abs() / want.abs()
}

#[test]
fn closed_forms_are_the_hand_values() {
    let b = A + W;
    assert!(rel(annulus_change(A, b, 0.25, 1.0, Plane::Stress), PLANE_STRESS) < 1e-6);
    assert!(rel(annulus_change(A, b, 0.25, 1.0, Plane::Strain), PLANE_STRAIN) < 1e-6);
    assert!(rel(free_change(A, 1.0), FREE) < 1e-12);
}

#[test]
fn deck_names_the_inner_wall_nodes_and_heats_the_ring() {
    let g = RingGeometry { heating: Heating::Uniform, ..RingGeometry::default() };
    let text = ring_deck(&g, &RingMesh::default(), Support::OuterHeld, 0.2).unwrap();
    let deck = kdfem::inp::parse_str(&text, std::path::Path::new("ring.inp")).unwrap();
    for set in INNER_SETS {
        let card = deck.cards_named("NSET").find(|c| c.get("NSET") == Some(set)).unwrap();
        assert_eq!(card.data.iter().map(|l| l.len()).sum::<usize>(), 1, "{set} is one node");
    }
    for kw in
        ["*EXPANSION, ZERO=0.", "*INITIAL CONDITIONS, TYPE=TEMPERATURE", "NLGEOM=YES", "*TEMPERATURE\nALLNODES, 0.2"]
    {
        assert!(text.contains(kw), "{kw} missing");
    }
    assert!(text.contains("*ELASTIC\n350., 0.25\n"), "table 4.1 bone");
}

/// The model's ring heats its AP walls: each node at 0.2·x²/(x² + y²) of its own coordinates (x anterior, y
/// lateral), the full 0.2 on the AP axis, nothing on the lateral axis.
#[test]
fn ap_walls_deck_heats_each_node_by_cos_squared() {
    let text = ring_deck(&RingGeometry::default(), &RingMesh::default(), Support::OuterHeld, 0.2).unwrap();
    let data = |after: &str| -> Vec<Vec<f64>> {
        let block = text.split(after).nth(1).unwrap();
        let rows = block.lines().take_while(|l| !l.starts_with('*'));
        rows.map(|l| l.split(',').map(|f| f.trim().parse().unwrap()).collect()).collect()
    };
    let xy: std::collections::HashMap<u64, (f64, f64)> =
        data("*NODE\n").iter().map(|f| (f[0] as u64, (f[1], f[2]))).collect();
    let step = text.split("*TEMPERATURE\n").nth(1).unwrap();
    let lines: Vec<(u64, f64)> = step
        .lines()
        .take_while(|l| !l.starts_with('*'))
        .map(|l| {
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect();
    assert_eq!(lines.len(), xy.len(), "one temperature per node");
    let (mut on_ap, mut on_lateral) = (0, 0);
    for (n, t) in lines {
        let (x, y) = xy[&n];
        assert!((t - 0.2 * x * x / (x * x + y * y)).abs() < 1e-12, "node {n}: {t}");
        if y.abs() < 1e-9 {
            on_ap += 1;
            assert!((t - 0.2).abs() < 1e-12);
        } else if x.abs() < 1e-9 {
            on_lateral += 1;
            assert!(t.abs() < 1e-12);
        }
    }
    assert!(on_ap > 0 && on_lateral > 0);
}

/// Superposition (small strain): cos²θ = ½ + ½cos 2θ. The uniform half narrows both diameters by half the uniform
/// ring's change U; the cos 2θ half, rotated by 90° on a ring that is symmetric under the rotation, changes sign,
/// so it moves the AP diameter by +m and the lateral one by −m. Their sum is U exactly.
#[test]
fn ap_walls_ring_superposes_to_the_uniform_ring() {
    let uniform = RingGeometry::circular(A, W, RingGeometry::default().height);
    let ap = RingGeometry { heating: Heating::ApWalls, ..uniform };
    let m = mesh(32, 4, 8);
    let u = solve_ring(&uniform, &m, Support::OuterHeld, EPS).unwrap();
    let r = solve_ring(&ap, &m, Support::OuterHeld, EPS).unwrap();
    let sum = r.ap_change_mm + r.lateral_change_mm;
    eprintln!("cos²: AP {:.6e}, lateral {:.6e}; uniform {:.6e}", r.ap_change_mm, r.lateral_change_mm, u.ap_change_mm);
    assert!(rel(sum, u.ap_change_mm) < 1e-2, "{r:?} against {u:?}");
    assert!(r.ap_change_mm < u.ap_change_mm / 2.0, "the AP walls narrow the AP diameter most: {r:?}");
}

/// Outer wall and both faces held along the axis: every section is in plane strain, so the 3D ring is the
/// plane-strain annulus up to the discretisation.
#[test]
fn ring_with_held_faces_is_the_plane_strain_annulus() {
    let g = RingGeometry::circular(A, W, 2.0);
    let r = solve_ring(&g, &mesh(32, 4, 2), Support::OuterHeldFacesAxial, EPS).unwrap();
    let want = PLANE_STRAIN * EPS;
    eprintln!("plane strain: AP {:.6e}, lateral {:.6e}, closed form {want:.6e}", r.ap_change_mm, r.lateral_change_mm);
    assert!(rel(r.ap_change_mm, want) < 0.01 && rel(r.lateral_change_mm, want) < 0.01, "{r:?} against {want}");
}

/// A thin ring with free faces (H = w/40) carries no axial stress: the plane-stress annulus. Its outer wall is
/// held axially too, a boundary layer about H wide that the last element column smears over its width: 16
/// columns keep it under 0.5 % (4 columns: +1.9 %, measured).
#[test]
fn thin_free_ring_is_the_plane_stress_annulus() {
    let g = RingGeometry::circular(A, W, 0.1);
    let r = solve_ring(&g, &mesh(32, 16, 2), Support::OuterHeld, EPS).unwrap();
    let want = PLANE_STRESS * EPS;
    eprintln!("plane stress: AP {:.6e}, lateral {:.6e}, closed form {want:.6e}", r.ap_change_mm, r.lateral_change_mm);
    assert!(rel(r.ap_change_mm, want) < 0.01 && rel(r.lateral_change_mm, want) < 0.01, "{r:?} against {want}");
}

/// The model's ring (faces free, 14.5 mm high, its outer wall held also axially) is neither: it lies between,
/// so its small-strain grade-1 strain lies in §10.4's bracket 1.57/11.304 = 0.139 … 1.57/8.118 = 0.193.
#[test]
fn model_height_ring_lies_between_the_bounds() {
    let g = RingGeometry::circular(A, W, RingGeometry::default().height);
    let r = solve_ring(&g, &mesh(32, 4, 8), Support::OuterHeld, EPS).unwrap();
    let eps1 = GRADE_REDUCTION_MM[1] / (r.ap_change_mm / EPS).abs();
    eprintln!("3D ring H = {}: AP/ε {:.4}, small-strain ε1 {eps1:.4}", g.height, r.ap_change_mm / EPS);
    assert!(PLANE_STRAIN * EPS < r.ap_change_mm && r.ap_change_mm < PLANE_STRESS * EPS, "{r:?}");
    assert!(0.139 < eps1 && eps1 < 0.193, "{eps1}");
}

/// Nothing held but the rigid-body motion: u = εX exactly, which every hexahedron represents (θ = 1 + ε).
#[test]
fn free_ring_widens_with_its_hole() {
    let g = RingGeometry { heating: Heating::Uniform, ..RingGeometry::default() };
    let r = solve_ring(&g, &mesh(16, 2, 2), Support::Free, EPS).unwrap();
    let (ap, lat) = (FREE * EPS, 2.0 * g.lat_semi * EPS);
    assert!(rel(r.ap_change_mm, ap) < 1e-6 && rel(r.lateral_change_mm, lat) < 1e-6, "{r:?} against {ap}, {lat}");
}

/// With E × 10 the residual, its tangent and the solver's tolerances all scale by 10 (f_floor ∝ μ), so every
/// Newton iterate is the same in exact arithmetic: the two solves agree to round-off, far inside 1e-9.
#[test]
fn narrowing_does_not_depend_on_e() {
    let g = RingGeometry::default();
    let m = mesh(16, 2, 2);
    let r1 = solve_ring_with(&g, &m, Support::OuterHeld, 0.1, 350.0).unwrap();
    let r10 = solve_ring_with(&g, &m, Support::OuterHeld, 0.1, 3500.0).unwrap();
    assert!(rel(r10.ap_change_mm, r1.ap_change_mm) < 1e-9, "{r1:?} {r10:?}");
    assert!(rel(r10.lateral_change_mm, r1.lateral_change_mm) < 1e-9, "{r1:?} {r10:?}");
}

#[test]
fn grades_calibrate_on_the_default_ring() {
    let g = RingGeometry::default();
    let m = RingMesh::default();
    let mut previous = 0.0;
    for (grade, &target) in GRADE_REDUCTION_MM.iter().enumerate() {
        let t = calibrate_grade(&g, &m, target).unwrap();
        eprintln!(
            "grade {grade}: T = {:.5}, reduction {:.4} mm, {} solves",
            t.temperature, t.achieved_reduction_mm, t.solves
        );
        assert!((t.achieved_reduction_mm - target).abs() <= GRADE_TOLERANCE_MM, "grade {grade}: {t:?}");
        assert!(t.temperature >= previous, "grade {grade}: T falls: {t:?}");
        previous = t.temperature;
    }
}

/// Heated whole on the 70 % of a 27 mm body (18.9 mm), the narrowing peaks near 2.3–2.6 mm (T ≈ 0.35–0.4,
/// measured on 24 × 2 × 4 and 64 × 8 × 16): grade 2 is out of reach, and the calibration says so instead of
/// looping.
#[test]
fn grade_two_is_out_of_reach_on_a_tall_ring() {
    let g = RingGeometry { heating: Heating::Uniform, ..RingGeometry::for_body_height(27.0) };
    assert!((g.height - 18.9).abs() < 1e-12);
    match calibrate_grade(&g, &mesh(24, 2, 4), GRADE_REDUCTION_MM[2]) {
        Err(Error::Failed { message, .. }) => assert!(message.contains("peaks below the target"), "{message}"),
        other => panic!("expected a failed calibration, got {other:?}"),
    }
}

/// §7.2 and §10.8: SCD 12.75 / 11.18 / 9.95 mm, TPR 0.354 / 0.310 / 0.276 on VBD 36.06 mm; grade 1 sits on the
/// threshold (not below it), grade 2 passes it.
#[test]
fn grade_reports_are_the_torg_numbers() {
    let want = [(12.75, 0.354, false), (11.18, 0.310, false), (9.95, 0.276, true)];
    for (&red, (scd, tpr, stenotic)) in GRADE_REDUCTION_MM.iter().zip(want) {
        let r = GradeReport::from_reduction(red);
        assert!((r.scd_mm - scd).abs() < 1e-9 && (r.tpr - tpr).abs() < 5e-4 && r.stenotic == stenotic, "{r:?}");
        assert!((r.vbd_mm - 36.06).abs() < 5e-3, "{r:?}");
    }
}

#[test]
fn bad_rings_are_errors_not_panics() {
    let g = RingGeometry::default();
    let m = RingMesh::default();
    let model = |r: kdfem::error::Result<String>| matches!(r, Err(Error::Model { .. }));
    assert!(model(ring_deck(&g, &RingMesh { around: 30, ..m }, Support::OuterHeld, 0.1)));
    assert!(model(ring_deck(&g, &RingMesh { along: 3, ..m }, Support::OuterHeld, 0.1)));
    assert!(model(ring_deck(&g, &RingMesh { through: 0, ..m }, Support::OuterHeld, 0.1)));
    assert!(model(ring_deck(&g, &RingMesh { around: usize::MAX / 2, ..m }, Support::OuterHeld, 0.1)));
    assert!(model(ring_deck(&RingGeometry { width: -1.0, ..g }, &m, Support::OuterHeld, 0.1)));
    assert!(model(ring_deck(&RingGeometry { height: f64::NAN, ..g }, &m, Support::OuterHeld, 0.1)));
    assert!(model(ring_deck(&g, &m, Support::OuterHeld, f64::INFINITY)));
    assert!(matches!(calibrate_grade(&g, &m, -1.0), Err(Error::Model { .. })));
    assert_eq!(calibrate_grade(&g, &m, 0.0).unwrap().solves, 0);
}
