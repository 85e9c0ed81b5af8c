//! The L4L5 disc (mesh, energy and its Fortran, the harness, ccx) and the canal (deck, geometry, measures, the L4
//! foramen ring).

mod canal_deck;
mod canal_geometry;
mod canal_measures;
mod canal_ring;
mod disc_ccx;
mod disc_energy;
mod disc_harness;
mod disc_mesh;
mod nucleus;
