//! Sparse assembly and factorisation with faer.
//!
//! The stiffness block K_ff is factorised by a supernodal LDLᵀ (AMD, METIS or geometric nested-dissection
//! ordering, whichever fills least): positive definite tangents and mildly indefinite ones (softening,
//! compressive geometric stiffness) take the same Cholesky-cost route. The symbolic analysis and the factor
//! storage are computed once per sparsity pattern and reused by every Newton iteration and increment; on large
//! systems a new tangent is first solved by GMRES preconditioned with the last factorisation, to the residual a
//! direct solve is accepted at, and refactorised only when that would cost more than a factorisation (the
//! preconditioner's back-substitutions run in single precision on two threads: [`super::tree_solve`]). Cavity
//! multipliers are eliminated through the Schur complement S = Gᵀ K⁻¹ G (one extra solve per cavity). A solution
//! whose residual check fails (a near-zero pivot without pivoting), and the non-symmetric systems of follower
//! loads, go to faer's pivoting sparse LU instead.

use faer::dyn_stack::{GlobalPodBuffer, PodStack};
use faer::sparse::linalg::cholesky::{self, SymbolicCholesky};
use faer::sparse::linalg::solvers::{Lu, SpSolver, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Parallelism, Side};

use super::tree_factor::PermutedLower;
use super::tree_solve::TreeSolve;

/// A fixed sparsity pattern (CSC), built once per step, with a reusable symbolic factorisation.
pub struct Pattern {
    n: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// `rows` in 4 bytes each: GMRES's matrix product streams the pattern, so its index width is a third of
    /// the traffic.
    rows32: Vec<u32>,
    symbolic: SymbolicSparseColMat<usize>,
    lu: Option<SymbolicLu<usize>>,
    /// Number of displacement unknowns (the multipliers come after them).
    n_free: usize,
    /// K_ff sub-pattern and the positions of its entries in the full value array.
    sub: SymbolicSparseColMat<usize>,
    sub_map: Vec<usize>,
    ldlt: Option<Ldlt>,
    /// Threads for the numeric factorisation.
    parallelism: Parallelism<'static>,
    /// Threads for the single-precision back-substitutions ([`TreeSolve`]).
    solve_threads: usize,
    /// The last successful factorisation (for [`Pattern::resolve`]).
    last: Option<Last>,
    /// Values the last factorisation was computed from (for the Schur complement and residual checks).
    last_values: Vec<f64>,
    /// Scratch: K_ff values.
    kv: Vec<f64>,
    /// Counters of the work done (for profiling: `FE_PROFILE=1`).
    pub stats: SolveStats,
    /// Candidate fill-reducing orders of the K_ff unknowns (name, new position → old index); none = AMD.
    orderings: Vec<(&'static str, Vec<usize>)>,
    /// Also try AMD and keep whichever candidate fills the factor least.
    compare_amd: bool,
    /// Solve by GMRES preconditioned with the last LDLᵀ factor (of an earlier tangent) before refactorising.
    krylov: bool,
    /// The LDLᵀ factor storage holds a factorisation usable as a preconditioner.
    precond: bool,
    /// Relative residual ‖A x − b‖ / ‖b‖ a GMRES solution is accepted at (see [`Pattern::set_krylov_tol`]).
    krylov_tol: f64,
    /// Seconds of the last numeric LDLᵀ factorisation and of the last preconditioner application.
    factor_s: f64,
    apply_s: f64,
    /// Decades of residual reduction per GMRES iteration in the last tight-tolerance solve on the current
    /// preconditioner.
    tight_rate: Option<f64>,
}

/// Stored entries from which [`Pattern::multiply`] uses two threads (a thread start costs about as much as
/// 50,000 multiply-adds).
const PARALLEL_PRODUCT_NNZ: usize = 500_000;

/// Entries of GMRES's new vector orthogonalised against all basis vectors at a time (16 KB: stays in L1).
const ORTHO_BLOCK: usize = 2048;

/// Relative residual a direct (LDLᵀ) solution is accepted at.
const DIRECT_TOL: f64 = 1e-6;

/// GMRES tolerances from which a solve counts as tight (a predictor, a first correction), and the share of the
/// budget a tight solve may need, at the last one's rate, for the six decades of a direct solve's accuracy, for
/// the next one still to be tried by GMRES on the same factor.
const TIGHT_TOL: f64 = 1e-3;
const STALE_SHARE: f64 = 0.5;

/// Factorisations done on a pattern and their wall time.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolveStats {
    /// LDLᵀ factorisations.
    pub ldlt: usize,
    /// Seconds in LDLᵀ factorisations and solves, GMRES included.
    pub ldlt_s: f64,
    /// Seconds of `ldlt_s` in GMRES (its back-substitutions and matrix products).
    pub krylov_s: f64,
    /// LDLᵀ solutions rejected by the residual check.
    pub rejected: usize,
    /// LU factorisations.
    pub lu: usize,
    /// Seconds in LU factorisations and solves.
    pub lu_s: f64,
    /// Seconds in symbolic analyses.
    pub symbolic_s: f64,
    /// Name of the ordering the symbolic LDLᵀ used ("amd", "nd", "metis"; empty before the first one).
    pub ordering: &'static str,
    /// Stored entries of the LDLᵀ factor (its fill).
    pub factor_nnz: usize,
    /// Solves done by GMRES on an earlier factorisation (no refactorisation).
    pub krylov: usize,
    /// GMRES iterations in all (each one back-substitution with the factor and one product with the matrix).
    pub krylov_its: usize,
    /// GMRES attempts that did not converge within their budget (then the matrix was factorised).
    pub krylov_failed: usize,
    /// Tight-tolerance solves factorised without a GMRES attempt (the last one on this factor came close to its
    /// budget).
    pub krylov_skipped: usize,
}

