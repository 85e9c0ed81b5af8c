//! ABAQUS input decks as data: cards with source spans, a parser, a writer with two dialects,
//! flattening of parts/instances, and a resolved view (nodes, elements, sets, steps…).
//!
//! - [`parse_str`] / [`parse_file`]: comments, blank lines, CRLF, case-insensitive keywords and
//!   parameters, quoted values, continued keyword lines, continued `*ELEMENT` lines, `*INCLUDE`
//!   (textual, relative to the including file, Windows paths) and `INPUT=` on data cards. Text
//!   before the first keyword line is ignored, as ccx does.
//! - [`write()`](fn@write) / [`write_to`]: one keyword line per card, fields joined by `", "`, list cards
//!   re-flowed (≤ 16 set entries, ≤ 4 amplitude pairs per line), `*ELEMENT` lines continued
//!   after 16 entries. The calculix dialect writes [`Deck::flattened`] when the deck has parts.
//!   `parse(write(d)) == d` (card equality ignores spans and, for list cards, line breaks).
//! - [`resolve()`](fn@resolve): the model, its materials, boundary conditions, loads and steps read by
//!   [`semantic`] (laws with coefficients, each with its span); instance names are `INSTANCE.NAME`; `Deck::flattened` uses
//!   `INSTANCE_NAME` because a flat deck has no instances to qualify names with.

mod flatten;
pub mod ids;
pub mod keywords;
pub mod model;
pub mod parse;
pub mod resolve;
pub mod semantic;
pub mod writer;

pub use model::{canonical, trim_blanks, Card, Data, DataLine, Deck, Dialect, Param, Span};
pub use parse::{parse_file, parse_file_with, parse_str, parse_str_with, real, ParseOptions};
pub use resolve::{
    resolve, resolve_all, Amplitude, Element, Material, Model, Node, Orientation, RigidBody, Section, Set, Step,
    Surface, SurfaceEntry, Table, Transform,
};
pub use writer::{is_hierarchical, write, write_to};
