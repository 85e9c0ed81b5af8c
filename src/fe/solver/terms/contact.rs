//! Frictionless penalty contact of slave nodes on master facets, and the active-set prediction of the slaves a
//! Newton step would close.

use super::{At, Contribution, Coupler};
use crate::fe::contact::{contact_point, nearest, plane_gap};
use crate::fe::error::FeError;
use crate::fe::model::FeModel;
use crate::fe::solver::assemble::free_rhs_of;
use crate::fe::solver::state::positions;
use crate::fe::solver::{Assembled, Prepared, State, System, NONE};
use crate::linalg::{LinalgError, SolveParams};

/// The model's contact pairs.
pub(in crate::fe::solver) struct Contacts;

impl Contribution for Contacts {
    fn couple(&self, prep: &Prepared, c: &mut Coupler) -> Result<(), FeError> {
        for (pair, near) in prep.model.contacts.iter().zip(&prep.contact_near) {
            for (&(s, _), tris) in pair.slaves.iter().zip(near) {
                let mut nodes: Vec<usize> = tris.iter().flat_map(|&t| pair.master[t]).collect();
                nodes.push(s);
                nodes.sort_unstable();
                nodes.dedup();
                c.nodes(&nodes);
            }
        }
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        for (ci, c) in at.prep.model.contacts.iter().enumerate() {
            for k in 0..c.slaves.len() {
                if let Some((dofs, ka, _)) = contact_term(at.prep, at.sys, at.x, ci, k).filter(|t| t.2 < 0.0) {
                    add_contact(at.sys, at.x, dofs, ka, true, &mut a.r, &mut a.values);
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

/// Holds, for the increment about to start, each slave's nearest master facet at the displacements `u`.
pub(in crate::fe::solver) fn hold_facets(prep: &Prepared, sys: &mut System, u: &[f64]) {
    if prep.model.contacts.is_empty() {
        return;
    }
    let x_start = positions(prep.model, u);
    sys.contact_facets = prep
        .model
        .contacts
        .iter()
        .zip(&prep.contact_near)
        .map(|(c, near)| {
            let held = |(&(s, _), tris): (&(usize, f64), &Vec<usize>)| nearest(&x_start, s, &c.master, tris);
            c.slaves.iter().zip(near).map(held).collect()
        })
        .collect();
}

/// Slave `k` of contact pair `ci` at positions `x`: its node and the held facet's nodes, k·A, and the signed
/// distance from the facet's plane (`None` without a facet).
fn contact_term(prep: &Prepared, sys: &System, x: &[[f64; 3]], ci: usize, k: usize) -> Option<([usize; 4], f64, f64)> {
    let c = &prep.model.contacts[ci];
    let (s, area) = c.slaves[k];
    let held = sys.contact_facets.get(ci).and_then(|f| f.get(k).copied().flatten());
    let near = &prep.contact_near[ci][k];
    let tris = held.as_ref().map(std::slice::from_ref).unwrap_or(near);
    let (nodes, g) = contact_point(x, s, &c.master, tris)?;
    Some(([s, nodes[0], nodes[1], nodes[2]], c.stiffness * area, g))
}

/// Adds a closed slave's penalty to the residual and the tangent: energy ½ k A g², g = (x_s − x_a)·n the signed
/// distance to the facet's plane (g < 0 closed), a frictionless normal force −k A g on the slave, and the
/// tangent's k A g ∇²g term (the facet's turning), which keeps Newton quadratic with the decks' soft penalties.
fn add_contact(
    sys: &System,
    x: &[[f64; 3]],
    dofs: [usize; 4],
    ka: f64,
    turning: bool,
    r: &mut [f64],
    values: &mut [f64],
) {
    let gap = plane_gap(x, dofs[0], [dofs[1], dofs[2], dofs[3]]);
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
/// nothing of their contact. Returns each one's pair, slave index, nodes and k·A.
fn predicted_closures(
    prep: &Prepared,
    sys: &System,
    (x0, u): (&[[f64; 3]], &[f64]),
    dx: &[f64],
    force: f64,
    skip: &[(usize, usize)],
) -> Vec<(usize, usize, [usize; 4], f64)> {
    let m = prep.model;
    // The displacements only: condensed modes (not in `eq`) belong to internal nodes, which no contact uses.
    let u1: Vec<f64> = u.iter().zip(&sys.eq).map(|(&ug, &e)| if e == NONE { ug } else { ug + dx[e] }).collect();
    let x1 = positions(m, &u1);
    let mut out = Vec::new();
    for (ci, c) in m.contacts.iter().enumerate() {
        for k in (0..c.slaves.len()).filter(|&k| !skip.contains(&(ci, k))) {
            let (Some((dofs, ka, g0)), Some((_, _, g1))) =
                (contact_term(prep, sys, x0, ci, k), contact_term(prep, sys, &x1, ci, k))
            else {
                continue;
            };
            if g0 >= 0.0 && g1 < 0.0 && ka * -g1 > force {
                out.push((ci, k, dofs, ka));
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
/// step. Only slaves whose predicted penalty force exceeds the residual norm `rn` count.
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
) -> Result<(), LinalgError> {
    let x = positions(prep.model, &st.u);
    let mut forced: Vec<(usize, usize)> = Vec::new();
    let mut r = a.r.clone();
    for _ in 0..CLOSURE_ROUNDS {
        let new = predicted_closures(prep, sys, (&x, &st.u), rhs, rn, &forced);
        if new.is_empty() {
            break;
        }
        for &(ci, k, dofs, ka) in &new {
            add_contact(sys, &x, dofs, ka, false, &mut r, values);
            forced.push((ci, k));
        }
        log::debug!("    {} slave(s) linearised as closed", forced.len());
        // From the last correction: the changed tangent and residual differ from the old ones at a few slaves,
        // so the defect there is small and GMRES (if it solves) needs fewer iterations than from zero.
        let mut b = free_rhs_of(sys, &r, a);
        sys.pattern.solve_from(Some(values), &mut b, rhs, params)?;
        *rhs = b;
    }
    Ok(())
}
