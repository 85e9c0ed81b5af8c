//! VKS history → ABAQUS / CalculiX deck: reference points, local systems, amplitudes, BCs, steps.
//!
//! Units: the history is SI (m, rad); the deck is mm-N-MPa-s. This module is the only place where
//! lengths are converted (×1000).

pub mod canal;
pub mod canal_discs;
pub mod chain;
pub mod deck;
pub mod mesh;
pub mod replay;
pub mod vertebra_mesh;

pub use chain::{Chain, Vertebra};
pub use deck::{translate, translate_with_tissue, AxialDrive, Tissue, TranslateOptions};
pub use replay::{replay, ReplayedMotion, RpMotion};

/// Millimetres per metre: the MSD side is SI, decks are mm.
pub const MM_PER_M: f64 = 1000.0;
