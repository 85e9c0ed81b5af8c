//! Step cards read: boundary conditions (`*BOUNDARY`) and procedures (`*STATIC`, …).

use super::{at_field, SemanticError};
use crate::inp::model::{canonical, Card, Deck, Span};
use crate::inp::parse::real;

/// A `*BOUNDARY` card.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// `OP=NEW`: the card removes the boundary conditions of earlier steps.
    pub op_new: bool,
    /// `AMPLITUDE=`, as written.
    pub amplitude: Option<String>,
    /// `TYPE=`, canonical (`DISPLACEMENT` by default in ABAQUS), when given.
    pub kind: Option<String>,
    /// The data lines in order.
    pub lines: Vec<BoundaryLine>,
    /// The card.
    pub span: Span,
}

/// One `*BOUNDARY` data line: `target, first DOF[, last DOF[, magnitude]]` or `target, TYPE`.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryLine {
    /// Index of the data line in the card.
    pub index: usize,
    /// 1-based source line (0 when generated).
    pub line: u32,
    /// Node number or node set, as written.
    pub target: String,
    /// The degrees of freedom, or why they do not read.
    pub dofs: Result<DofSpec, SemanticError>,
    /// The magnitude (0 when blank or missing), or why it does not read.
    pub magnitude: Result<f64, SemanticError>,
    /// Number of fields on the line.
    pub fields: usize,
}

/// The degrees of freedom of a boundary line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DofSpec {
    /// `first, last` (last = first when blank); numbers as written, not yet range-checked.
    Range {
        /// First DOF.
        first: i64,
        /// Last DOF.
        last: i64,
    },
    /// A BC type name (`ENCASTRE`, `PINNED`, `XSYMM`, …), upper case, or any other word found there.
    Named(String),
    /// No DOF field.
    Blank,
}

/// Read a `*BOUNDARY` card (`deck` names the file in the errors).
pub fn boundary(deck: &Deck, c: &Card) -> Boundary {
    let lines = c
        .data
        .iter()
        .enumerate()
        .map(|(li, l)| {
            let field = |k: usize| l.get(k).unwrap_or("");
            let f1 = field(1);
            let dofs = if f1.is_empty() {
                Ok(DofSpec::Blank)
            } else {
                match f1.parse::<i64>() {
                    Ok(first) => match l.get(2).filter(|f| !f.is_empty()) {
                        None => Ok(DofSpec::Range { first, last: first }),
                        Some(f2) => {
                            f2.parse::<i64>().map(|last| DofSpec::Range { first, last }).map_err(|_| SemanticError {
                                at: at_field(deck, c, li, 2),
                                message: format!("*BOUNDARY: last DOF `{f2}` is not an integer"),
                            })
                        }
                    },
                    Err(_) => Ok(DofSpec::Named(f1.to_ascii_uppercase())),
                }
            };
            let f3 = field(3);
            let magnitude = real(f3).ok_or_else(|| SemanticError {
                at: at_field(deck, c, li, 3),
                message: format!("*BOUNDARY: magnitude `{f3}` is not a real number"),
            });
            BoundaryLine { index: li, line: l.line(), target: field(0).to_string(), dofs, magnitude, fields: l.len() }
        })
        .collect();
    Boundary {
        op_new: c.get("OP").is_some_and(|o| o.eq_ignore_ascii_case("NEW")),
        amplitude: c.get("AMPLITUDE").map(str::to_string),
        kind: c.get("TYPE").map(canonical),
        lines,
        span: c.span,
    }
}

/// The procedure of a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Procedure {
    /// The procedure keyword (`STATIC`, `DYNAMIC`, …).
    pub keyword: String,
    /// Initial time increment, time period, minimum and maximum increment: the first data line's numbers
    /// (`None` when blank, missing or not a number).
    pub increments: [Option<f64>; 4],
    /// The procedure card.
    pub span: Span,
}

impl Procedure {
    /// Read a procedure card.
    pub fn read(c: &Card) -> Procedure {
        let field = |k: usize| c.data.get(0).and_then(|l| l.get(k)).filter(|f| !f.is_empty()).and_then(real);
        Procedure { keyword: c.keyword.clone(), increments: [field(0), field(1), field(2), field(3)], span: c.span }
    }
    /// True for the procedures whose first data line gives a time period.
    pub fn is_timed(&self) -> bool {
        matches!(
            self.keyword.as_str(),
            "STATIC"
                | "DYNAMIC"
                | "VISCO"
                | "HEAT TRANSFER"
                | "COUPLED TEMPERATURE-DISPLACEMENT"
                | "UNCOUPLED TEMPERATURE-DISPLACEMENT"
                | "SOILS"
        )
    }
    /// The time period of a timed procedure (1.0 when not given); `None` for the others.
    pub fn period(&self) -> Option<f64> {
        self.is_timed().then(|| self.increments[1].unwrap_or(1.0))
    }
}
