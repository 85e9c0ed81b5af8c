//! The lumbar canal with progressive L4 stenosis (dissertation chapter 4; docs/theory/canal.md): the dimensions
//! and constants of the model, the stenosis measures, and the thermal L4 foramen ring that narrows the canal.
//!
//! - [`measures`]: diameters from node pairs, elliptic areas, aspect ratios, % changes, R², the table 4.3 rows;
//! - [`ring`]: the heated L4 foramen ring, its closed forms and the temperature of each stenosis grade;
//! - [`section`]: the section caliper's plane, its cut through a surface mesh, and a bone's fitted rigid motion.
//!
//! Tags in the comments follow the specification: *seed* (the dissertation's value), *inferred* (derived from
//! its numbers) and *choice* (a default where the dissertation gives none).

pub mod cards;
pub mod geometry;
pub mod measures;
pub mod mesh;
pub mod ring;
pub mod section;

/// Dural sac outer diameter (mm; seed).
pub const DURA_OD_MM: f64 = 6.5;
/// Dural sac wall thickness (mm; seed).
pub const DURA_WALL_MM: f64 = 0.5;
/// Cauda equina diameter (mm; seed).
pub const CE_DIAMETER_MM: f64 = 4.0;
/// Initial CSF pressure (MPa; seed: 1.76 kPa).
pub const CSF_PRESSURE_MPA: f64 = 0.00176;
/// Grade-0 AP canal depth at L4, posterior body wall to lamina (mm; inferred from 11.18 + 1.57).
pub const SCD_MM: f64 = 12.75;
/// Canal width, interpedicular (mm; choice, typical L4 20-25 mm).
pub const ICD_MM: f64 = 20.0;
/// Radial thickness of the deformable L4 foramen ring (mm; choice).
pub const RING_WIDTH_MM: f64 = 4.0;
/// Critical AP canal distance (mm; seed).
pub const CRITICAL_SCD_MM: f64 = 11.18;
/// Torg-Pavlov ratio below which L4 is stenotic (seed, from Aebli 2013 and Bajwa 2013).
pub const STENOTIC_TPR: f64 = 0.31;
/// L4 AP vertebral body distance implied by the critical distance and the ratio (mm; inferred, 11.18 / 0.31).
pub const VBD_MM: f64 = CRITICAL_SCD_MM / STENOTIC_TPR;
/// Reduction of the AP canal depth from grade 0 for each grade (mm; seed: 0, 1.57, 2.80).
pub const GRADE_REDUCTION_MM: [f64; 3] = [0.0, 1.57, 2.80];
/// Tolerance on a grade's achieved AP reduction (mm; the seed's values have 0.01 mm resolution).
pub const GRADE_TOLERANCE_MM: f64 = 0.01;

/// Bone of the L4 foramen region: Young's modulus (MPa; seed, table 4.1).
pub const BONE_E_MPA: f64 = 350.0;
/// Bone of the L4 foramen region: Poisson's ratio (seed, table 4.1).
pub const BONE_NU: f64 = 0.25;
/// Thermal expansion coefficient of the foramen region (per unit temperature; choice, so T is the free strain).
pub const BONE_ALPHA: f64 = 1.0;
