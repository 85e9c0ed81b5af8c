//! ABAQUS input decks as data: cards with source spans, a parser, a writer with two dialects,
//! flattening of parts/instances, and a resolved view (nodes, elements, sets, steps…).

mod flatten;
pub mod model;
pub mod parse;
pub mod resolve;
pub mod write;

pub use model::{canonical, trim_blanks, Card, Data, DataLine, Deck, Dialect, Param, Span};
pub use parse::{parse_file, parse_file_with, parse_str, parse_str_with, real, ParseOptions};
pub use resolve::{
    resolve, Amplitude, Element, Material, Model, Node, Orientation, RigidBody, Section, Set, Step, Surface,
    SurfaceEntry, Table, Transform,
};
pub use write::{write, write_to};
