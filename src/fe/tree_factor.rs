//! The numeric supernodal LDLᵀ factorisation split over the threads along the elimination tree.
//!
//! faer 0.19's supernodal LDLᵀ is left-looking over the supernodes one after another and uses threads only
//! inside each supernode's dense products, which on the many small supernodes of a nested-dissection order gain
//! little (two threads factorised the refine-4 disc 1.3× faster than one). The subtrees [`TreeSolve`] hands to
//! different threads depend on nothing outside themselves, so here each thread factorises its subtrees with
//! one-thread kernels and the ancestors follow with faer's two-thread dense kernels. Same algorithm, layout
//! and values as faer's (to rounding): its solves and [`TreeSolve`]'s read the result.

use faer::dyn_stack::{GlobalPodBuffer, PodStack, SizeOverflow, StackReq};
use faer::linalg::cholesky::ldlt_diagonal::compute::{raw_cholesky_in_place, raw_cholesky_in_place_req};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place;
use faer::mat::{from_column_major_slice_with_stride, from_column_major_slice_with_stride_mut};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::SymbolicSparseColMat;
use faer::Parallelism;

use super::tree_solve::TreeSolve;

/// The lower triangle of P A Pᵀ by columns of the factor order: row and position in the caller's value array of
/// each entry, computed once per pattern.
pub struct PermutedLower {
    ptr: Vec<usize>,
    row: Vec<usize>,
    src: Vec<usize>,
}

impl PermutedLower {
    /// From the lower-triangle pattern `a` (original order) and the factor order `fwd` (position → original).
    pub fn new(a: &SymbolicSparseColMat<usize>, fwd: &[usize]) -> Self {
        let n = fwd.len();
        let mut inv = vec![0; n];
        fwd.iter().enumerate().for_each(|(i, &f)| inv[f] = i);
        let mut entries = Vec::with_capacity(a.row_indices().len());
        for c in 0..a.ncols() {
            for k in a.col_ptrs()[c]..a.col_ptrs()[c + 1] {
                let (i, j) = (inv[a.row_indices()[k]], inv[c]);
                entries.push((i.min(j), i.max(j), k));
            }
        }
        entries.sort_unstable();
        let mut ptr = vec![0; n + 1];
        entries.iter().for_each(|e| ptr[e.0 + 1] += 1);
        (0..n).for_each(|c| ptr[c + 1] += ptr[c]);
        Self { ptr, row: entries.iter().map(|e| e.1).collect(), src: entries.iter().map(|e| e.2).collect() }
    }
}

/// The factor value array, shared by the threads: each writes only the blocks of its own supernodes and reads
/// only those of their descendants, which the same thread (or, for the ancestors, the join before) finished.
struct Shared(*mut f64);
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// A thread's work space: row positions within the current supernode, the dense update and its scaled factor.
struct Work {
    local: Vec<usize>,
    update: Vec<f64>,
    scaled: Vec<f64>,
}

impl TreeSolve {
    /// Work space the ancestors' dense LDLᵀ needs from the caller's stack in [`TreeSolve::factor`].
    pub fn factor_req(&self, par: Parallelism) -> Result<StackReq, SizeOverflow> {
        raw_cholesky_in_place_req::<f64>(self.widest(&self.top), par, Default::default())
    }

    /// Columns of the widest of the supernodes `nodes`.
    fn widest(&self, nodes: &[usize]) -> usize {
        nodes.iter().map(|&s| self.begin[s + 1] - self.begin[s]).max().unwrap_or(1)
    }

