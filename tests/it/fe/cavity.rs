//! Cavity volume, gradient and Hessian: closed-surface identities and finite differences.

use kdfem::fe::cavity::{gradient, hessian, volume};

/// Closed octahedron with vertices ±e_i, outward normals; volume 4/3.
fn octahedron() -> (Vec<[f64; 3]>, Vec<Vec<usize>>) {
    let x = vec![[1., 0., 0.], [-1., 0., 0.], [0., 1., 0.], [0., -1., 0.], [0., 0., 1.], [0., 0., -1.]];
    let mut t = Vec::new();
    for &(a, b) in &[(0, 2), (2, 1), (1, 3), (3, 0)] {
        t.push(vec![a, b, 4]);
        t.push(vec![b, a, 5]);
    }
    (x, t)
}

fn distorted() -> (Vec<[f64; 3]>, Vec<Vec<usize>>) {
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

/// A unit cube of six bilinear faces (outward node order).
fn cube() -> (Vec<[f64; 3]>, Vec<Vec<usize>>) {
    let x: Vec<[f64; 3]> = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]).collect();
    let faces = vec![
        vec![0, 2, 3, 1],
        vec![4, 5, 7, 6],
        vec![0, 1, 5, 4],
        vec![2, 6, 7, 3],
        vec![0, 4, 6, 2],
        vec![1, 3, 7, 5],
    ];
    (x, faces)
}

/// Warping the top face (two opposite corners up by w, the other two down) leaves the bilinear surface's
/// enclosed volume unchanged: the face becomes z = 1 + w(2ξ − 1)(2η − 1), whose mean height is 1. A split along
/// one diagonal would read ±w/3 of volume change, which the hexahedron's own volume does not have; moving one
/// corner up by d adds d/4 (the trilinear element's volume, ∫ det J, by hand).
#[test]
fn bilinear_faces_do_not_read_a_warp_as_volume() {
    let (mut x, faces) = cube();
    assert!((volume(&x, &faces) - 1.0).abs() < 1e-14);
    let w = 0.1;
    for (n, s) in [(4, -1.0), (5, 1.0), (6, 1.0), (7, -1.0)] {
        x[n][2] += s * w;
    }
    assert!((volume(&x, &faces) - 1.0).abs() < 1e-14, "warp changed the volume: {}", volume(&x, &faces));
    let (mut y, _) = cube();
    y[7][2] += 0.2;
    assert!((volume(&y, &faces) - 1.05).abs() < 1e-14, "{}", volume(&y, &faces));
    // The gradient and Hessian of the warped cube against finite differences of the volume.
    let g = gradient(&x, &faces);
    let h = 1e-6;
    for n in 0..8 {
        for i in 0..3 {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[n][i] += h;
            xm[n][i] -= h;
            let fd = (volume(&xp, &faces) - volume(&xm, &faces)) / (2.0 * h);
            assert!((fd - g[3 * n + i]).abs() < 1e-8, "∂V/∂x[{n}][{i}]: {} vs {fd}", g[3 * n + i]);
        }
    }
    let mut hd = vec![[[0.0; 3]; 3]; 64];
    for (a, b, blk) in hessian(&x, &faces) {
        for k in 0..3 {
            for l in 0..3 {
                hd[8 * a + b][k][l] += blk[k][l];
            }
        }
    }
    for b in 0..8 {
        for l in 0..3 {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[b][l] += h;
            xm[b][l] -= h;
            let (gp, gm) = (gradient(&xp, &faces), gradient(&xm, &faces));
            for a in 0..8 {
                for k in 0..3 {
                    let fd = (gp[3 * a + k] - gm[3 * a + k]) / (2.0 * h);
                    assert!((fd - hd[8 * a + b][k][l]).abs() < 1e-8, "H[{a},{b}][{k}][{l}]");
                }
            }
        }
    }
}
