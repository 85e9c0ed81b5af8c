//! The deck's meaning, read once: materials as laws with their coefficients, boundary conditions, loads,
//! temperatures, procedures and local frames, each with the span of its card. The resolved view ([`super::resolve`]) holds
//! them; the FE adapter, the checker and the replay read them instead of the raw cards.
//!
//! A card that does not read keeps its place with a [`SemanticError`] (file:line:column and what was
//! expected) instead of failing the deck, so the checker can still report every card in one pass and the
//! adapter can say which card it left out.

pub mod loads;
pub mod materials;
pub mod orientation;

pub use loads::{
    Boundary, BoundaryLine, Cload, CloadLine, Distributed, DistributedLine, DistributedLoad, DofSpec, Procedure,
    Temperatures,
};
pub use materials::{AnisotropicHyperelastic, Elastic, Expansion, HyperForm, Hyperelastic, Law, LawKind};

use super::model::{Card, Deck};
use super::parse::real;
use crate::Location;

/// A card (or one of its fields) that does not read as the keyword defines it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{at}: {message}")]
pub struct SemanticError {
    /// Where: the card's file and line, and the field's column when known.
    pub at: Location,
    /// What was found and what was expected.
    pub message: String,
}

/// Location of field `field` of data line `line` of `c` (the card's line when the line is generated).
pub(crate) fn at_field(deck: &Deck, c: &Card, line: usize, field: usize) -> Location {
    let mut at = deck.location(c.span);
    if let Some(l) = c.data.get(line) {
        if l.line() > 0 {
            at.line = l.line() as usize;
        }
    }
    at.column = c.data.column(line, field).unwrap_or(0);
    at
}

/// Every non-empty field of the card's data lines as a real, in order; the first field that is not a real
/// number is the error.
pub(crate) fn constants(deck: &Deck, c: &Card) -> Result<Vec<f64>, SemanticError> {
    let mut v = Vec::new();
    for (li, l) in c.data.iter().enumerate() {
        for (k, f) in l.fields().enumerate() {
            if f.is_empty() {
                continue;
            }
            match real(f) {
                Some(x) => v.push(x),
                None => {
                    return Err(SemanticError {
                        at: at_field(deck, c, li, k),
                        message: format!("*{}: `{f}` is not a real number (expected a constant)", c.keyword),
                    })
                }
            }
        }
    }
    Ok(v)
}
