//! The numeric supernodal LDLᵀ factorisation split over the threads along the elimination tree (the `tree-split`
//! feature).
//!
//! faer's supernodal LDLᵀ is left-looking over the supernodes one after another and uses threads only inside
//! each supernode's dense products, which on the many small supernodes of a nested-dissection order gain little.
//! The subtrees [`TreeSolve`] hands to different threads depend on nothing outside themselves, so here each
//! thread factorises its subtrees with one-thread kernels and the ancestors follow with faer's multi-threaded
//! dense kernels. Same algorithm, layout and values as faer's (to rounding): its solves and [`TreeSolve`]'s read
//! the result.
//!
//! No `unsafe`: the factor's value array is cut into one block per supernode, each thread owns the blocks of its
//! subtrees, and a supernode's block is taken out of its owner's table while it is computed, the blocks of its
//! descendants (all finished: [`TreeSolve::new`] only plans trees whose parents come after their children) read
//! from the table. A missing descendant block would be a bug in the plan and panics.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::solvers::LdltError;
use faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::SymbolicSparseColMatRef;
use faer::{Accum, MatMut, MatRef, Par};

use super::tree_solve::TreeSolve;
use super::LinalgError;

/// The lower triangle of P A Pᵀ by columns of the factor order: row and position in the caller's value array of
/// each entry, computed once per pattern.
pub(crate) struct PermutedLower {
    ptr: Vec<usize>,
    row: Vec<usize>,
    src: Vec<usize>,
}

