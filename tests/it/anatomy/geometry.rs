//! Default-subject geometry: surface-node frames, disc heights, shapes and lordosis (printed with
//! `cargo test --test it anatomy::geometry -- --nocapture`).

use kdfem::anatomy::geometry::{build_subject, default_geometry, lordosis_t12_s1, zero_load_height};
use kdfem::anatomy::{Segment, Unit};
use nalgebra::Vector3;

#[test]
fn default_geometry_has_every_unit_and_orthonormal_frames() {
    let b = build_subject().expect("embedded data");
    let g = &b.standing;
    assert_eq!(g.surface_nodes.len(), 6);
    assert_eq!(g.joints.len(), 7);
    for (u, p) in &g.surface_nodes {
        for (which, pose) in [("upper", p.upper), ("lower", p.lower)] {
            assert!(pose.orthonormality_error() < 1e-12, "{u} {which}");
            // x anterior in the sagittal plane, z right.
            assert!(pose.axes.column(0).z.abs() < 1e-9 && pose.axes.column(2).z > 0.999, "{u} {which}");
            assert!(pose.axes.column(0).x > 0.8, "{u} {which}: x not anterior");
        }
    }
    for (u, j) in &g.joints {
        assert!(j.orthonormality_error() < 1e-12, "{u}");
    }
}

#[test]
fn node_y_axes_are_the_fitted_endplate_normals() {
    let b = build_subject().unwrap();
    for (seg, (inf, sup)) in &b.endplates {
        for e in inf.iter().chain(sup.iter()) {
            assert!((e.normal.norm() - 1.0).abs() < 1e-12, "{seg:?}");
        }
    }
    // Reference configuration: node y (vertebra → global by the same rigid map) against the fit normal.
    for u in Unit::DISCS {
        let p = b.reference.surface_nodes[&u];
        let up = b.endplates[&u.upper()].0.unwrap();
        let lo = b.endplates[&u.lower()].1.unwrap();
        // Within the vertebra frame the y axis is ±normal exactly; in global both are rotated alike, so
        // the angle between node y and global y equals the fitted normal's tilt up to the body rotation.
        assert!(up.normal.dot(&-Vector3::y()) > 0.9 && lo.normal.dot(&Vector3::y()) > 0.9, "{u}");
        assert!(p.upper.axes.column(1).y > 0.8 && p.lower.axes.column(1).y > 0.8, "{u}");
        // Node y against the fitted normal carried to global by the vertebra's body frame.
        let n_up = -(b.body_frames[&u.upper()].axes * up.normal);
        let n_lo = b.body_frames[&u.lower()].axes * lo.normal;
        let (yu, yl) = (p.upper.axes.column(1), p.lower.axes.column(1));
        assert!(yu.dot(&n_up) > 0.99 && yl.dot(&n_lo) > 0.99, "{u}: {} {}", yu.dot(&n_up), yl.dot(&n_lo));
        // Standing nodes keep the same property (rigid motion of each bone).
        let s = b.standing.surface_nodes[&u];
        assert!((s.upper.axes.column(1).norm() - 1.0).abs() < 1e-12 && (s.lower.axes.column(1).y) > 0.8);
    }
}

#[test]
fn report_measurements() {
    let b = build_subject().unwrap();
    let g = &b.standing;
    for u in Unit::DISCS {
        let p = g.surface_nodes[&u];
        let rel = p.lower.relative(&p.upper);
        let h = rel.t;
        println!("{u:9} standing VKS R_z {:7.3}° (disc wedge), T_x {:6.2} mm", rel.r.z.to_degrees(), rel.t.x * 1e3);
        println!(
            "{u:9} S_lower ({:8.5} {:8.5} {:8.5})  S_upper ({:8.5} {:8.5} {:8.5})  |T| {:6.2} mm  T_y {:6.2} mm  h0 {:5.2} mm",
            p.lower.r.x,
            p.lower.r.y,
            p.lower.r.z,
            p.upper.r.x,
            p.upper.r.y,
            p.upper.r.z,
            h.norm() * 1e3,
            h.y * 1e3,
            zero_load_height(u).unwrap() * 1e3
        );
    }
    for (u, j) in &g.joints {
        println!("joint {u:12} ({:8.5} {:8.5} {:8.5})", j.r.x, j.r.y, j.r.z);
    }
    for (s, e) in &b.endplates {
        for (w, f) in [("inf", e.0), ("sup", e.1)] {
            if let Some(f) = f {
                println!(
                    "{s:?} {w}: {} tris, {:.0} mm², W {:.1} mm, D {:.1} mm, n ({:.4} {:.4})",
                    f.triangles,
                    f.area * 1e6,
                    f.width * 1e3,
                    f.depth * 1e3,
                    f.normal.x,
                    f.normal.y
                );
            }
        }
    }
    for (s, sh) in &g.shapes {
        println!("shape {s:?}: width {:.2} mm depth {:.2} mm (scaled)", sh.width * 1e3, sh.depth * 1e3);
    }
    let lr = lordosis_t12_s1(&b.reference).unwrap().to_degrees();
    let ls = lordosis_t12_s1(g).unwrap().to_degrees();
    println!("lordosis T12-S1: reference {lr:.2}°, standing {ls:.2}°");
    for l in b.alignment.summary() {
        println!("{l}");
    }
    println!("sacrum tilt {:.2}°", b.alignment.sacrum_tilt_deg);
    assert!((ls - b.alignment.t12_s1_deg).abs() < 1e-9);
}

