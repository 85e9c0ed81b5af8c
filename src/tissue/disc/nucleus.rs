//! The disc's nucleus pressure from a solution of our FE solver, per increment: the fluid cavity's pressure, or
//! the mean hydrostatic pressure of a solid nucleus.

use crate::fe::element;
use crate::fe::model::FeModel;
use crate::fe::results::Solution;

/// Where the nucleus pressure comes from.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum NucleusSource {
    /// A fluid cavity (its Lagrange-multiplier pressure).
    Cavity(usize),
    /// The volume-averaged hydrostatic pressure of a solid element set (index into `element_sets`).
    Solid(usize),
}

/// Name of the canal's CSF fluid cavity (`tissue::canal::cards`).
pub const CSF_CAVITY: &str = "CSF";

/// The nucleus of a model: its fluid cavity named `set_name` (else its first fluid cavity that is neither a
/// prestress carrier nor the CSF), else the solid element set carrying an initial stress, else the element set
/// named `set_name`.
pub fn nucleus_source(model: &FeModel, set_name: &str) -> Option<NucleusSource> {
    let carriers: Vec<usize> = model.prestress.iter().map(|p| p.cavity).collect();
    let fluid: Vec<usize> = (0..model.cavities.len()).filter(|c| !carriers.contains(c)).collect();
    // With several fluid cavities (the canal's CSF beside the nucleus) the nucleus is the one named so.
    let named = fluid.iter().copied().find(|&c| model.cavities[c].name.eq_ignore_ascii_case(set_name));
    // The canal's CSF is never the nucleus, even where it is the only cavity.
    let other = fluid.iter().copied().find(|&c| !model.cavities[c].name.eq_ignore_ascii_case(CSF_CAVITY));
    if let Some(c) = named.or(other) {
        return Some(NucleusSource::Cavity(c));
    }
    let by_name = |n: &str| model.element_sets.iter().position(|s| s.name.eq_ignore_ascii_case(n));
    model.prestress.first().and_then(|p| by_name(&p.name)).or_else(|| by_name(set_name)).map(NucleusSource::Solid)
}

/// Volume-averaged hydrostatic pressure p = p0 − tr σ/3 of elements (each element's mean over its current
/// volume, as its own stress gives it: −U′(J̄) for a mean-dilatation element without thermal load), with
/// displacements `u` and nodal temperatures `temp` (empty: none); p0 from a prestress on them. Elements are
/// weighted by their reference volume.
pub fn solid_mean_pressure(model: &FeModel, u: &[[f64; 3]], temp: &[f64], elements: &[usize]) -> f64 {
    let (sum, vol) =
        element_pressures(model, u, temp, elements).iter().fold((0.0, 0.0), |(s, v), (v0, p)| (s + v0 * p, v + v0));
    if vol > 0.0 {
        sum / vol
    } else {
        f64::NAN
    }
}

/// Each listed element's (reference volume, mean hydrostatic pressure p0 − tr σ/3) as [`solid_mean_pressure`]
/// weighs them; elements that cannot be evaluated are left out.
pub fn element_pressures(model: &FeModel, u: &[[f64; 3]], temp: &[f64], elements: &[usize]) -> Vec<(f64, f64)> {
    let mut p0 = vec![0.0; model.elements.len()];
    for ps in &model.prestress {
        for &e in &ps.elements {
            if let Some(p) = p0.get_mut(e) {
                *p = ps.pressure;
            }
        }
    }
    let mut out = Vec::with_capacity(elements.len());
    // One response for all elements (it carries the tangent's work space).
    let mut r = element::ElementResponse::zero();
    for &e in elements {
        let Some(pre) = crate::fe::solver::precompute_element(model, e) else { continue };
        if crate::fe::solver::respond_at(model, (e, &pre), (u, temp), &mut r).is_some() {
            out.push((pre.v0, p0[e] + r.p_mean));
        }
    }
    out
}

/// Nucleus pressure (MPa) per converged increment; needs `Solution::fields` for a solid nucleus.
pub fn nucleus_pressure(model: &FeModel, sol: &Solution, source: &NucleusSource) -> Vec<f64> {
    sol.increments
        .iter()
        .enumerate()
        .map(|(i, r)| match source {
            NucleusSource::Cavity(c) => r.cavities.get(*c).map(|c| c.pressure).unwrap_or(f64::NAN),
            NucleusSource::Solid(s) => match (sol.fields.get(i), model.element_sets.get(*s)) {
                (Some(u), Some(set)) => {
                    let t = sol.temperatures.get(i).map(Vec::as_slice).unwrap_or(&[]);
                    solid_mean_pressure(model, u, t, &set.elements)
                }
                _ => f64::NAN,
            },
        })
        .collect()
}
