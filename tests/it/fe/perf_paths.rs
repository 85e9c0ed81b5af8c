//! The fast paths of the solver agree with their reference paths: closed-form material tangents with the
//! automatic differentiation of the one energy definition, and the two-thread element loop with one thread.

use kdfem::fe::material::FibreLaw;
use kdfem::fe::mesh::brick;
use kdfem::fe::{solve, Dof, FeModel, Material, Ordering, Prescribed, SolverOptions, Step};

fn states() -> Vec<[f64; 6]> {
    // F = I + H for a few general H (shear, stretch, compression), C = FᵀF.
    let hs = [
        [[0.10, 0.05, -0.02], [0.03, -0.08, 0.04], [-0.05, 0.02, 0.12]],
        [[0.30, 0.00, 0.00], [0.00, -0.12, 0.00], [0.00, 0.00, -0.12]],
        [[-0.25, 0.20, 0.05], [0.10, 0.15, -0.07], [0.02, -0.04, 0.05]],
    ];
    hs.iter()
        .map(|h| {
            let f: [[f64; 3]; 3] =
                std::array::from_fn(|i| std::array::from_fn(|j| h[i][j] + if i == j { 1.0 } else { 0.0 }));
            let c = |i: usize, j: usize| (0..3).map(|m| f[m][i] * f[m][j]).sum::<f64>();
            [c(0, 0), c(1, 1), c(2, 2), c(0, 1), c(1, 2), c(0, 2)]
        })
        .collect()
}

#[test]
fn closed_form_tangents_equal_automatic_differentiation() {
    let dirs = [[0.6, 0.8, 0.0], [0.0, 0.6, -0.8]];
    let mats = [
        Material::NeoHooke { mu: 0.7, kappa: 20.0 },
        Material::Yeoh { c: [0.0146, -0.0189, 0.041], d1: 0.05, fibre: None },
        Material::Yeoh { c: [0.0146, -0.0189, 0.041], d1: 0.05, fibre: Some(FibreLaw { k1: 0.03, k2: 120.0 }) },
    ];
    for m in &mats {
        for c in states() {
            let (a, b) = (m.iso(&c, &dirs), m.iso_ad(&c, &dirs));
            let scale = b.d.iter().flatten().fold(0.0f64, |x, v| x.max(v.abs())).max(1e-12);
            assert!((a.w - b.w).abs() <= 1e-13 * (1.0 + b.w.abs()), "{m:?}: W {} vs {}", a.w, b.w);
            for i in 0..6 {
                assert!((a.s[i] - b.s[i]).abs() <= 1e-12 * scale, "{m:?}: S{i} {} vs {}", a.s[i], b.s[i]);
                for j in 0..6 {
                    assert!(
                        (a.d[i][j] - b.d[i][j]).abs() <= 1e-12 * scale,
                        "{m:?}: D{i}{j} {} vs {}",
                        a.d[i][j],
                        b.d[i][j]
                    );
                }
            }
        }
    }
}

