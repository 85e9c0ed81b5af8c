//! SN-DJR driver (docs/theory/esn.md, ESN): zero rotation = standing pose; pure z joint rotations; flexion sweep.

use kdfem::anatomy::geometry::{default_geometry, joint_upper_standing};
use kdfem::anatomy::sn_djr::{djr_flexion_history, joint_angles_to_vks, SnDjrOffsets};
use kdfem::anatomy::Unit;
use kdfem::kinematics::djr::{djr_joint_rotations, rhythm_c};
use kdfem::kinematics::rotation::{matrix_to_rotvec, rotvec_to_matrix};
use nalgebra::Vector3;
use std::collections::BTreeMap;

#[test]
fn zero_rotation_gives_the_standing_relative_pose() {
    let g = default_geometry();
    let h = joint_angles_to_vks(&[0.0, 1.0], &BTreeMap::new(), &g);
    assert_eq!(h.units.len(), 6);
    assert_eq!(h.initial, g.surface_nodes);
    for u in Unit::DISCS {
        let p = g.surface_nodes[&u];
        let expect = p.lower.relative(&p.upper);
        for f in 0..2 {
            let v = h.vks(u, f).unwrap();
            assert!((v.t - expect.t).norm() < 1e-15 && (v.r - expect.r).norm() < 1e-15, "{u}: {v:?} vs {expect:?}");
        }
    }
    assert!(h.validate().is_ok());
    assert!(h.notes[0].contains("joint-and-rhythm model written for surface nodes (SN-DJR; Jaradat 2022)"));
}

#[test]
fn five_degree_z_joint_rotation_turns_s_upper_by_five_degrees() {
    let g = default_geometry();
    let phi = Vector3::new(0.0, 0.0, 5f64.to_radians());
    for u in Unit::DISCS {
        let off = SnDjrOffsets::measure(&g, u).unwrap();
        let v0 = off.vks(&Vector3::zeros());
        let v = off.vks(&phi);
        // Rotation of S_upper relative to its standing orientation, in its own standing frame.
        let rel = matrix_to_rotvec(&(rotvec_to_matrix(&v0.r).transpose() * rotvec_to_matrix(&v.r)));
        assert!((rel - phi).norm() < 1e-12, "{u}: {rel:?}");
        // Translation: S_upper swings about the joint centre; independent check in global terms.
        let p = g.surface_nodes[&u];
        let j = joint_upper_standing(&g, u).unwrap();
        let rot = rotvec_to_matrix(&(j.axes * phi));
        let su_new = j.r + rot * (p.upper.r - j.r);
        let t_expect = p.lower.axes.transpose() * (su_new - p.lower.r);
        assert!((v.t - t_expect).norm() < 1e-15, "{u}");
    }
}

#[test]
fn general_rotation_matches_direct_composition() {
    let g = default_geometry();
    let phi = Vector3::new(0.03, -0.05, -0.1);
    let u = Unit::L4L5;
    let off = SnDjrOffsets::measure(&g, u).unwrap();
    let p = g.surface_nodes[&u];
    let j = joint_upper_standing(&g, u).unwrap();
    // Upper bone moves by J ∘ R(φ) ∘ J⁻¹ in global.
    let m = j.axes * rotvec_to_matrix(&phi) * j.axes.transpose();
    let su = kdfem::kinematics::Pose { r: j.r + m * (p.upper.r - j.r), axes: m * p.upper.axes };
    let expect = p.lower.relative(&su);
    let v = off.vks(&phi);
    assert!((v.t - expect.t).norm() < 1e-15 && (v.r - expect.r).norm() < 1e-13);
}

#[test]
fn flexion_sweep_has_frames_angles_and_meta() {
    let h = djr_flexion_history(0.0, -30.0, 1.0);
    assert_eq!(h.len(), 31);
    assert_eq!(h.times[30], 30.0);
    let a = h.input_angle_deg.as_ref().unwrap();
    assert_eq!((a[0], a[30]), (0.0, -30.0));
    assert_eq!(
        h.meta["model"],
        "DJR kinematics (spinal rhythm and spherical joints, as surface-node motion), no muscles"
    );
    assert!(h.validate().is_ok());
    // L4L5 rotation change at −30° is c·θ_TP about z (frames share z).
    let r0 = h.vks(Unit::L4L5, 0).unwrap().r;
    let r30 = h.vks(Unit::L4L5, 30).unwrap().r;
    let d = (r30 - r0).z;
    assert!((d - rhythm_c(Unit::L4L5) * (-30f64).to_radians()).abs() < 1e-12, "{d}");
    // The same through the public pieces.
    let tp: Vec<f64> = a.iter().map(|x| x.to_radians()).collect();
    let h2 = joint_angles_to_vks(&h.times, &djr_joint_rotations(&tp), &default_geometry());
    assert_eq!(h.units, h2.units);
    assert_eq!(djr_flexion_history(25.0, -30.0, 5.0).len(), 12);
    assert_eq!(djr_flexion_history(0.0, -30.0, 0.0).len(), 1);
    assert_eq!(djr_flexion_history(0.0, -1.0, 0.3).input_angle_deg.unwrap().last(), Some(&-1.0));
}
