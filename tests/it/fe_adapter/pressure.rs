//! `*DSLOAD` and `*DLOAD` read from a deck: a neo-Hooke unit block on symmetry planes under a follower pressure
//! on its top face, against the closed-form uniaxial Cauchy stress; the load carried into a later step, changed
//! with a ramp from its last magnitude, removed by `OP=NEW`, and scaled by a total-time amplitude; the set strain
//! measures of the compressed block.

use kdfem::fe::{solve, Solution, SolverOptions};
use kdfem::fe_adapter::model_from_deck;
use kdfem::inp;

const C10: f64 = 0.5;
const D1: f64 = 0.2;

/// One C3D8 unit cube on the planes x = 0, y = 0, z = 0, `steps` appended.
fn deck(steps: &str) -> String {
    format!(
        "*NODE\n1, 0., 0., 0.\n2, 1., 0., 0.\n3, 1., 1., 0.\n4, 0., 1., 0.\n5, 0., 0., 1.\n6, 1., 0., 1.\n\
         7, 1., 1., 1.\n8, 0., 1., 1.\n*ELEMENT, TYPE=C3D8, ELSET=BLOCK\n1, 1, 2, 3, 4, 5, 6, 7, 8\n\
         *NSET, NSET=X0\n1, 4, 5, 8\n*NSET, NSET=Y0\n1, 2, 5, 6\n*NSET, NSET=Z0\n1, 2, 3, 4\n\
         *SURFACE, NAME=TOP, TYPE=ELEMENT\n1, S2\n\
         *AMPLITUDE, NAME=LATE, TIME=TOTAL TIME\n0., 0., 1., 0., 2., 1.\n\
         *MATERIAL, NAME=M\n*HYPERELASTIC, NEO HOOKE\n{C10}, {D1}\n*SOLID SECTION, ELSET=BLOCK, MATERIAL=M\n{steps}"
    )
}

/// A static step of period 1 in increments of `dt`, holding the symmetry planes, with `loads`.
fn step(dt: f64, loads: &str) -> String {
    format!("*STEP, NLGEOM=YES\n*STATIC\n{dt}, 1., 1e-05, {dt}\n*BOUNDARY\nX0, 1, 1\nY0, 2, 2\nZ0, 3, 3\n{loads}*END STEP\n")
}

fn run(text: &str) -> Solution {
    let d = inp::parse_str(text, std::path::Path::new("block.inp")).expect("deck parses");
    let m = model_from_deck(&inp::resolve(&d).expect("resolves")).expect("adapts");
    assert!(m.unmodelled.iter().all(|n| !n.contains("LOAD")), "{:?}", m.unmodelled);
    solve(&m, &SolverOptions { keep_fields: true, ..Default::default() }).expect("solves")
}

/// Vertical displacement of the top corner (node 7) at each converged increment, with its total time.
fn top(sol: &Solution) -> Vec<(f64, f64)> {
    sol.increments.iter().zip(&sol.fields).map(|(r, u)| (r.total_time, u[6][2])).collect()
}

/// Uniaxial Cauchy stress −p along z of the ABAQUS compressible neo-Hooke solid, lateral faces free: solves
/// σ_xx = 0, σ_zz = −p for the lateral stretch λ and the axial stretch λ3 (Newton, numerical Jacobian);
/// returns λ3 − 1.
fn closed_form(p: f64) -> f64 {
    let stress = |l: f64, l3: f64| {
        let j = l * l * l3;
        let (b1, b3) = (j.powf(-2.0 / 3.0) * l * l, j.powf(-2.0 / 3.0) * l3 * l3);
        let mean = (2.0 * b1 + b3) / 3.0;
        let vol = 2.0 / D1 * (j - 1.0);
        (2.0 * C10 / j * (b1 - mean) + vol, 2.0 * C10 / j * (b3 - mean) + vol + p)
    };
    let (mut l, mut l3) = (1.0, 1.0);
    for _ in 0..50 {
        let (f1, f2) = stress(l, l3);
        let h = 1e-7;
        let (a1, a2) = stress(l + h, l3);
        let (c1, c2) = stress(l, l3 + h);
        let (j11, j21, j12, j22) = ((a1 - f1) / h, (a2 - f2) / h, (c1 - f1) / h, (c2 - f2) / h);
        let det = j11 * j22 - j12 * j21;
        l -= (j22 * f1 - j12 * f2) / det;
        l3 -= (-j21 * f1 + j11 * f2) / det;
    }
    l3 - 1.0
}

