//! The fixed data of a model prepared for solving: element precomputations, rigid-body membership, contact
//! search lists, condensable elements and the rigid directions concentrated loads free.

use super::terms::TERMS;
use super::{Prepared, SolverOptions, NONE};
use crate::fe::cavity;
use crate::fe::contact::closest_on_triangle;
use crate::fe::element::{self, ElementKind};
use crate::fe::error::FeError;
use crate::fe::model::{Dof, FeModel, LoadTarget, ThermalRule};

/// Checks `model`'s indices and precomputes what every assembly reuses.
pub(super) fn prepare<'a>(model: &'a FeModel, opts: &SolverOptions) -> Result<Prepared<'a>, FeError> {
    let nn = model.nodes.len();
    let bad = |m: String| FeError::Model(m);
    let mut pre = Vec::with_capacity(model.elements.len());
    let mut size = 0.0;
    for e in &model.elements {
        if e.nodes.len() != e.kind.nodes() {
            return Err(bad(format!(
                "element {}: {:?} needs {} nodes, has {}",
                e.label,
                e.kind,
                e.kind.nodes(),
                e.nodes.len()
            )));
        }
        if e.material >= model.materials.len() {
            return Err(bad(format!("element {}: material index {} out of range", e.label, e.material)));
        }
        let mut x0 = Vec::with_capacity(e.nodes.len());
        for &n in &e.nodes {
            x0.push(
                *model.nodes.get(n).ok_or_else(|| bad(format!("element {}: node index {n} out of range", e.label)))?,
            );
        }
        let p = element::precompute(e.kind, &x0).ok_or_else(|| {
            bad(format!("element {}: inverted or degenerate in the reference configuration", e.label))
        })?;
        size += p.v0.cbrt();
        pre.push(p);
    }
    let mut rigid_of = vec![NONE; nn];
    for (b, body) in model.rigid_bodies.iter().enumerate() {
        for &n in &body.nodes {
            let slot =
                rigid_of.get_mut(n).ok_or_else(|| bad(format!("rigid body {}: node {n} out of range", body.name)))?;
            if *slot != NONE && *slot != b {
                return Err(bad(format!("node {} belongs to two rigid bodies", model.node_label(n))));
            }
            *slot = b;
        }
    }
    for c in &model.cavities {
        if c.faces.iter().flatten().any(|&n| n >= nn) {
            return Err(bad(format!("cavity {}: node index out of range", c.name)));
        }
    }
    for t in &model.ties {
        if t.slave >= nn || t.masters.iter().any(|m| m.0 >= nn) {
            return Err(bad("tie: node index out of range".into()));
        }
    }
    let mean_size = if model.elements.is_empty() { 1.0 } else { size / model.elements.len() as f64 };
    let mu_max = model.materials.iter().map(|m| m.shear_modulus().abs()).fold(0.0, f64::max).max(1e-12);
    let tie_k = if opts.tie_penalty > 0.0 { opts.tie_penalty } else { 1e3 * mu_max * mean_size };
    let v_ref = model.cavities.iter().map(|c| cavity::volume(&model.nodes, &c.faces)).collect();
    let f_floor = 1e-12 * mu_max * mean_size * mean_size * (nn.max(1) as f64).sqrt();
    let unsymmetric = model.thermal_rule == ThermalRule::Ccx && model.expansion.iter().any(|a| *a != 0.0);
    let mut contact_near = Vec::with_capacity(model.contacts.len());
    for c in &model.contacts {
        if c.slaves.iter().any(|s| s.0 >= nn) || c.master.iter().flatten().any(|&n| n >= nn) {
            return Err(bad(format!("contact {}: node index out of range", c.name)));
        }
        // A slave can only meet master faces within a few element sizes of where it starts (the motions
        // here are a few mm); the sparsity pattern couples it with those faces' nodes.
        let reach = 3.0 * mean_size;
        let near = c
            .slaves
            .iter()
            .map(|&(s, _)| {
                let p = &model.nodes[s];
                (0..c.master.len())
                    .filter(|&t| {
                        let [a, b, q] = c.master[t];
                        !c.master[t].contains(&s)
                            && closest_on_triangle(p, &model.nodes[a], &model.nodes[b], &model.nodes[q]).1 <= reach
                    })
                    .collect()
            })
            .collect();
        contact_near.push(near);
    }
    let contact_shared = model.contacts.iter().map(|c| crate::fe::contact::shared_edges(&c.master)).collect();
    let mut node_volume = vec![0.0; nn];
    for (e, p) in model.elements.iter().zip(&pre) {
        let share = p.v0 / e.nodes.len().max(1) as f64;
        e.nodes.iter().for_each(|&n| node_volume[n] += share);
    }
    let (cond_prefix, mode_dofs) = condensable(model, opts.condense_modes);
    let (free_dirs, body_dirs) = free_directions(model)?;
    Ok(Prepared {
        model,
        pre,
        rigid_of,
        tie_k,
        v_ref,
        f_floor,
        unsymmetric,
        contact_near,
        contact_shared,
        node_volume,
        cond_prefix,
        mode_dofs,
        free_dirs,
        body_dirs,
    })
}

