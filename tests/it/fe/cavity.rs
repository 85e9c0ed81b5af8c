//! Cavity volume, gradient and Hessian: closed-surface identities and finite differences.

use kdfem::fe::cavity::{gradient, hessian, volume};

/// Closed octahedron with vertices ±e_i, outward normals; volume 4/3.
fn octahedron() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let x = vec![[1., 0., 0.], [-1., 0., 0.], [0., 1., 0.], [0., -1., 0.], [0., 0., 1.], [0., 0., -1.]];
    let mut t = Vec::new();
    for &(a, b) in &[(0, 2), (2, 1), (1, 3), (3, 0)] {
        t.push([a, b, 4]);
        t.push([b, a, 5]);
    }
    (x, t)
}

fn distorted() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let (mut x, t) = octahedron();
    for (i, p) in x.iter_mut().enumerate() {
        let f = i as f64;
        p[0] += 0.1 * (f * 1.3).sin() + 0.3;
        p[1] += 0.07 * (f * 0.7).cos() - 0.2;
        p[2] += 0.05 * f + 0.1;
    }
    (x, t)
}

#[test]
fn octahedron_volume_is_four_thirds_and_scales_cubically() {
    let (x, t) = octahedron();
    assert!((volume(&x, &t) - 4.0 / 3.0).abs() < 1e-14);
    let xs: Vec<[f64; 3]> = x.iter().map(|p| p.map(|v| 2.5 * v + 0.0)).collect();
    assert!((volume(&xs, &t) - 2.5f64.powi(3) * 4.0 / 3.0).abs() < 1e-12);
    let shifted: Vec<[f64; 3]> = x.iter().map(|p| [p[0] + 3.0, p[1] - 2.0, p[2] + 7.0]).collect();
    assert!((volume(&shifted, &t) - 4.0 / 3.0).abs() < 1e-12, "origin independence of a closed surface");
}

#[test]
fn gradient_identities_hold() {
    let (x, t) = distorted();
    let g = gradient(&x, &t);
    let v = volume(&x, &t);
    let mut sum = [0.0; 3];
    let mut moment = [0.0; 3];
    let mut virial = 0.0;
    for (a, p) in x.iter().enumerate() {
        let ga = [g[3 * a], g[3 * a + 1], g[3 * a + 2]];
        for i in 0..3 {
            sum[i] += ga[i];
            virial += p[i] * ga[i];
        }
        let c = kdfem::fe::cavity::cross(p, &ga);
        for i in 0..3 {
            moment[i] += c[i];
        }
    }
    assert!(sum.iter().all(|s| s.abs() < 1e-13), "Σ g = 0: {sum:?}");
    assert!(moment.iter().all(|s| s.abs() < 1e-13), "Σ x × g = 0: {moment:?}");
    assert!((virial - 3.0 * v).abs() < 1e-13, "Σ x·g = 3V");
}

#[test]
fn gradient_and_hessian_match_finite_differences() {
    let (x, t) = distorted();
    let n = x.len();
    let g = gradient(&x, &t);
    let mut hd = vec![vec![0.0; 3 * n]; 3 * n];
    for (a, b, blk) in hessian(&x, &t) {
        for i in 0..3 {
            for j in 0..3 {
                hd[3 * a + i][3 * b + j] += blk[i][j];
            }
        }
    }
    let h = 1e-6;
    for k in 0..3 * n {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[k / 3][k % 3] += h;
        xm[k / 3][k % 3] -= h;
        let fd = (volume(&xp, &t) - volume(&xm, &t)) / (2.0 * h);
        assert!((fd - g[k]).abs() < 1e-9, "gradient {k}: {} vs {fd}", g[k]);
        let (gp, gm) = (gradient(&xp, &t), gradient(&xm, &t));
        for l in 0..3 * n {
            let fd = (gp[l] - gm[l]) / (2.0 * h);
            assert!((fd - hd[l][k]).abs() < 1e-8, "hessian ({l},{k}): {} vs {fd}", hd[l][k]);
            assert!((hd[l][k] - hd[k][l]).abs() < 1e-15, "symmetry");
        }
    }
}