impl SolveStats {
    /// The symbolic LDLᵀ used a custom ordering (nested dissection, METIS) rather than faer's AMD.
    pub fn custom_ordering(&self) -> bool {
        !self.ordering.is_empty() && self.ordering != "amd"
    }
}

/// Symbolic LDLᵀ of K_ff with its value storage and workspace, allocated once.
struct Ldlt {
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    /// The factor rounded to single precision: GMRES's preconditioner, whose back-substitutions are memory bound
    /// (refine-4 disc, 19 M entries: half the bytes per iteration).
    l_single: Vec<f32>,
    /// The split of the factor's supernodes between threads for the single-precision solves (none on one thread
    /// or with a simplicial factor: faer's solve then).
    tree: Option<TreeSolve>,
    /// K_ff's lower triangle in the factor's order, for the tree-split factorisation (with `tree`).
    permuted: Option<PermutedLower>,
    stack: GlobalPodBuffer,
    /// The multiplier columns of the factorised matrix (none without cavities).
    border: Option<Border>,
}

/// The bordered part of A = [K B; Bᵀ 0] at a factorisation: B restricted to the displacement rows, Y = K⁻¹ B and
/// the LU of the Schur complement Bᵀ Y, computed once per factorisation instead of once per solve.
struct Border {
    b: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    schur: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

enum Last {
    Ldlt,
    /// Solved by GMRES with the LDLᵀ factor of an earlier matrix as preconditioner.
    Krylov,
    Lu(Box<Lu<usize, f64>>),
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
        let rows32 =
            rows.iter().map(|&r| u32::try_from(r).map_err(|_| "more than 2³² unknowns")).collect::<Result<_, _>>()?;
        let (mut sp, mut sr, mut sub_map) = (vec![0], Vec::new(), Vec::new());
        for c in 0..n_free {
            for k in col_ptr[c]..col_ptr[c + 1] {
                // Lower triangle only: the factorisation reads one side.
                if rows[k] < n_free && rows[k] >= c {
                    sr.push(rows[k]);
                    sub_map.push(k);
                }
            }
            sp.push(sr.len());
        }
        let sub = SymbolicSparseColMat::new_checked(n_free, n_free, sp, None, sr);
        Ok(Pattern {
            n,
            col_ptr,
            rows,
            rows32,
            symbolic,
            lu: None,
            n_free,
            sub,
            sub_map,
            ldlt: None,
            parallelism: Parallelism::None,
            solve_threads: 1,
            last: None,
            last_values: Vec::new(),
            kv: Vec::new(),
            stats: SolveStats::default(),
            orderings: Vec::new(),
            compare_amd: false,
            krylov: false,
            precond: false,
            krylov_tol: DIRECT_TOL,
            factor_s: 0.0,
            apply_s: 0.0,
            tight_rate: None,
        })
    }

