//! The MSD output readers and writer.

mod io;
mod real_layouts;
