//! `kdfem check --solve` measures the canal sections of any deck that names the measurement rings
//! (`<LEVEL>_<RING>_<ANGLE>` one-node sets): a slab stretched by a prescribed affine field, whose ring nodes
//! move by that field, so the diameters are known by hand.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// A 2 × 2 × 1 C3D8 slab over [−4, 4]² × [0, 1] mm. The rim nodes get u = (εx·x, εy·y, 0) in one step; the two
/// centre nodes are free in x and y and follow the field (a homogeneous deformation is exact for C3D8). The
/// nodes at (±4, 0) and (0, ±4) of the bottom layer are the L4 dura ring (0°, 180° on x; 90°, 270° on y), those
/// of the top layer the IVD cauda equina ring.
fn slab(ex: f64, ey: f64, rings: bool) -> String {
    let mut s = String::from("*HEADING\nslab with canal measurement rings\n*NODE\n");
    let id = |i: usize, j: usize, k: usize| 1 + i + 3 * j + 9 * k;
    let coord = |i: usize| -4.0 + 4.0 * i as f64;
    for k in 0..2 {
        for j in 0..3 {
            for i in 0..3 {
                let _ = writeln!(s, "{}, {}, {}, {}", id(i, j, k), coord(i), coord(j), k as f64);
            }
        }
    }
    s.push_str("*ELEMENT, TYPE=C3D8, ELSET=SLAB\n");
    for j in 0..2 {
        for i in 0..2 {
            let c = [id(i, j, 0), id(i + 1, j, 0), id(i + 1, j + 1, 0), id(i, j + 1, 0)];
            let _ = writeln!(
                s,
                "{}, {}, {}, {}, {}, {}, {}, {}, {}",
                1 + i + 2 * j,
                c[0],
                c[1],
                c[2],
                c[3],
                c[0] + 9,
                c[1] + 9,
                c[2] + 9,
                c[3] + 9
            );
        }
    }
    for (k, level, ring) in [(0, "L4", "DURA_OUTER"), (1, "IVD", "CE")].into_iter().filter(|_| rings) {
        for (angle, (i, j)) in [("0", (2, 1)), ("90", (1, 2)), ("180", (0, 1)), ("270", (1, 0))] {
            let _ = writeln!(s, "*NSET, NSET={level}_{ring}_{angle}\n{}", id(i, j, k));
        }
    }
    if rings {
        // The slab as the cauda equina, for the section caliper at the IVD ring's plane z = 1 (no bones named:
        // the plane stays there).
        s.push_str("*ELSET, ELSET=CE\n1, 2, 3, 4\n");
    }
    s.push_str("*MATERIAL, NAME=M\n*ELASTIC\n1., 0.3\n*SOLID SECTION, ELSET=SLAB, MATERIAL=M\n");
    s.push_str("*STEP, NLGEOM=YES\n*STATIC\n0.5, 1.\n*BOUNDARY\n");
    for k in 0..2 {
        for j in 0..3 {
            for i in 0..3 {
                let n = id(i, j, k);
                let _ = writeln!(s, "{n}, 3, 3, 0.");
                if (i, j) != (1, 1) {
                    let _ = writeln!(s, "{n}, 1, 1, {}\n{n}, 2, 2, {}", ex * coord(i), ey * coord(j));
                }
            }
        }
    }
    s.push_str("*END STEP\n");
    s
}

