//! The canal measures on hand-made sections and histories (canal-model §10.1-10.3): the ellipse formula and
//! aspect ratio by hand, Pearson R² of a line (1) and of θ² over 0…−30° (0.9338, computed independently in
//! Python from the definition), its invariance under y → αy + β, and the grade-0 table identity
//! (1 + ΔA)(1 + ΔAR) = (1 + Δa)², which follows from A = πab/4 and AR = a/b.

use kdfem::tissue::canal::measures::{
    caliper, pearson_r2, percent_change, summary_csv, summary_rows, Baseline, GradeHistory, Level, Measure, Section,
    Tissue, SUMMARY_HEADER,
};
use nalgebra::Vector3;
use std::f64::consts::PI;

fn angles() -> Vec<f64> {
    (0..=30).map(|k| -(k as f64)).collect()
}

#[test]
fn hand_made_ellipse_ring_gives_the_formula_area_and_aspect_ratio() {
    // Node ring of an ellipse a = 6 (AP, along x), b = 7 (lateral, along z), tilted out of the axes' plane.
    let (a, b) = (6.0, 7.0);
    let c = Vector3::new(1.0, 2.0, 3.0);
    let s = Section::from_nodes(
        c + Vector3::new(a / 2.0, 0.0, 0.0),
        c + Vector3::new(0.0, 0.5, b / 2.0),
        c - Vector3::new(a / 2.0, 0.0, 0.0),
        c - Vector3::new(0.0, 0.5, b / 2.0),
    );
    let lat = (b * b + 1.0f64).sqrt();
    assert!((s.ap - 6.0).abs() < 1e-12 && (s.lat - lat).abs() < 1e-12, "{s:?}");
    let flat = Section { ap: a, lat: b };
    assert!((flat.area() - 32.99).abs() < 0.005, "area {}", flat.area());
    assert!((flat.area() - PI * 42.0 / 4.0).abs() < 1e-12);
    assert!((flat.aspect_ratio() - 0.857).abs() < 0.0005, "AR {}", flat.aspect_ratio());
    // Reference geometry of §10.1: dura outer 33.18 mm², CE 12.566 mm², AR 1.
    let dura = Section { ap: 6.5, lat: 6.5 };
    let ce = Section { ap: 4.0, lat: 4.0 };
    assert!((dura.area() - 33.18).abs() < 0.005 && (ce.area() - 12.566).abs() < 0.0005);
    assert_eq!(dura.aspect_ratio(), 1.0);
}

#[test]
fn caliper_of_a_polygonal_ellipse_is_its_axes() {
    // 64 vertices on the ellipse (semi-axes 3, 3.5), centred off the origin; vertices at the axis ends, so the
    // chords through the centroid are exactly the axes.
    let c = [4.0, -2.0];
    let p: Vec<[f64; 2]> = (0..64)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / 64.0;
            [c[0] + 3.0 * t.cos(), c[1] + 3.5 * t.sin()]
        })
        .collect();
    let s = caliper(&p).expect("a contour");
    assert!((s.ap - 6.0).abs() < 1e-9 && (s.lat - 7.0).abs() < 1e-9, "{s:?}");
    assert!(caliper(&p[..2]).is_none());
    assert!(caliper(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_none(), "no area");
}

#[test]
fn pearson_r2_of_a_line_a_parabola_and_affine_images() {
    let x = angles();
    let line: Vec<f64> = x.iter().map(|t| 3.0 - 0.2 * t).collect();
    assert!((pearson_r2(&x, &line).unwrap() - 1.0).abs() < 1e-12);
    let sq: Vec<f64> = x.iter().map(|t| t * t).collect();
    let r2 = pearson_r2(&x, &sq).unwrap();
    assert!((r2 - 0.9338).abs() < 5e-5, "R² of θ² {r2}");
    for (alpha, beta) in [(2.5, -7.0), (-0.01, 100.0), (1e4, 3e6)] {
        let y: Vec<f64> = sq.iter().map(|v| alpha * v + beta).collect();
        let r = pearson_r2(&x, &y).unwrap();
        assert!((r - r2).abs() < 1e-12, "α {alpha} β {beta}: {r} against {r2}");
    }
    assert!(pearson_r2(&x, &vec![1.5; 31]).is_none(), "a constant curve has no R²");
    assert!(pearson_r2(&x[..3], &sq).is_none(), "unequal lengths");
}

