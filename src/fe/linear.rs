//! Sparse assembly and factorisation with faer.
//!
//! The stiffness block K_ff is factorised by sparse Cholesky (supernodal, AMD ordering); cavity multipliers are
//! eliminated through the Schur complement S = Gᵀ K⁻¹ G (one extra solve per cavity). When K_ff is not positive
//! definite (instability, follower loads) the whole bordered system falls back to a pivoting sparse LU.

use faer::sparse::linalg::solvers::{Cholesky, Lu, SpSolver, SymbolicCholesky, SymbolicLu};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::Side;

/// A fixed sparsity pattern (CSC), built once per step, with a reusable symbolic factorisation.
pub struct Pattern {
    n: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    symbolic: SymbolicSparseColMat<usize>,
    lu: Option<SymbolicLu<usize>>,
    /// Number of displacement unknowns (the multipliers come after them).
    n_free: usize,
    /// K_ff sub-pattern and the positions of its entries in the full value array.
    sub: SymbolicSparseColMat<usize>,
    sub_map: Vec<usize>,
    chol: Option<SymbolicCholesky<usize>>,
    /// Cholesky failed once on this pattern (indefinite K): go straight to LU afterwards.
    chol_failed: bool,
}

impl Pattern {
    /// Pattern of an n×n matrix from unsorted (row, col) pairs per column.
    pub fn new(n: usize, n_free: usize, mut cols: Vec<Vec<usize>>) -> Result<Self, String> {
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut rows = Vec::new();
        col_ptr.push(0);
        for c in cols.iter_mut() {
            c.sort_unstable();
            c.dedup();
            rows.extend_from_slice(c);
            col_ptr.push(rows.len());
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr.clone(), None, rows.clone());
        let (mut sp, mut sr, mut sub_map) = (vec![0], Vec::new(), Vec::new());
        for c in 0..n_free {
            for k in col_ptr[c]..col_ptr[c + 1] {
                if rows[k] < n_free {
                    sr.push(rows[k]);
                    sub_map.push(k);
                }
            }
            sp.push(sr.len());
        }
        let sub = SymbolicSparseColMat::new_checked(n_free, n_free, sp, None, sr);
        Ok(Pattern { n, col_ptr, rows, symbolic, lu: None, n_free, sub, sub_map, chol: None, chol_failed: false })
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.rows.len()
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Position of entry (r, c) in the value array (the pattern always contains it by construction).
    pub fn slot(&self, r: usize, c: usize) -> Option<usize> {
        let (a, b) = (self.col_ptr[c], self.col_ptr[c + 1]);
        self.rows[a..b].binary_search(&r).ok().map(|k| a + k)
    }

    /// Solve A x = rhs in place; `symmetric` allows the Cholesky/Schur route (LU is the fallback).
    pub fn solve(&mut self, values: &[f64], rhs: &mut [f64], symmetric: bool) -> Result<(), String> {
        if symmetric && !self.chol_failed {
            let keep = rhs.to_vec();
            if self.solve_spd(values, rhs).is_ok() {
                return Ok(());
            }
            self.chol_failed = true;
            rhs.copy_from_slice(&keep);
        }
        self.solve_lu(values, rhs)
    }

    fn solve_spd(&mut self, values: &[f64], rhs: &mut [f64]) -> Result<(), String> {
        let nf = self.n_free;
        let kv: Vec<f64> = self.sub_map.iter().map(|&k| values[k]).collect();
        let mat = SparseColMat::<usize, f64>::new(self.sub.clone(), kv);
        if self.chol.is_none() {
            self.chol = Some(SymbolicCholesky::try_new(self.sub.as_ref(), Side::Lower).map_err(|e| format!("{e:?}"))?);
        }
        let sym = self.chol.clone().ok_or("no symbolic factorisation")?;
        let llt = Cholesky::try_new_with_symbolic(sym, mat.as_ref(), Side::Lower).map_err(|e| format!("{e:?}"))?;
        let nm = self.n - nf;
        // G columns: the multiplier columns restricted to the displacement rows.
        let mut g = vec![vec![0.0; nf]; nm];
        for (j, gj) in g.iter_mut().enumerate() {
            let c = nf + j;
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                if self.rows[k] < nf {
                    gj[self.rows[k]] = values[k];
                }
            }
        }
        let mut z = rhs[..nf].to_vec();
        llt.solve_in_place(faer::col::from_slice_mut(&mut z));
        if nm > 0 {
            // A = [K B; Bᵀ 0] with B = the stored multiplier columns: Δu = z − Y Δp, (Bᵀ Y) Δp = Bᵀ z − b_p.
            let mut y = g.clone();
            for yj in y.iter_mut() {
                llt.solve_in_place(faer::col::from_slice_mut(yj));
            }
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let s = nalgebra::DMatrix::from_fn(nm, nm, |i, j| dot(&g[i], &y[j]));
            let r = nalgebra::DVector::from_fn(nm, |i, _| dot(&g[i], &z) - rhs[nf + i]);
            let dp = s.lu().solve(&r).ok_or("singular cavity Schur complement")?;
            for i in 0..nf {
                z[i] -= (0..nm).map(|j| y[j][i] * dp[j]).sum::<f64>();
            }
            for j in 0..nm {
                rhs[nf + j] = dp[j];
            }
        }
        rhs[..nf].copy_from_slice(&z);
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err("non-finite".into())
        }
    }

    fn solve_lu(&mut self, values: &[f64], rhs: &mut [f64]) -> Result<(), String> {
        let mat = SparseColMat::<usize, f64>::new(self.symbolic.clone(), values.to_vec());
        if self.lu.is_none() {
            self.lu = Some(SymbolicLu::try_new(self.symbolic.as_ref()).map_err(|e| format!("{e:?}"))?);
        }
        let sym = self.lu.clone().ok_or("no symbolic factorisation")?;
        let lu = Lu::try_new_with_symbolic(sym, mat.as_ref()).map_err(|e| format!("singular tangent ({e:?})"))?;
        lu.solve_in_place(faer::col::from_slice_mut(rhs));
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err("singular tangent (non-finite solution)".into())
        }
    }
}
