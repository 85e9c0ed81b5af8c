//! Single-precision solves with a supernodal LDLᵀ factor, split over the threads along its elimination tree
//! (the `tree-split` feature).
//!
//! GMRES applies the factor of an earlier tangent once per iteration, and on large meshes that back-substitution
//! is most of a solve: a pass that reads every factor entry twice and does little arithmetic on each, so it runs
//! at the speed of memory, which one thread does not saturate, while faer's solve walks the supernodes one after
//! another. Here disjoint subtrees of the supernodal elimination tree go to different threads (they touch
//! disjoint unknowns except their common ancestors), then the ancestors — the top separators of a
//! nested-dissection order — with their large supernodes split in column blocks between the threads.
//!
//! Invariants, checked when the plan is made (else there is no plan and faer's solve is used): every supernode's
//! parent has a larger index, and each supernode's row pattern is strictly ascending. The plan reads faer's
//! symbolic structure only through its public accessors and its value layout (per supernode a column-major block
//! of its columns × (its columns + its rows below)), which [`TreeSolve::new`] checks against the value pointers.

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

/// The supernodal structure of one factor and the split of its supernodes between threads, computed once per
/// symbolic analysis.
pub(crate) struct TreeSolve {
    /// First column of each supernode (one past the last at the end).
    pub(super) begin: Vec<usize>,
    /// Off-diagonal row pattern of each supernode: `rows[row_ptr[s]..row_ptr[s + 1]]`.
    pub(super) row_ptr: Vec<usize>,
    pub(super) rows: Vec<usize>,
    /// Dense column-major block of each supernode in the value array: `val_ptr[s]..val_ptr[s + 1]`.
    pub(super) val_ptr: Vec<usize>,
    /// Fill-reducing order: factor position → original unknown.
    pub(super) fwd: Vec<usize>,
    /// Supernodes of each thread (whole subtrees, ascending).
    pub(super) parts: Vec<Vec<usize>>,
    /// The remaining supernodes (ancestors of the parts), ascending, and their columns.
    pub(super) top: Vec<usize>,
    top_cols: Vec<usize>,
    /// Block entries from which an ancestor supernode is solved on two threads ([`SPLIT_NODE`]).
    split_node: usize,
    /// The supernodes whose rows below reach each supernode's columns (its updates in the factorisation).
    pub(super) updaters: Vec<Vec<usize>>,
}

