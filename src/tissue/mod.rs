//! Tissue and bone surface geometry (STL), and the parametric soft-tissue models.

pub mod disc;
pub mod stl;

pub use stl::{read_stl, read_stl_file, TriMesh};
