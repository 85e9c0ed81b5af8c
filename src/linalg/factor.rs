//! The direct factorisations behind [`LinearSolver`]: faer's supernodal LDLᵀ of a symmetric matrix (the stiffness
//! block K_ff) and its pivoting sparse LU of a general one (follower loads, and the fallback when an unpivoted
//! LDLᵀ solution fails its residual check).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::{LdltError, Solve};
use faer::sparse::linalg::cholesky::{self, SymbolicCholesky};
use faer::sparse::linalg::solvers::{Lu as FaerLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{ColMut, Conj, Par, Side};

use super::{LinalgError, LinearSolver};

#[cfg(feature = "tree-split")]
use super::{tree_factor::PermutedLower, tree_solve::TreeSolve};

/// What the LDLᵀ's symbolic analysis chooses between and how the factor is used.
#[derive(Clone, Debug, Default)]
pub struct LdltAnalysis {
    /// Candidate fill-reducing orders (name, new position → old index); none = AMD.
    pub orderings: Vec<(&'static str, Vec<usize>)>,
    /// Also try AMD and keep whichever candidate fills the factor least.
    pub compare_amd: bool,
    /// Threads of the numeric factorisation and the double-precision solves (1 = sequential).
    pub threads: usize,
    /// Threads of the single-precision solves (the tree-split solve of the `tree-split` feature from 2 on).
    pub solve_threads: usize,
    /// Log each candidate's fill (target `kdfem::profile`, debug level).
    pub profile: bool,
}

/// faer's parallelism for `threads` threads.
pub(crate) fn par(threads: usize) -> Par {
    if threads > 1 {
        Par::rayon(threads)
    } else {
        Par::Seq
    }
}

/// The supernodal (or, on small systems, simplicial) LDLᵀ of a symmetric matrix given by its lower triangle:
/// symbolic structure, factor values and workspace, allocated once per pattern.
pub struct Ldlt {
    lower: SymbolicSparseColMat<usize>,
    symbolic: SymbolicCholesky<usize>,
    ordering: &'static str,
    l_values: Vec<f64>,
    /// The factor rounded to single precision for [`Ldlt::solve_single`]: a preconditioner's back-substitutions
    /// are memory bound, and this halves the bytes they read.
    l_single: Vec<f32>,
    par: Par,
    stack: MemBuffer,
    /// The split of the supernodes between threads (none on one thread or with a simplicial factor).
    #[cfg(feature = "tree-split")]
    tree: Option<TreeSolve>,
    /// The lower triangle in the factor's order, for the tree-split factorisation (with `tree`).
    #[cfg(feature = "tree-split")]
    permuted: Option<PermutedLower>,
}

impl Ldlt {
    /// Name of the ordering the analysis kept ("amd", "nd", "metis").
    pub fn ordering(&self) -> &'static str {
        self.ordering
    }

    /// Stored entries of the factor (its fill).
    pub(crate) fn factor_len(&self) -> usize {
        self.l_values.len()
    }

    /// Keep a single-precision copy of the factor just computed for [`Ldlt::solve_single`].
    pub(crate) fn round_single(&mut self) {
        self.l_single.clear();
        self.l_single.extend(self.l_values.iter().map(|&v| v as f32));
    }

    /// v ← A⁻¹ v in single precision (a preconditioner application) if [`Ldlt::round_single`] was called after
    /// the last factorisation, else in double.
    pub(crate) fn solve_single(&mut self, v: &mut [f64]) {
        if self.l_single.len() != self.l_values.len() {
            return self.solve_double(v);
        }
        #[cfg(feature = "tree-split")]
        if let Some(tree) = &self.tree {
            return tree.solve(&self.l_single, v);
        }
        let mut w: Vec<f32> = v.iter().map(|&x| x as f32).collect();
        let fac = cholesky::LdltRef::<usize, f32>::new(&self.symbolic, &self.l_single);
        let stack = MemStack::new(&mut self.stack);
        fac.solve_in_place_with_conj(Conj::No, ColMut::from_slice_mut(&mut w).as_mat_mut(), self.par, stack);
        v.iter_mut().zip(&w).for_each(|(x, &y)| *x = f64::from(y));
    }

    /// v ← A⁻¹ v in double precision.
    fn solve_double(&mut self, v: &mut [f64]) {
        let fac = cholesky::LdltRef::<usize, f64>::new(&self.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.stack);
        fac.solve_in_place_with_conj(Conj::No, ColMut::from_slice_mut(v).as_mat_mut(), self.par, stack);
    }

    /// The numeric factorisation by faer's supernodal LDLᵀ.
    fn factor_faer(&mut self, values: &[f64]) -> Result<(), LinalgError> {
        let mat = SparseColMatRef::<usize, f64>::new(self.lower.as_ref(), values);
        self.symbolic
            .factorize_numeric_ldlt::<f64>(
                &mut self.l_values,
                mat,
                Side::Lower,
                Default::default(),
                self.par,
                MemStack::new(&mut self.stack),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|LdltError::ZeroPivot { index }| LinalgError::ZeroPivot(index))
    }
}

impl LinearSolver for Ldlt {
    type Analysis = LdltAnalysis;

    /// The symbolic LDLᵀ under each candidate ordering, keeping the one that fills the factor least.
    fn analyse(lower: SymbolicSparseColMatRef<'_, usize>, how: &LdltAnalysis) -> Result<Self, LinalgError> {
        let analysis_failed = |e: faer::sparse::FaerError| LinalgError::Analysis(format!("{e:?}"));
        let n = lower.ncols();
        let analyse = |ord: cholesky::SymmetricOrdering<'_, usize>| {
            cholesky::factorize_symbolic_cholesky(lower, Side::Lower, ord, Default::default()).map_err(analysis_failed)
        };
        // Which ordering fills less depends on the mesh's shape (geometric nested dissection wins on a compact
        // block, AMD and METIS on a thin disc); a symbolic analysis costs far less than one numeric
        // factorisation.
        let mut best: Option<(SymbolicCholesky<usize>, &'static str)> = None;
        let mut keep = |sym: SymbolicCholesky<usize>, name: &'static str| {
            if how.profile {
                log::debug!(target: "kdfem::profile", "ordering {name}: factor nnz {}", sym.len_val());
            }
            if best.as_ref().is_none_or(|(b, _)| sym.len_val() < b.len_val()) {
                best = Some((sym, name));
            }
        };
        for (name, fwd) in &how.orderings {
            let mut seen = vec![false; n];
            let ok = fwd.len() == n && fwd.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true));
            if !ok {
                return Err(LinalgError::NotPermutation { name, len: fwd.len(), n });
            }
            let mut inv = vec![0; n];
            fwd.iter().enumerate().for_each(|(i, &f)| inv[f] = i);
            let perm = faer::perm::PermRef::new_checked(fwd, &inv, n);
            keep(analyse(cholesky::SymmetricOrdering::Custom(perm))?, name);
        }
        if how.orderings.is_empty() || how.compare_amd {
            keep(analyse(cholesky::SymmetricOrdering::Amd)?, "amd");
        }
        let (symbolic, ordering) = best.ok_or(LinalgError::Analysis("no ordering".into()))?;
        let par = par(how.threads);
        // One stack for the factorisation and the solves in both precisions (and the tree-split factorisation's
        // ancestors).
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
            symbolic.solve_in_place_scratch::<f32>(1, par),
        ]);
        #[cfg(feature = "tree-split")]
        let (tree, req) = {
            let tree = if how.solve_threads > 1 { TreeSolve::new(&symbolic, how.solve_threads) } else { None };
            let req = tree.as_ref().map_or(req, |t| req.or(t.factor_req(par)));
            if let (true, Some(t)) = (how.profile, &tree) {
                let (shares, ancestors) = t.balance();
                log::debug!(target: "kdfem::profile", "tree solve: thread shares {shares:.3?}, ancestors {ancestors:.3}");
            }
            (tree, req)
        };
        #[cfg(feature = "tree-split")]
        let permuted = tree.as_ref().map(|t| PermutedLower::new(lower, t.permutation()));
        let stack = MemBuffer::try_new(req).map_err(|_| LinalgError::Analysis("out of memory".into()))?;
        Ok(Ldlt {
            lower: lower.to_owned().map_err(analysis_failed)?,
            l_values: vec![0.0; symbolic.len_val()],
            symbolic,
            ordering,
            l_single: Vec::new(),
            par,
            stack,
            #[cfg(feature = "tree-split")]
            tree,
            #[cfg(feature = "tree-split")]
            permuted,
        })
    }

    /// The numeric LDLᵀ of the matrix whose lower triangle has `values` (on the analysed pattern); the
    /// tree-split factorisation where there is a split (the `tree-split` feature), else faer's.
    fn factorise(&mut self, values: &[f64]) -> Result<(), LinalgError> {
        self.l_single.clear();
        #[cfg(feature = "tree-split")]
        let done = match (&self.tree, &self.permuted) {
            (Some(tree), Some(a)) => {
                tree.factor(a, values, &mut self.l_values, self.par, MemStack::new(&mut self.stack))?;
                true
            }
            _ => false,
        };
        #[cfg(not(feature = "tree-split"))]
        let done = false;
        if !done {
            self.factor_faer(values)?;
        }
        if self.l_values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinalgError::NonFiniteFactor)
        }
    }

    /// rhs ← A⁻¹ rhs in double precision.
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinalgError> {
        self.solve_double(rhs);
        finite(rhs)
    }
}

