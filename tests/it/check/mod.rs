//! The deck checker: rules, materials, the corpus, the command line.

mod canal_sections;
mod cli;
mod corpus;
mod materials;
mod registry;
mod rules;