    /// L D Lᵀ = P A Pᵀ into `l` (faer's supernodal layout; `values` are A's lower triangle as `a` maps them),
    /// the subtrees of each thread in parallel, then the ancestors with `par` in their dense kernels and `stack`
    /// (at least [`TreeSolve::factor_req`]).
    pub fn factor(
        &self,
        a: &PermutedLower,
        values: &[f64],
        l: &mut [f64],
        par: Parallelism,
        stack: PodStack<'_>,
    ) -> Result<(), String> {
        let n = self.fwd.len();
        let reqs = self
            .parts
            .iter()
            .map(|p| raw_cholesky_in_place_req::<f64>(self.widest(p), Parallelism::None, Default::default()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("{e:?}"))?;
        let shared = Shared(l.as_mut_ptr());
        let shared = &shared;
        let run = |part: &[usize], req: StackReq| {
            let mut w = Work { local: vec![0; n], update: Vec::new(), scaled: Vec::new() };
            let mut buf = GlobalPodBuffer::new(req);
            for &s in part {
                self.factor_node(s, a, values, shared, &mut w, Parallelism::None, PodStack::new(&mut buf));
            }
        };
        rayon::scope(|sc| {
            for (part, &req) in self.parts.iter().zip(&reqs).skip(1) {
                let run = &run;
                sc.spawn(move |_| run(part, req));
            }
            run(&self.parts[0], reqs[0]);
        });
        let mut w = Work { local: vec![0; n], update: Vec::new(), scaled: Vec::new() };
        let mut stack = stack;
        for &s in &self.top {
            self.factor_node(s, a, values, shared, &mut w, par, stack.rb_mut());
        }
        Ok(())
    }

    /// Subtract from the columns `cols` of supernode `s` (held in `ls`, from column `cols.start`) the updates of
    /// the descendants whose rows reach them: L_d,rows L_d,colsᵀ D_d.
    #[allow(clippy::too_many_arguments)]
    fn update(
        &self,
        s: usize,
        cols: std::ops::Range<usize>,
        ls: &mut [f64],
        local: &[usize],
        scaled: &mut Vec<f64>,
        update: &mut Vec<f64>,
        l: &Shared,
    ) {
        let c0 = self.begin[s];
        let nr = self.begin[s + 1] - c0 + self.row_ptr[s + 1] - self.row_ptr[s];
        let (lo, hi) = (c0 + cols.start, c0 + cols.end);
        let m = self.begin[s + 1] - c0;
        for &d in &self.updaters[s] {
            let dp = &self.rows[self.row_ptr[d]..self.row_ptr[d + 1]];
            let dm = self.begin[d + 1] - self.begin[d];
            let dnr = dm + dp.len();
            let start = dp.partition_point(|&r| r < lo);
            let len = dp[start..].partition_point(|&r| r < hi);
            if len == 0 {
                continue;
            }
            // SAFETY: d is a descendant of s, finished before s (see `Shared`).
            let ld = unsafe {
                std::slice::from_raw_parts(
                    l.0.add(self.val_ptr[d]) as *const f64,
                    self.val_ptr[d + 1] - self.val_ptr[d],
                )
            };
            // Rows of d from the first of these columns down; W = L_d,cols D_d (len × dm); the update is
            // L_d,rows Wᵀ (below × len), of which the part above each column's diagonal is not needed.
            let below = dnr - dm - start;
            scaled.clear();
            for jc in 0..dm {
                let dj = ld[jc * dnr + jc];
                scaled.extend(ld[jc * dnr + dm + start..jc * dnr + dm + start + len].iter().map(|v| v * dj));
            }
            // Overwritten by the products (the part above the diagonal is never read).
            if update.len() < below * len {
                update.resize(below * len, 0.0);
            }
            let rows_d = from_column_major_slice_with_stride::<f64>(&ld[dm + start..], below, dm, dnr);
            let wmat = from_column_major_slice_with_stride::<f64>(scaled, len, dm, len);
            let upd = from_column_major_slice_with_stride_mut::<f64>(&mut update[..below * len], below, len, below);
            let (mut upd_top, upd_bot) = upd.split_at_row_mut(len);
            let (rows_top, rows_bot) = rows_d.split_at_row(len);
            triangular::matmul(
                upd_top.rb_mut(),
                BlockStructure::TriangularLower,
                rows_top,
                BlockStructure::Rectangular,
                wmat.transpose(),
                BlockStructure::Rectangular,
                None,
                1.0,
                Parallelism::None,
            );
            matmul(upd_bot, rows_bot, wmat.transpose(), None, 1.0, Parallelism::None);
            for jj in 0..len {
                let col = &mut ls[(dp[start + jj] - lo) * nr..];
                let u = &update[jj * below..(jj + 1) * below];
                for ii in jj..below {
                    let r = dp[start + ii];
                    col[if r < c0 + m { r - c0 } else { local[r] }] -= u[ii];
                }
            }
        }
    }

    /// Supernode `s`: its columns of A, minus the updates of the descendants whose rows reach them, then the
    /// dense LDLᵀ of its diagonal block and the rows below solved against it.
    #[allow(clippy::too_many_arguments)]
    fn factor_node(
        &self,
        s: usize,
        a: &PermutedLower,
        values: &[f64],
        l: &Shared,
        w: &mut Work,
        par: Parallelism,
        stack: PodStack<'_>,
    ) {
        let (c0, c1) = (self.begin[s], self.begin[s + 1]);
        let m = c1 - c0;
        let pattern = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
        let nr = m + pattern.len();
        pattern.iter().enumerate().for_each(|(i, &r)| w.local[r] = m + i);
        // SAFETY: the block of s is written by this call only (see `Shared`).
        let ls =
            unsafe { std::slice::from_raw_parts_mut(l.0.add(self.val_ptr[s]), self.val_ptr[s + 1] - self.val_ptr[s]) };
        ls.iter_mut().for_each(|v| *v = 0.0);
        for j in c0..c1 {
            let col = &mut ls[(j - c0) * nr..(j - c0 + 1) * nr];
            for k in a.ptr[j]..a.ptr[j + 1] {
                let i = a.row[k];
                col[if i < c1 { i - c0 } else { w.local[i] }] += values[a.src[k]];
            }
        }
        if par == Parallelism::None || m < 64 {
            self.update(s, 0..m, ls, &w.local, &mut w.scaled, &mut w.update, l);
        } else {
            // The ancestors' updates (hundreds of small products on the refine-4 disc's root separator) in two
            // column ranges of about equal work (column j receives the rows from j down).
            let q = pattern.len();
            let total: usize = (0..m).map(|j| m - j + q).sum();
            let mut acc = 0;
            let split = (0..m).find(|&j| {
                acc += m - j + q;
                2 * acc >= total
            });
            let split = split.unwrap_or(m / 2).max(1);
            let (left, right) = ls.split_at_mut(split * nr);
            let local = &w.local;
            rayon::join(
                || self.update(s, 0..split, left, local, &mut Vec::new(), &mut Vec::new(), l),
                || self.update(s, split..m, right, local, &mut Vec::new(), &mut Vec::new(), l),
            );
        }
        let block = from_column_major_slice_with_stride_mut::<f64>(ls, nr, m, nr);
        let (mut top, mut bot) = block.split_at_row_mut(m);
        raw_cholesky_in_place(top.rb_mut(), Default::default(), par, stack, Default::default());
        for j in 0..m {
            for i in 0..j {
                top.write(i, j, 0.0);
            }
        }
        solve_unit_lower_triangular_in_place(top.rb(), bot.rb_mut().transpose_mut(), par);
        for j in 0..m {
            let d = 1.0 / top.read(j, j);
            for i in 0..pattern.len() {
                bot.write(i, j, bot.read(i, j) * d);
            }
        }
    }
}