/// faer's pivoting sparse LU of a general square matrix.
pub struct Lu {
    pattern: SymbolicSparseColMat<usize>,
    symbolic: SymbolicLu<usize>,
    numeric: Option<FaerLu<usize, f64>>,
}

impl LinearSolver for Lu {
    type Analysis = ();

    /// The column ordering and symbolic structure of the LU of `pattern` (both triangles).
    fn analyse(pattern: SymbolicSparseColMatRef<'_, usize>, _: &()) -> Result<Self, LinalgError> {
        let failed = |e: faer::sparse::FaerError| LinalgError::Analysis(format!("{e:?}"));
        let symbolic = SymbolicLu::try_new(pattern).map_err(failed)?;
        Ok(Lu { pattern: pattern.to_owned().map_err(failed)?, symbolic, numeric: None })
    }

    /// The numeric LU with partial pivoting of the matrix with `values`.
    fn factorise(&mut self, values: &[f64]) -> Result<(), LinalgError> {
        self.numeric = None;
        let mat = SparseColMatRef::<usize, f64>::new(self.pattern.as_ref(), values);
        let lu = FaerLu::try_new_with_symbolic(self.symbolic.clone(), mat)
            .map_err(|e| LinalgError::Singular(format!("{e:?}")))?;
        self.numeric = Some(lu);
        Ok(())
    }

    /// rhs ← A⁻¹ rhs.
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinalgError> {
        let lu = self.numeric.as_ref().ok_or(LinalgError::NoFactorisation)?;
        lu.solve_in_place(ColMut::from_slice_mut(rhs).as_mat_mut());
        finite(rhs)
    }
}

/// Ok if every entry of `v` is finite.
pub(crate) fn finite(v: &[f64]) -> Result<(), LinalgError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(LinalgError::NonFiniteSolution)
    }
}