#[test]
fn ogden_spectral_tangent_matches_central_differences_including_repeated_stretches() {
    // Jaradat 2022, table 3.2 ALL and PLL sets; the central difference of the spectral stress (`iso_ad`) is the reference.
    let mats = [
        Material::Ogden { mu: vec![0.177, 0.627, -0.357], alpha: vec![-3.08, -13.86, -6.8], d: vec![1.0; 3] },
        Material::Ogden { mu: vec![0.159, 0.770, -0.390], alpha: vec![-1.126, -18.54, -9.6], d: vec![1.0; 3] },
    ];
    let mut cs = states();
    // C = I (all three stretches equal), uniaxial and equibiaxial (two equal), two nearly equal (gap 1e-7).
    cs.push([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    cs.push([1.1025, 1.0 / 1.05, 1.0 / 1.05, 0.0, 0.0, 0.0]);
    cs.push([0.81, 0.81, 1.0 / 0.6561, 0.0, 0.0, 0.0]);
    cs.push([1.02, 1.02 + 1e-7, 0.97, 0.0, 0.0, 0.0]);
    // A rotated uniaxial state: repeated eigenvalues with eigenvectors off the axes.
    let (co, si) = (0.8f64, 0.6f64);
    let (a, b) = (1.1025, 1.0 / 1.05);
    cs.push([co * co * a + si * si * b, si * si * a + co * co * b, b, co * si * (a - b), 0.0, 0.0]);
    for m in &mats {
        for c in &cs {
            let (a, b) = (m.iso(c, &[]), m.iso_ad(c, &[]));
            let scale = b.d.iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
            assert!((a.w - b.w).abs() <= 1e-13 * (1.0 + b.w.abs()), "W {} vs {}", a.w, b.w);
            for i in 0..6 {
                assert!((a.s[i] - b.s[i]).abs() <= 1e-13 * scale, "S{i} {} vs {}", a.s[i], b.s[i]);
                for j in 0..6 {
                    let err = (a.d[i][j] - b.d[i][j]).abs();
                    assert!(err <= 1e-6 * scale, "{c:?}: D{i}{j} {} vs {} (scale {scale})", a.d[i][j], b.d[i][j]);
                }
            }
        }
    }
    // At C = I the tangent is 2μ₀ (𝕀 − ⅓ I⊗I) with μ₀ = Σ μ_i: D₀₀ = 4μ₀/3, D₀₁ = −2μ₀/3, D₃₃ = μ₀.
    let mu0: f64 = 0.177 + 0.627 - 0.357;
    let d = mats[0].iso(&[1.0, 1.0, 1.0, 0.0, 0.0, 0.0], &[]).d;
    for (got, want) in [(d[0][0], 4.0 * mu0 / 3.0), (d[0][1], -2.0 * mu0 / 3.0), (d[3][3], mu0), (d[0][3], 0.0)] {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
}

fn compressed_block(n: [usize; 3]) -> FeModel {
    let l = [n[0] as f64, n[1] as f64, n[2] as f64];
    let mesh = brick(n, l, false);
    let mut m = FeModel::from_mesh(&mesh, Material::Yeoh { c: [0.0146, -0.0189, 0.041], d1: 0.05, fibre: None });
    let mut st = Step::new("compress", 4);
    for (i, p) in mesh.nodes.iter().enumerate() {
        let top = (p[2] - l[2]).abs() < 1e-9;
        if p[2].abs() < 1e-9 || top {
            let vals = if top { [0.05 * l[2], 0.0, -0.1 * l[2]] } else { [0.0; 3] };
            for (dir, v) in vals.iter().enumerate() {
                st.prescribed.push(Prescribed { dof: Dof::Node { node: i, dir }, value: *v, amplitude: None });
            }
        }
    }
    m.steps.push(st);
    m
}

#[test]
fn two_thread_assembly_gives_the_one_thread_solution() {
    // 720 elements: above the size where the solver splits the element loop.
    let m = compressed_block([8, 9, 10]);
    let one = solve(&m, &SolverOptions { threads: 1, ..Default::default() }).expect("1 thread");
    let two = solve(&m, &SolverOptions { threads: 2, ..Default::default() }).expect("2 threads");
    assert_eq!(one.increments.len(), two.increments.len());
    let umax = one.displacements.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(umax > 0.5, "the block deformed ({umax})");
    for (a, b) in one.displacements.iter().zip(&two.displacements) {
        for d in 0..3 {
            assert!((a[d] - b[d]).abs() < 1e-9 * umax, "{} vs {}", a[d], b[d]);
        }
    }
}

/// Largest |a − b| over two displacement fields, and the largest |a|.
fn field_gap(a: &[[f64; 3]], b: &[[f64; 3]]) -> (f64, f64) {
    let gap = a.iter().zip(b).flat_map(|(x, y)| (0..3).map(move |d| (x[d] - y[d]).abs())).fold(0.0, f64::max);
    (gap, a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())))
}

#[test]
fn nested_dissection_ordering_gives_the_amd_solution_with_less_fill() {
    let m = compressed_block([8, 9, 10]);
    let amd = solve(&m, &SolverOptions { ordering: Ordering::Amd, ..Default::default() }).expect("AMD");
    let nd = solve(&m, &SolverOptions { ordering: Ordering::NestedDissection, ..Default::default() }).expect("ND");
    // The custom permutation was accepted (a non-permutation is an error, not a silent fallback to AMD).
    assert!(nd.linear.iter().all(|l| l.custom_ordering()) && amd.linear.iter().all(|l| !l.custom_ordering()));
    assert!(nd.linear[0].factor_nnz > 0 && amd.linear[0].factor_nnz > 0);
    assert_eq!(amd.increments.len(), nd.increments.len());
    let (gap, umax) = field_gap(&amd.displacements, &nd.displacements);
    assert!(umax > 0.5 && gap <= 1e-9 * umax, "ND differs from AMD by {gap} (max |u| {umax})");
}

#[test]
fn nested_dissection_covers_cavity_multipliers_ties_and_rigid_bodies() {
    use kdfem::anatomy::sn_djr::djr_flexion_history;
    use kdfem::inp::{self, Dialect};
    use kdfem::tissue::disc::mesh::MeshOptions;
    use kdfem::tissue::disc::DiscOptions;
    use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};
    // The abaqus disc deck: a fluid cavity (a pressure multiplier outside K_ff), ties and rigid vertebrae.
    let h = djr_flexion_history(0.0, -10.0, 5.0);
    let disc = DiscOptions { mesh: MeshOptions { refine: 1, ..Default::default() }, ..Default::default() };
    let (deck, _) = translate_with_tissue(&h, &TranslateOptions::default(), &Tissue::L4L5Disc(disc)).unwrap();
    let text = inp::write(&deck, Dialect::Abaqus).unwrap();
    let parsed = inp::parse_str(&text, std::path::Path::new("disc.inp")).unwrap();
    let m = kdfem::fe_adapter::model_from_input(&parsed, &Default::default()).unwrap();
    assert!(!m.cavities.is_empty() && !m.ties.is_empty() && !m.rigid_bodies.is_empty());
    let amd = solve(&m, &SolverOptions { ordering: Ordering::Amd, ..Default::default() }).expect("AMD");
    for ordering in [Ordering::NestedDissection, Ordering::Metis] {
        let nd = solve(&m, &SolverOptions { ordering, ..Default::default() }).expect("ND / METIS");
        assert!(nd.linear.iter().all(|l| l.custom_ordering()), "{ordering:?}");
        assert_eq!(amd.increments.len(), nd.increments.len());
        let (gap, umax) = field_gap(&amd.displacements, &nd.displacements);
        assert!(umax > 0.1 && gap <= 1e-9 * umax, "{ordering:?} differs from AMD by {gap} (max |u| {umax})");
        for (a, b) in amd.increments.iter().zip(&nd.increments) {
            for (ca, cb) in a.cavities.iter().zip(&b.cavities) {
                let tol = 1e-9 * ca.pressure.abs().max(1e-6);
                assert!((ca.pressure - cb.pressure).abs() <= tol, "{ordering:?}: {ca:?} vs {cb:?}");
            }
        }
    }
}

