//! The tables of a solve: the per-increment CSV, the cavity CSV, the canal sections CSV and the solve JSON.

use crate::fe::model::FeModel;
use crate::fe::results::Solution;
use crate::tissue::canal::measures::{MeasuredRing, Section};
use crate::tissue::disc::nucleus::NucleusSource;
use nalgebra::Vector3;
use std::fmt::Write as _;

/// The cavity CSV: `step,increment,time,cavity,pressure_mpa,volume_mm3`, one row per increment and cavity.
pub(crate) fn cavity_csv(sol: &Solution) -> String {
    let mut s = String::from("step,increment,time,cavity,pressure_mpa,volume_mm3\n");
    for r in &sol.increments {
        for c in &r.cavities {
            let _ = writeln!(
                s,
                "{},{},{},{},{:.9e},{:.9e}",
                r.step, r.increment, r.total_time, c.name, c.pressure, c.volume
            );
        }
    }
    s
}

/// The sections of the canal's measurement rings at every converged increment (node pairs on the deformed
/// mesh; needs a solve with `keep_fields`), in the increments' order and the rings' order.
pub(crate) fn canal_sections(model: &FeModel, sol: &Solution, rings: &[MeasuredRing]) -> Vec<Vec<Section>> {
    sol.fields
        .iter()
        .map(|u| rings.iter().map(|r| r.section(|n| Vector3::from(model.nodes[n]) + Vector3::from(u[n]))).collect())
        .collect()
}

/// The canal CSV: `step,increment,total_time,angle_deg,level,tissue,ap_mm,lateral_mm,area_mm2,aspect_ratio`,
/// one row per increment and ring (the area is the ellipse formula of table 4.2).
pub(crate) fn canal_csv(
    sol: &Solution,
    rings: &[MeasuredRing],
    sections: &[Vec<Section>],
    angle: &[Option<f64>],
) -> String {
    let mut s =
        String::from("step,increment,total_time,angle_deg,level,tissue,ap_mm,lateral_mm,area_mm2,aspect_ratio\n");
    for (i, (r, secs)) in sol.increments.iter().zip(sections).enumerate() {
        let a = angle.get(i).copied().flatten().map(|a| format!("{a:.6}")).unwrap_or_default();
        for (ring, sec) in rings.iter().zip(secs) {
            let _ = writeln!(
                s,
                "{},{},{:.9e},{a},{},{},{:.9e},{:.9e},{:.9e},{:.9e}",
                r.step,
                r.increment,
                r.total_time,
                ring.level.as_str(),
                ring.tissue.as_str(),
                sec.ap,
                sec.lat,
                sec.area(),
                sec.aspect_ratio()
            );
        }
    }
    s
}

/// Per-increment CSV: step, increment, times, iterations, nucleus pressure, every cavity's pressure and
/// volume, every rigid body's reaction (N, N·mm), every set's max principal log strain and every contact pair's
/// normal force, area and closed slaves.
pub(crate) fn increments_csv(sol: &Solution, nucleus: &[f64], angle: &[Option<f64>]) -> String {
    let mut s = String::from("step,increment,step_time,total_time,iterations,angle_deg,nucleus_pressure_mpa");
    let Some(first) = sol.increments.first() else {
        s.push('\n');
        return s;
    };
    for c in &first.cavities {
        let _ = write!(s, ",{0}_pressure_mpa,{0}_volume_mm3", c.name);
    }
    for r in &first.reactions {
        for q in ["fx", "fy", "fz", "mx", "my", "mz"] {
            let _ = write!(s, ",rp{}_{q}", r.name);
        }
    }
    for st in &first.strains {
        let _ = write!(s, ",{0}_max_log_strain,{0}_max_abs_log_strain,{0}_p99_abs_log_strain", st.name);
    }
    for c in &first.contacts {
        let _ = write!(s, ",{0}_contact_force_n,{0}_contact_area_mm2,{0}_closed_slaves", c.name);
    }
    s.push('\n');
    for (i, r) in sol.increments.iter().enumerate() {
        let a = angle.get(i).copied().flatten().map(|a| format!("{a:.6}")).unwrap_or_default();
        let _ = write!(
            s,
            "{},{},{:.9e},{:.9e},{},{a},{:.9e}",
            r.step,
            r.increment,
            r.time,
            r.total_time,
            r.iterations,
            nucleus.get(i).copied().unwrap_or(f64::NAN)
        );
        for c in &r.cavities {
            let _ = write!(s, ",{:.9e},{:.9e}", c.pressure, c.volume);
        }
        for rr in &r.reactions {
            for v in rr.force.iter().chain(&rr.moment) {
                let _ = write!(s, ",{v:.9e}");
            }
        }
        for st in &r.strains {
            let _ = write!(
                s,
                ",{:.9e},{:.9e},{:.9e}",
                st.max_principal_log_strain, st.max_abs_principal_log_strain, st.p99_abs_principal_log_strain
            );
        }
        for c in &r.contacts {
            let _ = write!(s, ",{:.9e},{:.9e},{}", c.normal_force, c.area, c.closed);
        }
        s.push('\n');
    }
    s
}

/// JSON of a solve: what was not modelled, the nucleus source, and per increment everything the CSV has.
pub(crate) fn solve_json(
    model: &FeModel,
    sol: &Solution,
    source: Option<&NucleusSource>,
    nucleus: &[f64],
    angle: &[Option<f64>],
) -> serde_json::Value {
    let incs: Vec<serde_json::Value> = sol
        .increments
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut v = serde_json::to_value(r).unwrap_or_default();
            if let Some(o) = v.as_object_mut() {
                o.insert(
                    "nucleus_pressure_mpa".into(),
                    serde_json::json!(nucleus.get(i).copied().filter(|p| p.is_finite())),
                );
                o.insert("angle_deg".into(), serde_json::json!(angle.get(i).copied().flatten()));
            }
            v
        })
        .collect();
    serde_json::json!({
        "nodes": model.mesh_nodes(),
        "elements": model.elements.len(),
        "cavities": model.cavities.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
        "rigid_bodies": model.rigid_bodies.len(),
        "ties": model.ties.len(),
        "not_modelled": model.unmodelled,
        "left_out": model.left_out,
        "nucleus": source.map(|s| match s {
            NucleusSource::Cavity(c) => format!("cavity {}", model.cavities.get(*c).map(|c| c.name.as_str()).unwrap_or("")),
            NucleusSource::Solid(e) => format!("solid set {}", model.element_sets.get(*e).map(|s| s.name.as_str()).unwrap_or("")),
        }),
        "increments": incs,
        "stabilised": sol.stabilised,
    })
}
