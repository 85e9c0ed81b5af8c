//! STL reader: hand-written binary and ASCII files, welding, truncation errors.

use kdfem::stl::read_stl;
use std::path::Path;

/// Two triangles forming the unit square in z = 0 (4 distinct corners, area 1).
fn square_binary() -> Vec<u8> {
    let tris =
        [[[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]], [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]];
    let mut b = vec![b' '; 80];
    b[..5].copy_from_slice(b"solid"); // binary headers may start with "solid": the size test must win
    b.extend_from_slice(&2u32.to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]); // normal: ignored
        for p in t {
            for c in p {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

const SQUARE_ASCII: &str = "solid sq
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 0 0
      vertex 1 1 0
    endloop
  endfacet
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 1 0
      vertex 0 1 0
    endloop
  endfacet
endsolid sq
";

#[test]
fn binary_square_welds_to_four_vertices() {
    let m = read_stl(&square_binary(), Path::new("sq.stl")).unwrap();
    assert_eq!(m.vertices.len(), 4);
    assert_eq!(m.triangles.len(), 2);
    assert!((m.area() - 1.0).abs() < 1e-12);
    assert_eq!(m.triangles[0][0], m.triangles[1][0]);
}

#[test]
fn ascii_square_matches_binary() {
    let a = read_stl(SQUARE_ASCII.as_bytes(), Path::new("sq.stl")).unwrap();
    let b = read_stl(&square_binary(), Path::new("sq.stl")).unwrap();
    assert_eq!(a, b);
}

#[test]
fn truncated_binary_names_file_and_offset() {
    let b = square_binary();
    for cut in [0, 10, 83, 84, 100, 133, b.len() - 1] {
        let e = read_stl(&b[..cut], Path::new("cut.stl")).unwrap_err().to_string();
        assert!(e.contains("cut.stl"), "{cut}: {e}");
        if cut >= 84 {
            assert!(e.contains("byte offset"), "{cut}: {e}");
        }
    }
    let e = read_stl(&b[..134], Path::new("cut.stl")).unwrap_err().to_string();
    assert!(e.contains("byte offset 134") && e.contains("triangle 2"), "{e}");
}

#[test]
fn truncated_or_malformed_ascii_names_the_line() {
    let cut: String = SQUARE_ASCII.lines().take(11).collect::<Vec<_>>().join("\n");
    let e = read_stl(cut.as_bytes(), Path::new("a.stl")).unwrap_err().to_string();
    assert!(e.starts_with("a.stl:11") && e.contains("truncated"), "{e}");
    let bad = SQUARE_ASCII.replace("vertex 1 0 0", "vertex 1 zero 0");
    let e = read_stl(bad.as_bytes(), Path::new("a.stl")).unwrap_err().to_string();
    assert!(e.starts_with("a.stl:5") && e.contains("zero"), "{e}");
    let four = SQUARE_ASCII.replacen("vertex 1 1 0\n", "vertex 1 1 0\n      vertex 2 2 0\n", 1);
    assert!(read_stl(four.as_bytes(), Path::new("a.stl")).is_err());
}

#[test]
fn non_finite_coordinates_are_rejected() {
    let mut b = square_binary();
    b[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = read_stl(&b, Path::new("n.stl")).unwrap_err().to_string();
    assert!(e.contains("byte offset 96") && e.contains("non-finite"), "{e}");
}

#[test]
fn random_garbage_never_panics() {
    // Deterministic LCG bytes of many lengths, with and without an ASCII prefix.
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    for len in 0..400usize {
        let mut b: Vec<u8> = (0..len)
            .map(|_| {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (x >> 56) as u8
            })
            .collect();
        let _ = read_stl(&b, Path::new("g.stl"));
        b.splice(0..0, b"solid x\nfacet normal 0 0 1\nouter loop\nvertex ".iter().copied());
        let _ = read_stl(&b, Path::new("g.stl"));
    }
}

#[test]
fn myotorso_vertebra_reads_welded_and_closed() {
    let m = read_stl(include_bytes!("../../../fixtures/subject/lumbar4.stl"), Path::new("lumbar4.stl")).unwrap();
    assert_eq!(m.triangles.len(), 424);
    // Closed surface: every edge shared by exactly two triangles ⇒ V − E + F = 2 (genus 0) or less.
    let mut edges = std::collections::BTreeMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            *edges.entry((a, b)).or_insert(0) += 1;
        }
    }
    assert!(edges.values().all(|&n| n == 2), "open or non-manifold edges");
    let chi = m.vertices.len() as i64 - edges.len() as i64 + m.triangles.len() as i64;
    assert!(chi <= 2 && chi % 2 == 0, "Euler characteristic {chi}");
}
