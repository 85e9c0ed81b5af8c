//! Fill-reducing orders of a mesh's unknowns: a geometric nested dissection of the nodes and METIS's multilevel
//! one of their graph. Both are handed to the LDLᵀ's analysis as candidates ([`super::LdltAnalysis`]).

use super::LinalgError;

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
pub fn metis_order(adj: &[Vec<usize>], weights: &[usize]) -> Result<Vec<usize>, LinalgError> {
    use metis_sys as ms;
    let n = adj.len();
    if weights.len() != n {
        return Err(LinalgError::Weights { weights: weights.len(), vertices: n });
    }
    let nnz: usize = adj.iter().map(Vec::len).sum();
    if nnz == 0 {
        // METIS needs at least one edge; without any, every order fills nothing.
        return Ok((0..n).collect());
    }
    let idx = |v: usize| ms::idx_t::try_from(v).map_err(|_| LinalgError::GraphTooLarge);
    let mut xadj = Vec::with_capacity(n + 1);
    let mut adjncy = Vec::with_capacity(nnz);
    xadj.push(0);
    for (v, a) in adj.iter().enumerate() {
        for &w in a {
            // METIS reads out of bounds on a bad index and misbehaves on a one-sided edge: check first.
            if w >= n || w == v || !adj[w].contains(&v) {
                return Err(LinalgError::BadEdge { from: v, to: w });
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
        return Err(LinalgError::Metis(rc));
    }
    // METIS: row i of the permuted matrix is row perm[i] of the original (new position → old).
    perm.into_iter().map(|p| usize::try_from(p).map_err(|_| LinalgError::MetisIndex)).collect()
}
