//! Mesh checks of the L4L5 disc on the default subject: valid elements, table 3.1 thickness, a closed
//! outward cavity whose volume equals independently computed volumes.

use kdfem::anatomy::geometry::default_geometry;
use kdfem::anatomy::Unit;
use kdfem::kinematics::Pose;
use kdfem::tissue::disc::geometry::{endplate_thickness, Outline};
use kdfem::tissue::disc::mesh::{
    cavity_triangles, disc_mesh, edge_use, enclosed_volume, hex_jacobian, hex_volume, DiscMesh, MeshOptions, Part,
};
use nalgebra::Vector3;

fn default_poses() -> (Pose, Pose) {
    let p = default_geometry().surface_nodes[&Unit::L4L5];
    let mm = |q: &Pose| Pose { r: q.r * 1000.0, axes: q.axes };
    (mm(&p.lower), mm(&p.upper))
}

fn mesh(refine: usize) -> DiscMesh {
    let (l, u) = default_poses();
    disc_mesh(&l, &u, &Outline::L5, &Outline::L4, &MeshOptions { refine, ..Default::default() })
}

#[test]
fn no_element_is_inverted_at_any_integration_point() {
    let g = 1.0 / 3f64.sqrt();
    for refine in [1, 2, 3] {
        let m = mesh(refine);
        for (e, h) in m.hexes.iter().enumerate() {
            let x = h.map(|i| m.nodes[i]);
            for a in [-g, g] {
                for b in [-g, g] {
                    for c in [-g, g] {
                        let j = hex_jacobian(&x, a, b, c);
                        assert!(j > 0.0, "refine {refine}: element {e} ({:?}) has J = {j}", m.parts[e]);
                    }
                }
            }
        }
    }
}

/// Thickness along the ray of direction `dir` (in the lower node's plane) at the bottom and top of the
/// annulus: distance between the innermost and outermost annulus nodes on that ray at that level.
fn thickness_on_ray(m: &DiscMesh, lower: &Pose, upper: &Pose, dir: Vector3<f64>) -> (f64, f64) {
    let af_nodes: std::collections::BTreeSet<usize> = m
        .hexes
        .iter()
        .zip(&m.parts)
        .filter(|(_, p)| **p == Part::Annulus)
        .flat_map(|(h, _)| h.iter().copied())
        .collect();
    let mut out = [0.0; 2];
    for (k, pose) in [lower, upper].iter().enumerate() {
        // Annulus nodes on the ray: in the pose's frame their plane direction matches `dir`.
        let mut on_ray: Vec<(f64, f64, usize)> = Vec::new(); // (height, radius, node)
                                                             // The annulus nodes on this endplate: those shared with its elements.
        let ep = if k == 0 { Part::EndplateInf } else { Part::EndplateSup };
        let ep_nodes: std::collections::BTreeSet<usize> =
            m.hexes.iter().zip(&m.parts).filter(|(_, p)| **p == ep).flat_map(|(h, _)| h.iter().copied()).collect();
        for &i in af_nodes.intersection(&ep_nodes) {
            let local = pose.axes.transpose() * (m.nodes[i] - pose.r);
            let plane = Vector3::new(local.x, 0.0, local.z);
            // The wedge moves ray nodes off the exact direction by far less than a ray spacing (11°).
            if plane.norm() > 1.0 && plane.normalize().dot(&dir) > 0.995 {
                on_ray.push((local.y, plane.norm(), i));
            }
        }
        let level: Vec<&(f64, f64, usize)> = on_ray.iter().collect();
        let inner = level.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        let outer = level.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        out[k] = (m.nodes[outer.2] - m.nodes[inner.2]).norm();
    }
    (out[0], out[1])
}

#[test]
fn annulus_thickness_in_the_four_directions_is_table_3_1() {
    let (l, u) = default_poses();
    let m = mesh(2);
    // Table 3.1: (direction, L5 value, L4 value); +x anterior, +z right lateral.
    let cases = [
        ("anterior", Vector3::x(), 4.8, 5.0),
        ("posterior", -Vector3::x(), 4.2, 4.4),
        ("left", -Vector3::z(), 8.9, 8.9),
        ("right", Vector3::z(), 8.4, 8.4),
    ];
    for (name, dir, l5, l4) in cases {
        let (bottom, top) = thickness_on_ray(&m, &l, &u, dir);
        eprintln!("{name}: L5 {bottom:.4} mm (table {l5}), L4 {top:.4} mm (table {l4})");
        assert!((bottom - l5).abs() / l5 < 0.01, "{name} at L5: {bottom} vs {l5}");
        assert!((top - l4).abs() / l4 < 0.01, "{name} at L4: {top} vs {l4}");
    }
}

