//! ABAQUS input decks as data: cards with source spans, a parser, a writer with two dialects.

pub mod model;

pub use model::{canonical, Card, Data, DataLine, Deck, Dialect, Param, Span};
