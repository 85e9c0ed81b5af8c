//! The deck checker: rules, materials, the corpus, the command line.

mod cli;
mod corpus;
mod materials;
mod registry;
mod rules;
