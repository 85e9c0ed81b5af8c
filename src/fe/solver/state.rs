//! The drivers of a step (prescribed motions, cavity controls, temperatures, concentrated loads) and their
//! imposition at a step time, rigid bodies placed from their reference points, and the unknowns' updates.

use super::prepare::free_dir_of;
use super::{Assembled, Drivers, LoadKey, Prepared, State, System, NONE};
use crate::fe::cavity;
use crate::fe::condense::{self, CORNERS, RECOVERY};
use crate::fe::error::FeError;
use crate::fe::model::{CavityMode, ConcentratedLoad, Dof, FeModel, LoadTarget, Prescribed, Step};
use crate::kinematics::rotvec_to_matrix;
use nalgebra::Vector3;
use std::collections::BTreeMap;

pub(super) fn current_value(st: &State, dof: Dof) -> f64 {
    match dof {
        Dof::Node { node, dir } => st.u[3 * node + dir],
        Dof::Rigid { body, dof } => st.rp[body][dof],
    }
}

pub(super) fn drivers(
    prep: &Prepared,
    step: &Step,
    st: &State,
    active: &mut BTreeMap<Dof, Prescribed>,
    active_loads: &mut BTreeMap<LoadKey, ConcentratedLoad>,
    held_by: &[[f64; 3]],
) -> Result<Drivers, FeError> {
    let m = prep.model;
    let mut prescribed = Vec::new();
    for p in &step.prescribed {
        let ok = match p.dof {
            Dof::Node { node, dir } => node < m.nodes.len() && dir < 3,
            Dof::Rigid { body, dof } => body < m.rigid_bodies.len() && dof < 6,
        };
        if !ok {
            return Err(FeError::Model(format!("step {}: prescribed {:?} is out of range", step.name, p.dof)));
        }
        active.insert(p.dof, p.clone());
    }
    for (dof, p) in active.iter() {
        let start = current_value(st, *dof);
        // A prescription carried over from an earlier step holds its value (no amplitude, no ramp).
        let carried = !step.prescribed.iter().any(|q| q.dof == *dof);
        let q = if carried { Prescribed { dof: *dof, value: start, amplitude: None } } else { p.clone() };
        prescribed.push((*dof, start, q));
    }
    let v_now: Vec<f64> = (0..m.cavities.len()).map(|c| cavity_volume(prep, st, c)).collect();
    let mut vol_ctrl: Vec<Option<(f64, f64)>> = v_now.iter().map(|&v| Some((v, v))).collect();
    let mut p_ctrl = vec![None; m.cavities.len()];
    for c in &step.cavities {
        let i = c.cavity;
        if i >= m.cavities.len() {
            return Err(FeError::Model(format!("step {}: cavity index {i} out of range", step.name)));
        }
        match c.mode {
            CavityMode::Volume(v) => vol_ctrl[i] = Some((v_now[i], v)),
            CavityMode::VolumeRatio(r) => vol_ctrl[i] = Some((v_now[i], r * prep.v_ref[i])),
            CavityMode::HoldMass => vol_ctrl[i] = Some((v_now[i], v_now[i])),
            CavityMode::Pressure(p) => {
                vol_ctrl[i] = None;
                p_ctrl[i] = Some((st.p[i], p));
            }
        }
    }
    let mut temps = Vec::with_capacity(step.temperatures.len());
    for t in &step.temperatures {
        let start = *st
            .temp
            .get(t.node)
            .ok_or_else(|| FeError::Model(format!("step {}: temperature node out of range", step.name)))?;
        temps.push((t.node, start, t.clone()));
    }
    let nn = m.nodes.len();
    let was_loaded: Vec<LoadKey> = active_loads.keys().copied().collect();
    for l in &step.loads {
        let key = match l.target {
            LoadTarget::Node { node, dir } if node < nn && dir < 3 => {
                if prep.rigid_of[node] != NONE {
                    return Err(FeError::Model(format!(
                        "step {}: load on node {} of a rigid body (load its reference point)",
                        step.name,
                        m.node_label(node)
                    )));
                }
                LoadKey::Node(3 * node + dir)
            }
            LoadTarget::Node { .. } => {
                return Err(FeError::Model(format!("step {}: load on a node out of range", step.name)))
            }
            LoadTarget::Rigid { body, direction } => {
                LoadKey::Rigid(free_dir_of(prep, body, &direction).ok_or_else(|| {
                    FeError::Model(format!("step {}: load on rigid body {body} out of range", step.name))
                })?)
            }
        };
        active_loads.insert(key, l.clone());
    }
    // A rigid direction loaded for the first time was held until now: its load starts from the reaction that held
    // it, as ABAQUS ramps a released reaction down while the new load ramps up.
    let load_now = |key: LoadKey| match key {
        LoadKey::Node(g) => st.load_node.iter().find(|x| x.0 == g).map(|x| x.1).unwrap_or(0.0),
        LoadKey::Rigid(k) if was_loaded.contains(&key) => st.load_rig[k],
        LoadKey::Rigid(k) => {
            let (b, d) = prep.free_dirs[k];
            held_by.get(b).map(|f| (0..3).map(|i| f[i] * d[i]).sum()).unwrap_or(0.0)
        }
    };
    let loads = active_loads
        .iter()
        .map(|(&key, l)| {
            let start = load_now(key);
            // A load carried over from an earlier step holds its value.
            let carried = !step.loads.iter().any(|q| q.target == l.target);
            let l =
                if carried { ConcentratedLoad { target: l.target, value: start, amplitude: None } } else { l.clone() };
            (key, start, l)
        })
        .collect();
    Ok(Drivers { prescribed, vol_ctrl, p_ctrl, temps, loads })
}

