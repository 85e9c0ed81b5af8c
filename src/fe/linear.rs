//! Sparse assembly and factorisation (faer sparse LU; the system is a symmetric saddle point when a cavity
//! volume is prescribed, so a pivoting factorisation is used rather than Cholesky).

use faer::sparse::linalg::solvers::{Lu, SpSolver, SymbolicLu};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

/// A fixed sparsity pattern (CSC), built once per step, with a reusable symbolic factorisation.
pub struct Pattern {
    n: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    symbolic: SymbolicSparseColMat<usize>,
    lu: Option<SymbolicLu<usize>>,
}

impl Pattern {
    /// Pattern of an n×n matrix from unsorted (row, col) pairs per column.
    pub fn new(n: usize, mut cols: Vec<Vec<usize>>) -> Result<Self, String> {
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
        Ok(Pattern { n, col_ptr, rows, symbolic, lu: None })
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

    /// Solve A x = rhs in place for the matrix with these `values`.
    pub fn solve(&mut self, values: &[f64], rhs: &mut [f64]) -> Result<(), String> {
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
