//! The canal mesh on the default subject's standing skeleton against the specification's reference geometry
//! (canal-model §10.1): dura OD 6.5 / ID 5.5 mm, CE 4.0 mm, CSF gap 0.75 mm, areas by the ellipse formula,
//! SCD 12.75 mm at L4; every element with positive Jacobians; the CSF cavity closed, with the volume of the
//! polygonal annulus swept along the tube (Pappus: section area × the length of the centroid's path, the
//! centreline; the section's polygon of nc sides on circles of radius r has area (nc/2)·r²·sin(2π/nc)).

use kdfem::anatomy::geometry::default_geometry;
use kdfem::tissue::canal::geometry::{bones_of, Canal, CanalShape};
use kdfem::tissue::canal::measures::Section;
use kdfem::tissue::canal::mesh::{canal_mesh, CanalMesh, CanalMeshOptions, CanalPart, NodeRing, CAP_MM};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Node positions of each C3D8 face (S1 … S6), in ABAQUS's order.
const FACES: [[usize; 4]; 6] = [[0, 1, 2, 3], [4, 7, 6, 5], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]];

fn default_canal() -> (Canal, CanalMesh, CanalMeshOptions) {
    let bones = bones_of(&default_geometry()).expect("the default subject has every canal bone");
    let canal = Canal::place(&bones, CanalShape::default()).expect("placed");
    let o = CanalMeshOptions::default();
    let mesh = canal_mesh(&canal, &o);
    (canal, mesh, o)
}

fn section(m: &CanalMesh, r: &NodeRing) -> Section {
    let p = r.nodes.map(|n| m.nodes[n]);
    Section::from_nodes(p[0], p[1], p[2], p[3])
}

#[test]
fn reference_dimensions_at_both_levels() {
    let (canal, m, _) = default_canal();
    for rings in [&m.l4, &m.ivd] {
        let (od, id, ce) = (section(&m, &rings.dura_outer), section(&m, &rings.dura_inner), section(&m, &rings.ce));
        for (s, d) in [(od, 6.5), (id, 5.5), (ce, 4.0)] {
            assert!((s.ap - d).abs() < 1e-9 && (s.lat - d).abs() < 1e-9, "{s:?} against {d}");
        }
        assert!(((id.ap - ce.ap) / 2.0 - 0.75).abs() < 1e-9, "CSF gap");
        assert!((od.area() - 33.18).abs() < 0.005 && (id.area() - 23.76).abs() < 0.005);
        assert!((ce.area() - 12.566).abs() < 0.0005 && (od.aspect_ratio() - 1.0).abs() < 1e-12);
    }
    let scd = (m.nodes[m.scd_pair[0]] - m.nodes[m.scd_pair[1]]).norm();
    assert!((scd - 12.75).abs() < 1e-9, "SCD at L4 {scd}");
    // The L4 ring is centred on the L4 plane, and the two levels are ordered cranial to caudal.
    assert!(
        canal.l4_arc < canal.ivd_arc && canal.segment_arcs.0 < canal.l4_arc && canal.ivd_arc < canal.segment_arcs.1
    );
    let ring: Vec<f64> =
        m.parts.iter().zip(&m.element_arc).filter(|(p, _)| **p == CanalPart::L4Ring).map(|(_, s)| *s).collect();
    let mid =
        0.5 * (ring.iter().cloned().fold(f64::INFINITY, f64::min) + ring.iter().cloned().fold(f64::MIN, f64::max));
    assert!((mid - canal.l4_arc).abs() < 1.0, "ring centre {mid} against the L4 plane {}", canal.l4_arc);
}

/// Corner Jacobian determinants of a trilinear hex.
fn corner_jacobians(x: &[Vector3<f64>; 8]) -> [f64; 8] {
    // Each corner's three edge neighbours in the (ξ, η, ζ) directions.
    const NB: [[usize; 3]; 8] =
        [[1, 3, 4], [2, 0, 5], [3, 1, 6], [0, 2, 7], [7, 5, 0], [4, 6, 1], [5, 7, 2], [6, 4, 3]];
    let mut out = [0.0; 8];
    for (c, nb) in NB.iter().enumerate() {
        let (a, b, d) = (x[nb[0]] - x[c], x[nb[1]] - x[c], x[nb[2]] - x[c]);
        out[c] = a.cross(&b).dot(&d);
    }
    out
}

#[test]
fn every_element_has_positive_corner_jacobians() {
    let (_, m, _) = default_canal();
    for (e, h) in m.hexes.iter().enumerate() {
        let x = h.map(|n| m.nodes[n]);
        let j = corner_jacobians(&x);
        assert!(j.iter().all(|&v| v > 0.0), "element {e} ({:?}): {j:?}", m.parts[e]);
    }
    // No node is left without an element.
    let mut used = vec![false; m.nodes.len()];
    m.hexes.iter().flatten().for_each(|&n| used[n] = true);
    assert!(used.iter().all(|&u| u), "free nodes");
}

