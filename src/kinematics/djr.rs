//! DJR spinal rhythm and continuity (Jaradat 2022, table 2.1-§2.2, eqs. 2.6-2.9, 2.18-2.19).
//!
//! Convention used by [`djr_joint_rotations`] and consumed by
//! [`crate::anatomy::sn_djr::joint_angles_to_vks`]: a unit's joint rotation vector is the rotation
//! of J_upper **relative to its standing orientation** (θ_TP = 0), expressed in J_upper's standing
//! frame, in radians. The standing offset c·(−θ_AThorax,JT12 − θ_JPelvis,APelvis) of eq. 2.9 is
//! already built into [`crate::anatomy::geometry::default_geometry`], so the rotation passed on is
//! c·θ_TP about z; the absolute DJR joint angle is [`standing_joint_angle`] + that.

use crate::spine::Unit;
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// Angles from `from_deg` to `to_deg` by |`step_deg`| (degrees), the end value always included; a zero or
/// non-finite step or span gives `from_deg` alone. Rounded so 0 → −30 by 1 gives exactly 31 angles despite
/// floating-point steps.
pub(crate) fn sweep_angles(from_deg: f64, to_deg: f64, step_deg: f64) -> Vec<f64> {
    let span = to_deg - from_deg;
    if !(step_deg.is_finite() && step_deg != 0.0 && span.is_finite() && span != 0.0) {
        return vec![from_deg];
    }
    let step = step_deg.abs() * span.signum();
    let n = (span / step - 1e-9).ceil().max(1.0) as usize;
    let mut angles: Vec<f64> = (0..n).map(|i| from_deg + step * i as f64).collect();
    angles.push(to_deg);
    angles
}

/// θ_AThorax,JT12: thorax anatomical frame relative to the T12 joint frame (rad, default subject).
pub const THETA_ATHORAX_JT12: f64 = 0.1369624;
/// θ_JPelvis,APelvis: pelvis joint frame relative to the pelvis anatomical frame (rad, default subject).
pub const THETA_JPELVIS_APELVIS: f64 = 0.1161103;
/// Sum of the z rhythm coefficients of table 2.1 (eq. 2.6); the x column has the same values and sum.
pub const RHYTHM_SUM: f64 = 3.93863456;
/// Sum of the y (axial rotation) rhythm coefficients of table 2.1.
pub(crate) const RHYTHM_SUM_AXIAL: f64 = 3.4386346;
/// Coefficient of θ_T12L1 in the thoracolumbar-sacrum angle (eq. 2.18; table 2.1 sum without SacrumPelvis).
pub const THORACOLUMBAR_SACRUM_SUM: f64 = 3.8675784;
/// Factor of eq. 2.19 (≈ RHYTHM_SUM / THORACOLUMBAR_SACRUM_SUM).
pub(crate) const TP_FROM_TLS_FACTOR: f64 = 1.01837;

/// Table 2.1: rhythm coefficients (x lateral bending, y axial rotation, z flexion-extension) per unit.
pub fn rhythm(unit: Unit) -> Vector3<f64> {
    let (x, y, z) = match unit {
        Unit::T12L1 => (1.0, 1.0, 1.0),
        Unit::L1L2 => (0.9131695, 0.8263391, 0.9131695),
        Unit::L2L3 => (0.7462112, 0.6660833, 0.7462112),
        Unit::L3L4 => (0.5784718, 0.4908604, 0.5784718),
        Unit::L4L5 => (0.4020500, 0.3132395, 0.4020500),
        Unit::L5Sacrum => (0.2276759, 0.1421123, 0.2276759),
        Unit::SacrumPelvis => (0.0710562, 0.0, 0.0710562),
    };
    Vector3::new(x, y, z)
}

/// c_unit of eq. 2.9: the unit's share of the joint-chain flexion, z rhythm coefficient / 3.93863456.
pub fn rhythm_c(unit: Unit) -> f64 {
    rhythm(unit).z / RHYTHM_SUM
}

