//! A simple parametric vertebral body (hexahedra) between a vertebra's two endplate nodes, so that a
//! kinematics-only deck has elements (ccx stops on a model without any).

use crate::kinematics::Pose;
use nalgebra::Vector3;

/// Height given to the base (sacrum) and top (T12) bodies, which have only one endplate node (m).
pub const END_BODY_HEIGHT: f64 = 0.02;

/// Elements across the endplate in each direction.
const N_PLANE: usize = 4;
/// Element layers between the endplates.
const N_LAYERS: usize = 2;

/// A hexahedral mesh in global coordinates (m); connectivity in C3D8 order (positive Jacobian).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HexMesh {
    /// Node coordinates.
    pub nodes: Vec<Vector3<f64>>,
    /// Eight 0-based node indices per element.
    pub hexes: Vec<[usize; 8]>,
}

/// The body of a vertebra whose endplates are at `inferior` and `superior` (either may be absent),
/// with an elliptic endplate of the given width (lateral, z) and depth (anterior-posterior, x).
pub fn vertebral_body(inferior: Option<&Pose>, superior: Option<&Pose>, width: f64, depth: f64) -> HexMesh {
    let lift = |p: &Pose, dy: f64| Pose { r: p.r + p.axes * Vector3::new(0.0, dy, 0.0), axes: p.axes };
    let (bottom, top) = match (inferior, superior) {
        (Some(i), Some(s)) => (*i, *s),
        (Some(i), None) => (*i, lift(i, END_BODY_HEIGHT)),
        (None, Some(s)) => (lift(s, -END_BODY_HEIGHT), *s),
        (None, None) => return HexMesh::default(),
    };
    let n = N_PLANE + 1;
    let mut mesh = HexMesh::default();
    for layer in 0..=N_LAYERS {
        let f = layer as f64 / N_LAYERS as f64;
        for i in 0..n {
            for j in 0..n {
                let s = -1.0 + 2.0 * i as f64 / N_PLANE as f64;
                let t = -1.0 + 2.0 * j as f64 / N_PLANE as f64;
                // Square → disc mapping keeps the structured grid while rounding the outline.
                let u = s * (1.0 - t * t / 2.0).sqrt();
                let v = t * (1.0 - s * s / 2.0).sqrt();
                let local = Vector3::new(u * depth / 2.0, 0.0, v * width / 2.0);
                let pb = bottom.r + bottom.axes * local;
                let pt = top.r + top.axes * local;
                mesh.nodes.push(pb * (1.0 - f) + pt * f);
            }
        }
    }
    let id = |layer: usize, i: usize, j: usize| layer * n * n + i * n + j;
    for layer in 0..N_LAYERS {
        for i in 0..N_PLANE {
            for j in 0..N_PLANE {
                // Node 1→2 runs along +z (j), 1→4 along +x (i), bottom→top along +y: ẑ × x̂ = ŷ, so
                // the Jacobian is positive (checked in the tests).
                let b = [id(layer, i, j), id(layer, i, j + 1), id(layer, i + 1, j + 1), id(layer, i + 1, j)];
                let t = [
                    id(layer + 1, i, j),
                    id(layer + 1, i, j + 1),
                    id(layer + 1, i + 1, j + 1),
                    id(layer + 1, i + 1, j),
                ];
                mesh.hexes.push([b[0], b[1], b[2], b[3], t[0], t[1], t[2], t[3]]);
            }
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rotation::rot_z;

    #[test]
    fn elements_are_valid_and_span_the_endplates() {
        let inf = Pose { r: Vector3::new(0.0, 0.1, 0.0), axes: rot_z(0.1) };
        let sup = Pose { r: Vector3::new(0.002, 0.127, 0.0), axes: rot_z(0.2) };
        let m = vertebral_body(Some(&inf), Some(&sup), 0.045, 0.034);
        assert_eq!(m.hexes.len(), N_PLANE * N_PLANE * N_LAYERS);
        for h in &m.hexes {
            let x = h.map(|i| m.nodes[i]);
            // Positive at all eight integration points (the disc module's C3D8 Jacobian).
            let g = 1.0 / 3f64.sqrt();
            for p in [-g, g] {
                for q in [-g, g] {
                    for r in [-g, g] {
                        assert!(crate::tissue::disc::mesh::hex_jacobian(&x, p, q, r) > 0.0);
                    }
                }
            }
        }
        // Centre node of the bottom layer sits on the inferior endplate node.
        let c = N_PLANE / 2 * (N_PLANE + 1) + N_PLANE / 2;
        assert!((m.nodes[c] - inf.r).norm() < 1e-15);
        // Lateral extent equals the width (points at s=0, t=±1 lie at z = ±w/2).
        let zs: Vec<f64> = m.nodes[..25].iter().map(|p| p.z).collect();
        let zmax = zs.iter().cloned().fold(f64::MIN, f64::max);
        assert!((zmax - 0.0225).abs() < 1e-12);
    }
}