    /// Order the K_ff unknowns by the fewest-fill one of the named candidate orders `perms` (new position → old
    /// index), AMD included as a candidate with `compare_amd` (or when `perms` is empty); Err (and AMD kept)
    /// unless each order is a permutation of all n_free displacement unknowns (the multipliers are not in K_ff).
    pub fn set_orderings(&mut self, perms: Vec<(&'static str, Vec<usize>)>, compare_amd: bool) -> Result<(), String> {
        for (name, perm) in &perms {
            let mut seen = vec![false; self.n_free];
            let ok = perm.len() == self.n_free
                && perm.iter().all(|&p| p < self.n_free && !std::mem::replace(&mut seen[p], true));
            if !ok {
                return Err(format!(
                    "{name} ordering of {} entries is not a permutation of the {} unknowns",
                    perm.len(),
                    self.n_free
                ));
            }
        }
        self.orderings = perms;
        self.compare_amd = compare_amd;
        self.ldlt = None;
        Ok(())
    }

    /// Solve symmetric systems first by GMRES preconditioned with the last LDLᵀ factorisation (of an earlier
    /// tangent), to the residual the LDLᵀ solutions are accepted at, and factorise only when that does not
    /// converge within a budget of about one factorisation's time.
    pub fn set_krylov(&mut self, on: bool) {
        self.krylov = on;
    }

    /// Accept the next GMRES solutions at ‖A x − b‖ ≤ `rel` ‖b‖ (clamped to [1e-6, 0.1]; 1e-6, the default, is
    /// the residual a direct solution is accepted at): an inexact Newton method needs less far from convergence.
    pub fn set_krylov_tol(&mut self, rel: f64) {
        self.krylov_tol = if rel.is_finite() { rel.clamp(DIRECT_TOL, 0.1) } else { DIRECT_TOL };
    }

    /// y = A x for the matrix with `values` on this pattern (the full bordered matrix); on large systems the
    /// columns are split between two threads (GMRES does one product per iteration).
    pub fn multiply(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        let n = x.len().min(self.n);
        if self.rows.len() < PARALLEL_PRODUCT_NNZ {
            return self.multiply_columns(values, x, 0..n, y);
        }
        // Split where half the entries are.
        let mid = self.col_ptr.partition_point(|&p| p < self.rows.len() / 2).min(n);
        let mut upper = vec![0.0; y.len()];
        std::thread::scope(|s| {
            s.spawn(|| self.multiply_columns(values, x, mid..n, &mut upper));
            self.multiply_columns(values, x, 0..mid, y);
        });
        y.iter_mut().zip(&upper).for_each(|(a, b)| *a += b);
    }

    /// y = A x for a symmetric matrix with `values`, each y_c gathered from column c (= row c): no scattered
    /// writes, and on large systems the two threads fill disjoint halves of y. GMRES checks its result with
    /// [`Pattern::multiply`], which does not assume the symmetry.
    fn multiply_symmetric(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        let n = x.len().min(self.n);
        let gather = |cols: std::ops::Range<usize>, y: &mut [f64]| {
            for (c, yc) in cols.zip(y.iter_mut()) {
                let (k0, k1) = (self.col_ptr[c], self.col_ptr[c + 1]);
                *yc = gather_dot(&values[k0..k1], &self.rows32[k0..k1], x);
            }
        };
        y[n..].iter_mut().for_each(|v| *v = 0.0);
        if self.rows.len() < PARALLEL_PRODUCT_NNZ {
            return gather(0..n, &mut y[..n]);
        }
        let mid = self.col_ptr.partition_point(|&p| p < self.rows.len() / 2).min(n);
        let (y0, y1) = y[..n].split_at_mut(mid);
        rayon::join(|| gather(0..mid, y0), || gather(mid..n, y1));
    }

    /// y = (the columns `cols` of A) x.
    fn multiply_columns(&self, values: &[f64], x: &[f64], cols: std::ops::Range<usize>, y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for c in cols {
            let xc = x[c];
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                y[self.rows[k]] += values[k] * xc;
            }
        }
    }

    /// Use `threads` threads in the numeric factorisation (1 = sequential).
    pub fn set_threads(&mut self, threads: usize) {
        self.parallelism = if threads > 1 { Parallelism::Rayon(threads) } else { Parallelism::None };
    }

    /// Use `threads` threads in GMRES's single-precision back-substitutions (1 = faer's sequential solve); takes
    /// effect at the next symbolic analysis.
    pub fn set_solve_threads(&mut self, threads: usize) {
        self.solve_threads = threads.max(1);
    }

    /// Take over the symbolic factorisations of `old` if it has the same structure (a later step with the same
    /// constraints), so they are not recomputed.
    pub fn adopt(&mut self, old: Pattern) {
        if old.n == self.n
            && old.n_free == self.n_free
            && old.col_ptr == self.col_ptr
            && old.rows == self.rows
            && old.orderings == self.orderings
            && old.compare_amd == self.compare_amd
        {
            self.ldlt = old.ldlt;
            self.stats.ordering = old.stats.ordering;
            self.stats.factor_nnz = old.stats.factor_nnz;
            self.lu = old.lu;
        }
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
        let (a, b) = (*self.col_ptr.get(c)?, *self.col_ptr.get(c + 1)?);
        self.rows[a..b].binary_search(&r).ok().map(|k| a + k)
    }

    /// Solve A x = rhs in place; `symmetric` allows the LDLᵀ/Schur route (LU is the fallback).
    pub fn solve(&mut self, values: &[f64], rhs: &mut [f64], symmetric: bool) -> Result<(), String> {
        self.last = None;
        self.last_values.clear();
        self.last_values.extend_from_slice(values);
        if symmetric {
            let keep = rhs.to_vec();
            let budget = self.krylov_budget();
            // The iterations a tight solve needs grow as the tangent drifts from the factor's (on the disc
            // predictor: 14, 27, 35, then over the budget); once the last one came near the budget the next is
            // factorised directly instead of spending a failed attempt first.
            let tight = self.krylov_tol <= TIGHT_TOL;
            // Judged at a direct solve's six decades whatever this solve's tolerance, so that looser first
            // corrections do not let the factor grow staler.
            let decades = -DIRECT_TOL.log10();
            let stale = tight && self.tight_rate.is_some_and(|r| decades > r * STALE_SHARE * budget as f64);
            let attempt = self.krylov && self.precond && budget >= 2;
            self.stats.krylov_skipped += usize::from(attempt && stale);
            if attempt && !stale {
                let t = std::time::Instant::now();
                let (done, rate) = self.gmres(rhs, budget);
                let took = t.elapsed().as_secs_f64();
                self.stats.ldlt_s += took;
                self.stats.krylov_s += took;
                if done && tight {
                    self.tight_rate = Some(rate);
                }
                if done {
                    self.stats.krylov += 1;
                    self.last = Some(Last::Krylov);
                    return Ok(());
                }
                self.stats.krylov_failed += 1;
                rhs.copy_from_slice(&keep);
            }
            let t = std::time::Instant::now();
            self.precond = false;
            let ok = self.factor_ldlt().is_ok() && self.solve_ldlt(rhs, false).is_ok();
            self.stats.ldlt += 1;
            self.stats.ldlt_s += t.elapsed().as_secs_f64();
            if ok && self.residual_ok(&keep, rhs) {
                self.precond = true;
                self.last = Some(Last::Ldlt);
                return Ok(());
            }
            self.stats.rejected += 1;
            rhs.copy_from_slice(&keep);
        }
        let t = std::time::Instant::now();
        let out = self.solve_lu(rhs);
        self.stats.lu += 1;
        self.stats.lu_s += t.elapsed().as_secs_f64();
        out
    }