#[test]
fn csf_cavity_is_closed_and_holds_the_swept_annulus() {
    let (canal, m, o) = default_canal();
    // Every edge of the cavity surface is shared by exactly two of its faces.
    let mut edges: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut volume = 0.0;
    for &(e, f) in &m.csf_cavity {
        let h = m.hexes[e];
        let q = FACES[f as usize - 1].map(|i| h[i]);
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
        // Orient the face away from its element (the cavity side), then integrate x·n/3 over two triangles.
        let c: Vector3<f64> = h.iter().map(|&n| m.nodes[n]).sum::<Vector3<f64>>() / 8.0;
        let p = q.map(|n| m.nodes[n]);
        let fc = (p[0] + p[1] + p[2] + p[3]) / 4.0;
        let n = (p[2] - p[0]).cross(&(p[3] - p[1]));
        let sign = if n.dot(&(fc - c)) > 0.0 { 1.0 } else { -1.0 };
        for t in [[0, 1, 2], [0, 2, 3]] {
            let (a, b, d) = (p[t[0]], p[t[1]], p[t[2]]);
            volume += sign * a.dot(&(b - a).cross(&(d - a))) / 6.0;
        }
    }
    assert!(edges.values().all(|&k| k == 2), "an open edge on the CSF surface");
    // The element normals point into the cavity, so the enclosed volume comes out negative.
    let volume = -volume;
    let nc = 4 * o.quadrant;
    let factor = nc as f64 / 2.0 * (2.0 * PI / nc as f64).sin();
    let tube = canal.centreline.length() - 2.0 * CAP_MM;
    // Less the ten nerve roots' passages (five levels, left and right), each two of the 16 gap elements round
    // by 2 mm along.
    let want = factor * (2.75f64.powi(2) - 2.0f64.powi(2)) * (tube - 5.0 * 2.0 * 2.0 * 2.0 / nc as f64);
    assert!((volume - want).abs() < 2e-3 * want, "CSF volume {volume} against {want} mm³");
    assert_eq!(m.root_arcs.len(), 5);
    let roots = m.parts.iter().filter(|p| **p == kdfem::tissue::canal::mesh::CanalPart::Root).count();
    let slices = m
        .stations
        .windows(2)
        .filter(|w| m.root_arcs.iter().any(|r| w[0] >= r - 1.0 - 1e-6 && w[1] <= r + 1.0 + 1e-6))
        .count();
    assert_eq!(roots, 2 * 2 * slices, "two elements each side per root slice");
    // The exact circles give 11.192 mm² of annulus; the 16-gon holds the factor of it.
    assert!((PI * (2.75f64.powi(2) - 4.0) - 11.192).abs() < 5e-4);
}

/// The ligamentum flavum, when asked for, is the bony wall's posterior arc over each of the five interlaminar
/// gaps: every flavum element lies behind the sac (its centroid more than 90° round from the anterior midline,
/// the arc reaching 80° either side of the posterior one), reaches into its gap from at most the 2 mm
/// attachment beyond it, and each gap, about a disc high, is covered end to end. Without the option no wall
/// element is flavum.
#[test]
fn the_flavum_spans_each_interlaminar_gap_behind_the_sac() {
    let bones = bones_of(&default_geometry()).expect("the default subject has every canal bone");
    let canal = Canal::place(&bones, CanalShape::default()).expect("placed");
    assert!(!canal_mesh(&canal, &CanalMeshOptions::coarse()).parts.contains(&CanalPart::Flavum));
    let o = CanalMeshOptions { flavum: true, ..CanalMeshOptions::coarse() };
    let m = canal_mesh(&canal, &o);
    assert_eq!(canal.gaps.len(), 5, "L1L2 … L5S1");
    // The endplate planes cut the canal's centreline behind the bodies, where the lordotic wedges leave the
    // discs lower than at their centres (≈ 9.5 mm at L4L5, table 3.1) and lowest at L5S1.
    for &(_, a, b) in &canal.gaps {
        assert!(b - a > 2.0 && b - a < 9.5, "gap {a} … {b} mm");
    }
    let mut covered = vec![(f64::INFINITY, f64::NEG_INFINITY); canal.gaps.len()];
    for (e, h) in m.hexes.iter().enumerate().filter(|(e, _)| m.parts[*e] == CanalPart::Flavum) {
        let c: Vector3<f64> = h.iter().map(|&n| m.nodes[n]).sum::<Vector3<f64>>() / 8.0;
        let f = canal.centreline.frame(m.element_arc[e]);
        let angle = (c - f.origin).dot(&f.lateral).atan2((c - f.origin).dot(&f.anterior)).to_degrees().abs();
        assert!(angle > 90.0, "flavum element {e} at {angle}° from anterior");
        let arcs: Vec<f64> = h.iter().map(|&n| canal.centreline.nearest_arc(&m.nodes[n])).collect();
        let (lo, hi) = arcs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), &s| (l.min(s), u.max(s)));
        let g = canal.gaps.iter().position(|&(_, a, b)| hi > a - 2.0 - 0.1 && lo < b + 2.0 + 0.1);
        let g = g.unwrap_or_else(|| panic!("flavum element {e} ({lo} … {hi} mm) outside every gap"));
        covered[g] = (covered[g].0.min(lo), covered[g].1.max(hi));
    }
    for (&(_, a, b), &(lo, hi)) in canal.gaps.iter().zip(&covered) {
        // Gap ends snap to a station within 1 mm.
        assert!(lo <= a + 1.0 && hi >= b - 1.0, "gap {a} … {b} mm covered over {lo} … {hi} mm");
    }
}
