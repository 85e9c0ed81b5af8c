//! One sparsity pattern with its factorisations, and the choice of route per solve.
//!
//! The stiffness block K_ff is factorised by a supernodal LDLᵀ (AMD, METIS or geometric nested-dissection
//! ordering, whichever fills least): positive definite tangents and mildly indefinite ones (softening,
//! compressive geometric stiffness) take the same Cholesky-cost route. The symbolic analysis and the factor
//! storage are computed once per sparsity pattern and reused by every Newton iteration and increment; on large
//! systems a new tangent is first solved by GMRES preconditioned with the last factorisation (its
//! back-substitutions in single precision), to the residual the caller asks for, and refactorised only when that
//! would cost more than a factorisation. Cavity multipliers are eliminated through the Schur complement
//! S = Gᵀ K⁻¹ G (one extra solve per cavity). A solution whose residual check fails (a near-zero pivot without
//! pivoting), and the non-symmetric systems of follower loads, go to faer's pivoting sparse LU instead.

use std::time::Instant;

use faer::sparse::SymbolicSparseColMat;

use super::factor::{finite, Ldlt, LdltAnalysis, Lu};
use super::gmres::{dot, gather_dot, gmres};
use super::{LinalgError, LinearSolver, SolveParams, DIRECT_TOL};

/// A fixed sparsity pattern (CSC), built once per step, with reusable symbolic factorisations.
pub struct Pattern {
    a: Csc,
    /// The full pattern in faer's form, for the LU's analysis.
    symbolic: SymbolicSparseColMat<usize>,
    lu: Option<Lu>,
    /// K_ff sub-pattern (lower triangle) and the positions of its entries in the full value array.
    sub: SymbolicSparseColMat<usize>,
    sub_map: Vec<usize>,
    factors: Factors,
    /// Threads for the numeric factorisation.
    threads: usize,
    /// Threads for the single-precision back-substitutions.
    solve_threads: usize,
    /// Which factorisation the last successful solve used (for [`Pattern::resolve`]).
    last: Option<Last>,
    /// Values the last factorisation was computed from (for the Schur complement and residual checks).
    last_values: Vec<f64>,
    /// Scratch: K_ff values.
    kv: Vec<f64>,
    /// Counters of the work done (logged with the FE solver's time split, target `kdfem::profile`).
    pub stats: SolveStats,
    /// Candidate fill-reducing orders of the K_ff unknowns (name, new position → old index); none = AMD.
    orderings: Vec<(&'static str, Vec<usize>)>,
    /// Also try AMD and keep whichever candidate fills the factor least.
    compare_amd: bool,
    /// Solve by GMRES preconditioned with the last LDLᵀ factor (of an earlier tangent) before refactorising.
    krylov: bool,
    /// The LDLᵀ factor storage holds a factorisation usable as a preconditioner.
    precond: bool,
    /// Seconds of the last numeric LDLᵀ factorisation and of the last preconditioner application.
    factor_s: f64,
    apply_s: f64,
    /// Decades of residual reduction per GMRES iteration in the last tight-tolerance solve on the current
    /// preconditioner.
    tight_rate: Option<f64>,
}

/// The CSC structure and the matrix products on it.
struct Csc {
    n: usize,
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// `rows` in 4 bytes each: GMRES's matrix product streams the pattern, so its index width is a third of
    /// the traffic.
    rows32: Vec<u32>,
}

/// The LDLᵀ of K_ff and the bordered part of the factorised matrix.
struct Factors {
    /// Number of displacement unknowns (the multipliers come after them).
    n_free: usize,
    ldlt: Option<Ldlt>,
    /// The multiplier columns of the factorised matrix (none without cavities).
    border: Option<Border>,
}

/// Stored entries from which [`Csc::multiply`] uses two threads (a thread start costs about as much as
/// 50,000 multiply-adds).
const PARALLEL_PRODUCT_NNZ: usize = 500_000;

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
    Lu,
}