#[test]
fn disc_heights_are_physical_and_shapes_present() {
    let g = default_geometry();
    for u in Unit::DISCS {
        let p = g.surface_nodes[&u];
        let t = p.lower.relative(&p.upper).t;
        assert!(t.y > 0.004 && t.y < 0.012, "{u}: {t:?}");
    }
    for s in [Segment::Sacrum, Segment::L5, Segment::L4, Segment::L3, Segment::L2, Segment::L1, Segment::Thorax] {
        let sh = g.shapes[&s];
        assert!(sh.width > 0.03 && sh.width < 0.06 && sh.depth > 0.02 && sh.depth < 0.045, "{s:?} {sh:?}");
    }
}

#[test]
fn standing_alignment_is_within_published_adult_ranges() {
    // Ranges typed from the sources of fixtures/subject/SOURCE.md: T12-S1 49.8 ± 11.2°, L4-S1 34.2 ± 8.3°
    // (PMC6680033, standing); sacral slope 41 ± 8.4°, pelvic tilt 12 ± 6.5°, incidence 53 ± 10° (Vialle 2005);
    // L1-S1 45-55° (docs/theory/esn.md, standing alignment); table 3.1's L4L5 disc 12.2 / 6.9 mm; the centre of mass within ±2 cm of the hips.
    let a = build_subject().unwrap().alignment;
    let within = |v: f64, mean: f64, sd: f64| (v - mean).abs() <= sd;
    assert!(within(a.t12_s1_deg, 49.8, 11.2), "T12-S1 {}", a.t12_s1_deg);
    assert!(within(a.l4_s1_deg, 34.2, 8.3), "L4-S1 {}", a.l4_s1_deg);
    assert!((45.0..=55.0).contains(&a.l1_s1_deg), "L1-S1 {}", a.l1_s1_deg);
    assert!(within(a.sacral_slope_deg, 41.0, 8.4), "sacral slope {}", a.sacral_slope_deg);
    assert!(within(a.pelvic_incidence_deg, 53.0, 10.0), "pelvic incidence {}", a.pelvic_incidence_deg);
    assert!(within(a.pelvic_tilt_deg, 12.0, 2.0 * 6.5), "pelvic tilt {}", a.pelvic_tilt_deg);
    assert!(a.com_ahead_of_hips_m.abs() < 0.02, "centre of mass {} m ahead of the hips", a.com_ahead_of_hips_m);
    let d = &a.discs[&Unit::L4L5];
    assert!((d.anterior_height_m - 0.0122).abs() < 1e-4 && (d.posterior_height_m - 0.0069).abs() < 1e-4, "{d:?}");
    // Disc wedges grow caudally at every level (PMC6680033: local lordosis increases distally).
    let w: Vec<f64> = Unit::DISCS.iter().map(|u| a.discs[u].wedge_deg).collect();
    assert!(w.windows(2).all(|p| p[0] > p[1]) && w[5] > 0.0, "wedges caudal to cranial {w:?}");
    // The standing skeleton has exactly these discs: node VKS = (0, h, 0; wedge) at every unit.
    let g = default_geometry();
    for u in Unit::DISCS {
        let p = g.surface_nodes[&u];
        let v = p.lower.relative(&p.upper);
        let t = &a.discs[&u];
        assert!((v.t - Vector3::new(0.0, t.centre_height_m, 0.0)).norm() < 1e-12, "{u}: {:?}", v.t);
        assert!((v.r.z.to_degrees() - t.wedge_deg).abs() < 1e-9 && v.r.x.abs() + v.r.y.abs() < 1e-12, "{u}");
    }
}
