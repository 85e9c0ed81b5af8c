//! Rotation vector (axis × angle, AnyBody `RotVector`, ABAQUS DOF 4-6) ↔ rotation matrix.
//!
//! Both directions are exact to rounding near 0 (series) and near π (quaternion route), which
//! matters because VKS rotations are small and the replay check is held to 1e-9 rad.

use nalgebra::{Matrix3, Vector3};

/// Rotation matrix of the rotation vector `phi` (Rodrigues: exp of the skew matrix).
pub fn rotvec_to_matrix(phi: &Vector3<f64>) -> Matrix3<f64> {
    let th2 = phi.norm_squared();
    let th = th2.sqrt();
    // sin(θ)/θ and (1 − cos θ)/θ², by series where the closed forms lose digits.
    let (a, b) = if th < 1e-4 {
        (1.0 - th2 / 6.0 + th2 * th2 / 120.0, 0.5 - th2 / 24.0 + th2 * th2 / 720.0)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / th2)
    };
    let k = skew(phi);
    Matrix3::identity() + k * a + (k * k) * b
}

/// Rotation vector of the rotation matrix `m` (angle in [0, π]).
///
/// Goes through the unit quaternion (Shepperd's branch selection) and `θ = 2·atan2(|q_v|, q_w)`,
/// which keeps full precision at both ends of the angle range.
pub fn matrix_to_rotvec(m: &Matrix3<f64>) -> Vector3<f64> {
    let (w, v) = quaternion(m);
    let s = v.norm();
    if s < 1e-12 {
        // θ ≈ 2 s / w; φ = θ · v / s ≈ (2 / w) v.
        return v * (2.0 / w);
    }
    let th = 2.0 * s.atan2(w);
    v * (th / s)
}

/// Rotation vector of the composition `R(a) · R(b)` (rotation vectors never add).
pub fn compose(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    matrix_to_rotvec(&(rotvec_to_matrix(a) * rotvec_to_matrix(b)))
}

/// Skew-symmetric (cross-product) matrix of `v`.
pub(crate) fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation about the z axis by `angle` (rad).
pub fn rot_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Unit quaternion (w ≥ 0, vector part) of a rotation matrix, Shepperd's method.
fn quaternion(m: &Matrix3<f64>) -> (f64, Vector3<f64>) {
    let tr = m[(0, 0)] + m[(1, 1)] + m[(2, 2)];
    let (w, x, y, z);
    if tr >= m[(0, 0)] && tr >= m[(1, 1)] && tr >= m[(2, 2)] {
        let r = (1.0 + tr).sqrt();
        let s = 0.5 / r;
        w = 0.5 * r;
        x = (m[(2, 1)] - m[(1, 2)]) * s;
        y = (m[(0, 2)] - m[(2, 0)]) * s;
        z = (m[(1, 0)] - m[(0, 1)]) * s;
    } else if m[(0, 0)] >= m[(1, 1)] && m[(0, 0)] >= m[(2, 2)] {
        let r = (1.0 + m[(0, 0)] - m[(1, 1)] - m[(2, 2)]).sqrt();
        let s = 0.5 / r;
        x = 0.5 * r;
        w = (m[(2, 1)] - m[(1, 2)]) * s;
        y = (m[(0, 1)] + m[(1, 0)]) * s;
        z = (m[(0, 2)] + m[(2, 0)]) * s;
    } else if m[(1, 1)] >= m[(2, 2)] {
        let r = (1.0 + m[(1, 1)] - m[(0, 0)] - m[(2, 2)]).sqrt();
        let s = 0.5 / r;
        y = 0.5 * r;
        w = (m[(0, 2)] - m[(2, 0)]) * s;
        x = (m[(0, 1)] + m[(1, 0)]) * s;
        z = (m[(1, 2)] + m[(2, 1)]) * s;
    } else {
        let r = (1.0 + m[(2, 2)] - m[(0, 0)] - m[(1, 1)]).sqrt();
        let s = 0.5 / r;
        z = 0.5 * r;
        w = (m[(1, 0)] - m[(0, 1)]) * s;
        x = (m[(0, 2)] + m[(2, 0)]) * s;
        y = (m[(1, 2)] + m[(2, 1)]) * s;
    }
    let n = (w * w + x * x + y * y + z * z).sqrt();
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    (sign * w / n, Vector3::new(x, y, z) * (sign / n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
        (a - b).norm() <= tol
    }

    #[test]
    fn quarter_turn_about_z_is_the_textbook_matrix() {
        let m = rotvec_to_matrix(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        let expect = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        assert!((m - expect).norm() < 1e-15);
    }

    #[test]
    fn round_trip_small_medium_and_near_pi() {
        let axis = Vector3::new(0.3, -0.5, 0.81).normalize();
        for &th in &[
            0.0,
            1e-14,
            1e-9,
            1e-6,
            1e-4,
            0.01,
            0.5,
            2.0,
            3.0,
            std::f64::consts::PI - 1e-4,
            std::f64::consts::PI - 1e-8,
        ] {
            let phi = axis * th;
            let back = matrix_to_rotvec(&rotvec_to_matrix(&phi));
            assert!(close(&phi, &back, 1e-12 * th.max(1.0)), "θ={th}: {phi:?} vs {back:?}");
        }
    }

    #[test]
    fn exactly_pi_gives_angle_pi() {
        // R = 2 u uᵀ − I for a half turn.
        let u = Vector3::new(1.0, 2.0, 2.0) / 3.0;
        let m = u * u.transpose() * 2.0 - Matrix3::identity();
        let phi = matrix_to_rotvec(&m);
        assert!((phi.norm() - std::f64::consts::PI).abs() < 1e-12);
        assert!((phi.normalize().dot(&u).abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn composition_of_coaxial_rotations_adds_angles() {
        let a = Vector3::new(0.0, 0.0, 0.3);
        let b = Vector3::new(0.0, 0.0, -0.1);
        assert!(close(&compose(&a, &b), &Vector3::new(0.0, 0.0, 0.2), 1e-15));
    }

    #[test]
    fn composition_of_orthogonal_quarter_turns() {
        // Rx(90°)·Ry(90°) is a 120° rotation (hand calculation with quaternions:
        // (1+i)(1+j)/2 = (1 + i + j + k)/2 → axis (1,1,1)/√3 for Rx·Ry in the active convention).
        let h = std::f64::consts::FRAC_PI_2;
        let c = compose(&Vector3::new(h, 0.0, 0.0), &Vector3::new(0.0, h, 0.0));
        let expect = Vector3::new(1.0, 1.0, 1.0).normalize() * (2.0 * std::f64::consts::PI / 3.0);
        assert!(close(&c, &expect, 1e-12), "{c:?}");
    }

    #[test]
    fn rot_z_matches_rotvec() {
        assert!((rot_z(0.7) - rotvec_to_matrix(&Vector3::new(0.0, 0.0, 0.7))).norm() < 1e-15);
    }
}
