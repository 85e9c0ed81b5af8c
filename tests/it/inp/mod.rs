//! The deck parser: syntax, resolution, round trips, the corpus.

mod corpus;
mod parse;
mod resolve;
mod roundtrip;
mod semantic;
