//! Frictionless penalty contact of slave nodes on master facets, and the active-set prediction of the slaves a
//! Newton step would close.

use super::{At, Contribution, Coupler};
use crate::fe::contact::{
    corner_normals, nearest, outside_across, outside_by, patch_gap_hd, patch_gap_value, plane_distance, plane_gap,
    ON_EDGE,
};
use crate::fe::error::FeError;
use crate::fe::model::FeModel;
use crate::fe::results::ContactResult;
use crate::fe::solver::assemble::free_rhs_of;
use crate::fe::solver::state::positions;
use crate::fe::solver::{Assembled, Prepared, State, System, NONE};
use crate::linalg::{LinalgError, SolveParams};

/// The model's contact pairs.
pub(in crate::fe::solver) struct Contacts;

impl Contribution for Contacts {
    fn couple(&self, prep: &Prepared, c: &mut Coupler) -> Result<(), FeError> {
        // A slave's tangent couples it with one facet's three nodes at a time, so each candidate facet is its
        // own group: one group of all candidates would couple their nodes with each other too, for nothing.
        for (pair, near) in prep.model.contacts.iter().zip(&prep.contact_near) {
            for (&(s, _), tris) in pair.slaves.iter().zip(near) {
                for &t in tris {
                    let [a, b, q] = pair.master[t];
                    c.nodes(&[s, a, b, q]);
                }
            }
        }
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        for (ci, c) in at.prep.model.contacts.iter().enumerate() {
            for k in 0..c.slaves.len() {
                if let Some(term) = contact_term(at.prep, at.sys, at.x, ci, k).filter(|t| t.gap < 0.0) {
                    add_contact(at.sys, at.x, &term, true, &mut a.r, &mut a.values);
                }
            }
        }
        Ok(0.0)
    }

    fn reaches(&self, model: &FeModel, nodes: &mut Vec<usize>) {
        for c in &model.contacts {
            nodes.extend(c.slaves.iter().map(|s| s.0));
            nodes.extend(c.master.iter().flatten());
        }
    }
}

/// Holds, for the increment about to start, each slave's master facet at the displacements `u` (the facet it
/// held in the last increment while it still projects onto it, else the one [`nearest`] chooses), and the
/// corner normals of the smoothed master surface.
///
/// The assembly uses the held facet only: a slave that crossed an edge between two Newton iterates made the
/// contact force jump with it, which stalled Newton on the finer disc meshes. Across increments the slave moves
/// on, and the smoothed surface keeps its gap as it does. A slave that starts on a master node (a fat node on
/// the bone's, at zero gap) is as near every facet round that node: choosing afresh at each increment moved
/// dozens of them between facets for nothing.
pub(in crate::fe::solver) fn hold_facets(prep: &Prepared, sys: &mut System, u: &[f64]) {
    if prep.model.contacts.is_empty() {
        return;
    }
    let x_start = positions(prep.model, u);
    let previous = std::mem::take(&mut sys.contact_facets);
    sys.contact_facets = prep
        .model
        .contacts
        .iter()
        .zip(&prep.contact_near)
        .enumerate()
        .map(|(ci, (c, near))| {
            let before = previous.get(ci);
            let held = |(k, (&(s, _), tris)): (usize, (&(usize, f64), &Vec<usize>))| {
                before
                    .and_then(|b| b.get(k).copied().flatten())
                    .filter(|&t| outside_by(&x_start, s, c.master[t]) <= ON_EDGE)
                    .or_else(|| nearest(&x_start, s, &c.master, tris))
            };
            c.slaves.iter().zip(near).enumerate().map(held).collect()
        })
        .collect();
    sys.contact_normals = prep.model.contacts.iter().map(|c| corner_normals(&x_start, &c.master)).collect();
    if log::log_enabled!(log::Level::Debug) {
        for (ci, c) in prep.model.contacts.iter().enumerate() {
            let (Some(old), Some(new)) = (previous.get(ci), sys.contact_facets.get(ci)) else { continue };
            let gap = |t: Option<usize>, s: usize| t.map(|t| surface_gap(prep, sys, &x_start, ci, t, s));
            let moved: Vec<(usize, f64)> = (0..c.slaves.len())
                .filter(|&k| old[k] != new[k])
                .map(|k| {
                    (k, (gap(new[k], c.slaves[k].0).unwrap_or(0.0) - gap(old[k], c.slaves[k].0).unwrap_or(0.0)).abs())
                })
                .collect();
            if let Some(&(k, d)) = moved.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
                log::debug!(
                    "contact {}: {} slave(s) moved on to another facet; largest gap change {d:.3e} at node {}",
                    c.name,
                    moved.len(),
                    prep.model.node_label(c.slaves[k].0)
                );
            }
        }
    }
}

