//! Right-preconditioned restart-free GMRES, with the dot products it shares with the matrix product.

/// Entries of GMRES's new vector orthogonalised against all basis vectors at a time (16 KB: stays in L1).
const ORTHO_BLOCK: usize = 2048;

/// GMRES iterations before [`hopeless`] judges the convergence rate.
const RATE_AFTER: usize = 8;

/// How a GMRES run ended.
pub(super) struct Outcome {
    /// The iterate in `rhs` met the tolerance on the true residual.
    pub converged: bool,
    /// Decades of residual reduction per iteration (the least-squares estimate).
    pub rate: f64,
    /// Iterations done (each one preconditioner application and one matrix product).
    pub iterations: usize,
    /// The least-squares residual ratio at the end.
    pub ratio: f64,
}

/// GMRES on A x = rhs from x = 0 with the right preconditioner `precond` (v ← M⁻¹ v; Err stops), the product
/// `matvec` (y = A x) and the true-residual check `accept(b, x)`, at most `max_it` iterations, towards the
/// relative residual `tol`; x is left in `rhs` (the best iterate if it did not converge).
pub(super) fn gmres(
    rhs: &mut [f64],
    max_it: usize,
    tol: f64,
    mut precond: impl FnMut(&mut [f64]) -> bool,
    mut matvec: impl FnMut(&[f64], &mut [f64]),
    accept: impl Fn(&[f64], &[f64]) -> bool,
) -> Outcome {
    let n = rhs.len();
    let b = rhs.to_vec();
    let beta = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    if beta == 0.0 {
        return Outcome { converged: true, rate: f64::INFINITY, iterations: 0, ratio: 0.0 };
    }
    let failed = Outcome { converged: false, rate: 0.0, iterations: 0, ratio: 1.0 };
    if max_it == 0 {
        return failed;
    }
    let target = 0.9 * tol * beta;
    let mut v: Vec<Vec<f64>> = vec![b.iter().map(|x| x / beta).collect()];
    let mut z: Vec<Vec<f64>> = Vec::new();
    // Hessenberg columns after the Givens rotations, the rotations, and the rotated residual vector.
    let mut h: Vec<Vec<f64>> = Vec::new();
    let (mut cs, mut sn): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let mut g = vec![beta];
    let mut w = vec![0.0; n];
    let mut iterations = 0;
    for j in 0..max_it {
        let mut zj = v[j].clone();
        if !precond(&mut zj) {
            break;
        }
        iterations += 1;
        matvec(&zj, &mut w);
        z.push(zj);
        let mut hj = vec![0.0; j + 2];
        // Classical Gram–Schmidt, twice (as stable as modified Gram–Schmidt twice, which the factor of an
        // earlier tangent needs: it may leave A M⁻¹ far from normal), in blocks of w that stay in cache
        // while every basis vector passes.
        for _ in 0..2 {
            let mut d = vec![0.0; v.len()];
            for (blk, wb) in w.chunks(ORTHO_BLOCK).enumerate() {
                let at = blk * ORTHO_BLOCK..blk * ORTHO_BLOCK + wb.len();
                d.iter_mut().zip(&v).for_each(|(di, vi)| *di += dot(&vi[at.clone()], wb));
            }
            for (blk, wb) in w.chunks_mut(ORTHO_BLOCK).enumerate() {
                let at = blk * ORTHO_BLOCK..blk * ORTHO_BLOCK + wb.len();
                for (di, vi) in d.iter().zip(&v) {
                    wb.iter_mut().zip(&vi[at.clone()]).for_each(|(a, b)| *a -= di * b);
                }
            }
            hj.iter_mut().zip(&d).for_each(|(h, di)| *h += di);
        }
        let wn = dot(&w, &w).sqrt();
        hj[j + 1] = wn;
        for i in 0..j {
            let (a, c) = (hj[i], hj[i + 1]);
            hj[i] = cs[i] * a + sn[i] * c;
            hj[i + 1] = -sn[i] * a + cs[i] * c;
        }
        let r = hj[j].hypot(hj[j + 1]);
        if !r.is_finite() || r == 0.0 {
            break;
        }
        let (c, s_) = (hj[j] / r, hj[j + 1] / r);
        cs.push(c);
        sn.push(s_);
        hj[j] = r;
        hj[j + 1] = 0.0;
        g.push(-s_ * g[j]);
        g[j] *= c;
        h.push(hj);
        if g[j + 1].abs() <= target || wn == 0.0 || hopeless(j + 1, g[j + 1].abs() / beta, target / beta, max_it) {
            break;
        }
        v.push(w.iter().map(|x| x / wn).collect());
    }
    let k = h.len();
    if k == 0 {
        return Outcome { iterations, ..failed };
    }
    // Back-substitution for the least-squares coefficients, x = Z y.
    let mut y = vec![0.0; k];
    for i in (0..k).rev() {
        let s_: f64 = ((i + 1)..k).map(|l| h[l][i] * y[l]).sum();
        y[i] = (g[i] - s_) / h[i][i];
    }
    rhs.iter_mut().for_each(|x| *x = 0.0);
    for (zl, yl) in z.iter().zip(&y) {
        rhs.iter_mut().zip(zl).for_each(|(x, zv)| *x += yl * zv);
    }
    let converged = rhs.iter().all(|x| x.is_finite()) && accept(&b, rhs);
    let ratio = g[k].abs() / beta;
    // The least-squares estimate: the true residual is only checked at the end.
    let rate = -ratio.max(1e-300).log10() / k as f64;
    Outcome { converged, rate, iterations, ratio }
}

/// After `its` ≥ [`RATE_AFTER`] iterations with relative residual `ratio`, reaching `target` at the average rate
/// so far would take more than twice the budget `max_it`: give up and factorise rather than spend the rest of the
/// budget. The average rate is pessimistic when the convergence speeds up later (the usual superlinear GMRES),
/// hence the factor 2.
fn hopeless(its: usize, ratio: f64, target: f64, max_it: usize) -> bool {
    if its < RATE_AFTER || ratio <= target {
        return false;
    }
    ratio >= 1.0 || (its as f64) * target.ln() / ratio.ln() > 2.0 * max_it as f64
}

/// Σ v_k x[r_k] with four partial sums (one sum chains every addition on the previous one's latency).
pub(super) fn gather_dot(v: &[f64], r: &[u32], x: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (vc, rc) = (v.chunks_exact(4), r.chunks_exact(4));
    let tail: f64 = vc.remainder().iter().zip(rc.remainder()).map(|(a, &i)| a * x[i as usize]).sum();
    for (a, i) in vc.zip(rc) {
        for l in 0..4 {
            acc[l] += a[l] * x[i[l] as usize];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// a · b with four partial sums (vectorisable; one sum is bound by the latency of its additions).
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::hopeless;

    #[test]
    fn gmres_gives_up_only_when_the_average_rate_misses_the_target_by_far() {
        // 8 iterations to 0.1: 1e-6 needs 48 at that rate, within 2 × 30 but not within 2 × 20.
        assert!(!hopeless(8, 0.1, 1e-6, 30));
        assert!(hopeless(8, 0.1, 1e-6, 20));
        // Too early to judge, or already there.
        assert!(!hopeless(7, 0.5, 1e-6, 10));
        assert!(!hopeless(9, 1e-7, 1e-6, 10));
        // No progress at all after 8 iterations.
        assert!(hopeless(8, 1.0, 1e-6, 60));
    }
}