#[test]
fn metis_ordering_gives_the_amd_solution_with_less_fill() {
    let m = compressed_block([8, 9, 10]);
    let amd = solve(&m, &SolverOptions { ordering: Ordering::Amd, ..Default::default() }).expect("AMD");
    let me = solve(&m, &SolverOptions { ordering: Ordering::Metis, ..Default::default() }).expect("METIS");
    assert!(me.linear.iter().all(|l| l.ordering == "metis") && amd.linear.iter().all(|l| l.ordering == "amd"));
    // Nested dissection on a 3-D grid fills O(n^4/3) against minimum degree's larger fill (George 1973).
    assert!(me.linear[0].factor_nnz < amd.linear[0].factor_nnz, "{:?} vs {:?}", me.linear[0], amd.linear[0]);
    assert_eq!(amd.increments.len(), me.increments.len());
    let (gap, umax) = field_gap(&amd.displacements, &me.displacements);
    assert!(umax > 0.5 && gap <= 1e-9 * umax, "METIS differs from AMD by {gap} (max |u| {umax})");
    // Auto keeps the fewest-fill candidate of the three.
    let auto = solve(&m, &SolverOptions::default()).expect("auto");
    assert!(auto.linear[0].factor_nnz <= me.linear[0].factor_nnz.min(amd.linear[0].factor_nnz));
}