/// A grade-0 history whose diameters shrink and widen over the flexion (a and b linear, with a kink in b).
fn grade0() -> GradeHistory {
    let x = angles();
    let sec =
        |k: usize, s: f64| Section { ap: s * (6.5 - 0.01 * k as f64), lat: s * (6.5 + 0.004 * (k as f64).powf(1.5)) };
    let mut h = GradeHistory { angles_deg: x.clone(), ..Default::default() };
    for level in Level::ALL {
        for tissue in Tissue::ALL {
            let s = if tissue == Tissue::Dura { 1.0 } else { 4.0 / 6.5 };
            h.sections.push(((level, tissue), (0..x.len()).map(|k| sec(k, s)).collect()));
        }
    }
    h.max_log_strain = Tissue::ALL.iter().map(|t| (*t, x.iter().map(|a| 0.02 - 0.001 * a).collect())).collect();
    h
}

#[test]
fn grade0_rows_satisfy_the_table_identity() {
    let h = grade0();
    let b = Baseline::of_grade0(&h);
    let rows = summary_rows(&h, &b, 0);
    assert_eq!(rows.len(), 2 * 2 * 3 + 2);
    for level in Level::ALL {
        for tissue in Tissue::ALL {
            let get = |m: Measure| {
                rows.iter().find(|r| r.level == Some(level) && r.tissue == tissue && r.measure == m).unwrap().change
                    / 100.0
            };
            let (da, d_area, d_ar) = (get(Measure::Ap), get(Measure::Area), get(Measure::AspectRatio));
            let lhs = (1.0 + d_area) * (1.0 + d_ar);
            assert!((lhs - (1.0 + da).powi(2)).abs() < 1e-12, "{level:?} {tissue:?}: {lhs} vs {}", (1.0 + da).powi(2));
            // By hand: a goes 6.5 → 6.2 (dura), so Δa = −0.3/6.5.
            if tissue == Tissue::Dura {
                assert!((da + 0.3 / 6.5).abs() < 1e-12, "Δa {da}");
            }
        }
    }
    let strain = rows.iter().find(|r| r.measure == Measure::MaxLogStrain).unwrap();
    assert!((strain.change - 0.030).abs() < 1e-12 && strain.r2.is_none() && strain.level.is_none());
    let ap = rows.iter().find(|r| r.measure == Measure::Ap).unwrap();
    assert!((ap.r2.unwrap() - 1.0).abs() < 1e-12, "a linear AP curve");
}

#[test]
fn a_stenotic_grade_is_measured_from_the_grade0_baseline() {
    // Grade 2 starts 20 % narrower at 0° and narrows as grade 0 does: its % curve is offset by −20 points
    // and its change (in points of X₀) equals grade 0's scaled by 0.8.
    let g0 = grade0();
    let b = Baseline::of_grade0(&g0);
    let mut g2 = g0.clone();
    for (_, s) in g2.sections.iter_mut() {
        for sec in s.iter_mut() {
            sec.ap *= 0.8;
        }
    }
    let rows0 = summary_rows(&g0, &b, 0);
    let rows2 = summary_rows(&g2, &b, 2);
    let ap = |rows: &[kdfem::tissue::canal::measures::SummaryRow]| {
        rows.iter().find(|r| r.measure == Measure::Ap && r.level == Some(Level::L4)).unwrap().change
    };
    assert!((ap(&rows2) - 0.8 * ap(&rows0)).abs() < 1e-12);
    assert!((percent_change(0.8 * 6.5, 6.5) + 20.0).abs() < 1e-12);
    let csv = summary_csv(&rows2);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(SUMMARY_HEADER));
    assert_eq!(SUMMARY_HEADER, "level,tissue,measure,grade,change,r2");
    assert!(lines.clone().any(|l| l.starts_with("L4,dura,ap,2,")));
    assert!(lines.any(|l| l.starts_with(",cauda_equina,max_log_strain,2,") && l.ends_with(',')));
}