/// How far a closed slave may slide beyond the facet it holds within one increment (in barycentric weight) before
/// the increment is cut back.
pub(in crate::fe::solver) const SLIDE_LIMIT: f64 = 0.25;

/// The closed slave (node index) that slid furthest beyond its held facet at displacements `u`, and how far (in
/// barycentric weight), if any slid beyond [`SLIDE_LIMIT`].
///
/// Within an increment a slave meets its held facet's patch, continued past the facet's edge; the further it
/// slides beyond, the more that continuation departs from the next patch, and the difference comes back as a
/// jump in the contact force when the next increment moves the slave on. (On flat facets a fat node sliding
/// 0.8 mm round the canal's lateral recess in one increment came back 0.34 mm deep in the bone.) A slide across
/// the master's rim (the end of the canal wall, the crack between two bones' walls) is not counted: no
/// neighbouring facet's patch is there to jump to, and no shorter increment shortens it.
pub(in crate::fe::solver) fn overslid(prep: &Prepared, sys: &System, u: &[f64]) -> Option<(usize, f64)> {
    if prep.model.contacts.is_empty() {
        return None;
    }
    let x = positions(prep.model, u);
    let mut worst: Option<(usize, f64)> = None;
    for (ci, c) in prep.model.contacts.iter().enumerate() {
        for k in 0..c.slaves.len() {
            let Some(t) = sys.contact_facets.get(ci).and_then(|f| f.get(k).copied().flatten()) else { continue };
            let s = c.slaves[k].0;
            let out = outside_across(&x, s, c.master[t], prep.contact_shared[ci][t]);
            if out > SLIDE_LIMIT && worst.is_none_or(|w| out > w.1) && surface_gap(prep, sys, &x, ci, t, s) < 0.0 {
                worst = Some((s, out));
            }
        }
    }
    worst
}

/// Each pair's closed slaves at positions `x`: their normal forces and tributary areas summed, as the assembly
/// sees them (the held facets and the smoothed surface of the increment).
pub(in crate::fe::solver) fn pair_results(prep: &Prepared, sys: &System, x: &[[f64; 3]]) -> Vec<ContactResult> {
    prep.model
        .contacts
        .iter()
        .enumerate()
        .map(|(ci, c)| {
            let mut r = ContactResult { name: c.name.clone(), normal_force: 0.0, area: 0.0, closed: 0 };
            for k in 0..c.slaves.len() {
                if let Some(term) = contact_term(prep, sys, x, ci, k).filter(|t| t.gap < 0.0) {
                    r.normal_force += term.ka * -term.gap;
                    r.area += c.slaves[k].1;
                    r.closed += 1;
                }
            }
            r
        })
        .collect()
}

/// Slave `s`'s gap from master triangle `t` of pair `ci` at positions `x`: from the smoothed surface once the
/// increment holds its corner normals, else from the triangle's plane.
fn surface_gap(prep: &Prepared, sys: &System, x: &[[f64; 3]], ci: usize, t: usize, s: usize) -> f64 {
    let tri = prep.model.contacts[ci].master[t];
    match sys.contact_normals.get(ci).and_then(|n| n.get(t)) {
        Some(corners) => patch_gap_value(x, s, tri, corners),
        None => plane_distance(x, s, tri).unwrap_or(f64::NAN),
    }
}

/// One slave's contact at an assembly.
struct Term {
    /// The slave and its facet's nodes.
    dofs: [usize; 4],
    /// Penalty stiffness times the slave's area.
    ka: f64,
    /// Signed gap (negative: closed).
    gap: f64,
    /// The facet (index into the pair's master triangles).
    facet: usize,
    /// The pair.
    pair: usize,
}

/// Slave `k` of contact pair `ci` at positions `x` (`None` without a facet).
fn contact_term(prep: &Prepared, sys: &System, x: &[[f64; 3]], ci: usize, k: usize) -> Option<Term> {
    let c = &prep.model.contacts[ci];
    let (s, area) = c.slaves[k];
    let held = sys.contact_facets.get(ci).and_then(|f| f.get(k).copied().flatten());
    let near = &prep.contact_near[ci][k];
    let tris = held.as_ref().map(std::slice::from_ref).unwrap_or(near);
    let t = nearest(x, s, &c.master, tris)?;
    let [a, b, q] = c.master[t];
    let gap = surface_gap(prep, sys, x, ci, t, s);
    gap.is_finite().then_some(Term { dofs: [s, a, b, q], ka: c.stiffness * area, gap, facet: t, pair: ci })
}

