//! The check report: human text (summary first) and JSON (schema in docs/reference/check-codes.md).

use super::hyper::{MaterialStability, STRAIN_RANGE};
use super::mesh::Cavity;
use super::replay::{Replayed, UnitDiff};
use super::{Diagnostic, Severity, Summary};
use crate::inp::Dialect;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Everything a check run found.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// The deck checked.
    pub deck: PathBuf,
    /// Target dialect.
    pub dialect: Dialect,
    /// What the deck holds (`None` when it did not parse).
    pub summary: Option<Summary>,
    /// Findings in rule order.
    pub diagnostics: Vec<Diagnostic>,
    /// Hyperelastic stability per material.
    pub stability: Vec<MaterialStability>,
    /// Fluid cavities measured.
    pub cavities: Vec<Cavity>,
    /// Replayed kinematics, for kdfem decks.
    pub replay: Option<Replayed>,
    /// Comparison with an MSD output (`--vks`).
    pub comparison: Option<Vec<UnitDiff>>,
}

/// Largest replay difference accepted as the same motion (m, rad).
pub const REPLAY_TOL: f64 = 1e-6;

impl CheckReport {
    /// A report for a deck that did not parse (finding KD-E000).
    pub fn failed(deck: &Path, dialect: Dialect, e: crate::Error) -> Self {
        let at = e.location().cloned().unwrap_or_else(|| crate::Location::new(deck, 0, 0));
        let msg = match &e {
            crate::Error::Syntax { message, .. } | crate::Error::Invalid { message, .. } => message.clone(),
            other => other.to_string(),
        };
        CheckReport {
            deck: deck.to_path_buf(),
            dialect,
            summary: None,
            diagnostics: vec![Diagnostic {
                code: "KD-E000",
                severity: Severity::Error,
                location: at,
                message: format!("the deck cannot be read: {msg}"),
            }],
            stability: Vec::new(),
            cavities: Vec::new(),
            replay: None,
            comparison: None,
        }
    }
    /// Number of findings of a severity.
    pub fn count(&self, s: Severity) -> usize {
        self.diagnostics.iter().filter(|d| d.severity == s).count()
    }
    /// True when an error was found.
    pub fn has_errors(&self) -> bool {
        self.count(Severity::Error) > 0
    }
    /// Codes of all findings in order.
    pub fn codes(&self) -> Vec<&'static str> {
        self.diagnostics.iter().map(|d| d.code).collect()
    }
    /// Add the comparison with an MSD history; differences above [`REPLAY_TOL`] become KD-W401.
    pub fn compare_with(&mut self, h: &crate::kinematics::VksHistory, source: &Path) {
        let Some(r) = &self.replay else {
            self.diagnostics.push(Diagnostic {
                code: "KD-W402",
                severity: Severity::Warning,
                location: crate::Location::new(&self.deck, 0, 0),
                message: format!(
                    "--vks {}: the deck has no vertebra motions written by kdfem (amplitudes on reference points, RP) to replay, nothing was compared",
                    source.display()
                ),
            });
            return;
        };
        let diffs = super::replay::compare(r.times.len(), &r.vks, h);
        for d in &diffs {
            if let Some((dt, dr)) = d.max {
                if dt > REPLAY_TOL || dr > REPLAY_TOL {
                    self.diagnostics.push(Diagnostic {
                        code: "KD-W401",
                        severity: Severity::Warning,
                        location: crate::Location::new(&self.deck, 0, 0),
                        message: format!("{}: the deck's reference-point (RP) motions replay to vertebral kinematics (VKS) that differ from {} by up to {dt:.3e} m / {dr:.3e} rad; regenerate the deck from this musculoskeletal-model output", d.unit.name(), source.display()),
                    });
                }
            }
        }
        self.comparison = Some(diffs);
    }

    /// The human report: what the deck holds, then the findings.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let d = if self.dialect == Dialect::Abaqus { "abaqus" } else { "calculix" };
        let _ = writeln!(s, "{} ({d} dialect)", self.deck.display());
        if let Some(m) = &self.summary {
            let per: Vec<String> = m.elements.iter().map(|(k, n)| format!("{n} {k}")).collect();
            let _ = writeln!(s, "  files: {}; cards: {}", m.files, m.cards);
            let _ = writeln!(s, "  nodes: {}", m.nodes);
            let _ = writeln!(
                s,
                "  elements: {}{}",
                m.element_total(),
                if per.is_empty() { String::new() } else { format!(" ({})", per.join(", ")) }
            );
            let _ = writeln!(s, "  sets: {} node, {} element; surfaces: {}", m.nsets, m.elsets, m.surfaces);
            let _ =
                writeln!(s, "  materials: {}; sections: {}; rigid bodies: {}", m.materials, m.sections, m.rigid_bodies);
            let _ = writeln!(s, "  amplitudes: {}; steps: {}", m.amplitudes, m.steps);
            if !m.constraints.is_empty() {
                let per: Vec<String> = m.constraints.iter().map(|(k, n)| format!("{n} *{k}")).collect();
                let _ = writeln!(s, "  constraints and interactions: {}", per.join(", "));
            }
        }
        for st in &self.stability {
            let _ = writeln!(
                s,
                "  material {} ({}), Drucker-stable nominal strain ranges within {} … {}:",
                st.material, st.form, STRAIN_RANGE.0, STRAIN_RANGE.1
            );
            for r in &st.modes {
                let f = |x: Option<f64>, d: f64| x.map(|x| format!("{x:.4}")).unwrap_or_else(|| format!("{d}"));
                if r.stable_at_zero {
                    let _ = writeln!(
                        s,
                        "    {:<12} {} … {}",
                        r.mode.name(),
                        f(r.lower, STRAIN_RANGE.0),
                        f(r.upper, STRAIN_RANGE.1)
                    );
                } else {
                    let _ = writeln!(s, "    {:<12} unstable undeformed", r.mode.name());
                }
            }
        }
        for c in &self.cavities {
            let _ = writeln!(
                s,
                "  cavity {} (surface {}): {} faces, volume {:.6e} mm³, closed {}, oriented {}",
                c.name, c.surface, c.faces, c.volume, c.closed, c.oriented
            );
        }
        if let Some(r) = &self.replay {
            let units: Vec<&str> = r.vks.keys().map(|u| u.name()).collect();
            let _ = writeln!(s, "  replay: {} amplitude times, units {}", r.times.len(), units.join(" "));
        }
        if let Some(c) = &self.comparison {
            let _ = writeln!(s, "  {:<10} {:>14} {:>14}", "unit", "max |ΔT| (m)", "max |ΔR| (rad)");
            for d in c {
                match d.max {
                    Some((t, r)) => _ = writeln!(s, "  {:<10} {:>14.3e} {:>14.3e}", d.unit.name(), t, r),
                    None => _ = writeln!(s, "  {:<10} not in the deck", d.unit.name()),
                }
            }
        }
        for x in &self.diagnostics {
            let _ = writeln!(s, "{}: {} {}: {}", x.location, x.severity.name(), x.code, x.message);
        }
        let _ = write!(
            s,
            "{} error(s), {} warning(s), {} info",
            self.count(Severity::Error),
            self.count(Severity::Warning),
            self.count(Severity::Info)
        );
        s
    }

    /// The JSON report (docs/reference/check-codes.md describes the schema).
    pub fn to_json(&self) -> Value {
        let summary = self.summary.as_ref().map(|m| {
            json!({
                "files": m.files, "cards": m.cards, "nodes": m.nodes, "elements": m.elements,
                "element_total": m.element_total(), "nsets": m.nsets, "elsets": m.elsets, "surfaces": m.surfaces,
                "materials": m.materials, "sections": m.sections, "rigid_bodies": m.rigid_bodies,
                "amplitudes": m.amplitudes, "steps": m.steps, "constraints": m.constraints,
            })
        });
        let diags: Vec<Value> = self
            .diagnostics
            .iter()
            .map(|d| {
                json!({
                    "code": d.code, "severity": d.severity.name(),
                    "file": d.location.file.display().to_string(), "line": d.location.line, "column": d.location.column,
                    "message": d.message,
                })
            })
            .collect();
        let stability: Vec<Value> = self
            .stability
            .iter()
            .map(|st| {
                let modes: Vec<Value> = st
                    .modes
                    .iter()
                    .map(|r| json!({"mode": r.mode.name(), "stable_at_zero": r.stable_at_zero, "lower": r.lower, "upper": r.upper}))
                    .collect();
                json!({"material": st.material, "form": st.form, "strain_range": [STRAIN_RANGE.0, STRAIN_RANGE.1], "modes": modes})
            })
            .collect();
        let cavities: Vec<Value> = self
            .cavities
            .iter()
            .map(|c| json!({"name": c.name, "surface": c.surface, "faces": c.faces, "volume_mm3": c.volume, "closed": c.closed, "oriented": c.oriented}))
            .collect();
        let replay = self
            .replay
            .as_ref()
            .map(|r| json!({"times": r.times.len(), "units": r.vks.keys().map(|u| u.name()).collect::<Vec<_>>()}));
        let comparison = self.comparison.as_ref().map(|c| {
            c.iter()
                .map(|d| json!({"unit": d.unit.name(), "max_dt_m": d.max.map(|m| m.0), "max_dr_rad": d.max.map(|m| m.1)}))
                .collect::<Vec<_>>()
        });
        json!({
            "schema": "kdfem-check/1",
            "deck": self.deck.display().to_string(),
            "dialect": if self.dialect == Dialect::Abaqus { "abaqus" } else { "calculix" },
            "summary": summary,
            "counts": {"error": self.count(Severity::Error), "warning": self.count(Severity::Warning), "info": self.count(Severity::Info)},
            "diagnostics": diags,
            "stability": stability,
            "cavities": cavities,
            "replay": replay,
            "comparison": comparison,
        })
    }
}
