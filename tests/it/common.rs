//! Shared test fixtures: a synthetic but plausible lumbar VKS history built by hand.
#![allow(dead_code)]

use kdfem::anatomy::Unit;
use kdfem::kinematics::rotation::rot_z;
use kdfem::kinematics::{rotvec_to_matrix, NodePair, Pose, UnitSeries, Vks, VksHistory};
use nalgebra::Vector3;

/// Standing surface-node poses: a lordotic column, disc heights of table 2.2, bodies 27 mm tall.
pub fn standing() -> Vec<(Unit, NodePair)> {
    let heights = [0.00896, 0.00736, 0.00906, 0.00868, 0.00741, 0.00671];
    let wedge_deg: [f64; 6] = [10.0, 8.0, 6.0, 4.0, 3.0, 2.0];
    let mut lower = Pose { r: Vector3::new(0.0, 0.0, 0.0), axes: rot_z(30f64.to_radians()) };
    let mut out = Vec::new();
    for (k, u) in Unit::DISCS.iter().enumerate() {
        let upper = lower.then(&Vks {
            t: Vector3::new(0.0005, heights[k], 0.0),
            r: Vector3::new(0.0, 0.0, -wedge_deg[k].to_radians()),
        });
        out.push((*u, NodePair { upper, lower }));
        // Next lower node: across the vertebral body (27 mm), with a small anatomical tilt.
        lower = upper.then(&Vks { t: Vector3::new(-0.001, 0.027, 0.0), r: Vector3::new(0.0, 0.0, -0.02) });
    }
    out
}

/// A flexion history 0° → −30° of thorax-pelvis angle with coupled lateral and axial components,
/// `n` frames, 1 s apart; the first frame equals the standing configuration.
pub fn flexion_history(n: usize) -> VksHistory {
    let stand = standing();
    let mut h = VksHistory {
        times: (0..n).map(|k| k as f64).collect(),
        input_angle_deg: Some((0..n).map(|k| -30.0 * k as f64 / (n - 1).max(1) as f64).collect()),
        ..Default::default()
    };
    let share = [0.0578, 0.1021, 0.1469, 0.1895, 0.2318, 0.2539];
    for (k, (u, pair)) in stand.iter().enumerate() {
        let s0 = pair.lower.relative(&pair.upper);
        let mut series = UnitSeries::default();
        for f in 0..n {
            let a = -30f64.to_radians() * f as f64 / (n - 1).max(1) as f64 * share[k];
            let extra = rotvec_to_matrix(&Vector3::new(0.1 * a, 0.05 * a, a));
            let r = kdfem::kinematics::matrix_to_rotvec(&(rotvec_to_matrix(&s0.r) * extra));
            let t = s0.t + Vector3::new(-0.004 * a, 0.0008 * a, 0.0002 * a);
            series.vks.push(Vks { t, r });
        }
        h.units.insert(*u, series);
        h.initial.insert(*u, *pair);
    }
    h.meta.insert("Main.Study.Model".into(), "\"synthetic test history\"".into());
    h
}

/// The ccx binary, or None (the caller skips) where it is not installed; in CI (`CI=true`) a missing ccx is a
/// failure, because `make test` installs it.
pub fn ccx_or_skip() -> Option<std::path::PathBuf> {
    match kdfem::ccx::find() {
        Some(c) => Some(c),
        None if std::env::var("CI").as_deref() == Ok("true") => {
            panic!("ccx (calculix-ccx) is required in CI: `make test` installs it")
        }
        None => {
            eprintln!("skipping: ccx not found on PATH (apt-get install calculix-ccx)");
            None
        }
    }
}

/// Boundary faces of a solid mesh (faces used by one element only), outward as the elements list them.
pub fn boundary_faces(m: &kdfem::fe::FeModel) -> Vec<Vec<usize>> {
    use std::collections::HashMap;
    let mut count: HashMap<Vec<usize>, (usize, Vec<usize>)> = HashMap::new();
    for e in &m.elements {
        for f in e.kind.faces() {
            let face: Vec<usize> = f.iter().map(|&k| e.nodes[k]).collect();
            let mut key = face.clone();
            key.sort_unstable();
            count.entry(key).or_insert((0, face)).0 += 1;
        }
    }
    count.into_values().filter(|(c, _)| *c == 1).map(|(_, f)| f).collect()
}
