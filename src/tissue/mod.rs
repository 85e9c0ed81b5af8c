//! Tissue and bone surface geometry (STL), and the parametric soft-tissue models.

pub mod canal;
pub mod disc;
