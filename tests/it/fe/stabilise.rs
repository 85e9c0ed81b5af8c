//! Viscous stabilisation (`*STATIC, STABILIZE`) on a stable problem, where its effect is known in closed form: a
//! unit neo-Hooke block stretched by 0.1 % over N equal increments (the lateral contraction the only free motion,
//! uniform in time, and the strain energy E(t) = E_T (t/T)² at small strain). The first increment is solved
//! undamped and sets the factor so that it would have dissipated the fraction f of the energy E_T/N² it stored;
//! each later increment then dissipates f·E_T/N², so the step dissipates f(N − 1)/N² of E_T. The dashpots' force
//! is f/(2N) of the elastic force it acts beside, so the solution moves by that fraction at most.

use kdfem::fe::{solve, Solution, SolverOptions};
use kdfem::fe_adapter::model_from_deck;
use kdfem::inp;

/// The block on the planes x = 0, y = 0, z = 0, its top face moved 0.001 up in `n` increments, with the
/// procedure options `stabilize`.
fn stretched(n: usize, stabilize: &str) -> Solution {
    let dt = 1.0 / n as f64;
    let text = format!(
        "*NODE\n1, 0., 0., 0.\n2, 1., 0., 0.\n3, 1., 1., 0.\n4, 0., 1., 0.\n5, 0., 0., 1.\n6, 1., 0., 1.\n\
         7, 1., 1., 1.\n8, 0., 1., 1.\n*ELEMENT, TYPE=C3D8, ELSET=BLOCK\n1, 1, 2, 3, 4, 5, 6, 7, 8\n\
         *NSET, NSET=X0\n1, 4, 5, 8\n*NSET, NSET=Y0\n1, 2, 5, 6\n*NSET, NSET=Z0\n1, 2, 3, 4\n\
         *NSET, NSET=TOP\n5, 6, 7, 8\n\
         *MATERIAL, NAME=M\n*HYPERELASTIC, NEO HOOKE\n0.5, 0.2\n*SOLID SECTION, ELSET=BLOCK, MATERIAL=M\n\
         *STEP, NLGEOM=YES\n*STATIC{stabilize}\n{dt}, 1., 1e-05, {dt}\n\
         *BOUNDARY\nX0, 1, 1\nY0, 2, 2\nZ0, 3, 3\nTOP, 3, 3, 0.001\n*END STEP\n"
    );
    let d = inp::parse_str(&text, std::path::Path::new("block.inp")).expect("deck parses");
    let m = model_from_deck(&inp::resolve(&d).expect("resolves")).expect("adapts");
    assert!(m.unmodelled.iter().all(|n| !n.contains("STATIC")), "{:?}", m.unmodelled);
    solve(&m, &SolverOptions { keep_fields: true, ..Default::default() }).expect("solves")
}

#[test]
fn stabilisation_dissipates_its_fraction_and_leaves_a_stable_solution_alone() {
    let (n, f) = (10, 0.02);
    let damped = stretched(n, &format!(", STABILIZE={f}"));
    let plain = stretched(n, "");
    assert!(plain.stabilised.is_empty());
    assert_eq!(damped.increments.len(), n, "equal increments, none cut back");
    let s = &damped.stabilised[0];
    assert!(s.factor > 0.0 && s.strain_energy > 0.0, "{s:?}");
    let want = f * (n - 1) as f64 / (n * n) as f64;
    let ratio = s.dissipated / s.strain_energy;
    assert!((ratio - want).abs() < 0.01 * want, "dissipated {ratio} of the strain energy against {want}");
    // The lateral contraction of the free corner (node 7), damped against plain.
    let (ud, up) = (damped.displacements[6][0], plain.displacements[6][0]);
    assert!(up < 0.0 && (ud - up).abs() < f / (2.0 * n as f64) * up.abs(), "contraction {ud} against {up}");
}

#[test]
fn stabilize_without_a_value_takes_abaqus_default_fraction() {
    let s = &stretched(10, ", STABILIZE").stabilised[0];
    let ratio = s.dissipated / s.strain_energy;
    let want = 2e-4 * 9.0 / 100.0;
    assert!((ratio - want).abs() < 0.01 * want, "dissipated {ratio} of the strain energy against {want}");
}