    /// Whether [`Pattern::resolve`] has a factorisation to reuse.
    pub fn can_resolve(&self) -> bool {
        self.last.is_some()
    }

    /// Drop the last factorisation so [`Pattern::resolve`] cannot reuse it (nor GMRES precondition with it).
    pub fn forget(&mut self) {
        self.last = None;
        self.precond = false;
    }

    /// Solve with the matrix of the last successful [`Pattern::solve`] again (a frozen-tangent step, e.g. the
    /// increment predictor); Err if there is none.
    pub fn resolve(&mut self, rhs: &mut [f64]) -> Result<(), String> {
        match self.last.take() {
            Some(Last::Ldlt) => {
                let r = self.solve_ldlt(rhs, false);
                self.last = Some(Last::Ldlt);
                r
            }
            // The last matrix was solved iteratively: do the same (the factor alone belongs to an older one);
            // short of convergence the best iterate is still a frozen-tangent step.
            Some(Last::Krylov) => {
                let budget = self.krylov_budget();
                let t = std::time::Instant::now();
                let _ = self.gmres(rhs, budget.max(1));
                let took = t.elapsed().as_secs_f64();
                self.stats.ldlt_s += took;
                self.stats.krylov_s += took;
                self.last = Some(Last::Krylov);
                finite(rhs)
            }
            Some(Last::Lu(lu)) => {
                lu.solve_in_place(faer::col::from_slice_mut(rhs));
                self.last = Some(Last::Lu(lu));
                finite(rhs)
            }
            None => Err("no factorisation to reuse".into()),
        }
    }

    /// [`Pattern::solve`] (`values` given) or [`Pattern::resolve`] (`None`: the last matrix) of A x = rhs from
    /// the guess `x0`: solves A d = rhs − A x0 to the same absolute residual and returns x0 + d in `rhs`; from
    /// zero when there is no guess (`x0` empty) or it does not lower the residual. A good guess saves GMRES
    /// iterations (an increment's predictor from the last increment's displacement change).
    pub fn solve_from(
        &mut self,
        values: Option<&[f64]>,
        rhs: &mut [f64],
        x0: &[f64],
        symmetric: bool,
    ) -> Result<(), String> {
        let solve = |p: &mut Self, b: &mut [f64]| match values {
            Some(v) => p.solve(v, b, symmetric),
            None => p.resolve(b),
        };
        if x0.len() != self.n {
            return solve(self, rhs);
        }
        let mut ax = vec![0.0; self.n];
        match values {
            Some(v) => self.multiply(v, x0, &mut ax),
            None => self.matvec(x0, &mut ax),
        }
        let mut d: Vec<f64> = rhs.iter().zip(&ax).map(|(b, a)| b - a).collect();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (nb, nd) = (norm(rhs), norm(&d));
        if !nd.is_finite() || nd >= nb {
            return solve(self, rhs);
        }
        let tol = self.krylov_tol;
        self.set_krylov_tol(tol * nb / nd);
        let out = solve(self, &mut d);
        self.krylov_tol = tol;
        out?;
        rhs.iter_mut().zip(x0.iter().zip(&d)).for_each(|(r, (x, dx))| *r = x + dx);
        Ok(())
    }

    /// ‖A x − b‖ ≤ 1e-6 ‖b‖ on the full system (catches an unstable pivot of the unpivoted LDLᵀ; a Newton
    /// correction needs no more).
    fn residual_ok(&self, b: &[f64], x: &[f64]) -> bool {
        self.residual_within(b, x, DIRECT_TOL)
    }

    /// ‖A x − b‖ ≤ rel ‖b‖.
    fn residual_within(&self, b: &[f64], x: &[f64], rel: f64) -> bool {
        let mut ax = vec![0.0; self.n];
        self.matvec(x, &mut ax);
        let (mut rn, mut bn) = (0.0, 0.0);
        for i in 0..self.n {
            rn += (ax[i] - b[i]) * (ax[i] - b[i]);
            bn += b[i] * b[i];
        }
        rn.is_finite() && rn <= rel * rel * bn.max(1e-300)
    }

