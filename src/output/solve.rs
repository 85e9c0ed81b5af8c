//! The tables of a solve: the per-increment CSV, the cavity CSV, the canal sections CSV and the solve JSON.

use crate::fe::model::{FeModel, RigidBody};
use crate::fe::results::Solution;
use crate::tissue::canal::cards::DURA_CE_PAIR;
use crate::tissue::canal::measures::{caliper, MeasuredRing, Section, Tissue};
use crate::tissue::canal::section::{around_origin, cut, rigid_fit, Plane, RigidMotion};
use crate::tissue::disc::nucleus::{NucleusSource, CSF_CAVITY};
use nalgebra::Vector3;
use std::collections::HashMap;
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

/// One value per ring at each converged increment, in the increments' order.
pub(crate) type PerIncrement<T> = [Vec<T>];

/// A section caliper taken at every increment (canal-model §8.1, the diagnostic beside the node pairs): a ring's
/// plane in the reference configuration, the rigid bodies that carry it, and the tissue surface it cuts.
pub(crate) struct CaliperCut {
    /// The plane in the reference configuration.
    pub plane: Plane,
    /// Indices into `FeModel::rigid_bodies` of the bones the plane moves with (by their mean motion; none: the
    /// plane stays in place).
    pub bodies: Vec<usize>,
    /// The tissue's free boundary faces (solver node indices), shared by the levels that cut the same part.
    pub faces: std::rc::Rc<[Vec<usize>]>,
}

/// The caliper's section of each cut at every converged increment (needs a solve with `keep_fields`): the
/// plane moved with its bones' rigid motion fitted to their nodes, the tissue's contour around the plane's
/// origin, its chords through the contour's centroid; `None` where a cut is missing or finds no contour.
pub(crate) fn canal_calipers(
    model: &FeModel,
    sol: &Solution,
    cuts: &[Option<CaliperCut>],
) -> Vec<Vec<Option<Section>>> {
    let reference =
        |b: &RigidBody| -> Vec<Vector3<f64>> { b.nodes.iter().map(|&n| Vector3::from(model.nodes[n])).collect() };
    let bodies: Vec<Vec<Vector3<f64>>> = model.rigid_bodies.iter().map(reference).collect();
    sol.fields
        .iter()
        .map(|u| {
            let x = |n: usize| Vector3::from(model.nodes[n]) + Vector3::from(u[n]);
            let mut motions: HashMap<usize, Option<RigidMotion>> = HashMap::new();
            cuts.iter()
                .map(|c| {
                    let c = c.as_ref()?;
                    let moved: Option<Vec<_>> = c
                        .bodies
                        .iter()
                        .map(|&b| {
                            *motions.entry(b).or_insert_with(|| {
                                let now: Vec<Vector3<f64>> =
                                    model.rigid_bodies[b].nodes.iter().map(|&n| x(n)).collect();
                                rigid_fit(&bodies[b], &now)
                            })
                        })
                        .collect();
                    let plane = if c.bodies.is_empty() { c.plane } else { c.plane.moved_by_mean(&moved?)? };
                    caliper(around_origin(&cut(&c.faces, x, &plane))?)
                })
                .collect()
        })
        .collect()
}

