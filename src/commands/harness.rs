//! The single-DOF harness of the FE disc: from the standing pose, L4L5 is driven in one VKS component at a
//! time (the other five held at standing), the abaqus deck with the disc is solved by our FE solver, and the
//! change of L4's reaction and of the nucleus pressure is set beside Jaradat 2022, table 2.2's value for the same
//! displacement (the ESN's stiffness functions, evaluated from zero load).

use crate::anatomy::sn_djr::djr_flexion_history;
use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Result};
use crate::fe::{solve, SolverOptions};
use crate::fe_adapter::{model_from_input, DeckOptions};
use crate::inp::{self, Dialect};
use crate::kinematics::{Pose, VksHistory};
use crate::msd::stiffness::elastic_wrench;
use crate::tissue::disc::mesh::MeshOptions;
use crate::tissue::disc::DiscOptions;
use crate::translate::{translate_with_tissue, Tissue, TranslateOptions};
use crate::Location;
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::path::Path;

/// One single-DOF load case: VKS component `dof` (0-2: T_x, T_y, T_z; 3-5: R_x, R_y, R_z) changed by `value`
/// (mm or degrees) from standing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofCase {
    /// What it is, e.g. `axial compression`.
    pub name: &'static str,
    /// VKS component, 0-5.
    pub dof: usize,
    /// Change from standing (mm for 0-2, degrees for 3-5).
    pub value: f64,
}

/// The cases of issue 17: axial −0.2 / −0.5 mm, shear ±0.5 mm, flexion/extension ±2° / ±5°, lateral bending
/// and axial rotation ±2°. In the lower node's frame x is anterior, y superior (axial), z to the right;
/// rotation about −z is flexion.
pub fn default_cases() -> Vec<DofCase> {
    let c = |name, dof, value| DofCase { name, dof, value };
    vec![
        c("axial compression", 1, -0.2),
        c("axial compression", 1, -0.5),
        c("anterior shear", 0, 0.5),
        c("posterior shear", 0, -0.5),
        c("lateral shear", 2, 0.5),
        c("lateral shear", 2, -0.5),
        c("flexion", 5, -2.0),
        c("flexion", 5, -5.0),
        c("extension", 5, 2.0),
        c("extension", 5, 5.0),
        c("lateral bending", 3, 2.0),
        c("lateral bending", 3, -2.0),
        c("axial rotation", 4, 2.0),
        c("axial rotation", 4, -2.0),
    ]
}

/// What one case gives.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DofResult {
    /// The case's name.
    pub name: String,
    /// VKS component, 0-5.
    pub dof: usize,
    /// Displacement (mm or degrees).
    pub value: f64,
    /// Change of the disc's force (N, dof 0-2) or moment (N·m, dof 3-5) on L4 in that component, lower-node frame.
    pub fe: f64,
    /// Table 2.2's force (N) or moment (N·m) for the same displacement from zero load.
    pub table: f64,
    /// Nucleus pressure at standing, after step 1 (MPa).
    pub pressure_standing: f64,
    /// Nucleus pressure with the displacement (MPa).
    pub pressure: f64,
}

impl DofResult {
    /// FE over table 2.2 (NaN when the table gives 0).
    pub fn ratio(&self) -> f64 {
        self.fe / self.table
    }
    /// Secant stiffness of the FE disc, positive when it resists the displacement: N/mm or N·m/°.
    pub fn fe_stiffness(&self) -> f64 {
        -self.fe / self.value
    }
}

/// The two-frame history: the default subject standing, then the same with L4L5's component changed.
fn case_history(case: &DofCase) -> VksHistory {
    let mut h = djr_flexion_history(0.0, -1.0, 1.0);
    for s in h.units.values_mut() {
        s.vks[1] = s.vks[0];
    }
    if let Some(s) = h.units.get_mut(&Unit::L4L5) {
        let v = &mut s.vks[1];
        match case.dof {
            0..=2 => v.t[case.dof] += case.value * 1e-3,
            _ => v.r[case.dof - 3] += case.value.to_radians(),
        }
    }
    if let Some(a) = h.input_angle_deg.as_mut() {
        a[1] = 0.0;
    }
    // The first frame is the standing one (the second has the same thorax angle).
    h.meta.insert(crate::kinematics::vks::STANDING_FRAME_KEY.into(), "0".into());
    h
}

