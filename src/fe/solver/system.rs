//! Equation numbering, sparsity pattern and fill-reducing ordering of one step's system.

use super::terms::{Coupler, TERMS};
use super::{targets_of, Drivers, LoadKey, Ordering, Prepared, SolverOptions, System, AUTO_FACTOR_THREADS_DOFS, NONE};
use crate::fe::error::FeError;
use crate::fe::model::{Dof, Prescribed};
use crate::linalg::Pattern;
use std::collections::BTreeMap;
use std::sync::Mutex;

/// Numbers the unknowns of a step with drivers `d` and builds its sparsity pattern from the terms.
pub(super) fn system(
    prep: &Prepared,
    d: &Drivers,
    _active: &BTreeMap<Dof, Prescribed>,
    threads: usize,
    opts: &SolverOptions,
) -> Result<System, FeError> {
    let (factor_threads, ordering) = (opts.factor_threads, opts.ordering);
    let m = prep.model;
    let nn = m.nodes.len();
    let mut fixed = vec![false; 3 * nn];
    for (n, &b) in prep.rigid_of.iter().enumerate() {
        if b != NONE {
            fixed[3 * n..3 * n + 3].iter_mut().for_each(|f| *f = true);
        }
    }
    for (dof, _, _) in &d.prescribed {
        if let Dof::Node { node, dir } = dof {
            fixed[3 * node + dir] = true;
        }
    }
    // Condensed modes are eliminated inside their element: not global unknowns.
    prep.mode_dofs.iter().for_each(|&g| fixed[g] = true);
    let mut eq = vec![NONE; 3 * nn];
    let mut n_free = 0;
    for (g, f) in fixed.iter().enumerate() {
        if !f {
            eq[g] = n_free;
            n_free += 1;
        }
    }
    // Loaded rigid directions follow the node DOFs: they are stiffness unknowns like them, not multipliers.
    let n_node_free = n_free;
    let mut rig_eq = Vec::new();
    let mut rig_map: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut rig_slaves = Vec::new();
    for (key, _, _) in &d.loads {
        if let LoadKey::Rigid(k) = *key {
            if rig_map.is_empty() {
                rig_map = vec![Vec::new(); 3 * nn];
            }
            let (b, dir) = prep.free_dirs[k];
            let mut list = Vec::new();
            for &node in &m.rigid_bodies[b].nodes {
                for (i, &c) in dir.iter().enumerate().filter(|(_, c)| **c != 0.0) {
                    rig_map[3 * node + i].push((n_free, c));
                    list.push((3 * node + i, c));
                }
            }
            rig_eq.push((k, n_free));
            rig_slaves.push(list);
            n_free += 1;
        }
    }
    let mut p_eq = vec![NONE; m.cavities.len()];
    let mut n = n_free;
    for (c, v) in d.vol_ctrl.iter().enumerate() {
        if v.is_some() {
            p_eq[c] = n;
            n += 1;
        }
    }
    let mut coupler = Coupler::new(&eq, &rig_map, &p_eq, n);
    for term in TERMS {
        term.couple(prep, &mut coupler)?;
    }
    let mut cols = coupler.cols;
    for (i, c) in cols.iter_mut().enumerate() {
        if c.is_empty() {
            c.push(i);
        }
    }
    // Node graph of K_ff from the pattern itself (elements, ties, contacts, cavity and pressure faces alike):
    // the orderings work on mesh nodes (3× fewer vertices than unknowns) and are expanded to the free DOFs.
    let auto_large = ordering == Ordering::Auto && m.elements.len() >= 500;
    let use_nd = ordering == Ordering::NestedDissection || auto_large;
    let use_metis = ordering == Ordering::Metis || auto_large;
    let adj = if use_nd || use_metis {
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nn];
        let mut node_of = vec![NONE; n_node_free];
        for (g, &e) in eq.iter().enumerate() {
            if e != NONE {
                node_of[e] = g / 3;
            }
        }
        for (c, rows) in cols.iter().enumerate().take(n_node_free) {
            for &r in rows.iter().filter(|&&r| r < n_node_free) {
                let (a, b) = (node_of[r], node_of[c]);
                if a != b {
                    adj[a].push(b);
                    adj[b].push(a);
                }
            }
        }
        for a in adj.iter_mut() {
            a.sort_unstable();
            a.dedup();
        }
        adj
    } else {
        Vec::new()
    };
    let mut pattern = Pattern::new(n, n_free, cols)?;
    // Auto (0): a second factorisation thread pays off only on large factors (docs/benchmarks.md, the refine-4
    // disc); on small ones rayon's start-up and spinning cost more than it gains.
    let cores = std::thread::available_parallelism().map(|c| c.get()).unwrap_or(1);
    let ft = if factor_threads == 0 && n_free >= AUTO_FACTOR_THREADS_DOFS { cores.min(2) } else { factor_threads };
    pattern.set_threads(ft);
    pattern.set_krylov(opts.krylov_min_dofs > 0 && n_free >= opts.krylov_min_dofs);
    // GMRES's back-substitutions are memory bound and a second thread nearly doubles the bandwidth (16.5 against
    // 9.4 GB/s here), whatever the factorisation uses; `factor_threads: 1` keeps everything sequential.
    pattern.set_solve_threads(if factor_threads == 1 { 1 } else { cores.min(2) });
    // The loaded rigid directions couple with whole endplates: ordered last, like dense rows.
    let expand = |order: &[usize]| -> Vec<usize> {
        let mut v: Vec<usize> = order
            .iter()
            .flat_map(|&a| (0..3).map(move |i| 3 * a + i))
            .map(|g| eq[g])
            .filter(|&e| e < n_node_free)
            .collect();
        v.extend(n_node_free..n_free);
        v
    };
    let mut candidates = Vec::new();
    if use_metis {
        // Only the nodes with free DOFs are unknowns; their free DOF count weighs the separators.
        let free: Vec<usize> = (0..nn).filter(|&a| (0..3).any(|i| eq[3 * a + i] != NONE)).collect();
        let mut local = vec![NONE; nn];
        for (k, &a) in free.iter().enumerate() {
            local[a] = k;
        }
        let sub: Vec<Vec<usize>> = free.iter().map(|&a| adj[a].iter().map(|&b| local[b]).collect()).collect();
        let w: Vec<usize> = free.iter().map(|&a| (0..3).filter(|&i| eq[3 * a + i] != NONE).count()).collect();
        match crate::linalg::metis_order(&sub, &w) {
            Ok(order) => candidates.push(("metis", expand(&order.iter().map(|&k| free[k]).collect::<Vec<_>>()))),
            // Auto still has nested dissection and AMD to fall back on.
            Err(e) if ordering == Ordering::Auto => {
                log::debug!(target: "kdfem::profile", "METIS ordering skipped: {e}");
            }
            Err(e) => return Err(FeError::Model(format!("METIS ordering: {e}"))),
        }
    }
    if use_nd {
        candidates.push(("nd", expand(&crate::linalg::nested_dissection(&m.nodes, &adj))));
    }
    if !candidates.is_empty() {
        pattern
            .set_orderings(candidates, ordering == Ordering::Auto)
            .map_err(|e| FeError::Model(format!("fill-reducing ordering: {e}")))?;
    }
    let slots = m
        .elements
        .iter()
        .map(|e| {
            let dofs: Vec<usize> = e.nodes.iter().flat_map(|&a| (0..3).map(move |i| 3 * a + i)).collect();
            let mut s = Vec::with_capacity(dofs.len() * dofs.len());
            for &gr in &dofs {
                for &gc in &dofs {
                    let (r, c) = (eq[gr], eq[gc]);
                    s.push(if r == NONE || c == NONE { NONE } else { pattern.slot(r, c).unwrap_or(NONE) });
                }
            }
            s
        })
        .collect();
    let extra = if rig_map.is_empty() {
        Vec::new()
    } else {
        m.elements
            .iter()
            .map(|e| {
                let dofs: Vec<usize> = e.nodes.iter().flat_map(|&a| (0..3).map(move |i| 3 * a + i)).collect();
                let mut out = Vec::new();
                if dofs.iter().all(|&g| rig_map[g].is_empty()) {
                    return out;
                }
                let with = |g: usize| -> Vec<(usize, f64)> {
                    let mut v = Vec::new();
                    targets_of(&eq, &rig_map, g, |e, c| v.push((e, c)));
                    v
                };
                for (i, &gr) in dofs.iter().enumerate() {
                    for (j, &gc) in dofs.iter().enumerate() {
                        if rig_map[gr].is_empty() && rig_map[gc].is_empty() {
                            continue;
                        }
                        for (r, cr) in with(gr) {
                            for (c, cc) in with(gc) {
                                if let Some(sl) = pattern.slot(r, c) {
                                    out.push((i as u32, j as u32, cr * cc, sl));
                                }
                            }
                        }
                    }
                }
                out
            })
            .collect()
    };
    // A second thread only pays off once the element loop outweighs its start-up and the buffer reduction.
    let threads = if m.elements.len() >= 500 { threads } else { 1 };
    Ok(System {
        eq,
        p_eq,
        pattern,
        slots,
        threads,
        pool: Mutex::new(Vec::new()),
        assembly: Mutex::new((0, 0.0)),
        contact_facets: Vec::new(),
        contact_normals: Vec::new(),
        damping: Default::default(),
        rig_eq,
        rig_map,
        rig_slaves,
        extra,
    })
}
