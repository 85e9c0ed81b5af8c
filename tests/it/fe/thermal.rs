//! Thermal expansion through the deck adapter (*EXPANSION, *INITIAL CONDITIONS TYPE=TEMPERATURE,
//! *TEMPERATURE, *BOUNDARY on DOF 11 with an amplitude) on a unit neo-Hooke C3D8 block, against closed forms:
//! a free block stretches by 1 + αΔT under both thermal rules; a fully held block carries the pressure
//! p = κ(1 − θ⁻³) with θ = 1 + αΔT (multiplicative split) or, with CalculiX 2.20's F − εI rule,
//! p = (1 − ε)·κ(1 − (1 − ε)³) (the Green strain of F − εI gives S = J_m U′(J_m) C_m⁻¹, which at F = I
//! is the Cauchy stress). ccx 2.20 gives 4.878 MPa for the held block below (measured), the closed form
//! 0.9 · 20 · 0.271 = 4.878.

use kdfem::fe::{solve, FeModel, SolverOptions, ThermalRule};
use kdfem::fe_adapter::{model_from_input, DeckOptions};
use kdfem::tissue::disc::nucleus::solid_mean_pressure;
use std::path::Path;

/// C10 = 0.5 (μ = 1), D1 = 0.1 (κ = 2/D1 = 20), α = 1, ZERO = 3 (irrelevant for a constant α); the load is
/// (T₀, cards): *TEMPERATURE from T₀ = 5 to 5.1 (ramped), or DOF 11 from T₀ = 0 to 0.1 along an amplitude.
fn deck(held: bool, (t0, load): (f64, &str)) -> String {
    let bc = if held { "ALLN, 1, 3\n" } else { "1, 1, 3\n2, 2, 3\n4, 1, 1\n4, 3, 3\n5, 1, 2\n" };
    format!(
        "*NODE
1, 0, 0, 0
2, 1, 0, 0
3, 1, 1, 0
4, 0, 1, 0
5, 0, 0, 1
6, 1, 0, 1
7, 1, 1, 1
8, 0, 1, 1
*ELEMENT, TYPE=C3D8, ELSET=E
1, 1, 2, 3, 4, 5, 6, 7, 8
*NSET, NSET=ALLN
1, 2, 3, 4, 5, 6, 7, 8
*AMPLITUDE, NAME=UP
0., 0., 1., 1.
*MATERIAL, NAME=M
*HYPERELASTIC, NEO HOOKE
0.5, 0.1
*EXPANSION, ZERO=3.
1.
*SOLID SECTION, ELSET=E, MATERIAL=M
*INITIAL CONDITIONS, TYPE=TEMPERATURE
ALLN, {t0}
*STEP, NLGEOM
*STATIC
0.25, 1., 1e-5, 0.25
*BOUNDARY
{bc}{load}*END STEP
"
    )
}

const TEMPERATURE: (f64, &str) = (5.0, "*TEMPERATURE\nALLN, 5.1\n");
const DOF11: (f64, &str) = (0.0, "*BOUNDARY, AMPLITUDE=UP\nALLN, 11, 11, 0.1\n");

fn run(text: &str, rule: ThermalRule) -> (FeModel, kdfem::fe::Solution) {
    let d = kdfem::inp::parse_str(text, Path::new("t.inp")).expect("parses");
    let fe = model_from_input(&d, &DeckOptions { thermal: rule, ..Default::default() }).expect("adapts");
    assert!(!fe.unmodelled.iter().any(|n| n.contains("TEMPERATURE") || n.contains("EXPANSION")), "{:?}", fe.unmodelled);
    let sol = solve(&fe, &SolverOptions { keep_fields: true, ..Default::default() }).expect("solves");
    (fe, sol)
}

fn node(fe: &FeModel, label: u64) -> usize {
    fe.node_labels.iter().position(|&l| l == label).unwrap()
}

#[test]
fn free_block_stretches_by_one_plus_alpha_delta_t() {
    for rule in [ThermalRule::Multiplicative, ThermalRule::Ccx] {
        for load in [TEMPERATURE, DOF11] {
            let (fe, sol) = run(&deck(false, load), rule);
            let u = sol.displacements[node(&fe, 7)];
            for (k, uk) in u.iter().enumerate() {
                assert!((uk - 0.1).abs() < 1e-8, "{rule:?} {}: u7[{k}] = {uk}, expected αΔT·L = 0.1", load.1);
            }
            let p = solid_mean_pressure(&fe, &sol.displacements, sol.temperatures.last().unwrap(), &[0]);
            assert!(p.abs() < 1e-8, "{rule:?}: free block pressure {p}");
        }
    }
}

