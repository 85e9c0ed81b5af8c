//! Binary and ASCII STL reader producing a welded triangle mesh.
//!
//! STL stores every triangle with its own three vertex copies; the FE side needs shared nodes, so
//! vertices with bit-identical coordinates are merged ("welded"). No tolerance is applied: the
//! exporters we read write shared corners with identical bits, and a tolerance would silently merge
//! genuinely distinct nodes of fine meshes.
//!
//! Kept rather than `stl_io`: a malformed ASCII file must be reported at its file, line and column (the project's
//! rule for bad input), which a reader returning `std::io::Error` does not give.

use crate::error::{Error, Location, Result};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::path::Path;

/// A triangle surface with shared vertices (coordinates in the file's units, metres for MyoTorso).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Distinct vertex positions.
    pub vertices: Vec<Vector3<f64>>,
    /// Triangles as indices into `vertices`, in the file's winding order.
    pub triangles: Vec<[usize; 3]>,
    /// Triangles dropped because two of their corners welded into one vertex (zero area).
    pub dropped_degenerate: usize,
}

impl TriMesh {
    /// Corner positions of triangle `i`.
    pub fn corners(&self, i: usize) -> [Vector3<f64>; 3] {
        let [a, b, c] = self.triangles[i];
        [self.vertices[a], self.vertices[b], self.vertices[c]]
    }
    /// Area-scaled normal of triangle `i` (|n| = area, direction by the right-hand winding rule).
    pub fn area_normal(&self, i: usize) -> Vector3<f64> {
        let [a, b, c] = self.corners(i);
        (b - a).cross(&(c - a)) * 0.5
    }
    /// Centroid of triangle `i`.
    pub fn centroid(&self, i: usize) -> Vector3<f64> {
        let [a, b, c] = self.corners(i);
        (a + b + c) / 3.0
    }
    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len()).map(|i| self.area_normal(i).norm()).sum()
    }
    /// A copy with every vertex mapped by `v ↦ rot·v + shift`.
    pub fn transformed(&self, rot: &nalgebra::Matrix3<f64>, shift: &Vector3<f64>) -> TriMesh {
        TriMesh { vertices: self.vertices.iter().map(|v| rot * v + shift).collect(), ..self.clone() }
    }
}

/// Read an STL file's bytes (binary or ASCII, detected from the content); `name` is used in errors.
///
/// A file is binary when its length matches `84 + 50·n` for the triangle count `n` in its header, or
/// when it does not start with `solid` or contains a NUL byte (binary headers may also start with
/// `solid`, hence the size test first). Truncated or malformed files give [`Error::Syntax`] naming the byte offset (binary) or line.
pub fn read_stl(bytes: &[u8], name: &Path) -> Result<TriMesh> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            return read_binary(bytes, name);
        }
    }
    let head = bytes.iter().skip_while(|b| b.is_ascii_whitespace()).take(5).copied().collect::<Vec<u8>>();
    // Text never contains NUL, while binary triangle counts and coordinates almost always do.
    if head.eq_ignore_ascii_case(b"solid") && !bytes.contains(&0) {
        return read_ascii(bytes, name);
    }
    read_binary(bytes, name)
}

/// Read an STL file from disk ([`read_stl`] on its bytes).
pub fn read_stl_file(path: &Path) -> Result<TriMesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_stl(&bytes, path)
}

/// Welds vertices by exact coordinate bits while triangles are added.
#[derive(Default)]
struct Welder {
    mesh: TriMesh,
    index: HashMap<[u64; 3], usize>,
}

impl Welder {
    fn vertex(&mut self, p: Vector3<f64>) -> usize {
        // +0.0 and −0.0 are the same point.
        let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
        let mesh = &mut self.mesh;
        *self.index.entry(key).or_insert_with(|| {
            mesh.vertices.push(p);
            mesh.vertices.len() - 1
        })
    }
    fn triangle(&mut self, corners: [Vector3<f64>; 3]) {
        let t = corners.map(|p| self.vertex(p));
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            self.mesh.dropped_degenerate += 1;
        } else {
            self.mesh.triangles.push(t);
        }
    }
}

fn binary_error(name: &Path, offset: usize, message: String) -> Error {
    Error::syntax(Location::new(name, 0, 0), format!("binary STL, byte offset {offset}: {message}"))
}