pub(super) fn cavity_volume(prep: &Prepared, st: &State, c: usize) -> f64 {
    let x = positions(prep.model, &st.u);
    cavity::volume(&x, &prep.model.cavities[c].faces)
}

pub(super) fn positions(m: &FeModel, u: &[f64]) -> Vec<[f64; 3]> {
    m.nodes.iter().enumerate().map(|(i, x)| [x[0] + u[3 * i], x[1] + u[3 * i + 1], x[2] + u[3 * i + 2]]).collect()
}

/// Fraction of the step's ramp reached at step time t.
pub(super) fn ramp(step: &Step, t: f64) -> f64 {
    if step.duration > 0.0 {
        (t / step.duration).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// Impose the prescribed values, rigid motions and temperatures of step time t.
pub(super) fn impose(prep: &Prepared, step: &Step, d: &Drivers, t: f64, t_total: f64, st: &mut State) {
    let m = prep.model;
    let s = ramp(step, t);
    for (dof, start, p) in &d.prescribed {
        let v = match &p.amplitude {
            Some(a) => p.value * a.at(if a.total_time { t_total } else { t }),
            None => start + s * (p.value - start),
        };
        match *dof {
            Dof::Node { node, dir } => st.u[3 * node + dir] = v,
            Dof::Rigid { body, dof } => st.rp[body][dof] = v,
        }
    }
    st.load_node.clear();
    for (key, start, l) in &d.loads {
        let v = match &l.amplitude {
            Some(a) => l.value * a.at(if a.total_time { t_total } else { t }),
            None => start + s * (l.value - start),
        };
        match *key {
            LoadKey::Node(g) => st.load_node.push((g, v)),
            LoadKey::Rigid(k) => st.load_rig[k] = v,
        }
    }
    for b in 0..m.rigid_bodies.len() {
        place_rigid(prep, st, b);
    }
    for (n, start, tp) in &d.temps {
        st.temp[*n] = match &tp.amplitude {
            Some(a) => tp.value * a.at(if a.total_time { t_total } else { t }),
            None => start + s * (tp.value - start),
        };
    }
    st.pressure.clear();
    st.pressure.extend(step.pressures.iter().map(|l| match &l.amplitude {
        Some(a) => l.value * a.at(if a.total_time { t_total } else { t }),
        None => l.start + s * (l.value - l.start),
    }));
    for (c, pc) in d.p_ctrl.iter().enumerate() {
        if let Some((p0, p1)) = pc {
            st.p[c] = p0 + s * (p1 - p0);
        }
    }
}

/// Translation of rigid body `b`'s reference point: the prescribed part and its free directions.
pub(super) fn rigid_translation(prep: &Prepared, st: &State, b: usize) -> Vector3<f64> {
    let q = st.rp[b];
    let mut t = Vector3::new(q[0], q[1], q[2]);
    for &k in &prep.body_dirs[b] {
        t += Vector3::from(prep.free_dirs[k].1) * st.rig[k];
    }
    t
}

/// Moves rigid body `b`'s nodes with its reference point: x = X_rp + t + R(φ)(X − X_rp).
pub(super) fn place_rigid(prep: &Prepared, st: &mut State, b: usize) {
    let m = prep.model;
    let body = &m.rigid_bodies[b];
    let q = st.rp[b];
    let r = rotvec_to_matrix(&Vector3::new(q[3], q[4], q[5]));
    let x_rp = Vector3::from(body.ref_point);
    let t = rigid_translation(prep, st, b);
    for &n in &body.nodes {
        let x0 = Vector3::from(m.nodes[n]);
        let x = x_rp + t + r * (x0 - x_rp);
        for i in 0..3 {
            st.u[3 * n + i] = x[i] - x0[i];
        }
    }
}

/// Unknown vector update: displacements of free DOFs and cavity multipliers, then the condensed modes from
/// their element's corner increment (recovery data of `at`, the assembly at `base`).
pub(super) fn apply(prep: &Prepared, sys: &System, st: &mut State, base: &State, dx: &[f64], s: f64, at: &Assembled) {
    for (g, &e) in sys.eq.iter().enumerate() {
        if e != NONE {
            st.u[g] = base.u[g] + s * dx[e];
        }
    }
    for (c, &pe) in sys.p_eq.iter().enumerate() {
        if pe != NONE {
            st.p[c] = base.p[c] + s * dx[pe];
        }
    }
    move_free_rigid(prep, sys, st, base, dx, s);
    recover_modes(prep, st, base, s, at);
}

/// Free rigid directions to base + s·dx, and their bodies' nodes with them.
pub(super) fn move_free_rigid(prep: &Prepared, sys: &System, st: &mut State, base: &State, dx: &[f64], s: f64) {
    for &(k, e) in &sys.rig_eq {
        st.rig[k] = base.rig[k] + s * dx[e];
    }
    let mut moved: Vec<usize> = sys.rig_eq.iter().map(|&(k, _)| prep.free_dirs[k].0).collect();
    moved.dedup();
    for b in moved {
        place_rigid(prep, st, b);
    }
}

/// Sets the condensed modes of `st` to base + Δα, Δα = −s K_ii⁻¹ r_i − K_ii⁻¹ K_ic Δu_c with Δu_c = st − base at
/// the corners (a step of length s along the Newton direction scales both terms alike).
pub(super) fn recover_modes(prep: &Prepared, st: &mut State, base: &State, s: f64, at: &Assembled) {
    for (ei, e) in prep.model.elements.iter().enumerate() {
        let Some(c) = prep.condensed(ei) else { continue };
        let du: [f64; CORNERS] = std::array::from_fn(|k| {
            let g = 3 * e.nodes[k / 3] + k % 3;
            st.u[g] - base.u[g]
        });
        let da = condense::recover(&at.recovery[c * RECOVERY..(c + 1) * RECOVERY], &du, s);
        for (m, &n) in e.nodes[CORNERS / 3..].iter().enumerate() {
            for i in 0..3 {
                st.u[3 * n + i] = base.u[3 * n + i] + da[3 * m + i];
            }
        }
    }
}