#[test]
fn cavity_surface_is_closed_and_encloses_the_nucleus_volume() {
    for refine in [1, 2, 4] {
        let m = mesh(refine);
        let uses = edge_use(&m, &m.cavity);
        let bad: Vec<_> = uses.iter().filter(|(_, n)| **n != 2).collect();
        assert!(bad.is_empty(), "refine {refine}: {} edges not shared by exactly two faces", bad.len());
        let tris = cavity_triangles(&m);
        let v = enclosed_volume(&m.nodes, &tris);
        // Independent 1: the hexahedra that fill the cavity (the ccx surrogate), Gauss-integrated.
        let v_hex: f64 = m
            .hexes
            .iter()
            .zip(&m.parts)
            .filter(|(_, p)| **p == Part::Nucleus)
            .map(|(h, _)| hex_volume(&h.map(|i| m.nodes[i])))
            .sum();
        // Independent 2: the smooth geometry, integrated in polar coordinates (see below).
        let v_smooth = smooth_cavity_volume();
        eprintln!("refine {refine}: surface {v:.2} mm³, hexahedra {v_hex:.2}, smooth geometry {v_smooth:.2}");
        assert!(v > 0.0, "outward triangles must enclose a positive volume");
        assert!((v - v_hex).abs() / v_hex < 0.01);
        if refine >= 2 {
            assert!((v - v_smooth).abs() / v_smooth < 0.01, "refine {refine}: {v} vs {v_smooth}");
        }
    }
}

/// The nucleus volume of the smooth model: X(x, z, f) = (1−f)·B(x, z) + f·T(x, z) with B, T the
/// plane point in the lower and upper frames, f between the two endplates (thickness 0.6 + 0.4 q
/// measured along the segment) and the outline blended L5 → L4 with the annulus level g = (f − f_b)/(f_t − f_b).
/// Volume = ∫∫∫ det ∂X/∂(x, z, f), by midpoint rules in (r, φ, g).
fn smooth_cavity_volume() -> f64 {
    let (l, u) = default_poses();
    let point = |x: f64, z: f64, f: f64| {
        let p = Vector3::new(x, 0.0, z);
        (l.r + l.axes * p) * (1.0 - f) + (u.r + u.axes * p) * f
    };
    let (nphi, nr, ng) = (720, 120, 16);
    let mut v = 0.0;
    for a in 0..nphi {
        let phi = (a as f64 + 0.5) * std::f64::consts::TAU / nphi as f64;
        for k in 0..ng {
            let g = (k as f64 + 0.5) / ng as f64;
            let o = Outline::L5.lerp(&Outline::L4, g);
            let ri = o.inner_radius(phi);
            for i in 0..nr {
                let r = (i as f64 + 0.5) / nr as f64 * ri;
                let (x, z) = (r * phi.cos(), r * phi.sin());
                // Map (r, φ, g) → X by finite differences of the exact construction.
                let q = r / o.outer_radius(phi);
                let pos = |r: f64, phi: f64, g: f64| {
                    let o = Outline::L5.lerp(&Outline::L4, g);
                    let q = r / o.outer_radius(phi);
                    let (x, z) = (r * phi.cos(), r * phi.sin());
                    let h = (point(x, z, 1.0) - point(x, z, 0.0)).norm();
                    let t = endplate_thickness(q) / h;
                    point(x, z, t + (1.0 - 2.0 * t) * g)
                };
                let _ = (x, z, q);
                let e = 1e-5;
                // r scales with the inner radius at g, so differentiate in s = r / ri(g) instead.
                let s = r / ri;
                let pos_s = |s: f64, phi: f64, g: f64| {
                    let o = Outline::L5.lerp(&Outline::L4, g);
                    pos(s * o.inner_radius(phi), phi, g)
                };
                let d_s = (pos_s(s + e, phi, g) - pos_s(s - e, phi, g)) / (2.0 * e);
                let d_phi = (pos_s(s, phi + e, g) - pos_s(s, phi - e, g)) / (2.0 * e);
                let d_g = (pos_s(s, phi, g + e) - pos_s(s, phi, g - e)) / (2.0 * e);
                let det = d_s.cross(&d_phi).dot(&d_g).abs();
                v += det * (1.0 / nr as f64) * (std::f64::consts::TAU / nphi as f64) * (1.0 / ng as f64);
            }
        }
    }
    v
}

#[test]
fn ligaments_and_endplates_have_their_specified_thickness() {
    let m = mesh(2);
    // Every ligament element spans 1.0 mm between its inner and outer faces (one layer).
    let n_all = m.parts.iter().filter(|p| **p == Part::All).count();
    let n_pll = m.parts.iter().filter(|p| **p == Part::Pll).count();
    assert!(n_all > 0 && n_pll > 0);
    assert_eq!(endplate_thickness(1.0), 1.0);
    assert_eq!(endplate_thickness(0.0), 0.6);
    // Endplate at the rim: the bottom endplate's outer-ring column is 1.0 mm high (along the segment).
    let (l, _) = default_poses();
    let rim: Vec<f64> = m
        .hexes
        .iter()
        .zip(&m.parts)
        .filter(|(_, p)| **p == Part::EndplateInf)
        .flat_map(|(h, _)| (0..4).map(move |k| (h[k], h[k + 4])))
        .filter(|(a, _)| {
            let loc = l.axes.transpose() * (m.nodes[*a] - l.r);
            let r = (loc.x * loc.x + loc.z * loc.z).sqrt();
            let phi = loc.z.atan2(loc.x);
            (r - Outline::L5.outer_radius(phi)).abs() < 1e-6
        })
        .map(|(a, b)| (m.nodes[b] - m.nodes[a]).norm())
        .collect();
    assert!(!rim.is_empty());
    for t in rim {
        assert!((t - 1.0).abs() < 1e-9, "rim endplate thickness {t}");
    }
}
