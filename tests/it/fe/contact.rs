//! Frictionless penalty node-to-surface contact (*CONTACT PAIR, TYPE=NODE TO SURFACE with *SURFACE BEHAVIOR,
//! PRESSURE-OVERCLOSURE=LINEAR) against a hand calculation: a rigid unit cube pressed δ into a nearly rigid
//! block (E = 10⁶ MPa, so its own compression is ~10⁻⁵ of δ) carries the contact force F = k·δ·A
//! (k = 10 MPa/mm, A = 1 mm²: each of the four slave nodes holds a quarter of the face). A contact law the
//! solver does not model (HARD) stays in the `unmodelled` list.

use kdfem::fe::{solve, FeModel, SolverOptions};
use kdfem::fe_adapter::{model_from_input, DeckOptions};
use std::path::Path;

/// `*NODE` lines of a unit cube with labels first..first + 7, bottom face at z = z0 (C3D8 node order).
fn cube(first: u64, z0: f64) -> String {
    let corners = [[0, 0], [1, 0], [1, 1], [0, 1]];
    (0..8)
        .map(|n| {
            format!(
                "{}, {}, {}, {}\n",
                first + n,
                corners[n as usize % 4][0],
                corners[n as usize % 4][1],
                z0 + (n / 4) as f64
            )
        })
        .collect()
}

fn deck(behaviour: &str) -> String {
    let (low, up) = (cube(1, 0.0), cube(11, 1.0));
    format!(
        "*NODE
{low}{up}100, 0.5, 0.5, 1.5
*ELEMENT, TYPE=C3D8, ELSET=LOW
1, 1, 2, 3, 4, 5, 6, 7, 8
*ELEMENT, TYPE=C3D8, ELSET=UP
2, 11, 12, 13, 14, 15, 16, 17, 18
*NSET, NSET=BASE
1, 2, 3, 4
*MATERIAL, NAME=STIFF
*ELASTIC
1e6, 0.3
*SOLID SECTION, ELSET=LOW, MATERIAL=STIFF
*SOLID SECTION, ELSET=UP, MATERIAL=STIFF
*RIGID BODY, ELSET=UP, REF NODE=100
*SURFACE, NAME=UP_BOTTOM, TYPE=ELEMENT
2, S1
*SURFACE, NAME=LOW_TOP, TYPE=ELEMENT
1, S2
*SURFACE INTERACTION, NAME=SOFT
*SURFACE BEHAVIOR, {behaviour}
*CONTACT PAIR, INTERACTION=SOFT, TYPE=NODE TO SURFACE
UP_BOTTOM, LOW_TOP
*STEP, NLGEOM
*STATIC
0.5, 1., 1e-5, 0.5
*BOUNDARY
BASE, 1, 3
100, 1, 2
100, 4, 6
100, 3, 3, -0.01
*END STEP
"
    )
}

fn adapt(text: &str) -> FeModel {
    let d = kdfem::inp::parse_str(text, Path::new("t.inp")).expect("parses");
    model_from_input(&d, &DeckOptions::default()).expect("adapts")
}

#[test]
fn pressed_block_carries_k_times_overclosure_times_area() {
    let fe = adapt(&deck("PRESSURE-OVERCLOSURE=LINEAR\n10., 0.001\n"));
    assert_eq!(fe.contacts.len(), 1, "{:?}", fe.unmodelled);
    let c = &fe.contacts[0];
    assert_eq!(c.slaves.len(), 4);
    assert!(c.slaves.iter().all(|s| (s.1 - 0.25).abs() < 1e-12), "tributary areas {:?}", c.slaves);
    assert!(!fe.unmodelled.iter().any(|n| n.contains("contact")), "{:?}", fe.unmodelled);
    let sol = solve(&fe, &SolverOptions::default()).expect("solves");
    let (k, area) = (10.0, 1.0);
    for r in &sol.increments {
        let delta = 0.01 * r.time;
        let f = r.reactions[0].force;
        let want = k * delta * area;
        assert!((f[2].abs() - want).abs() < 1e-4 * want, "t = {}: F = {f:?}, expected |Fz| = {want}", r.time);
        assert!(f[0].abs() < 1e-9 && f[1].abs() < 1e-9, "no tangential force in frictionless contact: {f:?}");
    }
}

