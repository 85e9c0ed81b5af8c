//! `kdfem check`: deck validation rules with stable codes, a summary of what the deck holds,
//! kinematics replay, hyperelastic stability and a JSON report (see docs/reference/check-codes.md).
//!
//! Rules read the parsed [`Deck`] (card level: names, numbers, dialect traps) and, when the
//! deck resolves, the [`Model`] (sections, rigid bodies, steps, mesh, materials). Every rule is
//! a function pushing [`Diagnostic`]s into a [`Ctx`]; none of them fails on bad input.

pub mod cards;
pub mod complete;
pub mod dialect;
pub mod hyper;

pub mod mesh;
pub mod model_rules;
pub mod registry;
pub mod replay;
pub mod report;
pub mod summary;

use crate::inp::{self, Card, Deck, Dialect, Model, ParseOptions};
use crate::Location;
use std::path::Path;

pub use report::CheckReport;
pub use summary::Summary;

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The deck will fail or compute something wrong.
    Error,
    /// Probably a mistake or a silent change of meaning.
    Warning,
    /// Worth knowing (unknown keywords, what was measured).
    Info,
}

impl Severity {
    /// Lower-case name used in the reports.
    pub fn name(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "info",
        }
    }
}

/// One finding: stable code, severity, where, and what to do about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Stable code (`KD-E020`); docs/reference/check-codes.md lists them all.
    pub code: &'static str,
    /// Severity.
    pub severity: Severity,
    /// file:line:column of the card, parameter or data field concerned.
    pub location: Location,
    /// A sentence a person can act on.
    pub message: String,
}

/// What the checker is asked to do.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The dialect the deck is meant for (calculix adds the ccx trap rules).
    pub dialect: Dialect,
}

/// Shared state of one check run: the deck, its model (when it resolves) and the findings.
pub struct Ctx<'a> {
    /// The deck (flattened when it had parts, so names are global).
    pub deck: &'a Deck,
    /// The resolved model, when resolution succeeded.
    pub model: Option<&'a Model>,
    /// Target dialect.
    pub dialect: Dialect,
    /// Findings so far.
    pub out: Vec<Diagnostic>,
    /// Source lines per file, read only when a finding needs a column the parser did not keep.
    sources: std::cell::RefCell<std::collections::HashMap<u32, Vec<String>>>,
    /// Text of the main file when it was checked from a string.
    main_text: Option<&'a str>,
}

impl<'a> Ctx<'a> {
    /// A context over `deck` (and its model) for `dialect`.
    pub fn new(deck: &'a Deck, model: Option<&'a Model>, dialect: Dialect) -> Self {
        Ctx { deck, model, dialect, out: Vec::new(), sources: Default::default(), main_text: None }
    }
    /// Column (1-based) of field `field` on source line `line` of file `file`, from the text.
    fn column_from_source(&self, file: u32, line: usize, field: usize) -> usize {
        let mut cache = self.sources.borrow_mut();
        let lines = cache.entry(file).or_insert_with(|| {
            let text = match (file, self.main_text) {
                (0, Some(t)) => Some(t.to_string()),
                _ => self.deck.files.get(file as usize).and_then(|p| std::fs::read_to_string(p).ok()),
            };
            text.map(|t| t.lines().map(str::to_string).collect()).unwrap_or_default()
        });
        let Some(raw) = line.checked_sub(1).and_then(|i| lines.get(i)) else { return 0 };
        let mut start = 0;
        for (k, f) in raw.split(',').enumerate() {
            if k == field {
                let lead = f.len() - f.trim_start().len();
                return start + lead + 1;
            }
            start += f.len() + 1;
        }
        0
    }
    /// Record a finding.
    pub fn push(&mut self, code: &'static str, severity: Severity, location: Location, message: impl Into<String>) {
        self.out.push(Diagnostic { code, severity, location, message: message.into() });
    }
    /// Location of a card's keyword line.
    pub fn at_card(&self, c: &Card) -> Location {
        self.deck.location(c.span)
    }
    /// Location of a keyword parameter (the keyword line when its position is unknown).
    pub fn at_param(&self, c: &Card, name: &str) -> Location {
        let mut at = self.deck.location(c.span);
        if let Some((l, col)) = c.param_position(name) {
            at.line = l as usize;
            at.column = col as usize;
        }
        at
    }
    /// Location of field `field` of data line `line` of a card.
    pub fn at_field(&self, c: &Card, line: usize, field: usize) -> Location {
        let mut at = self.deck.location(c.span);
        if let Some(l) = c.data.get(line) {
            if l.line() > 0 {
                at.line = l.line() as usize;
                at.column = match c.data.column(line, field) {
                    Some(col) => col,
                    None => self.column_from_source(c.span.file, at.line, field),
                };
            }
        }
        at
    }
}

