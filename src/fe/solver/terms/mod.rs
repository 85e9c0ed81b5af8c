//! The residual and tangent terms of the global system, one file per term: elements, concentrated loads, ties,
//! contact, fluid cavities and follower pressure. Each term says which nodes it couples (the sparsity pattern),
//! adds its residual and tangent at an assembly, names the nodes it reaches (they cannot be condensed element
//! modes) and whether it keeps the tangent symmetric; a new load is a new file here and one entry in [`TERMS`].

mod cavities;
pub(super) mod contact;
pub(super) mod damping;
mod elements;
mod loads;
mod pressure;
mod ties;

use super::{Assembled, Prepared, State, System};
use crate::fe::error::FeError;
use crate::fe::model::{FeModel, Step};

/// Every term, in assembly order (the order the residual sums them in).
pub(super) const TERMS: &[&dyn Contribution] = &[
    &elements::Elements,
    &loads::NodeLoads,
    &ties::Ties,
    &contact::Contacts,
    &cavities::Cavities,
    &pressure::Pressures,
    &damping::Viscous,
];

/// What a term sees at one assembly (time-dependent magnitudes are in `st`, set by `state::impose`).
pub(super) struct At<'a> {
    pub prep: &'a Prepared<'a>,
    pub sys: &'a System,
    pub step: &'a Step,
    pub st: &'a State,
    /// Current nodal positions.
    pub x: &'a [[f64; 3]],
    /// Target volume of each volume-controlled cavity.
    pub v_target: &'a [f64],
    /// The tangent values are wanted, not only the residual.
    pub tangent: bool,
}

/// One residual/tangent term of the global system.
pub(super) trait Contribution: Sync {
    /// Declares the tangent entries the term fills: groups of nodes whose DOFs it couples with one another.
    fn couple(&self, prep: &Prepared, c: &mut Coupler) -> Result<(), FeError>;

    /// Adds the term's residual and tangent at `at` into `a`; returns the square of the force scale it adds to
    /// the reference force (the largest over the terms is taken), or Err(element index) if an element inverts.
    fn add(&self, at: &At, a: &mut Assembled) -> Result<f64, usize>;

    /// Pushes the nodes the term acts on besides the elements' own (an element's internal nodes that any term
    /// reaches are not condensed).
    fn reaches(&self, _model: &FeModel, _nodes: &mut Vec<usize>) {}

    /// Whether the term's tangent in `step` is symmetric.
    fn symmetric(&self, _step: &Step) -> bool {
        true
    }
}

/// Collects the sparsity pattern's columns from the terms' node groups.
pub(super) struct Coupler<'a> {
    /// Equation of each node DOF (NONE when it is not an unknown).
    pub eq: &'a [usize],
    /// Per node DOF of a body with a loaded free direction: the equations it follows.
    pub rig_map: &'a [Vec<(usize, f64)>],
    /// Equation of each cavity's multiplier (NONE when pressure-controlled).
    pub p_eq: &'a [usize],
    /// Row indices per column.
    pub cols: Vec<Vec<usize>>,
    scratch: Vec<usize>,
}

impl<'a> Coupler<'a> {
    /// An empty pattern of `n` columns over the given numbering.
    pub fn new(eq: &'a [usize], rig_map: &'a [Vec<(usize, f64)>], p_eq: &'a [usize], n: usize) -> Self {
        Coupler { eq, rig_map, p_eq, cols: vec![Vec::new(); n], scratch: Vec::new() }
    }

    /// The equations node DOF `g` moves with, appended to `out`.
    pub(crate) fn targets_of(&self, g: usize, out: &mut Vec<usize>) {
        super::targets_of(self.eq, self.rig_map, g, |e, _| out.push(e));
    }

    /// Couples every DOF of `nodes` with every other.
    pub fn nodes(&mut self, nodes: &[usize]) {
        let mut ts = std::mem::take(&mut self.scratch);
        ts.clear();
        for &a in nodes {
            for i in 0..3 {
                self.targets_of(3 * a + i, &mut ts);
            }
        }
        for &r in &ts {
            for &c in &ts {
                self.cols[c].push(r);
            }
        }
        self.scratch = ts;
    }
}
