//! The section caliper's geometry (canal-model §8.1, the diagnostic beside the node pairs): a measurement plane
//! that moves with its bones, the closed contours where it cuts a surface mesh, and the rigid motion of a bone
//! fitted to its nodes.

use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;

/// A rigid motion x ↦ R·x + t: the rotation R and the translation t.
pub type RigidMotion = (Matrix3<f64>, Vector3<f64>);

/// A measurement plane: a point on it and two orthonormal in-plane axes, AP and lateral.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point of the plane (the section's centre in the reference configuration).
    pub origin: Vector3<f64>,
    /// Unit AP axis (towards θ = 0°, anterior).
    pub ap: Vector3<f64>,
    /// Unit lateral axis, orthogonal to `ap`.
    pub lat: Vector3<f64>,
}

impl Plane {
    /// The plane of a measurement ring's four nodes at 0°, 90°, 180° and 270°: origin at their mean, AP from
    /// 180° to 0°, lateral from 270° to 90° made orthogonal to AP; `None` for coincident nodes.
    pub fn of_ring(x: [Vector3<f64>; 4]) -> Option<Plane> {
        let origin = (x[0] + x[1] + x[2] + x[3]) / 4.0;
        let ap = (x[0] - x[2]).try_normalize(1e-12)?;
        let l = x[1] - x[3];
        let lat = (l - ap * ap.dot(&l)).try_normalize(1e-12)?;
        Some(Plane { origin, ap, lat })
    }

    /// Unit normal, AP × lateral.
    pub fn normal(&self) -> Vector3<f64> {
        self.ap.cross(&self.lat)
    }

    /// The plane carried by the rigid motion x ↦ R·x + t.
    pub fn moved(&self, r: &Matrix3<f64>, t: &Vector3<f64>) -> Plane {
        Plane { origin: r * self.origin + t, ap: r * self.ap, lat: r * self.lat }
    }

    /// The plane carried by the mean of several rigid motions (the mid-disc plane moves with both its bones):
    /// the mean origin, and the mean axes made orthonormal again; `None` without motions.
    pub fn moved_by_mean(&self, motions: &[RigidMotion]) -> Option<Plane> {
        if motions.is_empty() {
            return None;
        }
        let n = motions.len() as f64;
        let each: Vec<Plane> = motions.iter().map(|(r, t)| self.moved(r, t)).collect();
        let origin = each.iter().map(|p| p.origin).sum::<Vector3<f64>>() / n;
        let ap = each.iter().map(|p| p.ap).sum::<Vector3<f64>>().try_normalize(1e-12)?;
        let l = each.iter().map(|p| p.lat).sum::<Vector3<f64>>();
        let lat = (l - ap * ap.dot(&l)).try_normalize(1e-12)?;
        Some(Plane { origin, ap, lat })
    }

    /// In-plane coordinates (AP, lateral) of a point's projection.
    fn coords(&self, x: &Vector3<f64>) -> [f64; 2] {
        let d = x - self.origin;
        [d.dot(&self.ap), d.dot(&self.lat)]
    }
}

/// The closed contours where `plane` cuts a surface of polygonal faces (node indices; each polygon fanned into
/// triangles), node `n` at `x(n)`, in the plane's (AP, lateral) coordinates. A node on the plane (within
/// rounding) counts as above it, so every cut point lies on an edge and neighbouring faces share it; open chains (a surface with a
/// free edge across the plane) are dropped.
pub fn cut(faces: &[Vec<usize>], x: impl Fn(usize) -> Vector3<f64>, plane: &Plane) -> Vec<Vec<[f64; 2]>> {
    let normal = plane.normal();
    // A node within rounding of the plane lies on it: a face that lies in the plane (a rigid motion carries
    // nodes and plane alike, to rounding) must not be cut by the noise's signs.
    let on = 1e-9 * (1.0 + plane.origin.norm());
    let side = |n: usize| {
        let d = (x(n) - plane.origin).dot(&normal);
        if d.abs() <= on {
            0.0
        } else {
            d
        }
    };
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    // Segments between cut edges; the cut point of each edge.
    let mut points: HashMap<(usize, usize), [f64; 2]> = HashMap::new();
    let mut segments: Vec<[(usize, usize); 2]> = Vec::new();
    for f in faces {
        for k in 1..f.len().saturating_sub(1) {
            let tri = [f[0], f[k], f[k + 1]];
            let d = tri.map(side);
            let mut ends = Vec::with_capacity(2);
            for i in 0..3 {
                let (a, b) = (i, (i + 1) % 3);
                if (d[a] >= 0.0) != (d[b] >= 0.0) {
                    let e = key(tri[a], tri[b]);
                    points.entry(e).or_insert_with(|| {
                        let s = d[a] / (d[a] - d[b]);
                        plane.coords(&(x(tri[a]) + (x(tri[b]) - x(tri[a])) * s))
                    });
                    ends.push(e);
                }
            }
            if let [p, q] = ends[..] {
                segments.push([p, q]);
            }
        }
    }
    // Each cut edge joins the two segments of the triangles on its sides: walk them into loops.
    let mut at: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (i, s) in segments.iter().enumerate() {
        for e in s {
            at.entry(*e).or_default().push(i);
        }
    }
    let mut used = vec![false; segments.len()];
    let mut loops = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let first = segments[start][0];
        let mut edge = segments[start][1];
        let mut chain = vec![points[&first], points[&edge]];
        let closed = loop {
            if edge == first {
                break true;
            }
            let Some(&next) = at[&edge].iter().find(|&&j| !used[j]) else { break false };
            used[next] = true;
            edge = if segments[next][0] == edge { segments[next][1] } else { segments[next][0] };
            chain.push(points[&edge]);
        };
        if closed && chain.len() > 3 {
            chain.pop();
            loops.push(chain);
        }
    }
    loops
}