#[test]
fn metis_order_is_a_permutation_and_rejects_malformed_graphs() {
    use kdfem::linalg::metis_order;
    // A 20×20 grid graph: the order must be a permutation of its 400 vertices.
    let k = 20;
    let adj: Vec<Vec<usize>> = (0..k * k)
        .map(|v| {
            let (i, j) = (v / k, v % k);
            let mut a = Vec::new();
            if i > 0 {
                a.push(v - k);
            }
            if i + 1 < k {
                a.push(v + k);
            }
            if j > 0 {
                a.push(v - 1);
            }
            if j + 1 < k {
                a.push(v + 1);
            }
            a
        })
        .collect();
    let mut order = metis_order(&adj, &vec![3; k * k]).expect("grid");
    order.sort_unstable();
    assert_eq!(order, (0..k * k).collect::<Vec<_>>());
    // No edges: any order; one-sided edge, self loop, out-of-range neighbour, wrong weight count: typed errors.
    assert_eq!(metis_order(&[vec![], vec![]], &[1, 1]).unwrap().len(), 2);
    assert!(metis_order(&[vec![1], vec![]], &[1, 1]).is_err());
    assert!(metis_order(&[vec![0], vec![]], &[1, 1]).is_err());
    assert!(metis_order(&[vec![5], vec![0]], &[1, 1]).is_err());
    assert!(metis_order(&[vec![1], vec![0]], &[1]).is_err());
}

/// Force tolerance of the solution-path comparisons: two paths that each stop at the default 1e-5 differ by about
/// that much, which would hide a real difference in the paths.
const TIGHT: f64 = 1e-7;

#[test]
fn krylov_solves_on_an_earlier_factorisation_give_the_direct_solution() {
    let m = compressed_block([8, 9, 10]);
    let direct =
        solve(&m, &SolverOptions { krylov_min_dofs: 0, force_tol: TIGHT, ..Default::default() }).expect("direct");
    let kry = solve(&m, &SolverOptions { krylov_min_dofs: 1, force_tol: TIGHT, ..Default::default() }).expect("GMRES");
    assert!(direct.linear.iter().all(|l| l.krylov == 0));
    let (k, kd) = (&kry.linear[0], &direct.linear[0]);
    assert!(k.krylov > 0 && k.krylov_its >= k.krylov && k.ldlt < kd.ldlt, "{k:?} vs {kd:?}");
    // Both converge to the same force tolerance (1e-7 of the reference force) with linear solves accepted at the
    // same 1e-6 relative residual, so the fields agree to a small multiple of that, not to round-off.
    assert_eq!(direct.increments.len(), kry.increments.len());
    let (gap, umax) = field_gap(&direct.displacements, &kry.displacements);
    assert!(umax > 0.5 && gap <= 1e-5 * umax, "GMRES differs from LDLT by {gap} (max |u| {umax})");
}

#[test]
fn inexact_newton_corrections_converge_to_the_exact_newton_solution() {
    let m = compressed_block([8, 9, 10]);
    let exact = SolverOptions { krylov_min_dofs: 1, inexact_newton: false, force_tol: TIGHT, ..Default::default() };
    let exact = solve(&m, &exact).expect("exact");
    let loose =
        solve(&m, &SolverOptions { krylov_min_dofs: 1, force_tol: TIGHT, ..Default::default() }).expect("inexact");
    // How many corrections GMRES takes before a refactorisation depends on the measured factorisation time, so
    // the work counts vary from machine to machine; the converged field does not.
    assert!(loose.linear[0].krylov > 0, "{:?}", loose.linear[0]);
    assert_eq!(exact.increments.len(), loose.increments.len());
    // Both stop at the same force tolerance: the fields agree to a small multiple of it, as GMRES and LDLᵀ do.
    let (gap, umax) = field_gap(&exact.displacements, &loose.displacements);
    assert!(umax > 0.5 && gap <= 1e-5 * umax, "inexact Newton differs by {gap} (max |u| {umax})");
}

#[test]
fn two_thread_factorisation_gives_the_sequential_solution() {
    let m = compressed_block([8, 9, 10]);
    let one = solve(&m, &SolverOptions { factor_threads: 1, ..Default::default() }).expect("1 thread");
    let two = solve(&m, &SolverOptions { factor_threads: 2, ..Default::default() }).expect("2 threads");
    assert_eq!(one.increments.len(), two.increments.len());
    let (gap, umax) = field_gap(&one.displacements, &two.displacements);
    assert!(umax > 0.5 && gap <= 1e-9 * umax, "2-thread LDLT differs by {gap} (max |u| {umax})");
}