impl TreeSolve {
    /// The plan for `symbolic` on `threads` threads; None for a simplicial factor (small systems, where faer's
    /// own solve is as fast).
    pub fn new(symbolic: &SymbolicCholesky<usize>, threads: usize) -> Option<Self> {
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else { return None };
        let ns = sn.n_supernodes();
        let n = sn.nrows();
        let mut begin = sn.supernode_begin().to_vec();
        begin.push(sn.supernode_end().last().copied().unwrap_or(0));
        let (mut row_ptr, mut rows) = (vec![0], Vec::new());
        for s in 0..ns {
            rows.extend_from_slice(sn.supernode(s).pattern());
            row_ptr.push(rows.len());
        }
        let val_ptr = sn.col_ptr_for_val()[..=ns].to_vec();
        let layout = (0..ns).all(|s| {
            let m = begin[s + 1] - begin[s];
            val_ptr[s + 1] - val_ptr[s] == m * (m + row_ptr[s + 1] - row_ptr[s])
        });
        if !layout {
            return None;
        }
        let fwd = match symbolic.perm() {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        // The parent of a supernode holds the first row below its diagonal block.
        let mut owner = vec![0; n];
        for s in 0..ns {
            owner[begin[s]..begin[s + 1]].iter_mut().for_each(|o| *o = s);
        }
        let parent: Vec<Option<usize>> =
            (0..ns).map(|s| rows[row_ptr[s]..row_ptr[s + 1]].iter().min().map(|&r| owner[r])).collect();
        if parent.iter().enumerate().any(|(s, p)| p.is_some_and(|p| p <= s)) {
            return None;
        }
        let mut updaters = vec![Vec::new(); ns];
        for d in 0..ns {
            let pattern = &rows[row_ptr[d]..row_ptr[d + 1]];
            if pattern.windows(2).any(|w| w[0] >= w[1]) {
                return None;
            }
            let mut last = None;
            for &r in pattern {
                if last != Some(owner[r]) {
                    updaters[owner[r]].push(d);
                    last = Some(owner[r]);
                }
            }
        }
        // Entries a solve reads (the upper half of the stored square diagonal block is not used).
        let weight: Vec<usize> = (0..ns)
            .map(|s| {
                let (m, q) = (begin[s + 1] - begin[s], row_ptr[s + 1] - row_ptr[s]);
                m * (m + 1) / 2 + m * q
            })
            .collect();
        let mut subtree = weight.clone();
        let mut children = vec![Vec::new(); ns];
        for s in 0..ns {
            if let Some(p) = parent[s] {
                subtree[p] += subtree[s];
                children[p].push(s);
            }
        }
        let roots: Vec<usize> = (0..ns).filter(|&s| parent[s].is_none()).collect();
        let (roots, bins, top) = split(roots, &weight, &subtree, &children, threads);
        let mut parts = vec![Vec::new(); threads];
        for (bin, &r) in bins.iter().zip(&roots) {
            let mut stack = vec![r];
            while let Some(s) = stack.pop() {
                parts[*bin].push(s);
                stack.extend(&children[s]);
            }
        }
        parts.iter_mut().for_each(|p| p.sort_unstable());
        let mut top = top;
        top.sort_unstable();
        let top_cols = top.iter().flat_map(|&s| begin[s]..begin[s + 1]).collect();
        Some(Self { begin, row_ptr, rows, val_ptr, fwd, parts, top, top_cols, split_node: SPLIT_NODE, updaters })
    }

    /// The fill-reducing order (factor position → original unknown).
    pub fn permutation(&self) -> &[usize] {
        &self.fwd
    }

    /// Share of the factor entries each thread's subtrees hold, and the ancestors' share (done by one thread).
    pub(crate) fn balance(&self) -> (Vec<f64>, f64) {
        let w = |s: &usize| (self.val_ptr[s + 1] - self.val_ptr[*s]) as f64;
        let total = *self.val_ptr.last().unwrap_or(&1) as f64;
        let parts = self.parts.iter().map(|p| p.iter().map(w).sum::<f64>() / total).collect();
        (parts, self.top.iter().map(w).sum::<f64>() / total)
    }

    /// v ← A⁻¹ v with A = P L D Lᵀ Pᵀ, the factor values `l` (faer's supernodal layout) in single precision.
    pub fn solve(&self, l: &[f32], v: &mut [f64]) {
        // On a pool thread the many joins below are cheap (the other worker is awake and steals).
        rayon::scope(|_| self.solve_on_pool(l, v));
    }

    fn solve_on_pool(&self, l: &[f32], v: &mut [f64]) {
        let mut x: Vec<f32> = self.fwd.iter().map(|&f| v[f] as f32).collect();
        // L y = P b, then D⁻¹: the subtrees in parallel, each on its own copy of x (a subtree writes only its own
        // unknowns and its ancestors'); the ancestors' updates are summed.
        let copies = self.on_parts(&x, |part, y| {
            let mut below = Vec::new();
            part.iter().for_each(|&s| self.forward(s, l, y, &mut below))
        });
        self.take_parts(&mut x, &copies);
        for &c in &self.top_cols {
            let o = x[c];
            x[c] = o + copies.iter().map(|y| y[c] - o).sum::<f32>();
        }
        self.top.iter().for_each(|&s| self.forward_split(s, l, &mut x));
        // Lᵀ z = y: the ancestors first, then the subtrees in parallel (each reads the ancestors' values).
        self.top.iter().rev().for_each(|&s| self.backward_split(s, l, &mut x));
        let copies = self.on_parts(&x, |part, y| {
            let mut below = Vec::new();
            part.iter().rev().for_each(|&s| self.backward(s, l, y, &mut below))
        });
        self.take_parts(&mut x, &copies);
        for (&f, &xi) in self.fwd.iter().zip(&x) {
            v[f] = f64::from(xi);
        }
    }

    /// Each part's own unknowns from the copy it worked on.
    fn take_parts(&self, x: &mut [f32], copies: &[Vec<f32>]) {
        for (part, y) in self.parts.iter().zip(copies) {
            for &s in part {
                let cols = self.begin[s]..self.begin[s + 1];
                x[cols.clone()].copy_from_slice(&y[cols]);
            }
        }
    }

    /// `work` on a copy of `x` for every part, the first on this thread and the others as tasks of rayon's pool.
    fn on_parts(&self, x: &[f32], work: impl Fn(&[usize], &mut Vec<f32>) + Sync) -> Vec<Vec<f32>> {
        let mut copies = vec![x.to_vec(); self.parts.len()];
        rayon::scope(|sc| {
            let (first, rest) = copies.split_first_mut().expect("at least one part");
            for (part, y) in self.parts[1..].iter().zip(rest) {
                let work = &work;
                sc.spawn(move |_| work(part, y));
            }
            work(&self.parts[0], first);
        });
        copies
    }

    /// The columns, the rows below and the block of supernode `s`.
    fn node<'a>(&'a self, s: usize, l: &'a [f32]) -> (usize, usize, &'a [usize], &'a [f32]) {
        let (c0, m) = (self.begin[s], self.begin[s + 1] - self.begin[s]);
        (c0, m, &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]], &l[self.val_ptr[s]..self.val_ptr[s + 1]])
    }

    /// [`Self::forward`] of one large supernode on two threads: in column blocks, the block's triangle by one
    /// thread, its update of the rows below split between two.
    fn forward_split(&self, s: usize, l: &[f32], x: &mut [f32]) {
        let (c0, m, pattern, block) = self.node(s, l);
        let nr = m + pattern.len();
        if m * nr < self.split_node {
            return self.forward(s, l, x, &mut Vec::new());
        }
        // The supernode's unknowns then its rows below, in the order of its block's rows.
        let mut v: Vec<f32> = x[c0..c0 + m].iter().chain(pattern.iter().map(|&r| &x[r])).copied().collect();
        for j0 in (0..m).step_by(SPLIT_BLOCK) {
            let j1 = (j0 + SPLIT_BLOCK).min(m);
            for j in j0..j1 {
                let (done, rest) = v.split_at_mut(j + 1);
                axpy(&mut rest[..j1 - j - 1], &block[j * nr + j + 1..j * nr + j1], done[j]);
            }
            let (head, tail) = v.split_at_mut(j1);
            let solved = &head[j0..j1];
            let half = tail.len() / 2;
            let (t0, t1) = tail.split_at_mut(half);
            let update = |t: &mut [f32], from: usize| {
                for (j, &xj) in (j0..j1).zip(solved) {
                    axpy(t, &block[j * nr + from..j * nr + from + t.len()], xj);
                }
            };
            rayon::join(|| update(t0, j1), || update(t1, j1 + half));
        }
        for j in 0..m {
            v[j] /= block[j * nr + j];
        }
        x[c0..c0 + m].copy_from_slice(&v[..m]);
        for (&r, &vi) in pattern.iter().zip(&v[m..]) {
            x[r] = vi;
        }
    }

    /// [`Self::backward`] of one large supernode on two threads: the products with the rows below split by
    /// columns, then the triangle in column blocks from the last, each block's products with the solved rows
    /// split, its own triangle by one thread.
    fn backward_split(&self, s: usize, l: &[f32], x: &mut [f32]) {
        let (c0, m, pattern, block) = self.node(s, l);
        let nr = m + pattern.len();
        if m * nr < self.split_node {
            return self.backward(s, l, x, &mut Vec::new());
        }
        let below: Vec<f32> = pattern.iter().map(|&r| x[r]).collect();
        let xs = &mut x[c0..c0 + m];
        let half = m / 2;
        let (x0, x1) = xs.split_at_mut(half);
        let rows_below = |xh: &mut [f32], first: usize| {
            for (k, xj) in xh.iter_mut().enumerate() {
                let j = first + k;
                *xj -= dot(&block[j * nr + m..(j + 1) * nr], &below);
            }
        };
        rayon::join(|| rows_below(x0, 0), || rows_below(x1, half));
        let starts: Vec<usize> = (0..m).step_by(SPLIT_BLOCK).collect();
        let mut partial = vec![0.0f32; SPLIT_BLOCK];
        for &j0 in starts.iter().rev() {
            let j1 = (j0 + SPLIT_BLOCK).min(m);
            let (head, solved) = xs.split_at_mut(j1);
            let half = (j1 - j0) / 2;
            let (p0, p1) = partial[..j1 - j0].split_at_mut(half);
            let products = |p: &mut [f32], first: usize| {
                for (k, pk) in p.iter_mut().enumerate() {
                    let j = first + k;
                    *pk = dot(&block[j * nr + j1..j * nr + m], solved);
                }
            };
            rayon::join(|| products(p0, j0), || products(p1, j0 + half));
            for j in (j0..j1).rev() {
                let (h, rest) = head.split_at_mut(j + 1);
                h[j] -= partial[j - j0] + dot(&block[j * nr + j + 1..j * nr + j1], &rest[..j1 - j - 1]);
            }
        }
    }

    /// Supernode `s` of L y = b, then y_s ← D_s⁻¹ y_s (y_s is final once its own block is solved).
    fn forward(&self, s: usize, l: &[f32], x: &mut [f32], below: &mut Vec<f32>) {
        let (c0, m, pattern, block) = self.node(s, l);
        let nr = m + pattern.len();
        // −L_bs y_s, added to the rows below once the block is solved.
        below.clear();
        below.resize(pattern.len(), 0.0);
        {
            let xs = &mut x[c0..c0 + m];
            for j in 0..m {
                let col = &block[j * nr..(j + 1) * nr];
                let (done, rest) = xs.split_at_mut(j + 1);
                let xj = done[j];
                axpy(rest, &col[j + 1..m], xj);
                axpy(below, &col[m..], xj);
            }
            for j in 0..m {
                xs[j] /= block[j * nr + j];
            }
        }
        for (&r, b) in pattern.iter().zip(below.iter()) {
            x[r] += b;
        }
    }

    /// Supernode `s` of Lᵀ z = y (its ancestors' z known).
    fn backward(&self, s: usize, l: &[f32], x: &mut [f32], below: &mut Vec<f32>) {
        let (c0, m, pattern, block) = self.node(s, l);
        let nr = m + pattern.len();
        below.clear();
        below.extend(pattern.iter().map(|&r| x[r]));
        let xs = &mut x[c0..c0 + m];
        // The rows below first, in ascending columns: memory read forwards streams about twice as fast as the
        // column-by-column descent the triangle needs.
        for (j, xj) in xs.iter_mut().enumerate() {
            *xj -= dot(&block[j * nr + m..(j + 1) * nr], below);
        }
        for j in (0..m).rev() {
            let (head, rest) = xs.split_at_mut(j + 1);
            head[j] -= dot(&block[j * nr + j + 1..j * nr + m], rest);
        }
    }
}