#[test]
fn held_block_carries_the_closed_form_pressure() {
    let (kappa, e) = (20.0, 0.1);
    let theta: f64 = 1.0 + e;
    let multiplicative = kappa * (1.0 - theta.powi(-3));
    let ccx = (1.0 - e) * kappa * (1.0 - (1.0 - e).powi(3));
    for (rule, want) in [(ThermalRule::Multiplicative, multiplicative), (ThermalRule::Ccx, ccx)] {
        for load in [TEMPERATURE, DOF11] {
            let (fe, sol) = run(&deck(true, load), rule);
            let p = solid_mean_pressure(&fe, &sol.displacements, sol.temperatures.last().unwrap(), &[0]);
            assert!((p - want).abs() < 1e-9 * want, "{rule:?} {}: p = {p}, expected {want}", load.1);
            // Halfway through the step the temperature has ramped (or followed the amplitude) half way.
            let half = sol.increments.iter().position(|r| (r.time - 0.5).abs() < 1e-9).unwrap();
            let t = sol.temperatures[half][0];
            assert!((t - load.0 - 0.05).abs() < 1e-12, "T(0.5) = {t}");
        }
    }
    assert!((ccx - 4.878).abs() < 1e-9, "the ccx closed form {ccx}");
}

/// A freely swollen block (ε = 0.031) turned rigidly by 20° about z, every node prescribed (F = (1 + ε)R):
/// objective kinematics leave it stress-free; CalculiX's F − εI rule does not. By hand (neo-Hooke C10 = 0.01,
/// D1 = 0.1): F_m = F − εI, S = μJ_m^(−2/3)(I − Ī1/3 C_m⁻¹)·… + J_m κ(J_m − 1)C_m⁻¹, σ = F S Fᵀ/J; ccx 2.20 prints
/// σ = (0.07481, 0.07481, 0.07502) MPa for this deck (C3D8R, measured), the hand value.
#[test]
fn rigidly_rotated_swollen_block_is_stress_free_only_under_the_objective_rule() {
    use nalgebra::Matrix3;
    let (e, phi, mu, kappa) = (0.031, 20f64.to_radians(), 0.02, 20.0);
    let r = Matrix3::new(phi.cos(), -phi.sin(), 0.0, phi.sin(), phi.cos(), 0.0, 0.0, 0.0, 1.0);
    let f = r * (1.0 + e);
    let fm = f - Matrix3::identity() * e;
    let cm = fm.transpose() * fm;
    let (jm, ci) = (fm.determinant(), cm.try_inverse().unwrap());
    let s =
        (Matrix3::identity() - ci * (cm.trace() / 3.0)) * (mu * jm.powf(-2.0 / 3.0)) + ci * (jm * kappa * (jm - 1.0));
    let sigma = f * s * f.transpose() / f.determinant();
    let hand = -sigma.trace() / 3.0;
    assert!((sigma[(0, 0)] - 0.074806).abs() < 1e-6 && (sigma[(2, 2)] - 0.075020).abs() < 1e-6, "{sigma}");

    let x = [
        [0., 0., 0.],
        [1., 0., 0.],
        [1., 1., 0.],
        [0., 1., 0.],
        [0., 0., 1.],
        [1., 0., 1.],
        [1., 1., 1.],
        [0., 1., 1.],
    ];
    let mut bc = String::new();
    for (i, p) in x.iter().enumerate() {
        let q = f * nalgebra::Vector3::from(*p);
        for k in 0..3 {
            bc.push_str(&format!("{}, {}, {}, {:.15}\n", i + 1, k + 1, k + 1, q[k] - p[k]));
        }
    }
    let text = deck(true, (0.0, "*TEMPERATURE\nALLN, 0.031\n"))
        .replace("0.5, 0.1\n", "0.01, 0.1\n")
        .replace("*BOUNDARY\nALLN, 1, 3\n", &format!("*BOUNDARY\n{bc}"));
    for (rule, want) in [(ThermalRule::Ccx, hand), (ThermalRule::Multiplicative, 0.0)] {
        let (fe, sol) = run(&text, rule);
        let p = solid_mean_pressure(&fe, &sol.displacements, sol.temperatures.last().unwrap(), &[0]);
        assert!((p - want).abs() < 1e-9, "{rule:?}: p = {p}, expected {want}");
    }
}

/// A free block heated in four equal increments expands as u = αΔT(t)·X, linear in the load: the extrapolation
/// of the last two converged increments is the exact next state, so from the third increment on Newton starts
/// converged (0 iterations) and the field is the closed form either way.
#[test]
fn load_only_increments_start_from_the_extrapolated_displacements() {
    let d = kdfem::inp::parse_str(&deck(false, TEMPERATURE), Path::new("t.inp")).expect("parses");
    let fe = model_from_input(&d, &DeckOptions::default()).expect("adapts");
    let run = |extrapolate: bool| solve(&fe, &SolverOptions { extrapolate, ..Default::default() }).expect("solves");
    let (with, without) = (run(true), run(false));
    let its = |s: &kdfem::fe::Solution| s.increments.iter().map(|r| r.iterations).collect::<Vec<_>>();
    assert_eq!(its(&with).len(), 4);
    assert!(its(&without).iter().all(|&n| n >= 1), "{:?}", its(&without));
    assert!(its(&with)[2..].iter().all(|&n| n == 0), "{:?}", its(&with));
    for sol in [&with, &without] {
        let u = sol.displacements[node(&fe, 7)];
        assert!(u.iter().all(|uk| (uk - 0.1).abs() < 1e-8), "u7 = {u:?}, expected αΔT·L = 0.1");
    }
}
