//! Tissue and bone surface geometry: triangle meshes read from STL files.

pub mod stl;

pub use stl::{read_stl, read_stl_file, TriMesh};