/// Lateral and axial stretch (λ, λ3) of the block under the pressure p of [`closed_form`].
fn stretches(p: f64) -> (f64, f64) {
    let l3 = 1.0 + closed_form(p);
    // σ_xx = 0 for the lateral stretch at this axial stretch (bisection on a bracket around 1).
    let sxx = |l: f64| {
        let j = l * l * l3;
        let (b1, b3) = (j.powf(-2.0 / 3.0) * l * l, j.powf(-2.0 / 3.0) * l3 * l3);
        2.0 * C10 / j * (b1 - (2.0 * b1 + b3) / 3.0) + 2.0 / D1 * (j - 1.0)
    };
    let (mut lo, mut hi) = (0.9, 1.1);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if sxx(lo) * sxx(mid) <= 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    (0.5 * (lo + hi), l3)
}

fn close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() <= 2e-4 * want.abs().max(1e-6), "{what}: {got} against {want}");
}

#[test]
fn a_surface_pressure_compresses_the_block_as_the_closed_form() {
    let sol = run(&deck(&step(0.5, "*DSLOAD\nTOP, P, 0.05\n")));
    let uz = top(&sol);
    close(uz.last().unwrap().1, closed_form(0.05), "end of the ramp");
    close(uz[0].1, closed_form(0.025), "half way (the load ramps from 0)");
    assert!(uz.last().unwrap().1 < 0.0, "a positive pressure pushes into the block");
}

#[test]
fn an_element_face_pressure_equals_the_surface_pressure() {
    let by_surface = top(&run(&deck(&step(0.5, "*DSLOAD\nTOP, P, 0.05\n"))));
    let by_face = top(&run(&deck(&step(0.5, "*DLOAD\n1, P2, 0.05\n"))));
    for ((_, a), (_, b)) in by_surface.iter().zip(&by_face) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
}

#[test]
fn a_pressure_is_carried_changed_from_its_last_value_and_removed_by_op_new() {
    let steps = [
        step(1.0, "*DSLOAD\nTOP, P, 0.05\n"),
        step(1.0, ""),
        step(0.5, "*DSLOAD\nTOP, P, 0.1\n"),
        step(1.0, "*DSLOAD, OP=NEW\n"),
    ];
    let uz = top(&run(&deck(&steps.concat())));
    let at = |t: f64| uz.iter().find(|(s, _)| (s - t).abs() < 1e-9).map(|x| x.1).unwrap();
    close(at(1.0), closed_form(0.05), "step 1");
    close(at(2.0), closed_form(0.05), "step 2 holds the load");
    close(at(2.5), closed_form(0.075), "step 3 ramps from 0.05 to 0.1");
    close(at(3.0), closed_form(0.1), "end of step 3");
    assert!(at(4.0).abs() < 1e-9, "OP=NEW removes the load: {}", at(4.0));
}

#[test]
fn a_total_time_amplitude_scales_the_pressure() {
    let steps = [step(1.0, ""), step(0.5, "*DSLOAD, AMPLITUDE=LATE\nTOP, P, 0.05\n")];
    let uz = top(&run(&deck(&steps.concat())));
    let at = |t: f64| uz.iter().find(|(s, _)| (s - t).abs() < 1e-9).map(|x| x.1).unwrap();
    assert!(at(1.0).abs() < 1e-12);
    close(at(1.5), closed_form(0.025), "total time 1.5: amplitude 0.5");
    close(at(2.0), closed_form(0.05), "total time 2: amplitude 1");
}

#[test]
fn an_unreadable_pressure_card_names_its_line() {
    let d = inp::parse_str(&deck(&step(1.0, "*DSLOAD\nNOSUCH, P, 0.05\n")), std::path::Path::new("block.inp")).unwrap();
    let err = model_from_deck(&inp::resolve(&d).unwrap()).unwrap_err().to_string();
    assert!(err.contains("NOSUCH is not an element-based surface") && err.contains(":34"), "{err}");
}