/// The unit's share of each component of a thorax-pelvis rotation vector: table 2.1 over its column sum
/// (x and z over [`RHYTHM_SUM`], y over [`RHYTHM_SUM_AXIAL`]); the shares of all units sum to 1 per component.
pub(crate) fn rhythm_share(unit: Unit) -> Vector3<f64> {
    let r = rhythm(unit);
    Vector3::new(r.x / RHYTHM_SUM, r.y / RHYTHM_SUM_AXIAL, rhythm_c(unit))
}

/// Eq. 2.9: the unit's absolute joint angle about z (rad, from the skeleton's reference configuration).
pub fn joint_angle_z(unit: Unit, theta_tp_rad: f64) -> f64 {
    rhythm_c(unit) * (theta_tp_rad - THETA_ATHORAX_JT12 - THETA_JPELVIS_APELVIS)
}

/// The unit's joint angle at standing (θ_TP = 0), rad: c·(−0.2530727); built into the default geometry.
pub fn standing_joint_angle(unit: Unit) -> f64 {
    joint_angle_z(unit, 0.0)
}

/// Eq. 2.18: thoracolumbar-sacrum angle θ_AThorax,JSacrum from the T12L1 joint angle (rad).
pub fn thoracolumbar_sacrum_from_t12l1(theta_t12l1: f64) -> f64 {
    THORACOLUMBAR_SACRUM_SUM * theta_t12l1 + THETA_ATHORAX_JT12
}

/// Eq. 2.19: thorax-pelvis input θ_TP from the thoracolumbar-sacrum angle (rad).
pub fn theta_tp_from_thoracolumbar_sacrum(theta_tls: f64) -> f64 {
    TP_FROM_TLS_FACTOR * (theta_tls - THETA_ATHORAX_JT12) + THETA_JPELVIS_APELVIS + THETA_ATHORAX_JT12
}

/// Inverse of eq. 2.19: thoracolumbar-sacrum angle from θ_TP (rad).
pub fn thoracolumbar_sacrum_from_theta_tp(theta_tp: f64) -> f64 {
    (theta_tp - THETA_JPELVIS_APELVIS - THETA_ATHORAX_JT12) / TP_FROM_TLS_FACTOR + THETA_ATHORAX_JT12
}

/// Joint rotation vectors per unit and frame for a thorax-pelvis flexion history `theta_tp` (rad),
/// **relative to the standing posture**: (0, 0, c_unit·θ_TP) for every unit including SacrumPelvis.
pub fn djr_joint_rotations(theta_tp: &[f64]) -> BTreeMap<Unit, Vec<Vector3<f64>>> {
    let tp: Vec<Vector3<f64>> = theta_tp.iter().map(|&t| Vector3::new(0.0, 0.0, t)).collect();
    djr_joint_rotations_3d(&tp)
}

/// Joint rotation vectors per unit and frame for a thorax-pelvis rotation-vector history `r_tp` (rad,
/// relative to standing): each component scaled by the unit's [`rhythm_share`] (table 2.1 applies per
/// component). Exact in one plane; for combined motions the composed joints approximate `r_tp`, since
/// rotation vectors do not add.
pub(crate) fn djr_joint_rotations_3d(r_tp: &[Vector3<f64>]) -> BTreeMap<Unit, Vec<Vector3<f64>>> {
    Unit::ALL
        .iter()
        .map(|&u| {
            let c = rhythm_share(u);
            (u, r_tp.iter().map(|r| r.component_mul(&c)).collect())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_offsets_sum_to_the_constants() {
        let s: f64 = Unit::ALL.iter().map(|&u| standing_joint_angle(u)).sum();
        assert!((s + THETA_ATHORAX_JT12 + THETA_JPELVIS_APELVIS).abs() < 1e-7);
    }

    #[test]
    fn shares_sum_to_one_per_component() {
        let s: Vector3<f64> = Unit::ALL.iter().map(|&u| rhythm_share(u)).sum();
        assert!((s - Vector3::new(1.0, 1.0, 1.0)).abs().max() < 1e-7, "{s}");
    }
}
