//! Writers of result files: the solve tables (CSV, JSON), ParaView VTU series, SVG line charts and the ESN
//! figures. The solvers return data; only this module and `commands` turn it into files.

pub mod esn;
pub mod solve;
pub mod svg;
pub mod vtu;