/// Absolute area of a closed polygon (shoelace).
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let twice: f64 = (0..p.len())
        .map(|i| {
            let (q, r) = (p[i], p[(i + 1) % p.len()]);
            q[0] * r[1] - r[0] * q[1]
        })
        .sum();
    twice.abs() / 2.0
}

/// The section at the plane's origin: of the contours around it (a hollow part's inner and outer walls), the
/// largest; contours elsewhere in the plane (the surface cut again far away) are not it.
pub fn around_origin(loops: &[Vec<[f64; 2]>]) -> Option<&[[f64; 2]]> {
    loops
        .iter()
        .filter(|p| winds_around_origin(p))
        .max_by(|a, b| polygon_area(a).total_cmp(&polygon_area(b)))
        .map(|p| p.as_slice())
}

/// Whether a closed polygon encloses (0, 0) (even-odd rule, a ray along +u).
fn winds_around_origin(p: &[[f64; 2]]) -> bool {
    let mut inside = false;
    for i in 0..p.len() {
        let (q, r) = (p[i], p[(i + 1) % p.len()]);
        if (q[1] > 0.0) != (r[1] > 0.0) && q[0] + (r[0] - q[0]) * (0.0 - q[1]) / (r[1] - q[1]) > 0.0 {
            inside = !inside;
        }
    }
    inside
}