    fn factor_ldlt(&mut self) -> Result<(), String> {
        if self.ldlt.is_none() {
            let t = std::time::Instant::now();
            let sub = self.sub.as_ref();
            let analyse = |ord: cholesky::SymmetricOrdering<'_, usize>| {
                cholesky::factorize_symbolic_cholesky(sub, Side::Lower, ord, Default::default())
                    .map_err(|e| format!("{e:?}"))
            };
            // Which ordering fills less depends on the mesh's shape (geometric nested dissection wins on the
            // compact block, AMD and METIS on the thin disc); a symbolic analysis costs far less than one
            // numeric factorisation.
            let mut best: Option<(SymbolicCholesky<usize>, &'static str)> = None;
            let profile = std::env::var_os("FE_PROFILE").is_some();
            let mut keep = |sym: SymbolicCholesky<usize>, name: &'static str| {
                if profile {
                    eprintln!("FE_PROFILE ordering {name}: factor nnz {}", sym.len_values());
                }
                if best.as_ref().map_or(true, |(b, _)| sym.len_values() < b.len_values()) {
                    best = Some((sym, name));
                }
            };
            for (name, fwd) in &self.orderings {
                let mut inv = vec![0; fwd.len()];
                for (i, &f) in fwd.iter().enumerate() {
                    inv[f] = i;
                }
                let perm = faer::perm::PermRef::new_checked(fwd, &inv);
                keep(analyse(cholesky::SymmetricOrdering::Custom(perm))?, name);
            }
            if self.orderings.is_empty() || self.compare_amd {
                keep(analyse(cholesky::SymmetricOrdering::Amd)?, "amd");
            }
            let (symbolic, name) = best.ok_or("no ordering")?;
            let tree = if self.solve_threads > 1 { TreeSolve::new(&symbolic, self.solve_threads) } else { None };
            // One stack for faer's factorisation and solves and the tree-split factorisation's ancestors.
            let req = symbolic
                .factorize_numeric_ldlt_req::<f64>(false, self.parallelism)
                .and_then(|a| symbolic.solve_in_place_req::<f64>(1).map(|b| a.or(b)))
                .and_then(|a| symbolic.solve_in_place_req::<f32>(1).map(|b| a.or(b)))
                .and_then(|a| tree.as_ref().map_or(Ok(a), |t| t.factor_req(self.parallelism).map(|b| a.or(b))))
                .map_err(|e| format!("{e:?}"))?;
            let l_values = vec![0.0; symbolic.len_values()];
            self.stats.ordering = name;
            self.stats.factor_nnz = symbolic.len_values();
            let stack = GlobalPodBuffer::new(req);
            if let (true, Some(t)) = (profile, &tree) {
                let (shares, ancestors) = t.balance();
                eprintln!("FE_PROFILE tree solve: thread shares {shares:.3?}, ancestors {ancestors:.3}");
            }
            let permuted = tree.as_ref().map(|t| PermutedLower::new(&self.sub, t.permutation()));
            self.ldlt = Some(Ldlt { symbolic, l_values, l_single: Vec::new(), tree, permuted, stack, border: None });
            self.stats.symbolic_s += t.elapsed().as_secs_f64();
        }
        self.kv.clear();
        self.kv.extend(self.sub_map.iter().map(|&k| self.last_values[k]));
        let ld = self.ldlt.as_mut().ok_or("no symbolic factorisation")?;
        let mat = SparseColMatRef::<usize, f64>::new(self.sub.as_ref(), &self.kv);
        let t = std::time::Instant::now();
        // The tree-split factorisation where there is a split (two threads, a supernodal factor), else faer's.
        let split = match (&ld.tree, &ld.permuted) {
            (Some(tree), Some(a)) => {
                tree.factor(a, &self.kv, &mut ld.l_values, self.parallelism, PodStack::new(&mut ld.stack)).is_ok()
            }
            _ => false,
        };
        if !split {
            ld.symbolic.factorize_numeric_ldlt::<f64>(
                &mut ld.l_values,
                mat,
                Side::Lower,
                Default::default(),
                self.parallelism,
                PodStack::new(&mut ld.stack),
            );
        }
        ld.border = None;
        self.tight_rate = None;
        if !ld.l_values.iter().all(|v| v.is_finite()) {
            return Err("non-finite factor".into());
        }
        // Only GMRES reads the single-precision copy.
        ld.l_single.clear();
        if self.krylov {
            ld.l_single.extend(ld.l_values.iter().map(|&v| v as f32));
        }
        self.factor_s = t.elapsed().as_secs_f64();
        self.factor_border()
    }

    /// [`Border`] of the matrix just factorised (`last_values`); Err if its Schur complement is singular.
    fn factor_border(&mut self) -> Result<(), String> {
        let nf = self.n_free;
        let nm = self.n - nf;
        if nm == 0 {
            return Ok(());
        }
        let mut b = vec![vec![0.0; nf]; nm];
        for (j, bj) in b.iter_mut().enumerate() {
            let c = nf + j;
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                if self.rows[k] < nf {
                    bj[self.rows[k]] = self.last_values[k];
                }
            }
        }
        let mut y = b.clone();
        for yj in y.iter_mut() {
            self.back_substitute(yj, false);
        }
        let s = nalgebra::DMatrix::from_fn(nm, nm, |i, j| dot(&b[i], &y[j]));
        let schur = s.lu();
        if !schur.is_invertible() {
            return Err("singular cavity Schur complement".into());
        }
        if let Some(ld) = self.ldlt.as_mut() {
            ld.border = Some(Border { b, y, schur });
        }
        Ok(())
    }

    /// v ← K⁻¹ v with the current factor of K_ff, in single precision with `single` (the GMRES preconditioner)
    /// when the factor was rounded.
    fn back_substitute(&mut self, v: &mut [f64], single: bool) {
        let par = self.parallelism;
        let Some(ld) = self.ldlt.as_mut() else { return };
        let stack = PodStack::new(&mut ld.stack);
        if single && ld.l_single.len() == ld.l_values.len() {
            if let Some(tree) = &ld.tree {
                return tree.solve(&ld.l_single, v);
            }
            let mut w: Vec<f32> = v.iter().map(|&x| x as f32).collect();
            let fac = cholesky::LdltRef::<usize, f32>::new(&ld.symbolic, &ld.l_single);
            fac.solve_in_place_with_conj(Conj::No, faer::col::from_slice_mut(&mut w).as_2d_mut(), par, stack);
            v.iter_mut().zip(&w).for_each(|(x, &y)| *x = f64::from(y));
        } else {
            let fac = cholesky::LdltRef::<usize, f64>::new(&ld.symbolic, &ld.l_values);
            fac.solve_in_place_with_conj(Conj::No, faer::col::from_slice_mut(v).as_2d_mut(), par, stack);
        }
    }

    /// Solve with the current LDLᵀ factor of K_ff, eliminating the multipliers by their Schur complement; in
    /// single precision with `single` (a preconditioner application).
    fn solve_ldlt(&mut self, rhs: &mut [f64], single: bool) -> Result<(), String> {
        let t = std::time::Instant::now();
        let r = self.solve_ldlt_inner(rhs, single);
        // The budget counts preconditioner applications: a direct solve's time is not one.
        if single {
            self.apply_s = t.elapsed().as_secs_f64();
        }
        r
    }

    fn solve_ldlt_inner(&mut self, rhs: &mut [f64], single: bool) -> Result<(), String> {
        let nf = self.n_free;
        if self.ldlt.is_none() {
            return Err("no factorisation".into());
        }
        let mut z = rhs[..nf].to_vec();
        self.back_substitute(&mut z, single);
        if let Some(bd) = self.ldlt.as_ref().and_then(|ld| ld.border.as_ref()) {
            // A = [K B; Bᵀ 0]: Δu = z − Y Δp, (Bᵀ Y) Δp = Bᵀ z − b_p.
            let nm = bd.b.len();
            let r = nalgebra::DVector::from_fn(nm, |i, _| dot(&bd.b[i], &z) - rhs[nf + i]);
            let dp = bd.schur.solve(&r).ok_or("singular cavity Schur complement")?;
            for (j, yj) in bd.y.iter().enumerate() {
                z.iter_mut().zip(yj).for_each(|(zi, yi)| *zi -= yi * dp[j]);
                rhs[nf + j] = dp[j];
            }
        }
        rhs[..nf].copy_from_slice(&z);
        finite(rhs)
    }

    /// GMRES iterations worth trying before a refactorisation: together about one factorisation's time (each
    /// costs one back-substitution with the factor and one product with the matrix), so a failed attempt at most
    /// doubles the cost of that solve. Refine-4 disc (19 M factor entries): half a factorisation's time left 47
    /// of 180 solves to factorise, one 25, for the same total (82–84 s).
    fn krylov_budget(&self) -> usize {
        let per_it = 1.2 * self.apply_s.max(1e-6);
        ((self.factor_s / per_it) as usize).min(60)
    }

    /// y = A x with the values of the current solve (`last_values`, the full pattern).
    fn matvec(&self, x: &[f64], y: &mut [f64]) {
        self.multiply(&self.last_values, x, y);
    }

    /// Right-preconditioned GMRES on A x = rhs (A = `last_values`, preconditioner = the stored LDLᵀ factor of an
    /// earlier matrix) from x = 0, at most `max_it` iterations; true, with x in `rhs`, once ‖A x − b‖ ≤ 1e-6 ‖b‖
    /// (the residual an LDLᵀ solution is accepted at) is verified on the true residual; otherwise `rhs` holds the
    /// best iterate and false is returned; with the decades of residual reduction per iteration.
    fn gmres(&mut self, rhs: &mut [f64], max_it: usize) -> (bool, f64) {
        let n = self.n;
        let b = rhs.to_vec();
        let beta = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        if beta == 0.0 {
            return (true, f64::INFINITY);
        }
        if max_it == 0 {
            return (false, 0.0);
        }
        let t0 = std::time::Instant::now();
        let tol = 0.9 * self.krylov_tol * beta;
        let mut v: Vec<Vec<f64>> = vec![b.iter().map(|x| x / beta).collect()];
        let mut z: Vec<Vec<f64>> = Vec::new();
        // Hessenberg columns after the Givens rotations, the rotations, and the rotated residual vector.
        let mut h: Vec<Vec<f64>> = Vec::new();
        let (mut cs, mut sn): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
        let mut g = vec![beta];
        let mut w = vec![0.0; n];
        for j in 0..max_it {
            let mut zj = v[j].clone();
            if self.solve_ldlt(&mut zj, true).is_err() {
                break;
            }
            self.stats.krylov_its += 1;
            self.multiply_symmetric(&self.last_values, &zj, &mut w);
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
            if g[j + 1].abs() <= tol || wn == 0.0 || hopeless(j + 1, g[j + 1].abs() / beta, tol / beta, max_it) {
                break;
            }
            v.push(w.iter().map(|x| x / wn).collect());
        }
        let k = h.len();
        if k == 0 {
            return (false, 0.0);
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
        let ok = finite(rhs).is_ok() && self.residual_within(&b, rhs, self.krylov_tol);
        if std::env::var_os("FE_DEBUG").is_some() {
            eprintln!(
                "    gmres {k}/{max_it} its ok {ok} ratio {:.2e} tol {:.1e} ({:.3} s; back-substitution {:.3} s, factorisation {:.2} s)",
                g[k].abs() / beta,
                self.krylov_tol,
                t0.elapsed().as_secs_f64(),
                self.apply_s,
                self.factor_s
            );
        }
        // Decades per iteration (the least-squares estimate: the true residual is only checked at the end).
        let rate = -(g[k].abs() / beta).max(1e-300).log10() / k as f64;
        (ok, rate)
    }

    fn solve_lu(&mut self, rhs: &mut [f64]) -> Result<(), String> {
        let mat = SparseColMatRef::<usize, f64>::new(self.symbolic.as_ref(), &self.last_values);
        if self.lu.is_none() {
            self.lu = Some(SymbolicLu::try_new(self.symbolic.as_ref()).map_err(|e| format!("{e:?}"))?);
        }
        let sym = self.lu.clone().ok_or("no symbolic factorisation")?;
        let lu = Lu::try_new_with_symbolic(sym, mat).map_err(|e| format!("singular tangent ({e:?})"))?;
        lu.solve_in_place(faer::col::from_slice_mut(rhs));
        finite(rhs).map_err(|_| "singular tangent (non-finite solution)".to_string())?;
        self.last = Some(Last::Lu(Box::new(lu)));
        Ok(())
    }
}