impl PermutedLower {
    /// From the lower-triangle pattern `a` (original order) and the factor order `fwd` (position → original).
    pub fn new(a: SymbolicSparseColMatRef<'_, usize>, fwd: &[usize]) -> Self {
        let n = fwd.len();
        let mut inv = vec![0; n];
        fwd.iter().enumerate().for_each(|(i, &f)| inv[f] = i);
        let mut entries = Vec::with_capacity(a.row_idx().len());
        for c in 0..a.ncols() {
            for k in a.col_ptr()[c]..a.col_ptr()[c + 1] {
                let (i, j) = (inv[a.row_idx()[k]], inv[c]);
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

/// The factor's blocks by supernode, each present while its owner may read or write it.
type Blocks<'a> = Vec<Option<&'a mut [f64]>>;

/// A thread's work space: row positions within the current supernode, the dense update and its scaled factor.
struct Work {
    local: Vec<usize>,
    update: Vec<f64>,
    scaled: Vec<f64>,
}

impl Work {
    fn new(n: usize) -> Self {
        Work { local: vec![0; n], update: Vec::new(), scaled: Vec::new() }
    }
}

/// The block of finished supernode `d`.
fn finished<'b>(blocks: &'b [Option<&mut [f64]>], d: usize) -> &'b [f64] {
    blocks[d].as_deref().expect("a descendant supernode is factorised before its ancestors")
}

impl TreeSolve {
    /// Work space the ancestors' dense LDLᵀ needs from the caller's stack in [`TreeSolve::factor`].
    pub(crate) fn factor_req(&self, par: Par) -> StackReq {
        cholesky_in_place_scratch::<f64>(self.widest(&self.top), par, Default::default())
    }

    /// Columns of the widest of the supernodes `nodes`.
    fn widest(&self, nodes: &[usize]) -> usize {
        nodes.iter().map(|&s| self.begin[s + 1] - self.begin[s]).max().unwrap_or(1)
    }

    /// L D Lᵀ = P A Pᵀ into `l` (faer's supernodal layout; `values` are A's lower triangle as `a` maps them),
    /// the subtrees of each thread in parallel, then the ancestors with `par` in their dense kernels and `stack`
    /// (at least [`TreeSolve::factor_req`]); Err on a zero pivot.
    pub fn factor(
        &self,
        a: &PermutedLower,
        values: &[f64],
        l: &mut [f64],
        par: Par,
        stack: &mut MemStack,
    ) -> Result<(), LinalgError> {
        let n = self.fwd.len();
        let ns = self.begin.len() - 1;
        let mut blocks: Blocks<'_> = Vec::with_capacity(ns);
        let mut rest = l;
        for s in 0..ns {
            let (block, tail) = std::mem::take(&mut rest).split_at_mut(self.val_ptr[s + 1] - self.val_ptr[s]);
            blocks.push(Some(block));
            rest = tail;
        }
        // Each part owns the blocks of its subtrees.
        let mut owned: Vec<Blocks<'_>> = self.parts.iter().map(|_| (0..ns).map(|_| None).collect()).collect();
        for (own, part) in owned.iter_mut().zip(&self.parts) {
            for &s in part {
                own[s] = blocks[s].take();
            }
        }
        let run = |part: &[usize], own: &mut Blocks<'_>| -> Result<(), LinalgError> {
            let mut w = Work::new(n);
            let mut buf =
                MemBuffer::new(cholesky_in_place_scratch::<f64>(self.widest(part), Par::Seq, Default::default()));
            for &s in part {
                self.factor_node(s, a, values, own, &mut w, Par::Seq, MemStack::new(&mut buf))?;
            }
            Ok(())
        };
        let mut results = vec![Ok(()); self.parts.len()];
        rayon::scope(|sc| {
            let (first, others) = owned.split_first_mut().expect("at least one part");
            let (r0, rs) = results.split_first_mut().expect("at least one part");
            for ((part, own), r) in self.parts[1..].iter().zip(others).zip(rs) {
                let run = &run;
                sc.spawn(move |_| *r = run(part, own));
            }
            *r0 = run(&self.parts[0], first);
        });
        results.into_iter().collect::<Result<(), _>>()?;
        for own in owned {
            for (s, block) in own.into_iter().enumerate() {
                if block.is_some() {
                    blocks[s] = block;
                }
            }
        }
        let mut w = Work::new(n);
        for &s in &self.top {
            self.factor_node(s, a, values, &mut blocks, &mut w, par, stack)?;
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
        blocks: &[Option<&mut [f64]>],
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
            let ld = finished(blocks, d);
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
            let rows_d = MatRef::from_column_major_slice_with_stride(&ld[dm + start..], below, dm, dnr);
            let wmat = MatRef::from_column_major_slice_with_stride(&scaled[..], len, dm, len);
            let upd = MatMut::from_column_major_slice_with_stride_mut(&mut update[..below * len], below, len, below);
            let (upd_top, upd_bot) = upd.split_at_row_mut(len);
            let (rows_top, rows_bot) = rows_d.split_at_row(len);
            triangular::matmul(
                upd_top,
                BlockStructure::TriangularLower,
                Accum::Replace,
                rows_top,
                BlockStructure::Rectangular,
                wmat.transpose(),
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
            matmul(upd_bot, Accum::Replace, rows_bot, wmat.transpose(), 1.0, Par::Seq);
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
        blocks: &mut Blocks<'_>,
        w: &mut Work,
        par: Par,
        stack: &mut MemStack,
    ) -> Result<(), LinalgError> {
        let (c0, c1) = (self.begin[s], self.begin[s + 1]);
        let m = c1 - c0;
        let pattern = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
        let nr = m + pattern.len();
        pattern.iter().enumerate().for_each(|(i, &r)| w.local[r] = m + i);
        let ls = blocks[s].take().expect("each supernode is factorised once, by the owner of its block");
        ls.iter_mut().for_each(|v| *v = 0.0);
        for j in c0..c1 {
            let col = &mut ls[(j - c0) * nr..(j - c0 + 1) * nr];
            for k in a.ptr[j]..a.ptr[j + 1] {
                let i = a.row[k];
                col[if i < c1 { i - c0 } else { w.local[i] }] += values[a.src[k]];
            }
        }
        if par == Par::Seq || m < 64 {
            self.update(s, 0..m, ls, &w.local, &mut w.scaled, &mut w.update, blocks);
        } else {
            // The ancestors' updates (hundreds of small products on a large root separator) in two column ranges
            // of about equal work (column j receives the rows from j down).
            let q = pattern.len();
            let total: usize = (0..m).map(|j| m - j + q).sum();
            let mut acc = 0;
            let split = (0..m).find(|&j| {
                acc += m - j + q;
                2 * acc >= total
            });
            let split = split.unwrap_or(m / 2).max(1);
            let (left, right) = ls.split_at_mut(split * nr);
            let (local, shared) = (&w.local, &blocks[..]);
            rayon::join(
                || self.update(s, 0..split, left, local, &mut Vec::new(), &mut Vec::new(), shared),
                || self.update(s, split..m, right, local, &mut Vec::new(), &mut Vec::new(), shared),
            );
        }
        let block = MatMut::from_column_major_slice_with_stride_mut(&mut ls[..], nr, m, nr);
        let (mut top, mut bot) = block.split_at_row_mut(m);
        cholesky_in_place(top.rb_mut(), Default::default(), par, stack, Default::default())
            .map_err(|LdltError::ZeroPivot { index }| LinalgError::ZeroPivot(c0 + index))?;
        for j in 0..m {
            for i in 0..j {
                top[(i, j)] = 0.0;
            }
        }
        solve_unit_lower_triangular_in_place(top.rb(), bot.rb_mut().transpose_mut(), par);
        for j in 0..m {
            let d = 1.0 / top[(j, j)];
            for i in 0..pattern.len() {
                bot[(i, j)] *= d;
            }
        }
        blocks[s] = Some(ls);
        Ok(())
    }
}
