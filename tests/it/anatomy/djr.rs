//! DJR rhythm and continuity (Jaradat 2022, table 2.1-§2.2), checked against hand-computed values.

use kdfem::anatomy::Unit;
use kdfem::kinematics::djr::*;

#[test]
fn rhythm_c_sums_to_one() {
    let s: f64 = Unit::ALL.iter().map(|&u| rhythm_c(u)).sum();
    assert!((s - 1.0).abs() < 1e-7, "{s}");
    // Table 2.1 z column summed by hand: 1 + .9131695 + .7462112 + .5784718 + .4020500 + .2276759 + .0710562.
    let z: f64 = Unit::ALL.iter().map(|&u| rhythm(u).z).sum();
    assert!((z - 3.9386346).abs() < 1e-9);
}

#[test]
fn c_matches_table_2_3_to_four_digits() {
    let t23 = [
        (Unit::T12L1, 0.2539),
        (Unit::L1L2, 0.2318),
        (Unit::L2L3, 0.1895),
        (Unit::L3L4, 0.1469),
        (Unit::L4L5, 0.1021),
        (Unit::L5Sacrum, 0.0578),
        (Unit::SacrumPelvis, 0.0180),
    ];
    for (u, c) in t23 {
        assert!((rhythm_c(u) - c).abs() < 5e-5, "{u}: {}", rhythm_c(u));
    }
}

#[test]
fn l4l5_joint_angle_at_minus_30_degrees_by_hand() {
    // c = 0.40205/3.93863456 = 0.10207...; θ = c·(−0.5235988 − 0.1369624 − 0.1161103) = c·(−0.7766715).
    // −30° written out by hand (π/6 = 0.5235988) on purpose: an independent value, not the constant.
    #[allow(clippy::approx_constant)]
    let expect = 0.40205 / 3.93863456 * (-0.5235988 - 0.2530727);
    let got = joint_angle_z(Unit::L4L5, -30f64.to_radians());
    assert!((got - expect).abs() < 1e-8, "{got} vs {expect}");
    assert!((got - (-0.0792805)).abs() < 1e-6, "{got}");
}

#[test]
fn continuity_eq_2_8_joint_angles_compose_to_theta_tp() {
    for deg in [-35.0, -30.0, -10.0, 0.0, 12.5, 25.0] {
        let tp = f64::to_radians(deg);
        let sum: f64 = Unit::ALL.iter().map(|&u| joint_angle_z(u, tp)).sum();
        let back = sum + THETA_ATHORAX_JT12 + THETA_JPELVIS_APELVIS;
        assert!((back - tp).abs() < 1e-7, "{deg}: {back} vs {tp}");
    }
}

#[test]
fn eq_2_18_and_2_19_round_trip() {
    for deg in [-30.0, -15.0, 0.0, 20.0] {
        let tp = f64::to_radians(deg);
        let t12 = joint_angle_z(Unit::T12L1, tp);
        let tls = thoracolumbar_sacrum_from_t12l1(t12);
        let tp_back = theta_tp_from_thoracolumbar_sacrum(tls);
        // 1.01837 is RHYTHM_SUM/3.8675784 rounded to 6 digits: the round trip holds to ~1e-6 rad.
        assert!((tp_back - tp).abs() < 5e-6, "{deg}: {tp_back} vs {tp}");
        assert!((thoracolumbar_sacrum_from_theta_tp(tp_back) - tls).abs() < 1e-12);
    }
    // 3.8675784 is the table 2.1 z sum without SacrumPelvis.
    let s: f64 = Unit::DISCS.iter().map(|&u| rhythm(u).z).sum();
    assert!((s - THORACOLUMBAR_SACRUM_SUM).abs() < 1e-7);
}

#[test]
fn djr_joint_rotations_are_relative_to_standing() {
    let r = djr_joint_rotations(&[0.0, -0.5]);
    assert_eq!(r.len(), 7);
    for (u, v) in &r {
        assert_eq!(v[0], nalgebra::Vector3::zeros());
        assert!((v[1].z - rhythm_c(*u) * -0.5).abs() < 1e-15 && v[1].x == 0.0 && v[1].y == 0.0);
        // Absolute joint angle = standing offset + relative rotation.
        assert!((standing_joint_angle(*u) + v[1].z - joint_angle_z(*u, -0.5)).abs() < 1e-15);
    }
}
