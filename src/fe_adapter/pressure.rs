//! `*DSLOAD` (uniform pressure `P` on an element-based surface) and `*DLOAD` (pressure `Pn` on face n of
//! elements) cards of a step, as follower pressure loads. A pressure stays at its last magnitude in later steps
//! until a card changes it; `OP=NEW` removes the earlier loads of its card type (ramped to zero over the step, as
//! in a static ABAQUS step); without an amplitude a changed load ramps from its previous magnitude. A *DSLOAD
//! and a *DLOAD on the same face are separate loads and add.

use crate::error::{Error, Result};
use crate::fe::model::{Amplitude, PressureLoad, Step};
use crate::fe_adapter::loads::semantic;
use crate::fe_adapter::{amplitude_of, kind_of, StepCtx};
use crate::inp::semantic::{loads::distributed, Distributed};
use crate::inp::Card;
use std::collections::BTreeMap;

/// One pressure load as the analysis has it so far.
#[derive(Clone, Debug)]
struct Active {
    faces: Vec<Vec<usize>>,
    /// Magnitude at the end of the last step that had it (this step's start until `finish`).
    end: f64,
    /// Magnitude this step ends at (× amplitude when it has one).
    value: f64,
    amplitude: Option<Amplitude>,
    /// Removed by `OP=NEW`: ramped to zero in this step, dropped afterwards.
    removed: bool,
}

/// The pressure loads carried from step to step, keyed by card type and target.
#[derive(Debug, Default)]
pub(crate) struct Carried {
    active: BTreeMap<(String, String), Active>,
    /// Total time at the start of the step being read.
    elapsed: f64,
}

impl Carried {
    /// Starts a step: every load carried over holds its last magnitude.
    pub(crate) fn begin(&mut self) {
        self.active.retain(|_, a| !a.removed);
        for a in self.active.values_mut() {
            a.value = a.end;
            a.amplitude = None;
        }
    }

    /// Reads one `*DSLOAD` or `*DLOAD` card of step `st`.
    pub(crate) fn read(&mut self, ctx: &StepCtx, c: &Card, st: &Step, notes: &mut Vec<String>) -> Result<()> {
        let Some(card) = distributed(ctx.files, c) else { return Ok(()) };
        let kind = c.keyword.clone();
        if card.op_new {
            for ((k, _), a) in self.active.iter_mut() {
                if *k == kind {
                    a.value = 0.0;
                    a.amplitude = None;
                    a.removed = true;
                }
            }
        }
        let amplitude = amplitude_of(ctx.deck, c, card.amplitude.as_deref())?;
        for line in card.lines {
            let (target, load, loc) = (line.target.as_str(), line.load.as_str(), line.at.clone());
            let value = line.magnitude.map_err(semantic)?;
            let faces = match (card.kind, load) {
                (Distributed::Surface, "P") => surface_faces(ctx, target).ok_or_else(|| {
                    Error::invalid(loc.clone(), format!("*DSLOAD: {target} is not an element-based surface"))
                })?,
                (Distributed::Element, l) if l.len() == 2 && l.starts_with('P') && l[1..].parse::<u8>().is_ok() => {
                    element_faces(ctx, target, &format!("S{}", &l[1..])).ok_or_else(|| {
                        Error::invalid(
                            loc.clone(),
                            format!("*DLOAD: {target} is neither an element nor an element set"),
                        )
                    })?
                }
                _ => {
                    notes.push(format!("step {}: *{kind} load type `{load}` on {target} not modelled", st.name));
                    continue;
                }
            };
            if faces.is_empty() {
                notes.push(format!("step {}: *{kind} on {target}: no solid element faces, not modelled", st.name));
                continue;
            }
            let key = (kind.clone(), format!("{}|{load}", target.to_ascii_uppercase()));
            // Redefined after an OP=NEW of the same card, it still starts where it ended (no jump at the step start).
            let previous = self.active.get(&key).map(|a| a.end).unwrap_or(0.0);
            self.active
                .insert(key, Active { faces, end: previous, value, amplitude: amplitude.clone(), removed: false });
        }
        Ok(())
    }

    /// Ends a step of duration `duration`: its pressure loads, and the magnitudes they leave for the next step.
    pub(crate) fn finish(&mut self, duration: f64) -> Vec<PressureLoad> {
        let t_total = self.elapsed + duration;
        self.elapsed = t_total;
        let mut out = Vec::with_capacity(self.active.len());
        for a in self.active.values_mut() {
            out.push(PressureLoad {
                faces: a.faces.clone(),
                value: a.value,
                amplitude: a.amplitude.clone(),
                start: a.end,
            });
            a.end = match &a.amplitude {
                Some(amp) => a.value * amp.at(if amp.total_time { t_total } else { duration }),
                None => a.value,
            };
        }
        out
    }
}

/// Solver faces of an element-based surface, oriented for [`PressureLoad`] (outward normal).
fn surface_faces(ctx: &StepCtx, name: &str) -> Option<Vec<Vec<usize>>> {
    let s = ctx.deck.surfaces.get(name)?;
    let mut faces = Vec::new();
    for en in &s.entries {
        let Some(label) = en.face.as_deref() else { continue };
        faces.extend(element_faces(ctx, &en.target, label).unwrap_or_default());
    }
    Some(faces)
}

/// Solver faces `label` (`S1`…) of an element or element set, as the solver's element orders them (outward,
/// with a C3D10's mid-side nodes); `None` if the target names neither.
fn element_faces(ctx: &StepCtx, target: &str, label: &str) -> Option<Vec<Vec<usize>>> {
    let ids: Vec<u64> = match target.trim().parse::<u64>() {
        Ok(id) => vec![id],
        Err(_) => ctx.deck.elsets.get(target.trim())?.ids.clone(),
    };
    let k: usize = label.trim().strip_prefix(['S', 's'])?.parse().ok()?;
    let mut out = Vec::new();
    for id in ids {
        let e = ctx.deck.element(id)?;
        let Some(local) = kind_of(&e.kind, true).and_then(|kind| kind.faces().get(k.checked_sub(1)?).copied()) else {
            continue;
        };
        let face: Option<Vec<usize>> =
            local.iter().map(|&p| e.nodes.get(p).and_then(|id| ctx.node_ix.get(id).copied())).collect();
        out.extend(face);
    }
    Some(out)
}