/// Table 2.2's force (N) or moment (N·m) on the upper node for the displacement alone (zero load otherwise).
pub fn table_value(case: &DofCase) -> f64 {
    let (mut t, mut r) = (Vector3::zeros(), Vector3::zeros());
    match case.dof {
        0..=2 => t[case.dof] = case.value * 1e-3,
        _ => r[case.dof - 3] = case.value.to_radians(),
    }
    match elastic_wrench(&t, &r, 0.0) {
        Ok((f, _)) if case.dof < 3 => f[case.dof],
        Ok((_, m)) => m[case.dof - 3],
        Err(_) => f64::NAN,
    }
}

/// Solve one case with the disc at `refine` and the nucleus at `p0` (MPa) at standing.
pub fn run_case(case: &DofCase, refine: usize, p0: f64) -> Result<DofResult> {
    let h = case_history(case);
    let opts = TranslateOptions { dialect: Dialect::Abaqus, ..Default::default() };
    let disc = DiscOptions {
        mesh: MeshOptions { refine, ..Default::default() },
        pressure_mpa: Some(p0),
        ..Default::default()
    };
    let (deck, _) = translate_with_tissue(&h, &opts, &Tissue::L4L5Disc(disc))?;
    let name = Path::new("<single-DOF harness>");
    let text = inp::write(&deck, Dialect::Abaqus)?;
    let parsed = inp::parse_str(&text, name)?;
    let model = model_from_input(&parsed, &DeckOptions::default())
        .map_err(|e| Error::invalid(Location::new(name, 0, 0), e.to_string()))?;
    let sol = solve(&model, &SolverOptions::default())
        .map_err(|e| Error::invalid(Location::new(name, 0, 0), format!("{}: {e}", case.name)))?;
    let at = |step: usize| sol.increments.iter().rfind(|r| r.step == step);
    let (Some(s1), Some(s2)) = (at(1), at(2)) else {
        return Err(Error::invalid(Location::new(name, 0, 0), format!("{}: the solve has no step 2", case.name)));
    };
    // The solver names a rigid body by its reference node.
    let elset = format!("VB_{}", Segment::L4.label());
    let body = deck
        .cards_named("RIGID BODY")
        .find(|c| c.get("ELSET").is_some_and(|e| e.eq_ignore_ascii_case(&elset)))
        .and_then(|c| c.get("REF NODE"))
        .unwrap_or_default()
        .to_string();
    let wrench = |r: &crate::fe::results::IncrementResult| {
        r.reactions.iter().find(|x| x.name == body).map(|x| (x.force, x.moment))
    };
    let (Some(w1), Some(w2)) = (wrench(s1), wrench(s2)) else {
        return Err(Error::invalid(Location::new(name, 0, 0), format!("no reaction of rigid body {elset}")));
    };
    // The disc's wrench on L4 is minus the reaction holding L4, taken in the L5 superior node's frame (which
    // the case does not move); moments about L4's reference point, the L4L5 upper surface node.
    let lower: Pose = h.initial[&Unit::L4L5].lower;
    let local = |v: [f64; 3]| lower.axes.transpose() * Vector3::from(v);
    let fe = match case.dof {
        0..=2 => -(local(w2.0) - local(w1.0))[case.dof],
        _ => -(local(w2.1) - local(w1.1))[case.dof - 3] * 1e-3,
    };
    let pressure = |r: &crate::fe::results::IncrementResult| r.cavities.first().map_or(f64::NAN, |c| c.pressure);
    Ok(DofResult {
        name: case.name.into(),
        dof: case.dof,
        value: case.value,
        fe,
        table: table_value(case),
        pressure_standing: pressure(s1),
        pressure: pressure(s2),
    })
}

/// The harness table: one line per case.
pub fn table(results: &[DofResult]) -> String {
    let mut s = String::from(
        "| case | displacement | FE disc | table 2.2 | FE / table | nucleus standing → displaced (MPa) |\n|---|---|---|---|---|---|\n",
    );
    for r in results {
        let (du, fu) = if r.dof < 3 { ("mm", "N") } else { ("°", "N·m") };
        let _ = writeln!(
            s,
            "| {} | {:+} {du} | {:+.1} {fu} | {:+.1} {fu} | {:.2} | {:.3} → {:.3} |",
            r.name,
            r.value,
            r.fe,
            r.table,
            r.ratio(),
            r.pressure_standing,
            r.pressure
        );
    }
    s
}