#[test]
#[ignore = "full tier (make test-all): runs CalculiX"]
fn ccx_gives_the_same_block_under_the_carried_and_ramped_pressure() {
    let Some(ccx) = crate::common::ccx_or_skip() else { return };
    let out = "*NODE PRINT, NSET=N7\nU\n";
    let steps = [
        step(1.0, &format!("*DSLOAD\nTOP, P, 0.05\n{out}")),
        step(1.0, out),
        step(0.5, &format!("*DSLOAD\nTOP, P, 0.1\n{out}")),
    ];
    let text = deck(&steps.concat()).replace("*SURFACE,", "*NSET, NSET=N7\n7\n*SURFACE,");
    let ours = top(&run(&text));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("block.inp");
    std::fs::write(&path, &text).unwrap();
    let r = kdfem::ccx::run(&ccx, &path).unwrap();
    assert!(r.status == 0 && r.errors.is_empty() && r.log.contains("Job finished"), "ccx:\n{}", r.log);
    assert!(r.ignored.is_empty(), "ccx ignored cards: {:?}", r.ignored);
    let tables = kdfem::ccx::parse_dat(&r.dat);
    let theirs: Vec<(f64, f64)> =
        tables.iter().filter(|t| t.quantity == "displacements").map(|t| (t.time, t.rows[0].1[2])).collect();
    for t in [1.0, 2.0, 2.5, 3.0] {
        let a = ours.iter().find(|x| (x.0 - t).abs() < 1e-9).unwrap().1;
        let b = theirs.iter().find(|x| (x.0 - t).abs() < 1e-6).unwrap_or_else(|| panic!("ccx has no t = {t}")).1;
        // ccx stops Newton at its default residual control (0.5 % of the mean force), which leaves 1e-4 of the
        // displacement here (measured: 1.7e-4 at t = 1, where ours is within 1e-6 of the closed form).
        assert!((a - b).abs() <= 1e-3 * a.abs(), "t = {t}: ours {a}, ccx {b}");
    }
}

#[test]
fn set_strains_count_compression_and_give_a_99th_percentile() {
    let sol = run(&deck(&step(0.5, "*DSLOAD\nTOP, P, 0.05\n")));
    let (l, l3) = stretches(0.05);
    let s = sol.increments.last().unwrap().strains.iter().find(|s| s.name.eq_ignore_ascii_case("BLOCK")).unwrap();
    // Uniaxial compression: the largest principal strain is the lateral stretch, the largest absolute the axial.
    close(s.max_principal_log_strain, l.ln(), "largest principal log strain");
    close(s.max_abs_principal_log_strain, -l3.ln(), "largest absolute principal log strain");
    assert_eq!(s.p99_abs_principal_log_strain, s.max_abs_principal_log_strain, "one element: p99 = max");
    // Nearest rank: the 99th of 1…100 is 99, of 1…10 it is 10, of one value that value.
    let v: Vec<f64> = (1..=100).map(f64::from).collect();
    assert_eq!(kdfem::fe::results::nearest_rank(&v, 0.99), 99.0);
    assert_eq!(kdfem::fe::results::nearest_rank(&v[..10], 0.99), 10.0);
    assert_eq!(kdfem::fe::results::nearest_rank(&[0.3], 0.99), 0.3);
}