/// The canal CSV: `step,increment,total_time,angle_deg,level,tissue,ap_mm,lateral_mm,area_mm2,aspect_ratio,
/// caliper_ap_mm,caliper_lateral_mm`, one row per increment and ring (the area is the ellipse formula of table
/// 4.2; the caliper's columns are empty where it found no section).
pub(crate) fn canal_csv(
    sol: &Solution,
    rings: &[MeasuredRing],
    (sections, calipers): (&[Vec<Section>], &[Vec<Option<Section>>]),
    angle: &[Option<f64>],
) -> String {
    let mut s = String::from(
        "step,increment,total_time,angle_deg,level,tissue,ap_mm,lateral_mm,area_mm2,aspect_ratio,caliper_ap_mm,\
         caliper_lateral_mm\n",
    );
    for (i, (r, secs)) in sol.increments.iter().zip(sections).enumerate() {
        let a = angle.get(i).copied().flatten().map(|a| format!("{a:.6}")).unwrap_or_default();
        for (k, (ring, sec)) in rings.iter().zip(secs).enumerate() {
            let cal = calipers
                .get(i)
                .and_then(|c| c.get(k).copied().flatten())
                .map(|c| format!("{:.9e},{:.9e}", c.ap, c.lat))
                .unwrap_or_else(|| ",".into());
            let _ = writeln!(
                s,
                "{},{},{:.9e},{a},{},{},{:.9e},{:.9e},{:.9e},{:.9e},{cal}",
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

/// Lengths measured on the deformed mesh at each converged increment (empty where the deck names no nodes).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct CanalLengths {
    /// The L4 SCD pair's distance (mm).
    pub scd: Vec<f64>,
    /// The cauda equina axis polyline's length, cap to cap (mm).
    pub sac: Vec<f64>,
}

impl CanalLengths {
    /// The lengths of `model`'s SCD pair and CE axis (solver node indices) at every increment of `sol`.
    pub fn of(model: &FeModel, sol: &Solution, scd_pair: Option<[usize; 2]>, axis: &[usize]) -> Self {
        let mut out = CanalLengths::default();
        for u in &sol.fields {
            let (scd, sac) = Self::at(scd_pair, axis, |n| Vector3::from(model.nodes[n]) + Vector3::from(u[n]));
            out.scd.extend(scd);
            out.sac.extend(sac);
        }
        out
    }

    /// The SCD and the CE axis's length with node `n` at `x(n)`; `None` where the deck names no such nodes.
    pub fn at(
        scd_pair: Option<[usize; 2]>,
        axis: &[usize],
        x: impl Fn(usize) -> Vector3<f64>,
    ) -> (Option<f64>, Option<f64>) {
        let scd = scd_pair.map(|[p, q]| (x(p) - x(q)).norm());
        let sac = (axis.len() > 1).then(|| axis.windows(2).map(|w| (x(w[1]) - x(w[0])).norm()).sum());
        (scd, sac)
    }
}

/// A segment set's tissue and its (largest von Mises, largest pressure) stress at every converged increment (MPa).
pub(crate) type SegmentStress = (Tissue, Vec<(f64, f64)>);

/// The largest von Mises stress and the largest pressure stress −tr σ/3 (MPa) over each segment set's elements
/// (element-mean Cauchy stress) at every converged increment (canal-model §8.7; needs `keep_fields`), per tissue
/// whose set the model has.
pub(crate) fn segment_stresses(model: &FeModel, sol: &Solution) -> Vec<SegmentStress> {
    let mut r = crate::fe::element::ElementResponse::zero();
    r.want_stress = true;
    let mut out = Vec::new();
    for (set, tissue) in SEGMENT_SETS {
        let Some(set) = model.element_sets.iter().find(|s| s.name.eq_ignore_ascii_case(set)) else { continue };
        // The reference geometry once, for every increment.
        let pre: Vec<_> =
            set.elements.iter().filter_map(|&e| Some((e, crate::fe::solver::precompute_element(model, e)?))).collect();
        let per_increment = sol
            .fields
            .iter()
            .enumerate()
            .map(|(k, u)| {
                let temp = sol.temperatures.get(k).map(Vec::as_slice).unwrap_or(&[]);
                let (mut mises, mut pressure) = (f64::NAN, f64::NAN);
                for (e, p) in &pre {
                    if crate::fe::solver::respond_at(model, (*e, p), (u, temp), &mut r).is_some() {
                        mises = mises.max(crate::fe::element::von_mises(&r.sigma_mean));
                        pressure = pressure.max(r.p_mean);
                    }
                }
                (mises, pressure)
            })
            .collect();
        out.push((tissue, per_increment));
    }
    out
}

/// Element sets whose largest absolute principal log strain is the canal's segment strain (canal-model §8.6).
pub const SEGMENT_SETS: [(&str, Tissue); 2] = [("DURA_SEG", Tissue::Dura), ("CE_SEG", Tissue::CaudaEquina)];

/// One grade's history at the MSD frames: frame k sits at time `frame_times[k]` of the last step (the flexion),
/// frame 0 at the end of the step before it; every measure is linear between the converged increments that
/// bracket a frame. Only the frames the solve reached.
pub(crate) fn canal_history(
    sol: &Solution,
    (rings, sections, calipers): (&[MeasuredRing], &PerIncrement<Section>, &PerIncrement<Option<Section>>),
    (lengths, stresses): (&CanalLengths, &[SegmentStress]),
    frame_times: &[f64],
    angles_deg: &[f64],
) -> crate::tissue::canal::measures::GradeHistory {
    use crate::tissue::canal::measures::GradeHistory;
    let last = sol.increments.last().map_or(0, |r| r.step);
    // (step time, increment index) of the flexion's points, the previous step's end first.
    let mut points: Vec<(f64, usize)> = Vec::new();
    if let Some(k) = sol.increments.iter().rposition(|r| r.step + 1 == last) {
        points.push((0.0, k));
    }
    points.extend(sol.increments.iter().enumerate().filter(|(_, r)| r.step == last).map(|(k, r)| (r.time, k)));
    let at = |t: f64| -> Option<(usize, usize, f64)> {
        let j = points.iter().position(|p| p.0 >= t - 1e-9)?;
        if j == 0 || (points[j].0 - t).abs() <= 1e-9 {
            return Some((points[j].1, points[j].1, 0.0));
        }
        let (a, b) = (points[j - 1], points[j]);
        Some((a.1, b.1, (t - a.0) / (b.0 - a.0)))
    };
    let reached: Vec<(usize, usize, f64)> = frame_times.iter().map_while(|&t| at(t)).collect();
    let lerp = |x: f64, y: f64, f: f64| x + (y - x) * f;
    let mut h =
        GradeHistory { angles_deg: angles_deg.iter().take(reached.len()).copied().collect(), ..Default::default() };
    for (i, ring) in rings.iter().enumerate() {
        let s = reached
            .iter()
            .map(|&(a, b, f)| {
                let (x, y) = (sections[a][i], sections[b][i]);
                Section { ap: lerp(x.ap, y.ap, f), lat: lerp(x.lat, y.lat, f) }
            })
            .collect();
        h.sections.push(((ring.level, ring.tissue), s));
        let at = |k: usize| calipers.get(k).and_then(|c| c.get(i).copied().flatten());
        let c: Option<Vec<Section>> = reached
            .iter()
            .map(|&(a, b, f)| {
                let (x, y) = (at(a)?, at(b)?);
                Some(Section { ap: lerp(x.ap, y.ap, f), lat: lerp(x.lat, y.lat, f) })
            })
            .collect();
        if let Some(c) = c.filter(|c| !c.is_empty()) {
            h.calipers.push(((ring.level, ring.tissue), c));
        }
    }
    // A per-increment scalar at the frames, if every bracketing increment has it.
    let series = |value: &dyn Fn(usize) -> Option<f64>| -> Option<Vec<f64>> {
        let v: Option<Vec<f64>> = reached.iter().map(|&(a, b, f)| Some(lerp(value(a)?, value(b)?, f))).collect();
        v.filter(|v| !v.is_empty())
    };
    for (set, tissue) in SEGMENT_SETS {
        let strain = |k: usize| sol.increments[k].strains.iter().find(|s| s.name.eq_ignore_ascii_case(set));
        if let Some(e) = series(&|k| strain(k).map(|s| s.max_abs_principal_log_strain)) {
            h.max_log_strain.push((tissue, e));
        }
        if let Some(e) = series(&|k| strain(k).map(|s| s.p99_abs_principal_log_strain)) {
            h.p99_log_strain.push((tissue, e));
        }
    }
    for (tissue, per_increment) in stresses {
        let at = |k: usize| per_increment.get(k).copied();
        if let (Some(mises), Some(pressure)) = (series(&|k| at(k).map(|v| v.0)), series(&|k| at(k).map(|v| v.1))) {
            h.max_mises_mpa.push((*tissue, mises));
            h.max_pressure_mpa.push((*tissue, pressure));
        }
    }
    let csf = |k: usize| {
        sol.increments[k].cavities.iter().find(|c| c.name.eq_ignore_ascii_case(CSF_CAVITY)).map(|c| c.pressure)
    };
    h.csf_pressure_mpa = series(&csf).unwrap_or_default();
    h.scd_mm = series(&|k| lengths.scd.get(k).copied()).unwrap_or_default();
    h.sac_length_mm = series(&|k| lengths.sac.get(k).copied()).unwrap_or_default();
    let pair = format!("{}/{}", DURA_CE_PAIR.0, DURA_CE_PAIR.1);
    let contact = |k: usize| sol.increments[k].contacts.iter().find(|c| c.name.eq_ignore_ascii_case(&pair));
    if let (Some(force), Some(area)) =
        (series(&|k| contact(k).map(|c| c.normal_force)), series(&|k| contact(k).map(|c| c.area)))
    {
        h.dura_ce_contact = force.into_iter().zip(area).collect();
    }
    h
}

/// One grade's per-frame CSV: `angle_deg,level,tissue,measure,value,percent` (measures `ap`, `lateral`, `area`,
/// `aspect_ratio` in mm, mm² or 1, and % of the grade-0 value at the start of flexion; the same of the section
/// caliper as `caliper_ap` … `caliper_aspect_ratio`, in % of the grade-0 caliper's value; the segment's
/// `max_log_strain`, `p99_log_strain`, `max_mises_mpa` and `max_pressure_mpa` (−tr σ/3), level `segment`; the canal's `scd_mm` at L4; the cauda equina's
/// `axis_length_mm`, the CSF's `pressure_mpa` and the dura-cauda equina `contact_force_n` and
/// `contact_area_mm2`, level `sac`; these with no percent).
pub(crate) fn canal_frames_csv(
    h: &crate::tissue::canal::measures::GradeHistory,
    b: &crate::tissue::canal::measures::Baseline,
) -> String {
    use crate::tissue::canal::measures::percent_change;
    let mut s = String::from("angle_deg,level,tissue,measure,value,percent\n");
    let values =
        |x: &Section| [("ap", x.ap), ("lateral", x.lat), ("area", x.area()), ("aspect_ratio", x.aspect_ratio())];
    for (k, a) in h.angles_deg.iter().enumerate() {
        for ((level, tissue), secs) in &h.sections {
            let x0 = b.section(*level, *tissue).map(|x| values(&x).map(|(_, v)| v));
            for (i, (m, v)) in values(&secs[k]).into_iter().enumerate() {
                let x0 = x0.map(|x| x[i]);
                let pct = x0.map(|x0| format!("{:.6}", percent_change(v, x0))).unwrap_or_default();
                let _ = writeln!(s, "{a},{},{},{m},{v:.9e},{pct}", level.as_str(), tissue.as_str());
            }
        }
        for ((level, tissue), secs) in &h.calipers {
            let x0 = b.caliper(*level, *tissue).map(|x| values(&x).map(|(_, v)| v));
            for (i, (m, v)) in values(&secs[k]).into_iter().enumerate() {
                let pct = x0.map(|x| format!("{:.6}", percent_change(v, x[i]))).unwrap_or_default();
                let _ = writeln!(s, "{a},{},{},caliper_{m},{v:.9e},{pct}", level.as_str(), tissue.as_str());
            }
        }
        for (measure, curves) in [
            ("max_log_strain", &h.max_log_strain),
            ("p99_log_strain", &h.p99_log_strain),
            ("max_mises_mpa", &h.max_mises_mpa),
            ("max_pressure_mpa", &h.max_pressure_mpa),
        ] {
            for (tissue, e) in curves {
                let _ = writeln!(s, "{a},segment,{},{measure},{:.9e},", tissue.as_str(), e[k]);
            }
        }
        if let Some(d) = h.scd_mm.get(k) {
            let _ = writeln!(s, "{a},L4,canal,scd_mm,{d:.9e},");
        }
        if let Some(l) = h.sac_length_mm.get(k) {
            let _ = writeln!(s, "{a},sac,cauda_equina,axis_length_mm,{l:.9e},");
        }
        if let Some(p) = h.csf_pressure_mpa.get(k) {
            let _ = writeln!(s, "{a},sac,csf,pressure_mpa,{p:.9e},");
        }
        if let Some((force, area)) = h.dura_ce_contact.get(k) {
            let _ = writeln!(s, "{a},sac,dura_cauda_equina,contact_force_n,{force:.9e},");
            let _ = writeln!(s, "{a},sac,dura_cauda_equina,contact_area_mm2,{area:.9e},");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::results::{CavityResult, ContactResult, IncrementResult, SetStrain};
    use crate::tissue::canal::measures::{Level, Tissue};

    fn inc(step: usize, time: f64, strain: f64) -> IncrementResult {
        IncrementResult {
            step,
            step_name: String::new(),
            increment: 1,
            time,
            total_time: time,
            iterations: 1,
            // The CSF at 1 + strain kPa, the dura-CE pair carrying 10·strain N over 100·strain mm².
            cavities: vec![CavityResult { name: "CSF".into(), pressure: 1e-3 * (1.0 + strain), volume: 1.0 }],
            reactions: vec![],
            strains: vec![SetStrain {
                name: "CE_SEG".into(),
                max_principal_log_strain: strain,
                max_abs_principal_log_strain: strain,
                p99_abs_principal_log_strain: strain / 2.0,
            }],
            contacts: vec![ContactResult {
                name: "CE_SURFACE/DURA_INNER".into(),
                normal_force: 10.0 * strain,
                area: 100.0 * strain,
                closed: 1,
            }],
        }
    }

    /// Frames between increments are linear interpolations; frame 0 is the previous step's end; frames the
    /// solve did not reach are left out.
    #[test]
    fn canal_history_interpolates_at_the_frames() {
        let sol = Solution {
            increments: vec![inc(1, 1.0, 9.0), inc(2, 1.0, 0.1), inc(3, 0.5, 0.2), inc(3, 2.0, 0.5)],
            ..Default::default()
        };
        let ring = MeasuredRing { level: Level::L4, tissue: Tissue::CaudaEquina, nodes: [0; 4] };
        // AP 4 + t and lateral 4 − t/2 in step 3's time (4 at the end of step 2).
        let sec = |t: f64| vec![Section { ap: 4.0 + t, lat: 4.0 - t / 2.0 }];
        let sections = vec![sec(-9.0), sec(0.0), sec(0.5), sec(2.0)];
        let lengths = CanalLengths { scd: vec![12.0, 11.0, 10.5, 9.0], sac: vec![] };
        // The caliper as the node pairs, 0.1 mm wider, at every increment but the first (which no frame uses).
        let calipers: Vec<Vec<Option<Section>>> = sections
            .iter()
            .enumerate()
            .map(|(k, s)| vec![(k > 0).then(|| Section { ap: s[0].ap + 0.1, lat: s[0].lat + 0.1 })])
            .collect();
        // Stresses per increment: Mises 1, 2, 3, 4 MPa, pressure 10 times less.
        let stresses = vec![(Tissue::Dura, (1..=4).map(|k| (k as f64, k as f64 / 10.0)).collect())];
        let h = canal_history(
            &sol,
            (&[ring], &sections, &calipers),
            (&lengths, &stresses),
            &[0.0, 1.0, 2.0, 3.0],
            &[0.0, -1.0, -2.0, -3.0],
        );
        assert_eq!(h.angles_deg, [0.0, -1.0, -2.0]);
        // Frame 1 sits a third of the way from increment 2 to 3 (as the strain below).
        let (m, p) = (&h.max_mises_mpa[0].1, &h.max_pressure_mpa[0].1);
        assert!((m[1] - (3.0 + 1.0 / 3.0)).abs() < 1e-12 && (p[1] - (0.3 + 0.1 / 3.0)).abs() < 1e-12, "{m:?} {p:?}");
        let c = &h.calipers[0].1;
        assert!((c[1].ap - 5.1).abs() < 1e-12 && (c[1].lat - 3.6).abs() < 1e-12, "{c:?}");
        // Its rows in the frames CSV, in % of its own grade-0 baseline (frame 0: 4.1 mm; frame 2: 6.1 mm).
        let csv = canal_frames_csv(&h, &crate::tissue::canal::measures::Baseline::of_grade0(&h));
        assert!(csv.contains("0,L4,cauda_equina,caliper_ap,4.100000000e0,0.000000\n"), "{csv}");
        assert!(csv.contains("-2,L4,cauda_equina,caliper_ap,6.100000000e0,48.780488\n"), "{csv}");
        let mut gap = calipers.clone();
        gap[2][0] = None;
        let missing = canal_history(&sol, (&[ring], &sections, &gap), (&lengths, &[]), &[0.0, 1.0], &[0.0, -1.0]);
        assert!(missing.calipers.is_empty(), "a frame without the caliper's section leaves the curve out");
        let s = h.sections_of(Level::L4, Tissue::CaudaEquina).unwrap();
        for (k, t) in [0.0, 1.0, 2.0].iter().enumerate() {
            assert!((s[k].ap - (4.0 + t)).abs() < 1e-12 && (s[k].lat - (4.0 - t / 2.0)).abs() < 1e-12, "{k}");
        }
        // Strain 0.1 at frame 0, 0.2 + (0.5 − 0.2)·(1 − 0.5)/1.5 = 0.3 at frame 1, 0.5 at frame 2.
        let e = h.strain_of(Tissue::CaudaEquina).unwrap();
        assert!((e[0] - 0.1).abs() < 1e-12 && (e[1] - 0.3).abs() < 1e-12 && (e[2] - 0.5).abs() < 1e-12, "{e:?}");
        assert!(h.strain_of(Tissue::Dura).is_none());
        // The other per-increment scalars follow the same interpolation: 0.1, 0.3, 0.5 scaled.
        let p99 = &h.p99_log_strain[0].1;
        assert!((p99[1] - 0.15).abs() < 1e-12, "{p99:?}");
        let csf = &h.csf_pressure_mpa;
        assert!((csf[0] - 1.1e-3).abs() < 1e-15 && (csf[1] - 1.3e-3).abs() < 1e-15 && (csf[2] - 1.5e-3).abs() < 1e-15);
        // SCD 11 at frame 0, 10.5 + (9 − 10.5)·(1 − 0.5)/1.5 = 10 at frame 1, 9 at frame 2.
        assert_eq!(h.scd_mm, [11.0, 10.0, 9.0]);
        assert!(h.sac_length_mm.is_empty());
        let (f, a) = h.dura_ce_contact[1];
        assert!((f - 3.0).abs() < 1e-12 && (a - 30.0).abs() < 1e-12, "{f} {a}");
    }
}