/// Err unless each of the named orders `perms` is a permutation of 0..n.
fn check_orderings(perms: &[(&'static str, Vec<usize>)], n: usize) -> Result<(), LinalgError> {
    for (name, perm) in perms {
        let mut seen = vec![false; n];
        if perm.len() != n || !perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true)) {
            return Err(LinalgError::NotPermutation { name, len: perm.len(), n });
        }
    }
    Ok(())
}

impl Pattern {
    /// Pattern of an n×n matrix from unsorted (row, col) pairs per column.
    pub fn new(n: usize, n_free: usize, mut cols: Vec<Vec<usize>>) -> Result<Self, LinalgError> {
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
            rows.iter().map(|&r| u32::try_from(r).map_err(|_| LinalgError::TooLarge)).collect::<Result<_, _>>()?;
        let (mut sp, mut sr, mut sub_map) = (vec![0], Vec::new(), Vec::new());
        for c in 0..n_free {
            let cols = col_ptr[c]..col_ptr[c + 1];
            for (k, &r) in cols.clone().zip(&rows[cols]) {
                // Lower triangle only: the factorisation reads one side.
                if r < n_free && r >= c {
                    sr.push(r);
                    sub_map.push(k);
                }
            }
            sp.push(sr.len());
        }
        let sub = SymbolicSparseColMat::new_checked(n_free, n_free, sp, None, sr);
        Ok(Pattern {
            a: Csc { n, col_ptr, rows, rows32 },
            symbolic,
            lu: None,
            sub,
            sub_map,
            factors: Factors { n_free, ldlt: None, border: None },
            threads: 1,
            solve_threads: 1,
            last: None,
            last_values: Vec::new(),
            kv: Vec::new(),
            stats: SolveStats::default(),
            orderings: Vec::new(),
            compare_amd: false,
            krylov: false,
            precond: false,
            factor_s: 0.0,
            apply_s: 0.0,
            tight_rate: None,
        })
    }