/// The unit cube as six C3D10H tetrahedra (Kuhn's split along the diagonal (0,0,0)–(1,1,1)), mid-side nodes
/// shared, the top faces (z = 1) as the surface TOP.
fn tet10_deck(steps: &str) -> String {
    let corner = |k: usize| [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64];
    // Corners by binary xyz; the six tets share the diagonal 0-7 and each follows one path along the edges.
    let paths = [[1, 3], [1, 5], [2, 3], [2, 6], [4, 5], [4, 6]];
    let mut nodes: Vec<[f64; 3]> = (0..8).map(corner).collect();
    let mut mid = std::collections::BTreeMap::new();
    let mut id_of = |a: usize, b: usize, nodes: &mut Vec<[f64; 3]>| {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            nodes.push(std::array::from_fn(|i| 0.5 * (nodes[a][i] + nodes[b][i])));
            nodes.len() - 1
        })
    };
    let mut elements = String::new();
    let mut top = String::new();
    for (e, [p, q]) in paths.iter().enumerate() {
        let mut c = [0usize, *p, *q, 7];
        let x = |k: usize| nodes[c[k]];
        let d = |k: usize, i: usize| x(k)[i] - x(0)[i];
        let vol = d(1, 0) * (d(2, 1) * d(3, 2) - d(2, 2) * d(3, 1)) - d(1, 1) * (d(2, 0) * d(3, 2) - d(2, 2) * d(3, 0))
            + d(1, 2) * (d(2, 0) * d(3, 1) - d(2, 1) * d(3, 0));
        if vol < 0.0 {
            c.swap(1, 2);
        }
        let m: Vec<usize> = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
            .iter()
            .map(|&(a, b)| id_of(c[a], c[b], &mut nodes))
            .collect();
        let ids: Vec<String> = c.iter().chain(&m).map(|n| (n + 1).to_string()).collect();
        elements.push_str(&format!("{}, {}\n", e + 1, ids.join(", ")));
        for (label, face) in [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]].iter().enumerate() {
            if face.iter().all(|&k| nodes[c[k]][2] == 1.0) {
                top.push_str(&format!("{}, S{}\n", e + 1, label + 1));
            }
        }
    }
    let set = |axis: usize| -> String {
        let ids: Vec<String> =
            (0..nodes.len()).filter(|&n| nodes[n][axis] == 0.0).map(|n| (n + 1).to_string()).collect();
        ids.join(", ")
    };
    let node_lines: String =
        nodes.iter().enumerate().map(|(n, x)| format!("{}, {}, {}, {}\n", n + 1, x[0], x[1], x[2])).collect();
    format!(
        "*NODE\n{node_lines}*ELEMENT, TYPE=C3D10H, ELSET=BLOCK\n{elements}*NSET, NSET=X0\n{}\n*NSET, NSET=Y0\n{}\n\
         *NSET, NSET=Z0\n{}\n*SURFACE, NAME=TOP, TYPE=ELEMENT\n{top}*MATERIAL, NAME=M\n*HYPERELASTIC, NEO HOOKE\n\
         {C10}, {D1}\n*SOLID SECTION, ELSET=BLOCK, MATERIAL=M\n{steps}",
        set(0),
        set(1),
        set(2)
    )
}

#[test]
fn a_c3d10h_block_reads_and_takes_the_pressure_on_its_quadratic_faces() {
    let text = tet10_deck(&step(0.5, "*DSLOAD\nTOP, P, 0.05\n"));
    let d = inp::parse_str(&text, std::path::Path::new("tet10.inp")).unwrap();
    let m = model_from_deck(&inp::resolve(&d).unwrap()).unwrap();
    assert_eq!(m.elements.len(), 6);
    assert!(m.elements.iter().all(|e| e.kind == kdfem::fe::ElementKind::Tet10));
    assert!(m.unmodelled.is_empty(), "{:?}", m.unmodelled);
    assert_eq!(m.steps[0].pressures[0].faces.len(), 2, "two triangles on top");
    assert!(m.steps[0].pressures[0].faces.iter().all(|f| f.len() == 6), "quadratic faces");
    let sol = solve(&m, &SolverOptions { keep_fields: true, ..Default::default() }).unwrap();
    // Node 8 is the corner (1, 1, 1); the state is homogeneous, which the quadratic element represents exactly.
    let uz = sol.fields.last().unwrap()[7][2];
    close(uz, closed_form(0.05), "C3D10H block");
}

#[test]
fn static_options_the_solver_lacks_are_reported() {
    // RIKS asks for an arc-length solve: a deck that needs it would otherwise solve as another problem (or fail)
    // without a word. STABILIZE is modelled (tests/it/fe/stabilise.rs) and not reported.
    let text = deck("*STEP, NLGEOM=YES\n*STATIC, RIKS, STABILIZE=0.0002\n0.1, 1.\n*BOUNDARY\nX0, 1, 1\n*END STEP\n");
    let d = inp::parse_str(&text, std::path::Path::new("block.inp")).expect("deck parses");
    let m = model_from_deck(&inp::resolve(&d).expect("resolves")).expect("adapts");
    assert!(
        m.unmodelled.iter().any(|n| n.contains("*STATIC, RIKS not modelled") && n.contains("load-controlled")),
        "{:?}",
        m.unmodelled
    );
    assert!(!m.unmodelled.iter().any(|n| n.contains("STABILIZE")), "{:?}", m.unmodelled);
    assert_eq!(m.steps[0].stabilize, Some(2e-4));
    let plain = deck(&step(0.1, ""));
    let d = inp::parse_str(&plain, std::path::Path::new("block.inp")).expect("deck parses");
    let m = model_from_deck(&inp::resolve(&d).expect("resolves")).expect("adapts");
    assert!(!m.unmodelled.iter().any(|n| n.contains("*STATIC")), "{:?}", m.unmodelled);
    assert_eq!(m.steps[0].stabilize, None);
}
