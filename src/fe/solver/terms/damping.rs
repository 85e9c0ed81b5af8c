//! Viscous stabilisation of a static step (`*STATIC, STABILIZE`): nodal dashpots that resist the motion within
//! an increment, so that a local instability (a thin wall buckling, a body floating before it touches) is
//! passed slowly instead of stopping Newton on a singular tangent.
//!
//! As in ABAQUS/Standard: the viscous force on a free node DOF is c·m·(u − u₀)/Δt, m the node's unit-density
//! lumped mass (its share of the elements' reference volume), u₀ its displacement at the start of the
//! increment and Δt the increment of step time. The first increment is solved without damping; c is then set so
//! that, with it, that increment would have dissipated the given fraction of the strain energy it stored. The
//! dissipated energy is summed over the step and reported beside the strain energy, since a large ratio means
//! the damping, not the model, carried the load.

use super::elements::{respond, Scratch};
use super::{At, Contribution, Coupler};
use crate::fe::error::FeError;
use crate::fe::solver::{positions, Assembled, Prepared, State, System, NONE};

/// The step's damping: its factor and the increment it acts over.
#[derive(Clone, Debug, Default)]
pub(in crate::fe::solver) struct Damping {
    /// c (1/time): zero until calibrated, and in steps without stabilisation.
    pub factor: f64,
    /// Displacements at the start of the increment.
    pub u0: Vec<f64>,
    /// The increment of step time.
    pub dt: f64,
    /// Energy dissipated by the dashpots in the step's converged increments.
    pub dissipated: f64,
}

/// The dashpots' residual and (diagonal) tangent.
pub(in crate::fe::solver) struct Viscous;

impl Contribution for Viscous {
    fn couple(&self, _prep: &Prepared, _c: &mut Coupler) -> Result<(), FeError> {
        // Diagonal entries only, which every node of an element already has.
        Ok(())
    }

    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize> {
        let d = &at.sys.damping;
        if d.factor <= 0.0 || d.dt <= 0.0 || d.u0.len() != at.st.u.len() {
            return Ok(0.0);
        }
        for (g, m) in free_masses(at.prep, at.sys) {
            let k = d.factor * m / d.dt;
            a.r[g] += k * (at.st.u[g] - d.u0[g]);
            if at.tangent {
                at.sys.add(&mut a.values, g, g, k);
            }
        }
        Ok(0.0)
    }
}

/// Every free node DOF with a positive lumped mass, and that mass.
fn free_masses<'a>(prep: &'a Prepared, sys: &'a System) -> impl Iterator<Item = (usize, f64)> + 'a {
    prep.node_volume
        .iter()
        .enumerate()
        .filter(|(_, &m)| m > 0.0)
        .flat_map(|(n, &m)| (3 * n..3 * n + 3).map(move |g| (g, m)))
        .filter(|&(g, _)| sys.eq[g] != NONE)
}

/// Σ m |u − u₀|² over the free node DOFs: the dissipated energy of a unit factor over a unit time.
pub(in crate::fe::solver) fn motion_norm(prep: &Prepared, sys: &System, u: &[f64], u0: &[f64]) -> f64 {
    free_masses(prep, sys).map(|(g, m)| m * (u[g] - u0[g]).powi(2)).sum()
}

/// The strain energy stored in the elements at state `st` (C3D8I elements at their corner displacements, their
/// modes left out).
pub(in crate::fe::solver) fn strain_energy(prep: &Prepared, st: &State) -> f64 {
    let x = positions(prep.model, &st.u);
    let mut scratch = Scratch::new();
    (0..prep.model.elements.len())
        .filter_map(|ei| respond(prep, &x, &st.temp, ei, false, &mut scratch).map(|()| scratch.out.energy))
        .sum()
}