fn read_binary(bytes: &[u8], name: &Path) -> Result<TriMesh> {
    if bytes.len() < 84 {
        return Err(binary_error(
            name,
            bytes.len(),
            format!("file ends inside the 84-byte header ({} bytes); not an STL file", bytes.len()),
        ));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    let need = 84u64 + 50 * n as u64;
    if (bytes.len() as u64) < need {
        let complete = (bytes.len() - 84) / 50;
        return Err(binary_error(
            name,
            84 + 50 * complete,
            format!(
                "truncated: header announces {n} triangles ({need} bytes) but the file has {} bytes; \
                 triangle {} is incomplete",
                bytes.len(),
                complete + 1
            ),
        ));
    }
    let mut w = Welder::default();
    for t in 0..n {
        let base = 84 + 50 * t;
        let mut corners = [Vector3::zeros(); 3];
        for (k, c) in corners.iter_mut().enumerate() {
            for d in 0..3 {
                // Skip the 12-byte facet normal: it is recomputed from the winding when needed.
                let off = base + 12 + 12 * k + 4 * d;
                let v = f32::from_le_bytes([bytes[off], bytes[off + 1], bytes[off + 2], bytes[off + 3]]);
                if !v.is_finite() {
                    return Err(binary_error(name, off, format!("triangle {} has a non-finite coordinate {v}", t + 1)));
                }
                c[d] = f64::from(v);
            }
        }
        w.triangle(corners);
    }
    Ok(w.mesh)
}

fn read_ascii(bytes: &[u8], name: &Path) -> Result<TriMesh> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::syntax(Location::new(name, line, 0), "ASCII STL contains bytes that are not UTF-8")
    })?;
    let mut w = Welder::default();
    // State machine over keyword lines; `corners` collects the vertices of the current facet.
    let mut corners: Vec<Vector3<f64>> = Vec::with_capacity(3);
    let mut in_facet = false;
    let mut in_solid = false;
    let mut last_line = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        last_line = line;
        let err = |m: String| Error::syntax(Location::new(name, line, 0), m);
        let mut tok = raw.split_whitespace();
        let Some(key) = tok.next() else { continue };
        match key.to_ascii_lowercase().as_str() {
            "solid" => {
                if in_solid {
                    return Err(err("`solid` inside a solid (missing `endsolid`)".into()));
                }
                in_solid = true;
            }
            "endsolid" => {
                if in_facet {
                    return Err(err("`endsolid` inside a facet".into()));
                }
                in_solid = false;
            }
            "facet" => {
                if !in_solid || in_facet {
                    return Err(err("`facet` outside a solid or inside another facet".into()));
                }
                in_facet = true;
                corners.clear();
            }
            "outer" | "endloop" => {
                if !in_facet {
                    return Err(err(format!("`{key}` outside a facet")));
                }
            }
            "vertex" => {
                if !in_facet {
                    return Err(err("`vertex` outside a facet".into()));
                }
                let mut p = Vector3::zeros();
                for d in 0..3 {
                    let s = tok.next().ok_or_else(|| err("`vertex` needs three coordinates".into()))?;
                    let v: f64 = s.parse().map_err(|_| err(format!("`{s}` is not a number")))?;
                    if !v.is_finite() {
                        return Err(err(format!("non-finite coordinate `{s}`")));
                    }
                    p[d] = v;
                }
                if corners.len() == 3 {
                    return Err(err("a facet has more than three vertices".into()));
                }
                corners.push(p);
            }
            "endfacet" => {
                if !in_facet || corners.len() != 3 {
                    return Err(err(format!("`endfacet` after {} vertices, expected 3", corners.len())));
                }
                w.triangle([corners[0], corners[1], corners[2]]);
                in_facet = false;
            }
            other => return Err(err(format!("unexpected keyword `{other}` in ASCII STL"))),
        }
    }
    if in_facet || in_solid {
        return Err(Error::syntax(
            Location::new(name, last_line, 0),
            "ASCII STL is truncated (file ends inside a facet or before `endsolid`)",
        ));
    }
    Ok(w.mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_input_is_an_error() {
        assert!(read_stl(b"", Path::new("e.stl")).is_err());
    }
}
