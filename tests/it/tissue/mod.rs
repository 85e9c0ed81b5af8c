//! The L4L5 disc: mesh, energy and its Fortran, the harness, ccx.

mod canal_deck;
mod canal_geometry;
mod canal_measures;
mod disc_ccx;
mod disc_energy;
mod disc_harness;
mod disc_mesh;
mod nucleus;