/// Σ v_k x[r_k] with four partial sums (one sum chains every addition on the previous one's latency).
fn gather_dot(v: &[f64], r: &[u32], x: &[f64]) -> f64 {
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
fn dot(a: &[f64], b: &[f64]) -> f64 {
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

fn finite(v: &[f64]) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err("non-finite".into())
    }
}

/// Nested-dissection order of a mesh's nodes (coordinates `x`, node adjacency `adj`): split along the longest
/// extent at the median, number both halves first and the separator (lower-half nodes touching the upper half)
/// last, recursively. On 3-D solid meshes it fills the Cholesky factor less than AMD.
pub fn nested_dissection(x: &[[f64; 3]], adj: &[Vec<usize>]) -> Vec<usize> {
    let mut mark = vec![0u32; x.len()];
    let mut id = 0u32;
    let mut out = Vec::with_capacity(x.len());
    dissect((0..x.len()).collect(), x, adj, &mut mark, &mut id, &mut out);
    out
}

fn dissect(
    mut nodes: Vec<usize>,
    x: &[[f64; 3]],
    adj: &[Vec<usize>],
    mark: &mut [u32],
    id: &mut u32,
    out: &mut Vec<usize>,
) {
    if nodes.len() <= 64 {
        out.extend(nodes);
        return;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &n in &nodes {
        for d in 0..3 {
            lo[d] = lo[d].min(x[n][d]);
            hi[d] = hi[d].max(x[n][d]);
        }
    }
    let axis = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
    nodes.sort_unstable_by(|&a, &b| x[a][axis].total_cmp(&x[b][axis]));
    let upper = nodes.split_off(nodes.len() / 2);
    *id += 1;
    for &u in &upper {
        mark[u] = *id;
    }
    let (sep, lower): (Vec<usize>, Vec<usize>) =
        nodes.into_iter().partition(|&n| adj.get(n).is_some_and(|a| a.iter().any(|&m| mark[m] == *id)));
    dissect(lower, x, adj, mark, id, out);
    dissect(upper, x, adj, mark, id, out);
    out.extend(sep);
}

/// METIS's multilevel nested dissection (`METIS_NodeND`, vendored C through `metis-sys`) of a graph:
/// `adj` symmetric adjacency lists without self loops, `weights` the unknowns of each vertex (a mesh node's free
/// DOFs); returns the order, new position → old vertex. Err on a malformed or too large graph.
pub fn metis_order(adj: &[Vec<usize>], weights: &[usize]) -> Result<Vec<usize>, String> {
    use metis_sys as ms;
    let n = adj.len();
    if weights.len() != n {
        return Err(format!("{} vertex weights for {n} vertices", weights.len()));
    }
    let nnz: usize = adj.iter().map(Vec::len).sum();
    if nnz == 0 {
        // METIS needs at least one edge; without any, every order fills nothing.
        return Ok((0..n).collect());
    }
    let idx = |v: usize| ms::idx_t::try_from(v).map_err(|_| "graph too large for METIS's 32-bit indices".to_string());
    let mut xadj = Vec::with_capacity(n + 1);
    let mut adjncy = Vec::with_capacity(nnz);
    xadj.push(0);
    for (v, a) in adj.iter().enumerate() {
        for &w in a {
            // METIS reads out of bounds on a bad index and misbehaves on a one-sided edge: check first.
            if w >= n || w == v || !adj[w].contains(&v) {
                return Err(format!("graph edge {v}–{w} is out of range, a self loop or one-sided"));
            }
            adjncy.push(idx(w)?);
        }
        xadj.push(idx(adjncy.len())?);
    }
    let mut vwgt = weights.iter().map(|&w| idx(w.max(1))).collect::<Result<Vec<_>, _>>()?;
    let mut nv = idx(n)?;
    let mut options = [0; ms::METIS_NOPTIONS as usize];
    let (mut perm, mut iperm) = (vec![0; n], vec![0; n]);
    // SAFETY: the arrays have the lengths METIS_NodeND reads and writes (nv + 1 offsets, xadj[nv] neighbours,
    // nv weights, METIS_NOPTIONS options, nv entries of perm and iperm), every neighbour index is < nv and the
    // graph is symmetric without self loops (checked above).
    let rc = unsafe {
        ms::METIS_SetDefaultOptions(options.as_mut_ptr());
        options[ms::moptions_et_METIS_OPTION_NUMBERING as usize] = 0;
        ms::METIS_NodeND(
            &mut nv,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            vwgt.as_mut_ptr(),
            options.as_mut_ptr(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if rc != ms::rstatus_et_METIS_OK {
        return Err(format!("METIS_NodeND failed (status {rc})"));
    }
    // METIS: row i of the permuted matrix is row perm[i] of the original (new position → old).
    perm.into_iter().map(|p| usize::try_from(p).map_err(|_| "METIS returned a negative index".to_string())).collect()
}

/// GMRES iterations before [`hopeless`] judges the convergence rate.
const RATE_AFTER: usize = 8;

/// After `its` ≥ [`RATE_AFTER`] iterations with relative residual `ratio`, reaching `target` at the average rate
/// so far would take more than twice the budget `max_it`: give up and factorise rather than spend the rest of the
/// budget (refine-4 disc: half the failed attempts ended 100–47,500× short of their target, after 13–28
/// iterations of 0.05 s each). The average rate is pessimistic when the convergence speeds up later (the usual
/// superlinear GMRES), hence the factor 2.
fn hopeless(its: usize, ratio: f64, target: f64, max_it: usize) -> bool {
    if its < RATE_AFTER || ratio <= target {
        return false;
    }
    ratio >= 1.0 || (its as f64) * target.ln() / ratio.ln() > 2.0 * max_it as f64
}

#[cfg(test)]
mod tests {
    use super::{hopeless, Pattern, PARALLEL_PRODUCT_NNZ};

    /// Tridiagonal [−1 2 −1] of order n (full pattern, both triangles), SPD.
    fn laplacian(n: usize) -> (Pattern, Vec<f64>) {
        let cols: Vec<Vec<usize>> = (0..n).map(|c| (c.saturating_sub(1)..(c + 2).min(n)).collect()).collect();
        let p = Pattern::new(n, n, cols).expect("pattern");
        let mut v = vec![0.0; p.nnz()];
        for c in 0..n {
            for r in c.saturating_sub(1)..(c + 2).min(n) {
                v[p.slot(r, c).expect("in the pattern")] = if r == c { 2.0 } else { -1.0 };
            }
        }
        (p, v)
    }

    #[test]
    fn a_solve_from_a_guess_gives_the_solution_whatever_the_guess() {
        // [−1 2 −1] x = e_1 + e_n has the solution x = 1 everywhere (by hand: 2 − 1 = 1 at the ends, 0 inside).
        let n = 6;
        let (mut p, v) = laplacian(n);
        let b: Vec<f64> = (0..n).map(|i| if i == 0 || i == n - 1 { 1.0 } else { 0.0 }).collect();
        for guess in [vec![0.9; n], vec![1e3; n], vec![1.0; n]] {
            let mut x = b.clone();
            p.solve_from(Some(&v), &mut x, &guess, true).expect("solves");
            assert!(x.iter().all(|xi| (xi - 1.0).abs() < 1e-12), "{x:?} from {guess:?}");
        }
        // From the last factorisation (no values given).
        let mut x = b.clone();
        p.solve_from(None, &mut x, &[0.5; 6], true).expect("resolves");
        assert!(x.iter().all(|xi| (xi - 1.0).abs() < 1e-12), "{x:?}");
    }

    #[test]
    fn the_two_thread_products_equal_the_one_by_hand() {
        // Large enough for two threads; A x with x_i = i is, row by row, 2i − (i − 1) − (i + 1) = 0 inside and
        // 2·0 − 1 = −1, 2(n−1) − (n−2) = n at the ends.
        let n = PARALLEL_PRODUCT_NNZ / 3 + 10;
        let (p, v) = laplacian(n);
        assert!(p.nnz() >= PARALLEL_PRODUCT_NNZ);
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y = vec![f64::NAN; n];
        p.multiply(&v, &x, &mut y);
        assert_eq!(y[0], -1.0);
        assert_eq!(y[n - 1], n as f64);
        assert!(y[1..n - 1].iter().all(|yi| *yi == 0.0));
        // The symmetric (gathering) product, on two threads and on one (a small system).
        let mut y = vec![f64::NAN; n];
        p.multiply_symmetric(&v, &x, &mut y);
        assert_eq!((y[0], y[n - 1]), (-1.0, n as f64));
        assert!(y[1..n - 1].iter().all(|yi| *yi == 0.0));
        let (p, v) = laplacian(7);
        let mut y = vec![f64::NAN; 7];
        p.multiply_symmetric(&v, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &mut y);
        assert_eq!(y, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 7.0]);
    }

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