#[test]
fn separating_block_carries_no_contact_force() {
    let fe = adapt(&deck("PRESSURE-OVERCLOSURE=LINEAR\n10., 0.001\n").replace("100, 3, 3, -0.01", "100, 3, 3, 0.01"));
    let sol = solve(&fe, &SolverOptions::default()).expect("solves");
    for r in &sol.increments {
        assert!(r.reactions[0].force.iter().all(|f| f.abs() < 1e-12), "{:?}", r.reactions[0].force);
    }
}

#[test]
fn an_unsupported_contact_law_is_reported_not_modelled() {
    let fe = adapt(&deck("PRESSURE-OVERCLOSURE=TABULAR\n0., 0.\n1., 0.1\n"));
    assert!(fe.contacts.is_empty());
    assert!(fe.unmodelled.iter().any(|n| n.contains("1 contact pair(s) not modelled")), "{:?}", fe.unmodelled);
    assert!(fe.left_out.iter().any(|n| n.contains("1 contact pair(s) not modelled")), "{:?}", fe.left_out);
}

#[test]
fn plane_gap_has_the_projection_weights_as_gradient_and_a_consistent_hessian() {
    use kdfem::fe::contact::plane_gap;
    // Facet in z = 0, slave 0.1 below (0.2, 0.3): g = −0.1, ∂g/∂x_s = n = e_z and ∂g/∂x_m = −w_m n with the
    // projection's barycentric weights w = (0.5, 0.2, 0.3).
    let x = [[0.2, 0.3, -0.1], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let g = plane_gap(&x, 0, [1, 2, 3]);
    assert!((g.v + 0.1).abs() < 1e-15, "gap {}", g.v);
    let want = [0.0, 0.0, 1.0, 0.0, 0.0, -0.5, 0.0, 0.0, -0.2, 0.0, 0.0, -0.3];
    for (k, (got, want)) in g.g.iter().zip(want).enumerate() {
        assert!((got - want).abs() < 1e-14, "gradient {k}: {got} vs {want}");
    }
    // A tilted facet: the Hessian against central differences of the gradient.
    let x = [[0.3, 0.4, 0.05], [0.0, 0.1, 0.0], [1.2, 0.0, 0.2], [0.1, 0.9, 0.3]];
    let g0 = plane_gap(&x, 0, [1, 2, 3]);
    let h = 1e-6;
    for k in 0..12 {
        let shifted = |d: f64| {
            let mut y = x;
            y[k / 3][k % 3] += d;
            plane_gap(&y, 0, [1, 2, 3])
        };
        let (p, m) = (shifted(h), shifted(-h));
        assert!(((p.v - m.v) / (2.0 * h) - g0.g[k]).abs() < 1e-8, "gradient {k}");
        for j in 0..12 {
            let fd = (p.g[j] - m.g[j]) / (2.0 * h);
            assert!((fd - g0.h[j][k]).abs() < 1e-7, "Hessian ({j}, {k}): {fd} vs {}", g0.h[j][k]);
        }
    }
}

/// A soft block (E = 0.01 MPa, top face held in z only) 0.05 mm above a stiff one, heated to a free expansion
/// of 0.1 mm in one increment: the first Newton correction is linearised with its bottom face open and, left
/// alone, would push it 0.05 mm into the stiff block (a penalty force 500× the thermal load).
fn expanding_block() -> FeModel {
    let (low, up) = (cube(1, 0.0), cube(11, 1.05));
    let text = format!(
        "*NODE
{low}{up}*ELEMENT, TYPE=C3D8, ELSET=LOW
1, 1, 2, 3, 4, 5, 6, 7, 8
*ELEMENT, TYPE=C3D8, ELSET=UP
2, 11, 12, 13, 14, 15, 16, 17, 18
*NSET, NSET=BASE
1, 2, 3, 4
*NSET, NSET=UPN
11, 12, 13, 14, 15, 16, 17, 18
*MATERIAL, NAME=STIFF
*ELASTIC
1e6, 0.3
*MATERIAL, NAME=SOFT
*ELASTIC
0.01, 0.3
*EXPANSION, ZERO=0.
0.1
*SOLID SECTION, ELSET=LOW, MATERIAL=STIFF
*SOLID SECTION, ELSET=UP, MATERIAL=SOFT
*SURFACE, NAME=UP_BOTTOM, TYPE=ELEMENT
2, S1
*SURFACE, NAME=LOW_TOP, TYPE=ELEMENT
1, S2
*SURFACE INTERACTION, NAME=PEN
*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR
10., 0.001
*CONTACT PAIR, INTERACTION=PEN, TYPE=NODE TO SURFACE
UP_BOTTOM, LOW_TOP
*INITIAL CONDITIONS, TYPE=TEMPERATURE
UPN, 0.
*STEP, NLGEOM
*STATIC
1., 1., 1e-5, 1.
*BOUNDARY
BASE, 1, 3
15, 1, 3
16, 2, 3
18, 1, 1
18, 3, 3
17, 3, 3
*TEMPERATURE
UPN, 1.
*END STEP
"
    );
    adapt(&text)
}

#[test]
fn a_correction_that_closes_an_open_contact_is_relinearised_with_it_closed() {
    let fe = expanding_block();
    assert_eq!(fe.contacts.len(), 1, "{:?}", fe.unmodelled);
    let run = |active: bool| {
        let opts = SolverOptions { keep_fields: true, contact_active_set: active, ..Default::default() };
        solve(&fe, &opts).expect("solves")
    };
    let (with, without) = (run(true), run(false));
    // Closed form: the bottom face rests on the stiff block (z = 1) pressed in by p = F / (k A) with F ≈ E·4.5 %
    // compression × ≈ 1.2 mm² of expanded area ≈ 5e-4 N, k A = 10 N/mm: p ≈ 5e-5 mm.
    let bottom = |sol: &kdfem::fe::Solution| -> Vec<f64> {
        let u = sol.fields.last().expect("a field");
        (0..4).map(|k| fe.nodes[8 + k][2] + u[8 + k][2]).collect()
    };
    for z in bottom(&with) {
        assert!(z < 1.0 && z > 1.0 - 2e-4, "bottom face at z = {z}");
    }
    // The same equilibrium either way, in fewer Newton iterations with the closure predicted.
    for (a, b) in bottom(&with).iter().zip(bottom(&without)) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
    let its = |sol: &kdfem::fe::Solution| sol.increments.iter().map(|r| r.iterations).sum::<usize>();
    let (n_with, n_without) = (its(&with), its(&without));
    assert!(n_with < n_without, "{n_with} iterations with the active-set step, {n_without} without");
}

/// Triangles of a cylinder of radius `r` about the y axis (`n` facets round, two rows of quads), oriented with
/// their normals towards the axis, as a master lining a canal is seen from the tissue inside it.
fn cylinder(r: f64, n: usize) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let mut x = Vec::new();
    for row in 0..3 {
        for j in 0..n {
            let t = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            x.push([r * t.cos(), row as f64 - 1.0, r * t.sin()]);
        }
    }
    let id = |row: usize, j: usize| row * n + j % n;
    let mut tris = Vec::new();
    for row in 0..2 {
        for j in 0..n {
            let (a, b, c, d) = (id(row, j), id(row, j + 1), id(row + 1, j + 1), id(row + 1, j));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    (x, tris)
}

/// The signed distance of point `p` from the cylinder's triangle `t` by the smoothed surface and by the plane.
fn gaps(x: &[[f64; 3]], tris: &[[usize; 3]], t: usize, p: [f64; 3]) -> (f64, f64) {
    use kdfem::fe::contact::{corner_normals, patch_gap_hd, plane_gap};
    let normals = corner_normals(x, tris);
    let mut y = x.to_vec();
    y.push(p);
    let s = y.len() - 1;
    (patch_gap_hd(&y, s, tris[t], &normals[t]).v, plane_gap(&y, s, tris[t]).v)
}

#[test]
fn the_smoothed_master_follows_a_cylinder_where_its_facets_do_not() {
    // 16 facets round R = 4: the flat facet misses the cylinder by its sagitta R(1 − cos 11.25°) = 0.0769 mm at
    // mid-facet. Points 0.1 mm inside the cylinder (true gap R − ρ = 0.1) over the facet from angle 0 to 22.5°,
    // and beyond its edge by a quarter facet (where a slave holding this facet meets it after sliding on). Each
    // patch edge is a parabola through two corners bulging by the arc's sagitta (Nagata), but a quadratic
    // triangle cannot be a cylinder inside: the requirement is a fifth of the facet's error.
    let (r, n) = (4.0, 16);
    let (x, tris) = cylinder(r, n);
    let sagitta = r * (1.0 - (std::f64::consts::PI / n as f64).cos());
    let step = 2.0 * std::f64::consts::PI / n as f64;
    let mut worst_flat: f64 = 0.0;
    for k in 0..=10 {
        let t = step * k as f64 / 8.0;
        let rho = r - 0.1;
        let p = [rho * t.cos(), -0.5, rho * t.sin()];
        // At y = −0.5 the first quad's upper triangle (1) spans 0 to 11.25°, its lower one (0) 11.25° to 22.5°;
        // beyond 22.5° the slave still holds triangle 0.
        let (patch, flat) = gaps(&x, &tris, if k < 4 { 1 } else { 0 }, p);
        assert!((patch - 0.1).abs() < 0.2 * sagitta, "angle {:.2}°: patch gap {patch} against 0.1", t.to_degrees());
        worst_flat = worst_flat.max((flat - 0.1).abs());
    }
    assert!(worst_flat > 0.9 * sagitta, "the flat facet's error {worst_flat} is its sagitta {sagitta}");
}

#[test]
fn neighbouring_patches_agree_where_a_slave_crosses_their_edge() {
    // Over the edge at 22.5° a slave 0.2 mm deep (penetrated) changes facet; the two planes differ there by
    // 0.2·(1/cos 11.25° − …) only at the edge itself, but a quarter facet past it the held plane is off by the
    // turn (22.5°) times the distance slid. The patches share the edge curve and the corner normals, so the
    // held patch and the next one give the same gap within the patches' own error (a fifth of the sagitta, as
    // above).
    let (r, n) = (4.0, 16);
    let (x, tris) = cylinder(r, n);
    let step = 2.0 * std::f64::consts::PI / n as f64;
    for frac in [1.0, 1.1, 1.25] {
        let t = step * frac;
        let rho = r + 0.2;
        let p = [rho * t.cos(), -0.5, rho * t.sin()];
        // Triangle 0 of quad 0 ends at 22.5°; triangle 3 is quad 1's, from 22.5° to 33.75° at y = −0.5.
        let (held, held_flat) = gaps(&x, &tris, 0, p);
        let (next, next_flat) = gaps(&x, &tris, 3, p);
        let sagitta = r * (1.0 - (std::f64::consts::PI / n as f64).cos());
        assert!((held - next).abs() < 0.2 * sagitta, "at {frac} facets: held patch {held}, next {next}");
        assert!((next + 0.2).abs() < 0.2 * sagitta, "next patch {next} against −0.2");
        if frac > 1.2 {
            assert!((held_flat - next_flat).abs() > 0.1, "the planes differ there: {held_flat} / {next_flat}");
        }
    }
}

#[test]
fn smoothed_gap_derivatives_match_finite_differences() {
    use kdfem::fe::contact::{corner_normals, patch_gap_hd};
    let (mut x, tris) = cylinder(4.0, 16);
    let t = 5;
    let normals = corner_normals(&x, &tris);
    // A slave near the triangle, and the triangle's corners moved off the cylinder (the normals held).
    x.push([3.7, -0.3, 1.1]);
    let s = x.len() - 1;
    let [a, b, c] = tris[t];
    x[a][1] += 0.05;
    x[b][0] -= 0.04;
    let g0 = patch_gap_hd(&x, s, tris[t], &normals[t]);
    let nodes = [s, a, b, c];
    let h = 1e-6;
    for k in 0..12 {
        let shifted = |d: f64| {
            let mut y = x.clone();
            y[nodes[k / 3]][k % 3] += d;
            patch_gap_hd(&y, s, tris[t], &normals[t])
        };
        let (p, m) = (shifted(h), shifted(-h));
        assert!(((p.v - m.v) / (2.0 * h) - g0.g[k]).abs() < 1e-7, "gradient {k}");
        for j in 0..12 {
            let fd = (p.g[j] - m.g[j]) / (2.0 * h);
            assert!((fd - g0.h[j][k]).abs() < 1e-6, "Hessian ({j}, {k}): {fd} vs {}", g0.h[j][k]);
        }
    }
}