    /// Order the K_ff unknowns by the fewest-fill one of the named candidate orders `perms` (new position → old
    /// index), AMD included as a candidate with `compare_amd` (or when `perms` is empty); Err (and AMD kept)
    /// unless each order is a permutation of all n_free displacement unknowns (the multipliers are not in K_ff).
    pub(crate) fn set_orderings(
        &mut self,
        perms: Vec<(&'static str, Vec<usize>)>,
        compare_amd: bool,
    ) -> Result<(), LinalgError> {
        check_orderings(&perms, self.factors.n_free)?;
        self.orderings = perms;
        self.compare_amd = compare_amd;
        self.factors.ldlt = None;
        Ok(())
    }

    /// Solve symmetric systems first by GMRES preconditioned with the last LDLᵀ factorisation (of an earlier
    /// tangent), to the residual each solve asks for, and factorise only when that does not converge within a
    /// budget of about one factorisation's time.
    pub(crate) fn set_krylov(&mut self, on: bool) {
        self.krylov = on;
    }

    /// y = A x for the matrix with `values` on this pattern (the full bordered matrix); on large systems the
    /// columns are split between two threads (GMRES does one product per iteration).
    pub fn multiply(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        self.a.multiply(values, x, y);
    }

    /// Use `threads` threads in the numeric factorisation (1 = sequential); takes effect at the next symbolic
    /// analysis.
    pub(crate) fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// Use `threads` threads in GMRES's single-precision back-substitutions (1 = faer's sequential solve); takes
    /// effect at the next symbolic analysis.
    pub(crate) fn set_solve_threads(&mut self, threads: usize) {
        self.solve_threads = threads.max(1);
    }

    /// Take over the symbolic factorisations of `old` if it has the same structure (a later step with the same
    /// constraints), so they are not recomputed.
    pub(crate) fn adopt(&mut self, old: Pattern) {
        if old.a.n == self.a.n
            && old.factors.n_free == self.factors.n_free
            && old.a.col_ptr == self.a.col_ptr
            && old.a.rows == self.a.rows
            && old.orderings == self.orderings
            && old.compare_amd == self.compare_amd
        {
            self.factors.ldlt = old.factors.ldlt;
            self.stats.ordering = old.stats.ordering;
            self.stats.factor_nnz = old.stats.factor_nnz;
            self.lu = old.lu;
        }
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.a.rows.len()
    }

    /// Dimension.
    pub(crate) fn dim(&self) -> usize {
        self.a.n
    }

    /// Position of entry (r, c) in the value array (the pattern always contains it by construction).
    pub(crate) fn slot(&self, r: usize, c: usize) -> Option<usize> {
        let (a, b) = (*self.a.col_ptr.get(c)?, *self.a.col_ptr.get(c + 1)?);
        self.a.rows[a..b].binary_search(&r).ok().map(|k| a + k)
    }

    /// Solve A x = rhs in place, A having `values` on this pattern, by the route and to the accuracy `params`
    /// allow (LU is the fallback of the symmetric route).
    pub fn solve(&mut self, values: &[f64], rhs: &mut [f64], params: SolveParams) -> Result<(), LinalgError> {
        self.last = None;
        self.last_values.clear();
        self.last_values.extend_from_slice(values);
        let tol = params.tol();
        if params.symmetric {
            let keep = rhs.to_vec();
            let budget = self.krylov_budget();
            // The iterations a tight solve needs grow as the tangent drifts from the factor's; once the last one
            // came near the budget the next is factorised directly instead of spending a failed attempt first.
            let tight = tol <= TIGHT_TOL;
            // Judged at a direct solve's six decades whatever this solve's tolerance, so that looser first
            // corrections do not let the factor grow staler.
            let decades = -DIRECT_TOL.log10();
            let stale = tight && self.tight_rate.is_some_and(|r| decades > r * STALE_SHARE * budget as f64);
            let attempt = self.krylov && self.precond && budget >= 2;
            self.stats.krylov_skipped += usize::from(attempt && stale);
            if attempt && !stale {
                let (done, rate) = self.krylov_solve(rhs, budget, tol);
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
            let t = Instant::now();
            self.precond = false;
            let ok = self.factor_ldlt().is_ok() && self.solve_ldlt(rhs, false).is_ok();
            self.stats.ldlt += 1;
            self.stats.ldlt_s += t.elapsed().as_secs_f64();
            if ok && self.a.residual_within(&self.last_values, &keep, rhs, DIRECT_TOL) {
                self.precond = true;
                self.last = Some(Last::Ldlt);
                return Ok(());
            }
            self.stats.rejected += 1;
            rhs.copy_from_slice(&keep);
        }
        let t = Instant::now();
        let out = self.solve_lu(rhs);
        self.stats.lu += 1;
        self.stats.lu_s += t.elapsed().as_secs_f64();
        out
    }

    /// Whether [`Pattern::resolve`] has a factorisation to reuse.
    pub(crate) fn can_resolve(&self) -> bool {
        self.last.is_some()
    }

    /// Drop the last factorisation so [`Pattern::resolve`] cannot reuse it (nor GMRES precondition with it).
    pub(crate) fn forget(&mut self) {
        self.last = None;
        self.precond = false;
    }

    /// Solve with the matrix of the last successful [`Pattern::solve`] again (a frozen-tangent step, e.g. the
    /// increment predictor), as accurately as a direct solve; Err if there is none.
    pub fn resolve(&mut self, rhs: &mut [f64]) -> Result<(), LinalgError> {
        self.resolve_to(rhs, DIRECT_TOL)
    }

    /// [`Pattern::resolve`], a GMRES route accepting the relative residual `tol`.
    fn resolve_to(&mut self, rhs: &mut [f64], tol: f64) -> Result<(), LinalgError> {
        match self.last {
            Some(Last::Ldlt) => self.solve_ldlt(rhs, false),
            // The last matrix was solved iteratively: do the same (the factor alone belongs to an older one);
            // short of convergence the best iterate is still a frozen-tangent step.
            Some(Last::Krylov) => {
                let budget = self.krylov_budget();
                let _ = self.krylov_solve(rhs, budget.max(1), tol);
                finite(rhs)
            }
            Some(Last::Lu) => self.lu.as_mut().ok_or(LinalgError::NoFactorisation)?.solve_in_place(rhs),
            None => Err(LinalgError::NoFactorisation),
        }
    }

    /// [`Pattern::solve`] (`values` given) or [`Pattern::resolve`] (`None`: the last matrix) of A x = rhs from
    /// the guess `x0`: solves A d = rhs − A x0 to the same absolute residual and returns x0 + d in `rhs`; from
    /// zero when there is no guess (`x0` empty) or it does not lower the residual. A good guess saves GMRES
    /// iterations (an increment's predictor from the last increment's displacement change).
    pub(crate) fn solve_from(
        &mut self,
        values: Option<&[f64]>,
        rhs: &mut [f64],
        x0: &[f64],
        params: SolveParams,
    ) -> Result<(), LinalgError> {
        let solve = |p: &mut Self, b: &mut [f64], params: SolveParams| match values {
            Some(v) => p.solve(v, b, params),
            None => p.resolve_to(b, params.tol()),
        };
        let n = self.a.n;
        if x0.len() != n {
            return solve(self, rhs, params);
        }
        let mut ax = vec![0.0; n];
        self.a.multiply(values.unwrap_or(&self.last_values), x0, &mut ax);
        let mut d: Vec<f64> = rhs.iter().zip(&ax).map(|(b, a)| b - a).collect();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (nb, nd) = (norm(rhs), norm(&d));
        if !nd.is_finite() || nd >= nb {
            return solve(self, rhs, params);
        }
        solve(self, &mut d, SolveParams { rel_tol: params.tol() * nb / nd, ..params })?;
        rhs.iter_mut().zip(x0.iter().zip(&d)).for_each(|(r, (x, dx))| *r = x + dx);
        Ok(())
    }

    /// GMRES on the matrix of this solve (`last_values`) preconditioned with the stored LDLᵀ factor of an
    /// earlier one, at most `max_it` iterations, to ‖A x − b‖ ≤ `tol` ‖b‖ verified on the true residual: true
    /// with x in `rhs`; otherwise `rhs` holds the best iterate. With the decades of residual reduction per
    /// iteration.
    fn krylov_solve(&mut self, rhs: &mut [f64], max_it: usize, tol: f64) -> (bool, f64) {
        let t0 = Instant::now();
        let (a, values, factors, apply_s) = (&self.a, &self.last_values, &mut self.factors, &mut self.apply_s);
        let precond = |z: &mut [f64]| {
            let t = Instant::now();
            let ok = factors.solve(z, true).is_ok();
            // The budget counts preconditioner applications: a direct solve's time is not one.
            *apply_s = t.elapsed().as_secs_f64();
            ok
        };
        let out = gmres(
            rhs,
            max_it,
            tol,
            precond,
            |x, y| a.multiply_symmetric(values, x, y),
            |b, x| a.residual_within(values, b, x, tol),
        );
        let took = t0.elapsed().as_secs_f64();
        self.stats.krylov_its += out.iterations;
        self.stats.ldlt_s += took;
        self.stats.krylov_s += took;
        log::debug!(
            "    gmres {}/{max_it} its ok {} ratio {:.2e} tol {tol:.1e} ({took:.3} s; back-substitution {:.3} s, \
             factorisation {:.2} s)",
            out.iterations,
            out.converged,
            out.ratio,
            self.apply_s,
            self.factor_s
        );
        (out.converged, out.rate)
    }

    /// The numeric LDLᵀ of this solve's K_ff, after the symbolic analysis if there is none yet.
    fn factor_ldlt(&mut self) -> Result<(), LinalgError> {
        if self.factors.ldlt.is_none() {
            let t = Instant::now();
            let how = LdltAnalysis {
                orderings: self.orderings.clone(),
                compare_amd: self.compare_amd,
                threads: self.threads,
                solve_threads: self.solve_threads,
                profile: log::log_enabled!(target: "kdfem::profile", log::Level::Debug),
            };
            let ldlt = Ldlt::analyse(self.sub.as_ref(), &how)?;
            self.stats.ordering = ldlt.ordering();
            self.stats.factor_nnz = ldlt.factor_len();
            self.factors.ldlt = Some(ldlt);
            self.stats.symbolic_s += t.elapsed().as_secs_f64();
        }
        self.kv.clear();
        self.kv.extend(self.sub_map.iter().map(|&k| self.last_values[k]));
        let ld = self.factors.ldlt.as_mut().ok_or(LinalgError::NoFactorisation)?;
        let t = Instant::now();
        self.factors.border = None;
        self.tight_rate = None;
        ld.factorise(&self.kv)?;
        // Only GMRES reads the single-precision copy.
        if self.krylov {
            ld.round_single();
        }
        self.factor_s = t.elapsed().as_secs_f64();
        self.factor_border()
    }

    /// [`Border`] of the matrix just factorised (`last_values`); Err if its Schur complement is singular.
    fn factor_border(&mut self) -> Result<(), LinalgError> {
        let nf = self.factors.n_free;
        let nm = self.a.n - nf;
        if nm == 0 {
            return Ok(());
        }
        let mut b = vec![vec![0.0; nf]; nm];
        for (j, bj) in b.iter_mut().enumerate() {
            let c = nf + j;
            for k in self.a.col_ptr[c]..self.a.col_ptr[c + 1] {
                if self.a.rows[k] < nf {
                    bj[self.a.rows[k]] = self.last_values[k];
                }
            }
        }
        let mut y = b.clone();
        for yj in y.iter_mut() {
            self.factors.back_substitute(yj, false)?;
        }
        let s = nalgebra::DMatrix::from_fn(nm, nm, |i, j| dot(&b[i], &y[j]));
        let schur = s.lu();
        if !schur.is_invertible() {
            return Err(LinalgError::SingularSchur);
        }
        self.factors.border = Some(Border { b, y, schur });
        Ok(())
    }

    /// Solve with the current LDLᵀ factor of K_ff, eliminating the multipliers by their Schur complement; in
    /// single precision with `single` (a preconditioner application).
    fn solve_ldlt(&mut self, rhs: &mut [f64], single: bool) -> Result<(), LinalgError> {
        let t = Instant::now();
        let r = self.factors.solve(rhs, single);
        if single {
            self.apply_s = t.elapsed().as_secs_f64();
        }
        r
    }

    /// GMRES iterations worth trying before a refactorisation: together about one factorisation's time (each
    /// costs one back-substitution with the factor and one product with the matrix), so a failed attempt at most
    /// doubles the cost of that solve.
    fn krylov_budget(&self) -> usize {
        let per_it = 1.2 * self.apply_s.max(1e-6);
        ((self.factor_s / per_it) as usize).min(60)
    }

    /// The LU route: analysed once per pattern, factorised per matrix.
    fn solve_lu(&mut self, rhs: &mut [f64]) -> Result<(), LinalgError> {
        if self.lu.is_none() {
            self.lu = Some(Lu::analyse(self.symbolic.as_ref(), &())?);
        }
        let lu = self.lu.as_mut().ok_or(LinalgError::NoFactorisation)?;
        lu.factorise(&self.last_values)?;
        lu.solve_in_place(rhs)?;
        self.last = Some(Last::Lu);
        Ok(())
    }
}

impl Factors {
    /// v ← K⁻¹ v with the current factor of K_ff, in single precision with `single` (the GMRES preconditioner)
    /// when the factor was rounded.
    fn back_substitute(&mut self, v: &mut [f64], single: bool) -> Result<(), LinalgError> {
        let ld = self.ldlt.as_mut().ok_or(LinalgError::NoFactorisation)?;
        if single {
            ld.solve_single(v);
            Ok(())
        } else {
            ld.solve_in_place(v)
        }
    }

    /// Solve the bordered system with the current factor: K⁻¹ on the displacement rows, the multipliers by the
    /// Schur complement.
    fn solve(&mut self, rhs: &mut [f64], single: bool) -> Result<(), LinalgError> {
        let nf = self.n_free;
        let mut z = rhs[..nf].to_vec();
        self.back_substitute(&mut z, single)?;
        if let Some(bd) = self.border.as_ref() {
            // A = [K B; Bᵀ 0]: Δu = z − Y Δp, (Bᵀ Y) Δp = Bᵀ z − b_p.
            let nm = bd.b.len();
            let r = nalgebra::DVector::from_fn(nm, |i, _| dot(&bd.b[i], &z) - rhs[nf + i]);
            let dp = bd.schur.solve(&r).ok_or(LinalgError::SingularSchur)?;
            for (j, yj) in bd.y.iter().enumerate() {
                z.iter_mut().zip(yj).for_each(|(zi, yi)| *zi -= yi * dp[j]);
                rhs[nf + j] = dp[j];
            }
        }
        rhs[..nf].copy_from_slice(&z);
        finite(rhs)
    }
}

impl Csc {
    /// y = A x (see [`Pattern::multiply`]).
    fn multiply(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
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
    /// [`Csc::multiply`], which does not assume the symmetry.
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

    /// ‖A x − b‖ ≤ rel ‖b‖ for the matrix with `values`.
    fn residual_within(&self, values: &[f64], b: &[f64], x: &[f64], rel: f64) -> bool {
        let mut ax = vec![0.0; self.n];
        self.multiply(values, x, &mut ax);
        let (mut rn, mut bn) = (0.0, 0.0);
        for i in 0..self.n {
            rn += (ax[i] - b[i]) * (ax[i] - b[i]);
            bn += b[i] * b[i];
        }
        rn.is_finite() && rn <= rel * rel * bn.max(1e-300)
    }
}

#[cfg(test)]
mod tests {
    use super::{Pattern, PARALLEL_PRODUCT_NNZ};
    use crate::linalg::{LinalgError, SolveParams};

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
            p.solve_from(Some(&v), &mut x, &guess, SolveParams::exact(true)).expect("solves");
            assert!(x.iter().all(|xi| (xi - 1.0).abs() < 1e-12), "{x:?} from {guess:?}");
        }
        // From the last factorisation (no values given).
        let mut x = b.clone();
        p.solve_from(None, &mut x, &[0.5; 6], SolveParams::exact(true)).expect("resolves");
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
        p.a.multiply_symmetric(&v, &x, &mut y);
        assert_eq!((y[0], y[n - 1]), (-1.0, n as f64));
        assert!(y[1..n - 1].iter().all(|yi| *yi == 0.0));
        let (p, v) = laplacian(7);
        let mut y = vec![f64::NAN; 7];
        p.a.multiply_symmetric(&v, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &mut y);
        assert_eq!(y, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 7.0]);
    }