/// The rigid motion x ↦ R·x + t that best carries `reference` onto `current` (least squares, Kabsch: the SVD of
/// the cross-covariance, with the reflection removed); `None` for fewer than three points or points on a line.
pub fn rigid_fit(reference: &[Vector3<f64>], current: &[Vector3<f64>]) -> Option<RigidMotion> {
    if reference.len() < 3 || reference.len() != current.len() {
        return None;
    }
    let n = reference.len() as f64;
    let (cr, cc) = (reference.iter().sum::<Vector3<f64>>() / n, current.iter().sum::<Vector3<f64>>() / n);
    let h: Matrix3<f64> = reference.iter().zip(current).map(|(p, q)| (p - cr) * (q - cc).transpose()).sum();
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let sv = svd.singular_values;
    if sv[1] <= 1e-12 * sv[0].max(1e-300) {
        return None;
    }
    let v = v_t.transpose();
    let flip = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, (v * u.transpose()).determinant().signum()));
    let r = v * flip * u.transpose();
    Some((r, cc - r * cr))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tissue::canal::measures::{caliper, Section};
    use nalgebra::Rotation3;

    #[test]
    fn the_fitted_motion_is_the_applied_one() {
        let r = *Rotation3::from_euler_angles(0.3, -0.2, 1.1).matrix();
        let t = Vector3::new(4.0, -2.0, 7.5);
        let p: Vec<Vector3<f64>> =
            [[0.0, 0.0, 0.0], [10.0, 1.0, 0.0], [0.0, 8.0, 2.0], [3.0, 3.0, 9.0]].iter().map(|&a| a.into()).collect();
        let q: Vec<Vector3<f64>> = p.iter().map(|x| r * x + t).collect();
        let (rf, tf) = rigid_fit(&p, &q).unwrap();
        assert!((rf - r).abs().max() < 1e-12 && (tf - t).abs().max() < 1e-12, "{rf} {tf}");
        let line: Vec<Vector3<f64>> = (0..4).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        assert!(rigid_fit(&line, &line).is_none(), "points on a line fix no rotation");
    }

    #[test]
    fn the_mean_of_two_motions_halves_a_rotation_about_the_normal() {
        let plane = Plane { origin: Vector3::zeros(), ap: Vector3::x(), lat: Vector3::y() };
        let turn = |deg: f64| *Rotation3::from_axis_angle(&Vector3::z_axis(), deg.to_radians()).matrix();
        let p =
            plane.moved_by_mean(&[(turn(0.0), Vector3::zeros()), (turn(20.0), Vector3::new(0.0, 0.0, 2.0))]).unwrap();
        let expect = 10f64.to_radians();
        assert!((p.ap - Vector3::new(expect.cos(), expect.sin(), 0.0)).norm() < 1e-12, "{}", p.ap);
        assert!((p.origin - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
        assert!((p.normal() - Vector3::z()).norm() < 1e-12);
    }

    /// An elliptic tube, outer diameters `ap` × `lat` (x anterior, y lateral), wall 0.5 mm, 32 sectors, z from −2 to
    /// 2 mm in 1 mm slices: its inner and outer wall faces, and its node positions.
    fn tube(ap: f64, lat: f64) -> (Vec<Vec<usize>>, Vec<Vector3<f64>>) {
        let (sectors, slices) = (32, 5);
        let mut x = Vec::new();
        for wall in 0..2 {
            let (a, b) = (ap / 2.0 - 0.5 * wall as f64, lat / 2.0 - 0.5 * wall as f64);
            for j in 0..slices {
                for i in 0..sectors {
                    let th = std::f64::consts::TAU * i as f64 / sectors as f64;
                    x.push(Vector3::new(a * th.cos(), b * th.sin(), j as f64 - 2.0));
                }
            }
        }
        let id = |wall: usize, j: usize, i: usize| (wall * slices + j) * sectors + i % sectors;
        let mut faces = Vec::new();
        for wall in 0..2 {
            for j in 0..slices - 1 {
                for i in 0..sectors {
                    faces.push(vec![id(wall, j, i), id(wall, j, i + 1), id(wall, j + 1, i + 1), id(wall, j + 1, i)]);
                }
            }
        }
        (faces, x)
    }

    fn outer_caliper(faces: &[Vec<usize>], x: &[Vector3<f64>], plane: &Plane) -> Section {
        let loops = cut(faces, |n| x[n], plane);
        assert_eq!(loops.len(), 2, "the inner and the outer wall");
        caliper(around_origin(&loops).unwrap()).unwrap()
    }

    #[test]
    fn the_caliper_of_an_elliptic_tube_gives_its_diameters_and_the_oblique_cut_stretches_ap_by_one_over_cos() {
        let (faces, x) = tube(6.0, 7.0);
        // Between the slices, and through a slice's nodes (a cut through vertices).
        for z in [0.3, 0.0] {
            let plane = Plane { origin: Vector3::new(0.0, 0.0, z), ap: Vector3::x(), lat: Vector3::y() };
            let s = outer_caliper(&faces, &x, &plane);
            assert!((s.ap - 6.0).abs() < 1e-12 && (s.lat - 7.0).abs() < 1e-12, "z = {z}: {s:?}");
        }
        // Tilted by φ about the lateral axis: the section is an ellipse of AP diameter 6/cos φ, lateral 7 (§8.1).
        let phi = 10f64.to_radians();
        let plane = Plane { origin: Vector3::zeros(), ap: Vector3::new(phi.cos(), 0.0, phi.sin()), lat: Vector3::y() };
        let s = outer_caliper(&faces, &x, &plane);
        assert!((s.ap - 6.0 / phi.cos()).abs() < 1e-12, "{s:?}");
        assert!((s.lat - 7.0).abs() < 1e-12, "{s:?}");
        // A rigid motion of the tube and its plane changes nothing.
        let r = *Rotation3::from_euler_angles(0.4, 0.1, -0.7).matrix();
        let t = Vector3::new(1.0, 2.0, 3.0);
        let moved: Vec<Vector3<f64>> = x.iter().map(|p| r * p + t).collect();
        let (rf, tf) = rigid_fit(&x, &moved).unwrap();
        let s2 = outer_caliper(&faces, &moved, &plane.moved(&rf, &tf));
        assert!((s2.ap - s.ap).abs() < 1e-9 && (s2.lat - s.lat).abs() < 1e-9, "{s2:?} against {s:?}");
    }

    #[test]
    fn the_section_is_the_largest_contour_around_the_origin() {
        let square = |c: [f64; 2], h: f64| {
            vec![[c[0] - h, c[1] - h], [c[0] + h, c[1] - h], [c[0] + h, c[1] + h], [c[0] - h, c[1] + h]]
        };
        let loops = vec![square([0.0, 0.0], 1.0), square([0.0, 0.0], 2.0), square([30.0, 0.0], 5.0)];
        assert_eq!(around_origin(&loops).map(polygon_area), Some(16.0), "the outer wall, not the far cut");
        assert!(around_origin(&loops[2..]).is_none());
    }

    #[test]
    fn a_plane_beside_the_surface_cuts_nothing_and_an_open_surface_gives_no_loop() {
        let (faces, x) = tube(6.0, 7.0);
        let beside = Plane { origin: Vector3::new(0.0, 0.0, 5.0), ap: Vector3::x(), lat: Vector3::y() };
        assert!(cut(&faces, |n| x[n], &beside).is_empty());
        // Half the outer wall (sectors 0-15): the cut is an open arc, not a contour.
        let half: Vec<Vec<usize>> = faces.iter().take(4 * 32).filter(|f| f[0] % 32 < 16).cloned().collect();
        let across = Plane { origin: Vector3::new(0.0, 0.0, 0.3), ap: Vector3::x(), lat: Vector3::y() };
        assert!(cut(&half, |n| x[n], &across).is_empty());
    }
}
