//! Drucker stability of the Ogden sets of Jaradat 2022, table 3.2 (ALL, PLL), evaluated independently:
//! for the incompressible Ogden energy in principal log strains e1, e2 (e3 = −e1 − e2),
//!   Ŵ = Σ 2μk/αk² (exp(αk e1) + exp(αk e2) + exp(−αk (e1+e2)) − 3),
//! the analytic Hessian is H11 = Σ 2μk (exp(αk e1) + exp(−αk s)), H22 = Σ 2μk (exp(αk e2) + exp(−αk s)),
//! H12 = Σ 2μk exp(−αk s), s = e1 + e2; Drucker stability ⇔ H positive definite.
//! The along-path tangent of the analytic uniaxial true stress, σ(λ) = Σ 2μk/αk (λ^αk − λ^(−αk/2)),
//! is also checked: it must be positive wherever the checker says the material is stable.

use kdfem::check::hyper::{evaluate, parse_hyper, Mode, STRAIN_RANGE};
use kdfem::inp::parse_str;
use std::path::Path;

const ALL: ([f64; 3], [f64; 3]) = ([0.177, 0.627, -0.357], [-3.080, -13.86, -6.8]);
const PLL: ([f64; 3], [f64; 3]) = ([0.159, 0.770, -0.390], [-1.126, -18.54, -9.6]);

fn analytic_stable(p: &([f64; 3], [f64; 3]), e1: f64, e2: f64) -> bool {
    let s = e1 + e2;
    let (mut h11, mut h22, mut h12) = (0.0, 0.0, 0.0);
    for k in 0..3 {
        let (mu, a) = (p.0[k], p.1[k]);
        h11 += 2.0 * mu * ((a * e1).exp() + (-a * s).exp());
        h22 += 2.0 * mu * ((a * e2).exp() + (-a * s).exp());
        h12 += 2.0 * mu * (-a * s).exp();
    }
    // H11 H22 − H12² loses every digit when λ^α reaches 1e13; with d1 = H11 − H12 and
    // d2 = H22 − H12 (= Σ 2μ exp(α e1), Σ 2μ exp(α e2)) the determinant is d1 d2 + H12 (d1 + d2).
    let d1: f64 = (0..3).map(|k| 2.0 * p.0[k] * (p.1[k] * e1).exp()).sum();
    let d2: f64 = (0..3).map(|k| 2.0 * p.0[k] * (p.1[k] * e2).exp()).sum();
    h11 > 0.0 && h22 > 0.0 && d1 * d2 + h12 * (d1 + d2) > 0.0
}

fn strains(mode: Mode, eps: f64) -> (f64, f64) {
    let e = (1.0 + eps).ln();
    match mode {
        Mode::Uniaxial => (e, -e / 2.0),
        Mode::Equibiaxial => (e, e),
        Mode::Planar => (e, 0.0),
    }
}

/// First strain from 0 towards `end` where the analytic test fails (grid of 1e-4).
fn analytic_limit(p: &([f64; 3], [f64; 3]), mode: Mode, end: f64) -> Option<f64> {
    let n = (end.abs() / 1e-4) as usize;
    (1..=n).map(|k| end.signum() * k as f64 * 1e-4).find(|&e| {
        let (a, b) = strains(mode, e);
        !analytic_stable(p, a, b)
    })
}

fn uniaxial_true_stress(p: &([f64; 3], [f64; 3]), l: f64) -> f64 {
    (0..3).map(|k| 2.0 * p.0[k] / p.1[k] * (l.powf(p.1[k]) - l.powf(-p.1[k] / 2.0))).sum()
}

fn card(p: &([f64; 3], [f64; 3])) -> kdfem::inp::Card {
    let text = format!(
        "*HYPERELASTIC, OGDEN, N=3\n{}, {}, {}, {}, {}, {}, 1., 1.\n1.\n",
        p.0[0], p.1[0], p.0[1], p.1[1], p.0[2], p.1[2]
    );
    parse_str(&text, Path::new("t.inp")).unwrap().cards.remove(0)
}

#[test]
fn ogden_sets_of_table_3_2_stable_ranges() {
    for (name, p) in [("ALL", ALL), ("PLL", PLL)] {
        let h = parse_hyper(&card(&p)).unwrap();
        assert_eq!(h.d, vec![1.0, 1.0, 1.0]);
        let st = evaluate(name, &h);
        for r in &st.modes {
            assert!(r.stable_at_zero, "{name} unstable undeformed");
            for (got, end) in [(r.lower, STRAIN_RANGE.0), (r.upper, STRAIN_RANGE.1)] {
                let want = analytic_limit(&p, r.mode, end);
                match (got, want) {
                    (None, None) => {}
                    (Some(g), Some(w)) => assert!((g - w).abs() < 2e-4, "{name} {:?}: {g} vs analytic {w}", r.mode),
                    other => {
                        panic!("{name} {:?} towards {end}: checker {:?} vs analytic {:?}", r.mode, other.0, other.1)
                    }
                }
            }
            // Inside the reported range the uniaxial true stress rises with stretch.
            if r.mode == Mode::Uniaxial {
                let lo = r.lower.unwrap_or(STRAIN_RANGE.0);
                let hi = r.upper.unwrap_or(STRAIN_RANGE.1);
                let mut e = lo + 1e-3;
                while e < hi - 1e-3 {
                    let l = 1.0 + e;
                    let d = uniaxial_true_stress(&p, l + 1e-6) - uniaxial_true_stress(&p, l - 1e-6);
                    assert!(d > 0.0, "{name}: uniaxial true stress falls at strain {e}");
                    e += 1e-3;
                }
            }
            eprintln!(
                "{name} {:<12} stable for nominal strain {} … {}",
                r.mode.name(),
                r.lower.map(|x| format!("{x:.4}")).unwrap_or("-0.9 (whole range)".into()),
                r.upper.map(|x| format!("{x:.4}")).unwrap_or("5 (whole range)".into())
            );
        }
    }
}

#[test]
fn neo_hooke_and_mooney_rivlin_are_stable_everywhere() {
    for text in ["*HYPERELASTIC, NEO HOOKE\n0.5, 0.1\n", "*HYPERELASTIC, MOONEY-RIVLIN\n0.3, 0.1, 0.1\n"] {
        let c = parse_str(text, Path::new("t.inp")).unwrap().cards.remove(0);
        let st = evaluate("M", &parse_hyper(&c).unwrap());
        assert!(st.modes.iter().all(|r| r.stable_at_zero && r.lower.is_none() && r.upper.is_none()), "{st:?}");
    }
}

#[test]
fn negative_shear_modulus_is_unstable_undeformed() {
    let c = parse_str("*HYPERELASTIC, NEO HOOKE\n-0.5, 0.1\n", Path::new("t.inp")).unwrap().cards.remove(0);
    let st = evaluate("M", &parse_hyper(&c).unwrap());
    assert!(st.modes.iter().all(|r| !r.stable_at_zero));
}