/// Parse a deck file for checking: includes that are missing are kept as cards (rule KD-E002)
/// instead of stopping the parse; a syntax error becomes finding KD-E000.
pub fn check_file(path: &Path, opts: &Options) -> CheckReport {
    let popts = ParseOptions { missing_includes_ok: true, ..ParseOptions::default() };
    match inp::parse_file_with(path, &popts) {
        Ok(deck) => check_deck(&deck, opts),
        Err(e) => CheckReport::failed(path, opts.dialect, e),
    }
}

/// Parse deck text for checking (see [`check_file`]).
pub fn check_str(text: &str, name: &Path, opts: &Options) -> CheckReport {
    let popts = ParseOptions { missing_includes_ok: true, ..ParseOptions::default() };
    match inp::parse_str_with(text, name, &popts) {
        Ok(deck) => check_deck_text(&deck, opts, Some(text)),
        Err(e) => CheckReport::failed(name, opts.dialect, e),
    }
}

/// Run every rule on a parsed deck.
pub fn check_deck(deck: &Deck, opts: &Options) -> CheckReport {
    check_deck_text(deck, opts, None)
}

fn check_deck_text(deck: &Deck, opts: &Options, main_text: Option<&str>) -> CheckReport {
    let mut pre = Ctx::new(deck, None, opts.dialect);
    pre.main_text = main_text;
    // Traps that only show in the hierarchical deck (parts, continued lines) run on it as written.
    dialect::hierarchical_rules(&mut pre);
    let mut diags = std::mem::take(&mut pre.out);
    let flat;
    let d = if inp::is_hierarchical(deck) {
        match deck.flattened() {
            Ok(f) => {
                flat = f;
                &flat
            }
            Err(e) => {
                let mut r = CheckReport::failed(
                    deck.files.first().map(|p| p.as_path()).unwrap_or(Path::new("")),
                    opts.dialect,
                    e,
                );
                r.diagnostics.splice(0..0, diags);
                return r;
            }
        }
    } else {
        deck
    };
    // Every card that resolves is checked, whatever the others do: all findings in one pass.
    let (resolved, resolve_errors) = inp::resolve_all(d);
    let model = Some(resolved);
    let mut ctx = Ctx::new(d, model.as_ref(), opts.dialect);
    ctx.main_text = main_text;
    cards::run(&mut ctx);
    complete::run(&mut ctx);
    dialect::flat_rules(&mut ctx);
    let mut stability = Vec::new();
    let mut cavities = Vec::new();
    // The card-level rules usually name a resolve error's cause already (same place): report the others.
    for e in resolve_errors {
        let at = e.location().cloned().unwrap_or_default();
        if ctx
            .out
            .iter()
            .any(|x| x.severity == Severity::Error && x.location.file == at.file && x.location.line == at.line)
        {
            continue;
        }
        let msg = match &e {
            crate::Error::Syntax { message, .. } | crate::Error::Invalid { message, .. } => message.clone(),
            other => other.to_string(),
        };
        ctx.push("KD-E001", Severity::Error, at, format!("the deck does not resolve: {msg}"));
    }
    if ctx.model.is_some() {
        model_rules::run(&mut ctx);
        cavities = mesh::run(&mut ctx);
        stability = hyper::run(&mut ctx);
    }
    diags.append(&mut ctx.out);
    let summary = Summary::of(d, model.as_ref());
    let replay = replay::replay_deck(d, model.as_ref());
    CheckReport {
        deck: deck.files.first().cloned().unwrap_or_default(),
        dialect: opts.dialect,
        summary: Some(summary),
        diagnostics: diags,
        stability,
        cavities,
        replay,
        comparison: None,
    }
}
