//! Materials against closed-form incompressible uniaxial / equibiaxial stresses, and the tangent against
//! finite differences of the stress.

use kdfem::fe::material::FibreLaw;
use kdfem::fe::Material;

const YEOH: [f64; 3] = [0.0146, -0.0189, 0.041];

fn yeoh() -> Material {
    Material::Yeoh { c: YEOH, d1: 1e-3, fibre: None }
}

/// Cauchy stress of the isochoric part at F = diag(l) (J = 1, so U'(1) = 0 adds nothing).
fn cauchy_diag(m: &Material, l: [f64; 3], dirs: &[[f64; 3]]) -> [f64; 3] {
    let c = [l[0] * l[0], l[1] * l[1], l[2] * l[2], 0.0, 0.0, 0.0];
    let r = m.iso(&c, dirs);
    [l[0] * l[0] * r.s[0], l[1] * l[1] * r.s[1], l[2] * l[2] * r.s[2]]
}

/// W'(I1) of the Yeoh matrix.
fn yeoh_w1(i1: f64) -> f64 {
    let x = i1 - 3.0;
    YEOH[0] + 2.0 * YEOH[1] * x + 3.0 * YEOH[2] * x * x
}

#[test]
fn yeoh_uniaxial_and_equibiaxial_match_closed_form() {
    let m = yeoh();
    for &l in &[0.7, 1.1, 1.5, 2.0] {
        let s = cauchy_diag(&m, [l, 1.0 / l.sqrt(), 1.0 / l.sqrt()], &[]);
        let want = 2.0 * yeoh_w1(l * l + 2.0 / l) * (l * l - 1.0 / l);
        assert!((s[0] - s[1] - want).abs() < 1e-12 * (1.0 + want.abs()), "uniaxial λ={l}: {} vs {want}", s[0] - s[1]);
        let s = cauchy_diag(&m, [l, l, 1.0 / (l * l)], &[]);
        let want = 2.0 * yeoh_w1(2.0 * l * l + 1.0 / l.powi(4)) * (l * l - l.powi(-4));
        assert!((s[0] - s[2] - want).abs() < 1e-12 * (1.0 + want.abs()), "equibiaxial λ={l}");
    }
}

#[test]
fn ogden_uniaxial_and_equibiaxial_match_closed_form() {
    // docs/theory/disc.md ALL constants.
    let mu = [0.177, 0.627, -0.357];
    let al = [-3.080, -13.86, -6.8];
    let m = Material::Ogden { mu: mu.to_vec(), alpha: al.to_vec(), d: vec![1.0; 3] };
    for &l in &[0.9, 1.05, 1.2] {
        let s = cauchy_diag(&m, [l, 1.0 / l.sqrt(), 1.0 / l.sqrt()], &[]);
        let want: f64 = (0..3).map(|i| 2.0 * mu[i] / al[i] * (l.powf(al[i]) - l.powf(-al[i] / 2.0))).sum();
        assert!((s[0] - s[1] - want).abs() < 1e-10 * (1.0 + want.abs()), "uniaxial λ={l}: {} vs {want}", s[0] - s[1]);
        let s = cauchy_diag(&m, [l, l, 1.0 / (l * l)], &[]);
        let want: f64 = (0..3).map(|i| 2.0 * mu[i] / al[i] * (l.powf(al[i]) - l.powf(-2.0 * al[i]))).sum();
        assert!((s[0] - s[2] - want).abs() < 1e-10 * (1.0 + want.abs()), "equibiaxial λ={l}");
    }
}

#[test]
fn fibre_term_is_tension_only_and_matches_closed_form() {
    let f = FibreLaw { k1: 0.03, k2: 120.0 };
    let m = Material::Yeoh { c: YEOH, d1: 1e-3, fibre: Some(f) };
    let dir = [[1.0, 0.0, 0.0]];
    // Stretch along the fibre (incompressible uniaxial): σ11 − σ22 gains 2 λ² ∂W_f/∂I4 = 4 k1 (I4 − 1) e^{k2 (I4−1)²} λ²
    // minus its deviatoric share; compare the difference with and without fibres on σ11 − σ22 in full.
    let l: f64 = 1.05;
    let lt = 1.0 / l.sqrt();
    let with = cauchy_diag(&m, [l, lt, lt], &dir);
    let without = cauchy_diag(&yeoh(), [l, lt, lt], &dir);
    let i4 = l * l;
    let dw = f.k1 * 2.0 * (i4 - 1.0) * (f.k2 * (i4 - 1.0).powi(2)).exp();
    let want = 2.0 * i4 * dw; // σ_f = 2 λ² W_f' a⊗a, deviatoric part: σ11 − σ22 unchanged by −p I.
    let got = (with[0] - with[1]) - (without[0] - without[1]);
    assert!((got - want).abs() < 1e-12, "fibre {got} vs {want}");
    // Compressed fibre: no contribution.
    let l: f64 = 0.95;
    let lt = 1.0 / l.sqrt();
    let a = cauchy_diag(&m, [l, lt, lt], &dir);
    let b = cauchy_diag(&yeoh(), [l, lt, lt], &dir);
    assert!((a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15);
}

#[test]
fn tangent_matches_finite_differences_of_stress() {
    let c0 = [1.21, 0.93, 1.05, 0.07, -0.04, 0.03];
    let mats = [
        yeoh(),
        Material::Yeoh { c: YEOH, d1: 1e-3, fibre: Some(FibreLaw { k1: 0.03, k2: 120.0 }) },
        Material::linear_elastic(23.8, 0.4),
        Material::Ogden { mu: vec![0.159, 0.770, -0.390], alpha: vec![-1.126, -18.54, -9.6], d: vec![1.0; 3] },
    ];
    let dirs = [[0.866, 0.5, 0.0], [0.866, -0.5, 0.0]];
    for m in &mats {
        let r = m.iso(&c0, &dirs);
        let h = 1e-6;
        for j in 0..6 {
            let step = if j < 3 { 2.0 * h } else { h };
            let (mut cp, mut cm) = (c0, c0);
            cp[j] += step;
            cm[j] -= step;
            let (sp, sm) = (m.iso(&cp, &dirs).s, m.iso(&cm, &dirs).s);
            // Energy check too: ∂W/∂E_j = S_j.
            let dw = (m.iso(&cp, &dirs).w - m.iso(&cm, &dirs).w) / (2.0 * h);
            assert!((dw - r.s[j]).abs() < 1e-6 * (1.0 + r.s[j].abs()), "{m:?}: dW/dE_{j} {dw} vs S {}", r.s[j]);
            for i in 0..6 {
                let fd = (sp[i] - sm[i]) / (2.0 * h);
                assert!(
                    (fd - r.d[i][j]).abs() < 1e-5 * (1.0 + r.d[i][j].abs()),
                    "{m:?}: D[{i}][{j}] {} vs {fd}",
                    r.d[i][j]
                );
            }
        }
    }
}

#[test]
fn linear_elastic_mapping_has_the_small_strain_moduli() {
    // E = 23.8, ν = 0.4 → μ = 8.5, K = 39.666…; uniaxial small strain: σ = E ε with free lateral contraction.
    let m = Material::linear_elastic(23.8, 0.4);
    assert!((m.shear_modulus() - 8.5).abs() < 1e-12);
    assert!((m.bulk_modulus() - 23.8 / 0.6).abs() < 1e-12);
}
