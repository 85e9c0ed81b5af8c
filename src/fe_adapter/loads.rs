//! `*CLOAD` cards of a step: forces on free nodes and on rigid reference points. A force on a reference point
//! frees its body along the force (in the point's `*TRANSFORM` frame when it has one); a force on a DOF that a
//! boundary condition holds goes into the reaction, as in ABAQUS.

use crate::error::{Error, Result};
use crate::fe::model::{ConcentratedLoad, Dof, LoadTarget, Step};
use crate::fe_adapter::{amplitude_of, StepCtx};
use crate::inp::semantic::{loads::cload, SemanticError};
use crate::inp::Card;
use std::collections::HashSet;

/// Adds the loads of one `*CLOAD` card to `st`; `loaded` lists every load target given so far in the analysis
/// (`OP=NEW` removes them, ramped to zero over the step as ABAQUS does in a static step).
pub(crate) fn read(
    ctx: &StepCtx,
    c: &Card,
    held: &HashSet<Dof>,
    loaded: &mut Vec<LoadTarget>,
    st: &mut Step,
    notes: &mut Vec<String>,
    left_out: &mut Vec<String>,
) -> Result<()> {
    let name = st.name.clone();
    let card = cload(ctx.files, c);
    if card.op_new {
        for t in loaded.iter() {
            st.loads.push(ConcentratedLoad { target: *t, value: 0.0, amplitude: None });
        }
    }
    if card.follower {
        notes.push(format!("step {name}: *CLOAD, FOLLOWER read as a fixed direction"));
    }
    let amplitude = amplitude_of(ctx.deck, c, card.amplitude.as_deref())?;
    for line in card.lines {
        let target = line.target.as_str();
        let nodes = crate::fe_adapter::node_targets(ctx.deck, ctx.node_ix, target);
        if nodes.is_empty() {
            return Err(Error::invalid(line.at, format!("*CLOAD: {target} is neither a node nor a node set")));
        }
        let dof = line.dof.map_err(semantic)?;
        let value = line.magnitude.map_err(semantic)?;
        for n in nodes {
            let label = ctx.deck.nodes().get(n).map(|x| x.id).unwrap_or(0);
            let (target, dof_key) = if let Some(&body) = ctx.rp_body.get(&n) {
                if dof > 3 {
                    leave(
                        notes,
                        left_out,
                        format!("step {name}: *CLOAD moment on reference node {label} not modelled"),
                    );
                    continue;
                }
                let direction = match ctx.frames.get(&n) {
                    Some(frame) => frame[dof - 1],
                    None => std::array::from_fn(|i| if i == dof - 1 { 1.0 } else { 0.0 }),
                };
                (LoadTarget::Rigid { body, direction }, Dof::Rigid { body, dof: dof - 1 })
            } else if ctx.rot_body.contains_key(&n) || ctx.rigid_nodes.contains(&n) {
                leave(
                    notes,
                    left_out,
                    format!("step {name}: *CLOAD on node {label} of a rigid body not modelled (load its REF NODE)"),
                );
                continue;
            } else if dof > 3 || ctx.frames.contains_key(&n) {
                let why = "a moment, or a node with a *TRANSFORM";
                leave(notes, left_out, format!("step {name}: *CLOAD on node {label}, DOF {dof} not modelled ({why})"));
                continue;
            } else {
                (LoadTarget::Node { node: n, dir: dof - 1 }, Dof::Node { node: n, dir: dof - 1 })
            };
            if held.contains(&dof_key) {
                notes.push(format!(
                    "step {name}: *CLOAD on node {label}, DOF {dof} acts on a DOF a boundary condition holds: \
                     it goes into the reaction"
                ));
                continue;
            }
            if !loaded.contains(&target) {
                loaded.push(target);
            }
            st.loads.retain(|l| l.target != target);
            st.loads.push(ConcentratedLoad { target, value, amplitude: amplitude.clone() });
        }
    }
    Ok(())
}

/// A card that does not read is an input error at its field.
pub(crate) fn semantic(e: SemanticError) -> Error {
    Error::invalid(e.at, e.message)
}

/// A load the solver cannot apply: noted, and listed as left out (a solve then needs `--partial`).
fn leave(notes: &mut Vec<String>, left_out: &mut Vec<String>, note: String) {
    left_out.push(note.clone());
    notes.push(note);
}
