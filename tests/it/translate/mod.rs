//! The translator: decks, meshes, the axial-force option, replay, the golden decks.

mod axial;
mod canal;
mod golden;
mod golden_disc;
mod mesh;
mod replay;
