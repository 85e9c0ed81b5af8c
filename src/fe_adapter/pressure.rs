//! `*DSLOAD` (uniform pressure `P` on an element-based surface) and `*DLOAD` (pressure `Pn` on face n of
//! elements) cards of a step, as follower pressure loads. A pressure stays at its last magnitude in later steps
//! until a card changes it; `OP=NEW` removes the earlier loads of its card type (ramped to zero over the step, as
//! in a static ABAQUS step); without an amplitude a changed load ramps from its previous magnitude. A *DSLOAD
//! and a *DLOAD on the same face are separate loads and add.

use crate::error::{Error, Location, Result};
use crate::fe::model::{Amplitude, PressureLoad, Step};
use crate::fe_adapter::geometry::face_of;
use crate::fe_adapter::{amplitude_of, StepCtx};
use crate::inp::{self, Card};
use std::collections::BTreeMap;

/// Edge (pair of corner positions, sorted) → mid-side node position of a C3D10.
const TET10_MIDS: [((usize, usize), usize); 6] =
    [((0, 1), 4), ((1, 2), 5), ((0, 2), 6), ((0, 3), 7), ((1, 3), 8), ((2, 3), 9)];

/// One pressure load as the analysis has it so far.
#[derive(Clone, Debug)]
struct Active {
    faces: Vec<Vec<usize>>,
    /// Magnitude at the end of the last step that had it.
    end: f64,
    /// Magnitude at this step's start.
    start: f64,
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
            a.start = a.end;
            a.value = a.end;
            a.amplitude = None;
        }
    }

    /// Reads one `*DSLOAD` or `*DLOAD` card of step `st`.
    pub(crate) fn read(&mut self, ctx: &StepCtx, c: &Card, st: &Step, notes: &mut Vec<String>) -> Result<()> {
        let kind = c.keyword.clone();
        if c.get("OP").is_some_and(|o| o.eq_ignore_ascii_case("NEW")) {
            for ((k, _), a) in self.active.iter_mut() {
                if *k == kind {
                    a.value = 0.0;
                    a.amplitude = None;
                    a.removed = true;
                }
            }
        }
        let amplitude = amplitude_of(ctx.deck, c)?;
        for line in c.data.iter() {
            let f: Vec<&str> = line.fields().map(str::trim).collect();
            let loc = Location::new(format!("<deck file {}>", c.span.file), line.line() as usize, 0);
            let target = f.first().copied().unwrap_or("");
            let load = f.get(1).map(|s| s.to_ascii_uppercase()).unwrap_or_default();
            let Some(value) = f.get(2).and_then(|s| inp::real(s)) else {
                return Err(Error::invalid(
                    loc,
                    format!(
                        "*{kind}: no magnitude; expected `{}, P, magnitude`",
                        if kind == "DSLOAD" { "surface" } else { "element, Pn" }
                    ),
                ));
            };
            let faces = match (kind.as_str(), load.as_str()) {
                ("DSLOAD", "P") => surface_faces(ctx, target).ok_or_else(|| {
                    Error::invalid(loc.clone(), format!("*DSLOAD: {target} is not an element-based surface"))
                })?,
                ("DLOAD", l) if l.len() == 2 && l.starts_with('P') && l[1..].parse::<u8>().is_ok() => {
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
            self.active.insert(
                key,
                Active { faces, end: previous, start: previous, value, amplitude: amplitude.clone(), removed: false },
            );
        }
        Ok(())
    }

    /// Ends a step of duration `duration`: its pressure loads, and the magnitudes they leave for the next step.
    pub(crate) fn finish(&mut self, duration: f64) -> Vec<PressureLoad> {
        let t_end = |a: &Amplitude| if a.total_time { self.elapsed + duration } else { duration };
        let mut out = Vec::with_capacity(self.active.len());
        let mut ends = Vec::with_capacity(self.active.len());
        for a in self.active.values() {
            ends.push(match &a.amplitude {
                Some(amp) => a.value * amp.at(t_end(amp)),
                None => a.value,
            });
            out.push(PressureLoad {
                faces: a.faces.clone(),
                value: a.value,
                amplitude: a.amplitude.clone(),
                start: a.start,
            });
        }
        for (a, e) in self.active.values_mut().zip(ends) {
            a.end = e;
        }
        self.elapsed += duration;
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

/// Solver faces `label` (`S1`…) of an element or element set, outward-oriented, with the mid-side nodes of a
/// C3D10; `None` if the target names neither.
fn element_faces(ctx: &StepCtx, target: &str, label: &str) -> Option<Vec<Vec<usize>>> {
    let ids: Vec<u64> = match target.trim().parse::<u64>() {
        Ok(id) => vec![id],
        Err(_) => ctx.deck.elsets.get(target.trim())?.ids.clone(),
    };
    let mut out = Vec::new();
    for id in ids {
        let e = ctx.deck.element(id)?;
        let Some(corners) = face_of(&e.kind, label) else { continue };
        // ABAQUS face order has its right-hand normal into the element; a PressureLoad face points out.
        let mut pos: Vec<usize> = corners.to_vec();
        pos[1..].reverse();
        if e.kind.to_ascii_uppercase().starts_with("C3D10") {
            let n = pos.len();
            for k in 0..n {
                let (a, b) = (pos[k], pos[(k + 1) % n]);
                let edge = (a.min(b), a.max(b));
                pos.push(TET10_MIDS.iter().find(|(e, _)| *e == edge)?.1);
            }
        }
        let face: Option<Vec<usize>> =
            pos.iter().map(|&k| e.nodes.get(k).and_then(|id| ctx.node_ix.get(id).copied())).collect();
        out.extend(face);
    }
    Some(out)
}
