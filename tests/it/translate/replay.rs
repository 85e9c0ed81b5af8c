//! The translator's RP motions, composed back by the replay, give the input VKS (issue: replay ≤ 1e-9).

use crate::common;

use kdfem::inp::Dialect;
use kdfem::translate::{replay, translate, TranslateOptions};

fn check(h: &kdfem::kinematics::VksHistory, dialect: Dialect) {
    let opts = TranslateOptions { dialect, ..Default::default() };
    let deck = translate(h, &opts).expect("translate");
    let m = replay(&deck).expect("replay");
    let vks = m.vks();
    assert_eq!(vks.len(), h.units.len());
    let frames = if h.len() == 1 { vec![(1usize, 0usize)] } else { (0..h.len()).map(|k| (k, k)).collect() };
    for (u, series) in &h.units {
        for &(replayed, input) in &frames {
            let a = &vks[u][replayed];
            let b = &series.vks[input];
            assert!((a.t - b.t).norm() < 1e-9, "{u} frame {input}: T {:?} vs {:?}", a.t, b.t);
            assert!((a.r - b.r).norm() < 1e-9, "{u} frame {input}: R {:?} vs {:?}", a.r, b.r);
        }
    }
}

#[test]
fn replay_reproduces_a_motion_in_both_dialects() {
    let h = common::flexion_history(31);
    check(&h, Dialect::Abaqus);
    check(&h, Dialect::Calculix);
}

#[test]
fn replay_reproduces_a_single_posture_ramp() {
    let mut h = common::flexion_history(31);
    // Keep only the last frame: a single posture reached from standing over the quasi-static step.
    h.times = vec![0.0];
    h.input_angle_deg = None;
    for s in h.units.values_mut() {
        let last = *s.vks.last().unwrap();
        s.vks = vec![last];
    }
    check(&h, Dialect::Abaqus);
    check(&h, Dialect::Calculix);
}

#[test]
fn amplitudes_start_at_zero_for_a_motion() {
    let h = common::flexion_history(5);
    let deck = translate(&h, &TranslateOptions::default()).unwrap();
    for a in deck.cards_named("AMPLITUDE") {
        let first = a.data.get(0).unwrap();
        assert_eq!(first.get(0), Some("0."));
        assert!(first.get(1).unwrap().parse::<f64>().unwrap().abs() < 1e-15, "{:?}", a.get("NAME"));
    }
    // 6 moving vertebrae × 6 DOF.
    assert_eq!(deck.cards_named("AMPLITUDE").count(), 36);
}

#[test]
fn replay_reproduces_the_default_subject_djr_flexion() {
    let h = kdfem::anatomy::sn_djr::djr_flexion_history(0.0, -30.0, 1.0);
    assert_eq!(h.len(), 31);
    check(&h, Dialect::Abaqus);
    check(&h, Dialect::Calculix);
}