/// The rigid translations some step loads (each distinct body and direction once), and each body's share.
#[allow(clippy::type_complexity)]
fn free_directions(model: &FeModel) -> Result<(Vec<(usize, [f64; 3])>, Vec<Vec<usize>>), FeError> {
    let mut dirs: Vec<(usize, [f64; 3])> = Vec::new();
    for step in &model.steps {
        for l in &step.loads {
            if let LoadTarget::Rigid { body, direction } = l.target {
                if body >= model.rigid_bodies.len() {
                    return Err(FeError::Model(format!("step {}: load on rigid body {body} out of range", step.name)));
                }
                let d = unit(&direction).ok_or_else(|| {
                    FeError::Model(format!("step {}: load on rigid body {body} has no direction", step.name))
                })?;
                if !dirs.iter().any(|(b, e)| *b == body && same_direction(e, &d)) {
                    dirs.push((body, d));
                }
            }
        }
    }
    let mut per_body = vec![Vec::new(); model.rigid_bodies.len()];
    for (k, (b, _)) in dirs.iter().enumerate() {
        per_body[*b].push(k);
    }
    Ok((dirs, per_body))
}

fn unit(v: &[f64; 3]) -> Option<[f64; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n > 0.0 && n.is_finite()).then(|| [v[0] / n, v[1] / n, v[2] / n])
}

fn same_direction(a: &[f64; 3], b: &[f64; 3]) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= 1e-9)
}

/// Index into `Prepared::free_dirs` of a rigid load's direction.
pub(super) fn free_dir_of(prep: &Prepared, body: usize, direction: &[f64; 3]) -> Option<usize> {
    let d = unit(direction)?;
    prep.body_dirs.get(body)?.iter().copied().find(|&k| same_direction(&prep.free_dirs[k].1, &d))
}

/// Which C3D8I elements have their modes condensed: those whose internal nodes belong to no other element,
/// constraint or load and are never prescribed (always, for the adapter's); returns the prefix counts and the
/// modes' DOFs.
fn condensable(model: &FeModel, enabled: bool) -> (Vec<usize>, Vec<usize>) {
    let ne = model.elements.len();
    let mut uses = vec![0usize; model.nodes.len()];
    for e in &model.elements {
        e.nodes.iter().for_each(|&n| uses[n] += 1);
    }
    // Nodes that prescriptions, rigid bodies or any term besides the elements reach are not the element's own
    // (prescribed nodes are range-checked later, in `drivers`).
    let mut elsewhere: Vec<usize> = Vec::new();
    for s in &model.steps {
        elsewhere.extend(s.prescribed.iter().filter_map(|p| match p.dof {
            Dof::Node { node, .. } => Some(node),
            Dof::Rigid { .. } => None,
        }));
    }
    for b in &model.rigid_bodies {
        elsewhere.extend(&b.nodes);
    }
    for term in TERMS {
        term.reaches(model, &mut elsewhere);
    }
    let mut shared = vec![false; model.nodes.len()];
    for n in elsewhere {
        if let Some(f) = shared.get_mut(n) {
            *f = true;
        }
    }
    let mut prefix = Vec::with_capacity(ne + 1);
    let mut dofs = Vec::new();
    prefix.push(0);
    for e in &model.elements {
        let modes = &e.nodes[e.kind.geometry_nodes().min(e.nodes.len())..];
        let ok = enabled
            && e.kind == ElementKind::Hex8I
            && modes.len() == 3
            && modes.iter().all(|&n| uses[n] == 1 && !shared[n]);
        if ok {
            dofs.extend(modes.iter().flat_map(|&n| (0..3).map(move |i| 3 * n + i)));
        }
        prefix.push(prefix.last().copied().unwrap_or(0) + usize::from(ok));
    }
    (prefix, dofs)
}