/// `kdfem check DIR/NAME.inp --solve -o DIR` on `text`: success and the summary.
fn check_solve(dir: &Path, name: &str, text: &str) -> String {
    let deck = dir.join(format!("{name}.inp"));
    std::fs::write(&deck, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem"))
        .args(["check", deck.to_str().unwrap(), "--solve", "-o", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let summary = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{summary}{}", String::from_utf8_lossy(&out.stderr));
    summary
}

#[test]
fn solve_writes_the_sections_of_the_named_rings_per_increment() {
    let dir = tempfile::tempdir().unwrap();
    let text = check_solve(dir.path(), "slab", &slab(-0.1, 0.05, true));
    assert!(text.contains("canal L4 dura: AP 8.000 → 7.200 mm, lateral 8.000 → 8.400 mm"), "{text}");
    let csv = std::fs::read_to_string(dir.path().join("slab.canal.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "step,increment,total_time,angle_deg,level,tissue,ap_mm,lateral_mm,area_mm2,aspect_ratio,caliper_ap_mm,\
             caliper_lateral_mm"
        )
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Two rings per increment; the last increment ends the step.
    assert!(rows.len() >= 2 && rows.len().is_multiple_of(2), "{csv}");
    for r in &rows {
        let t: f64 = r[2].parse().unwrap();
        let (ap, lat) = (8.0 * (1.0 - 0.1 * t), 8.0 * (1.0 + 0.05 * t));
        let v = |k: usize| r[k].parse::<f64>().unwrap();
        // The CSV holds ten significant digits.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs();
        assert!(close(v(6), ap) && close(v(7), lat), "{r:?}: AP {ap}, lateral {lat}");
        assert!(close(v(8), std::f64::consts::PI * ap * lat / 4.0) && close(v(9), ap / lat), "{r:?}");
        // The caliper cuts the slab's boundary at z = 1: the top face's rim, the square of side 8 stretched by
        // the same field, so its chords through the centre are the node pairs' diameters. No DURA part: none.
        if r[5] == "cauda_equina" {
            assert!(close(v(10), ap) && close(v(11), lat), "caliper {r:?}: AP {ap}, lateral {lat}");
        } else {
            assert_eq!((r[10], r[11]), ("", ""), "{r:?}");
        }
    }
    assert_eq!((rows[0][4], rows[0][5], rows[1][4], rows[1][5]), ("L4", "dura", "IVD", "cauda_equina"));
    // At the end: AP 7.2 mm, lateral 8.4 mm, area π·7.2·8.4/4 = 47.50 mm², aspect ratio 0.857.
    let last = &rows[rows.len() - 2];
    assert!((last[8].parse::<f64>().unwrap() - 47.501).abs() < 1e-3 && last[9].starts_with("8.571428"), "{last:?}");
}

#[test]
fn a_deck_without_the_rings_writes_no_canal_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = check_solve(dir.path(), "plain", &slab(-0.1, 0.05, false));
    assert!(!text.contains("canal.csv") && !dir.path().join("plain.canal.csv").exists(), "{text}");
}

#[test]
fn the_caliper_plane_turns_with_the_bone() {
    // The slab's 18 nodes held by L4's rigid body, turned 30° about x at its reference node: the IVD ring
    // (z = 1) stays 8 × 8 mm as node pairs, and the caliper, cutting in the plane carried by L4, gives 8 × 8
    // too. A plane left in place would cut the tilted slab: the rim's 8 mm lateral side across 8/cos 30°.
    let mut text = slab(0.0, 0.0, true);
    let step = text.find("*STEP").unwrap();
    text.truncate(step);
    text.push_str("*NODE\n100, 0., 0., 0.\n*NSET, NSET=RP_L4\n100\n*NSET, NSET=HELD, GENERATE\n1, 18, 1\n");
    text.push_str("*RIGID BODY, REF NODE=100, TIE NSET=HELD\n");
    text.push_str("*STEP, NLGEOM=YES\n*STATIC\n0.5, 1.\n*BOUNDARY\n100, 1, 3, 0.\n100, 4, 4, 0.5235987755982988\n");
    text.push_str("100, 5, 6, 0.\n*END STEP\n");
    let dir = tempfile::tempdir().unwrap();
    check_solve(dir.path(), "turned", &text);
    let csv = std::fs::read_to_string(dir.path().join("turned.canal.csv")).unwrap();
    let last = csv.lines().rfind(|l| l.contains(",IVD,cauda_equina,")).unwrap();
    let v: Vec<f64> = last.split(',').skip(6).map(|f| f.parse().unwrap_or(f64::NAN)).collect();
    for (x, what) in [(v[0], "AP"), (v[1], "lateral"), (v[4], "caliper AP"), (v[5], "caliper lateral")] {
        assert!((x - 8.0).abs() < 1e-9, "{what} {x}: {last}");
    }
}
