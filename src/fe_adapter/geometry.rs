//! Geometry the deck adapter needs: element faces by ABAQUS label, local directions in global components, and
//! the closest point of a triangle (for tie projections).

use crate::fe::cavity::dot;
pub use crate::fe::contact::closest_on_triangle;

/// Corner nodes (0-based positions) of a solid element's face `S1`…`S6`, in ABAQUS order (the right-hand
/// normal of that order points into the element).
pub fn face_of(kind: &str, label: &str) -> Option<&'static [usize]> {
    const HEX: [[usize; 4]; 6] = [[0, 1, 2, 3], [4, 7, 6, 5], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]];
    const TET: [[usize; 3]; 4] = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]];
    let k: usize = label.trim().strip_prefix(['S', 's'])?.parse().ok()?;
    let k = k.checked_sub(1)?;
    let kind = kind.to_ascii_uppercase();
    if kind.starts_with("C3D8") || kind.starts_with("C3D20") {
        HEX.get(k).map(|f| f.as_slice())
    } else if kind.starts_with("C3D4") || kind.starts_with("C3D10") {
        TET.get(k).map(|f| f.as_slice())
    } else {
        None
    }
}

fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(&a, &a).sqrt();
    (n > 1e-14).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Local direction `d` (components in frame `f`) as a global unit vector.
pub fn to_global(f: &[[f64; 3]; 3], d: &[f64; 3]) -> Option<[f64; 3]> {
    unit(std::array::from_fn(|m| d[0] * f[0][m] + d[1] * f[1][m] + d[2] * f[2][m]))
}