/// Adds a closed slave's penalty to the residual and the tangent: energy ½ k A g², g the signed distance to the
/// smoothed master surface (g < 0 closed), a frictionless normal force −k A g on the slave, and the tangent's
/// k A g ∇²g term (the surface's turning), which keeps Newton quadratic with the decks' soft penalties.
fn add_contact(sys: &System, x: &[[f64; 3]], term: &Term, turning: bool, r: &mut [f64], values: &mut [f64]) {
    let (dofs, ka) = (term.dofs, term.ka);
    let tri = [dofs[1], dofs[2], dofs[3]];
    let gap = match sys.contact_normals.get(term.pair).and_then(|n| n.get(term.facet)) {
        Some(corners) => patch_gap_hd(x, dofs[0], tri, corners),
        None => plane_gap(x, dofs[0], tri),
    };
    let gh = if turning { gap.v } else { 0.0 };
    for (p, &a) in dofs.iter().enumerate() {
        for i in 0..3 {
            let gi = gap.g[3 * p + i];
            r[3 * a + i] += ka * gap.v * gi;
            if sys.eq[3 * a + i] == NONE && sys.rig_map.is_empty() {
                continue;
            }
            for (q, &b) in dofs.iter().enumerate() {
                for j in 0..3 {
                    let v = ka * (gi * gap.g[3 * q + j] + gh * gap.h[3 * p + i][3 * q + j]);
                    sys.add(values, 3 * a + i, 3 * b + j, v);
                }
            }
        }
    }
}

/// Slaves open at positions `x0` (displacements `u`) that the full Newton correction `dx` would press into their
/// facet hard enough to matter (penalty force above `force`), skipping those in `skip`: the linearisation knew
/// nothing of their contact. Returns each one's pair, slave index and term.
fn predicted_closures(
    prep: &Prepared,
    sys: &System,
    (x0, u): (&[[f64; 3]], &[f64]),
    dx: &[f64],
    force: f64,
    skip: &[(usize, usize)],
) -> Vec<(usize, usize, Term)> {
    let m = prep.model;
    // The displacements only: condensed modes (not in `eq`) belong to internal nodes, which no contact uses.
    let u1: Vec<f64> = u.iter().zip(&sys.eq).map(|(&ug, &e)| if e == NONE { ug } else { ug + dx[e] }).collect();
    let x1 = positions(m, &u1);
    let mut out = Vec::new();
    for (ci, c) in m.contacts.iter().enumerate() {
        for k in (0..c.slaves.len()).filter(|&k| !skip.contains(&(ci, k))) {
            let (Some(t0), Some(t1)) = (contact_term(prep, sys, x0, ci, k), contact_term(prep, sys, &x1, ci, k)) else {
                continue;
            };
            if t0.gap >= 0.0 && t1.gap < 0.0 && t0.ka * -t1.gap > force {
                out.push((ci, k, t0));
            }
        }
    }
    out
}

/// Rounds of [`relinearise_closures`] per Newton iteration.
const CLOSURE_ROUNDS: usize = 2;

/// Active-set correction of a Newton step `rhs` solved at assembly `a` (tangent `values`): an open slave that the
/// step would press into its facet was linearised without its contact, so the step overshoots (a soft ligament
/// node moved 0.5 mm into the L4 side and the line search backtracked to 1/16 for three iterations running);
/// such slaves are linearised as closed (their penalty at the current, positive gap added to the residual and
/// the tangent) and the step is solved again, as a semismooth Newton method predicts the active set from the
/// step. Only slaves whose predicted penalty force exceeds the residual norm `rn` count. Returns how many slaves
/// were linearised as closed.
#[allow(clippy::too_many_arguments)]
pub(in crate::fe::solver) fn relinearise_closures(
    prep: &Prepared,
    sys: &mut System,
    st: &State,
    a: &Assembled,
    rn: f64,
    values: &mut [f64],
    rhs: &mut Vec<f64>,
    params: SolveParams,
) -> Result<usize, LinalgError> {
    let x = positions(prep.model, &st.u);
    let mut forced: Vec<(usize, usize)> = Vec::new();
    let mut r = a.r.clone();
    for _ in 0..CLOSURE_ROUNDS {
        let new = predicted_closures(prep, sys, (&x, &st.u), rhs, rn, &forced);
        if new.is_empty() {
            break;
        }
        for (ci, k, term) in &new {
            add_contact(sys, &x, term, false, &mut r, values);
            forced.push((*ci, *k));
        }
        log::debug!("    {} slave(s) linearised as closed", forced.len());
        // From the last correction: the changed tangent and residual differ from the old ones at a few slaves,
        // so the defect there is small and GMRES (if it solves) needs fewer iterations than from zero.
        let mut b = free_rhs_of(sys, &r, a);
        sys.pattern.solve_from(Some(values), &mut b, rhs, params)?;
        *rhs = b;
    }
    Ok(forced.len())
}
