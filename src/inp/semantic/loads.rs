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
        op_new: op_new(c),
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

/// `OP=NEW` on a step card: it removes the earlier steps' cards of its kind.
fn op_new(c: &Card) -> bool {
    c.get("OP").is_some_and(|o| o.eq_ignore_ascii_case("NEW"))
}

/// Where a data line is: the card's file and the line's own source line (field column 0).
fn at_line_of(deck: &Deck, c: &Card, li: usize) -> crate::Location {
    let mut at = at_field(deck, c, li, 0);
    at.column = 0;
    at
}

/// The magnitude in field `k` of data line `li`, or why it does not read (`what` says what was expected).
fn magnitude(deck: &Deck, c: &Card, li: usize, k: usize, what: &str) -> Result<f64, SemanticError> {
    let f = c.data.get(li).and_then(|l| l.get(k)).unwrap_or("").trim();
    match real(f) {
        Some(v) if !f.is_empty() => Ok(v),
        _ => Err(SemanticError {
            at: if f.is_empty() { at_line_of(deck, c, li) } else { at_field(deck, c, li, k) },
            message: format!(
                "*{}: {}; expected `{what}`",
                c.keyword,
                if f.is_empty() { "no magnitude".to_string() } else { format!("magnitude `{f}` is not a real number") }
            ),
        }),
    }
}

/// A `*CLOAD` card: concentrated forces and moments.
#[derive(Debug, Clone, PartialEq)]
pub struct Cload {
    /// `OP=NEW`: the card removes the concentrated loads of earlier steps.
    pub op_new: bool,
    /// `FOLLOWER`: the load rotates with its node.
    pub follower: bool,
    /// `AMPLITUDE=`, as written.
    pub amplitude: Option<String>,
    /// The data lines in order.
    pub lines: Vec<CloadLine>,
    /// The card.
    pub span: Span,
}

/// One `*CLOAD` data line: `target, DOF, magnitude`.
#[derive(Debug, Clone, PartialEq)]
pub struct CloadLine {
    /// Index of the data line in the card.
    pub index: usize,
    /// Node number or node set, as written.
    pub target: String,
    /// The degree of freedom (1-6), or why it does not read.
    pub dof: Result<usize, SemanticError>,
    /// The magnitude, or why it does not read.
    pub magnitude: Result<f64, SemanticError>,
    /// Where the line is.
    pub at: crate::Location,
}

/// Read a `*CLOAD` card (`deck` names the file in the errors).
pub fn cload(deck: &Deck, c: &Card) -> Cload {
    let lines = c
        .data
        .iter()
        .enumerate()
        .map(|(li, l)| {
            let f1 = l.get(1).unwrap_or("").trim();
            let dof = match real(f1) {
                Some(d) if !f1.is_empty() && d.fract() == 0.0 && (1.0..=6.0).contains(&d) => Ok(d as usize),
                _ => Err(SemanticError {
                    at: at_line_of(deck, c, li),
                    message: format!("*CLOAD: degree of freedom `{f1}`; expected 1 to 6"),
                }),
            };
            CloadLine {
                index: li,
                target: l.get(0).unwrap_or("").trim().to_string(),
                dof,
                magnitude: magnitude(deck, c, li, 2, "node, dof, magnitude"),
                at: at_line_of(deck, c, li),
            }
        })
        .collect();
    Cload {
        op_new: op_new(c),
        follower: c.has("FOLLOWER"),
        amplitude: c.get("AMPLITUDE").map(str::to_string),
        lines,
        span: c.span,
    }
}

/// Which distributed-load card: `*DSLOAD` (on a surface) or `*DLOAD` (on element faces or bodies).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distributed {
    /// `*DSLOAD`: the target is a surface.
    Surface,
    /// `*DLOAD`: the target is an element or an element set.
    Element,
}

/// A `*DSLOAD` or `*DLOAD` card.
#[derive(Debug, Clone, PartialEq)]
pub struct DistributedLoad {
    /// Which card.
    pub kind: Distributed,
    /// `OP=NEW`: the card removes the earlier loads of its card type.
    pub op_new: bool,
    /// `AMPLITUDE=`, as written.
    pub amplitude: Option<String>,
    /// The data lines in order.
    pub lines: Vec<DistributedLine>,
    /// The card.
    pub span: Span,
}

/// One data line of a distributed load: `target, load type, magnitude`.
#[derive(Debug, Clone, PartialEq)]
pub struct DistributedLine {
    /// Index of the data line in the card.
    pub index: usize,
    /// Surface, element or element set, as written.
    pub target: String,
    /// Load type label, upper case (`P`, `P1`…`P6`, `GRAV`…).
    pub load: String,
    /// The magnitude, or why it does not read.
    pub magnitude: Result<f64, SemanticError>,
    /// Where the line is.
    pub at: crate::Location,
}

/// Read a `*DSLOAD` or `*DLOAD` card; `None` for any other keyword.
pub fn distributed(deck: &Deck, c: &Card) -> Option<DistributedLoad> {
    let kind = match c.keyword.as_str() {
        "DSLOAD" => Distributed::Surface,
        "DLOAD" => Distributed::Element,
        _ => return None,
    };
    let form = if kind == Distributed::Surface { "surface, P, magnitude" } else { "element, Pn, magnitude" };
    let lines = c
        .data
        .iter()
        .enumerate()
        .map(|(li, l)| DistributedLine {
            index: li,
            target: l.get(0).unwrap_or("").trim().to_string(),
            load: l.get(1).unwrap_or("").trim().to_ascii_uppercase(),
            magnitude: magnitude(deck, c, li, 2, form),
            at: at_line_of(deck, c, li),
        })
        .collect();
    Some(DistributedLoad {
        kind,
        op_new: op_new(c),
        amplitude: c.get("AMPLITUDE").map(str::to_string),
        lines,
        span: c.span,
    })
}

/// A step's `*TEMPERATURE` card: prescribed nodal temperatures.
#[derive(Debug, Clone, PartialEq)]
pub struct Temperatures {
    /// `AMPLITUDE=`, as written.
    pub amplitude: Option<String>,
    /// `FILE=` or `INPUT=`: the values come from another file.
    pub from_file: bool,
    /// `(node or node set, temperature)` per data line; a blank or unreadable value is 0, as ABAQUS reads it.
    pub lines: Vec<(String, f64)>,
    /// The card.
    pub span: Span,
}

/// Read a `*TEMPERATURE` card.
pub fn temperatures(c: &Card) -> Temperatures {
    Temperatures {
        amplitude: c.get("AMPLITUDE").map(str::to_string),
        from_file: c.has("FILE") || c.has("INPUT"),
        lines: c
            .data
            .iter()
            .map(|l| (l.get(0).unwrap_or("").trim().to_string(), l.get(1).and_then(|s| real(s.trim())).unwrap_or(0.0)))
            .collect(),
        span: c.span,
    }
}
