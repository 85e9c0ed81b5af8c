//! The default subject: skeleton geometry, STL meshes, the DJR rhythm and the SN-DJR driver.

mod djr;
mod geometry;
mod sn_djr;
mod stl;