/// Stored block entries (columns × rows) from which a supernode among the ancestors is solved on two threads.
const SPLIT_NODE: usize = 200_000;

/// Columns per block of a supernode solved on two threads (each block costs two thread joins).
const SPLIT_BLOCK: usize = 128;

/// Expand the heaviest subtree into its children until the subtrees fill `threads` bins evenly, starting from the
/// tree's `roots`: the roots of the subtrees handed to the threads, the bin of each, and the expanded ancestors —
/// the split of least estimated time.
fn split(
    mut roots: Vec<usize>,
    weight: &[usize],
    subtree: &[usize],
    children: &[Vec<usize>],
    threads: usize,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut top = Vec::new();
    let mut serial = 0;
    let mut best = (usize::MAX, Vec::new(), Vec::new(), 0);
    for _ in 0..256 {
        let bins = lpt(&roots, subtree, threads);
        let mut load = vec![0; threads];
        bins.iter().zip(&roots).for_each(|(&b, &r)| load[b] += subtree[r]);
        let time = serial + load.iter().max().copied().unwrap_or(0);
        if time < best.0 {
            best = (time, roots.clone(), bins, top.len());
        }
        let Some(i) = (0..roots.len()).max_by_key(|&i| subtree[roots[i]]) else { break };
        let h = roots.swap_remove(i);
        top.push(h);
        // Counted in full although a large ancestor is solved on both threads: its column blocks synchronise
        // the threads twice per block, which leaves them near one thread's speed.
        serial += weight[h];
        roots.extend(&children[h]);
    }
    top.truncate(best.3);
    (best.1, best.2, top)
}