    #[test]
    fn the_failures_are_typed() {
        let (mut p, _) = laplacian(4);
        assert_eq!(p.resolve(&mut [1.0; 4]), Err(LinalgError::NoFactorisation));
        let bad = p.set_orderings(vec![("nd", vec![0, 1, 1, 3])], true);
        assert_eq!(bad, Err(LinalgError::NotPermutation { name: "nd", len: 4, n: 4 }));
        // A singular matrix (all zero) fails on both routes.
        let zero = vec![0.0; p.nnz()];
        assert!(p.solve(&zero, &mut [1.0; 4], SolveParams::exact(true)).is_err());
    }

    #[test]
    fn a_loose_solve_leaves_the_next_one_exact() {
        // The tolerance is the call's: a loose solve followed by an exact one gives the exact solution (x = 1).
        let n = 6;
        let (mut p, v) = laplacian(n);
        let b: Vec<f64> = (0..n).map(|i| if i == 0 || i == n - 1 { 1.0 } else { 0.0 }).collect();
        let mut x = b.clone();
        p.solve(&v, &mut x, SolveParams::inexact(true, 0.1)).expect("loose");
        let mut x = b.clone();
        p.solve(&v, &mut x, SolveParams::exact(true)).expect("exact");
        assert!(x.iter().all(|xi| (xi - 1.0).abs() < 1e-12), "{x:?}");
        assert_eq!(SolveParams::inexact(true, 1.0).tol(), crate::linalg::LOOSEST_TOL);
        assert_eq!(SolveParams::inexact(true, f64::NAN).tol(), crate::linalg::DIRECT_TOL);
    }
}