/// Longest-processing-time assignment of the subtrees under `roots` to `threads` bins: the bin of each root.
fn lpt(roots: &[usize], subtree: &[usize], threads: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..roots.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(subtree[roots[i]]));
    let mut load = vec![0; threads];
    let mut bin = vec![0; roots.len()];
    for i in order {
        let b = (0..threads).min_by_key(|&b| load[b]).unwrap_or(0);
        load[b] += subtree[roots[i]];
        bin[i] = b;
    }
    bin
}

/// y ← y − a x.
fn axpy(y: &mut [f32], a: &[f32], x: f32) {
    y.iter_mut().zip(a).for_each(|(yi, ai)| *yi -= ai * x);
}

/// a · b with eight partial sums (a single running sum would not vectorise).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
    use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
    use faer::{Par, Side};

    /// Lower triangle (CSC) of the 7-point Laplacian on a k×k×k grid plus 0.1 on the diagonal (positive
    /// definite), and b = A·1.
    fn grid(k: usize) -> (SymbolicSparseColMat<usize>, Vec<f64>, Vec<f64>) {
        let n = k * k * k;
        let id = |i: usize, j: usize, l: usize| i + k * (j + k * l);
        let (mut col_ptr, mut rows, mut vals) = (vec![0], Vec::new(), Vec::new());
        let mut b = vec![0.0; n];
        for l in 0..k {
            for j in 0..k {
                for i in 0..k {
                    let c = id(i, j, l);
                    let mut nb = 0.0;
                    let mut lower = Vec::new();
                    for (di, dj, dl) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        if i + di < k && j + dj < k && l + dl < k {
                            lower.push(id(i + di, j + dj, l + dl));
                        }
                    }
                    for (di, dj, dl) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        if i >= di && j >= dj && l >= dl {
                            nb += 1.0;
                        }
                    }
                    nb += lower.len() as f64;
                    rows.push(c);
                    vals.push(nb + 0.1);
                    for &r in &lower {
                        rows.push(r);
                        vals.push(-1.0);
                    }
                    col_ptr.push(rows.len());
                    // Row c of A·1: the diagonal minus one per neighbour.
                    b[c] = 0.1;
                }
            }
        }
        (SymbolicSparseColMat::new_checked(n, n, col_ptr, None, rows), vals, b)
    }

    /// faer's AMD-ordered supernodal LDLᵀ of the lower-triangle matrix (`pattern`, `vals`), on one thread.
    fn faer_factor(pattern: &SymbolicSparseColMat<usize>, vals: &[f64]) -> (SymbolicCholesky<usize>, Vec<f64>) {
        let sym =
            factorize_symbolic_cholesky(pattern.as_ref(), Side::Lower, SymmetricOrdering::Amd, Default::default())
                .unwrap();
        let req = sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default());
        let mut stack = MemBuffer::new(req);
        let mut l = vec![0.0; sym.len_val()];
        let mat = SparseColMatRef::<usize, f64>::new(pattern.as_ref(), vals);
        sym.factorize_numeric_ldlt::<f64>(
            &mut l,
            mat,
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut stack),
            Default::default(),
        )
        .expect("positive definite");
        (sym, l)
    }

    #[test]
    fn the_tree_split_solve_of_a_grid_laplacian_gives_its_solution_of_ones() {
        let (pattern, vals, b) = grid(18);
        let (sym, l) = faer_factor(&pattern, &vals);
        let tree = TreeSolve::new(&sym, 2).expect("a supernodal factor");
        let (shares, ancestors) = tree.balance();
        // Every entry is in exactly one thread's subtrees or among the ancestors; the threads share the work.
        assert!((shares.iter().sum::<f64>() + ancestors - 1.0).abs() < 1e-12);
        assert!(shares.iter().all(|&s| s > 0.25), "{shares:?} {ancestors}");
        let single: Vec<f32> = l.iter().map(|&v| v as f32).collect();
        // With the large-supernode kernels on every ancestor too (the test grid has none above SPLIT_NODE).
        let mut split = tree;
        for split_node in [SPLIT_NODE, 1] {
            split.split_node = split_node;
            let mut x = b.clone();
            split.solve(&single, &mut x);
            let worst = x.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-4, "split from {split_node} entries: worst |x − 1| = {worst}");
        }
    }

    #[test]
    fn the_tree_split_factorisation_equals_faers() {
        let (pattern, vals, b) = grid(18);
        let (sym, l) = faer_factor(&pattern, &vals);
        let tree = TreeSolve::new(&sym, 2).expect("a supernodal factor");
        assert!(tree.parts.iter().all(|p| !p.is_empty()) && !tree.top.is_empty());
        let a = crate::linalg::tree_factor::PermutedLower::new(pattern.as_ref(), &tree.fwd);
        let mut mine = vec![f64::NAN; l.len()];
        let mut stack = MemBuffer::new(tree.factor_req(Par::rayon(2)));
        tree.factor(&a, &vals, &mut mine, Par::rayon(2), MemStack::new(&mut stack)).expect("positive definite");
        let big = l.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = l.iter().zip(&mine).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-12 * big, "largest difference {worst:e} of {big:e}");
        // And the solve with it gives the grid's solution of ones.
        let single: Vec<f32> = mine.iter().map(|&v| v as f32).collect();
        let mut x = b.clone();
        tree.solve(&single, &mut x);
        assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-4));
    }
}
