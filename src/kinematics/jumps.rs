//! Jumps between frames of a VKS history: a unit whose VKS changes over one frame by far more than over its
//! other frames (a snap-through of the musculoskeletal solution, a switch between branches of the piecewise
//! stiffness functions, or a glitch in an exported file). FE decks driven by such a frame load the tissue
//! impulsively, and a solver may stop there.

use super::vks::{Pose, VksHistory};
use crate::spine::Unit;

/// A frame's step counts as a jump when it exceeds this many times the unit's median step …
pub(crate) const JUMP_RATIO: f64 = 5.0;
/// … and at least this translation (m) …
pub(crate) const JUMP_MIN_TRANSLATION: f64 = 0.05e-3;
/// … or this rotation (rad, 0.1°).
pub(crate) const JUMP_MIN_ROTATION: f64 = 0.1 * std::f64::consts::PI / 180.0;
/// Frames a history needs before its median step means anything.
const MIN_FRAMES: usize = 5;

/// One jump: `unit` between frames `frame - 1` and `frame` (0-based).
#[derive(Debug, Clone, PartialEq)]
pub struct Jump {
    /// The unit.
    pub unit: Unit,
    /// The later frame of the pair.
    pub frame: usize,
    /// Translation change over that frame (m).
    pub translation: f64,
    /// Rotation change over that frame (rad).
    pub rotation: f64,
    /// The larger of its translation and rotation steps over the unit's median step of the same kind.
    pub ratio: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The jumps of every unit of `h`, in unit then frame order.
pub fn jumps(h: &VksHistory) -> Vec<Jump> {
    let mut out = Vec::new();
    if h.len() < MIN_FRAMES {
        return out;
    }
    let id = Pose::identity();
    for (unit, s) in &h.units {
        // The relative motion of the upper node over each frame, in the lower node's frame.
        let steps: Vec<(f64, f64)> = s
            .vks
            .windows(2)
            .map(|w| {
                let d = id.then(&w[0]).relative(&id.then(&w[1]));
                ((w[1].t - w[0].t).norm(), d.r.norm())
            })
            .collect();
        let mt = median(steps.iter().map(|s| s.0).collect());
        let mr = median(steps.iter().map(|s| s.1).collect());
        for (k, &(dt, dr)) in steps.iter().enumerate() {
            let rt = if mt > 0.0 { dt / mt } else { f64::INFINITY };
            let rr = if mr > 0.0 { dr / mr } else { f64::INFINITY };
            let by_t = dt >= JUMP_MIN_TRANSLATION && rt > JUMP_RATIO;
            let by_r = dr >= JUMP_MIN_ROTATION && rr > JUMP_RATIO;
            if by_t || by_r {
                let ratio = match (by_t, by_r) {
                    (true, true) => rt.max(rr),
                    (true, false) => rt,
                    _ => rr,
                };
                out.push(Jump { unit: *unit, frame: k + 1, translation: dt, rotation: dr, ratio });
            }
        }
    }
    out
}

/// The sentence a history's notes carry about its jumps, if it has any: frames named by their thorax-pelvis
/// angle when the history has one, else by time.
pub(crate) fn jump_note(h: &VksHistory) -> Option<String> {
    let j = jumps(h);
    if j.is_empty() {
        return None;
    }
    let at = |k: usize| match &h.input_angle_deg {
        Some(a) => format!("{}° → {}°", a[k - 1], a[k]),
        None => format!("t = {} → {} s", h.times[k - 1], h.times[k]),
    };
    let items: Vec<String> = j
        .iter()
        .map(|j| {
            format!(
                "{} at {} (ΔT {:.3} mm; ΔR {:.3}°; {:.0}× its median step)",
                j.unit.name(),
                at(j.frame),
                j.translation * 1e3,
                j.rotation.to_degrees(),
                j.ratio
            )
        })
        .collect();
    Some(format!(
        "{JUMP_NOTE_PREFIX}: {} (a snap-through or a branch switch; FE decks load the tissue impulsively there)",
        items.join("; ")
    ))
}

/// How a jump note begins (so a history is not noted twice).
pub(crate) const JUMP_NOTE_PREFIX: &str = "kinematic jump between frames";

/// Add [`jump_note`] to the history's notes unless it has one.
pub(crate) fn note_jumps(h: &mut VksHistory) {
    if h.notes.iter().any(|n| n.starts_with(JUMP_NOTE_PREFIX)) {
        return;
    }
    if let Some(n) = jump_note(h) {
        h.notes.push(n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::sn_djr::djr_flexion_history;

    #[test]
    fn a_smooth_sweep_has_no_jump_and_a_shifted_frame_is_one() {
        let mut h = djr_flexion_history(0.0, -30.0, 1.0);
        assert!(jumps(&h).is_empty(), "{:?}", jumps(&h));
        // Shift L4L5 anteriorly by 0.2 mm from frame 20 on: one jump at frame 20, of 0.2 mm.
        let s = h.units.get_mut(&Unit::L4L5).unwrap();
        for v in s.vks.iter_mut().skip(20) {
            v.t.x += 0.2e-3;
        }
        let j = jumps(&h);
        assert_eq!(j.len(), 1, "{j:?}");
        assert_eq!((j[0].unit, j[0].frame), (Unit::L4L5, 20));
        let smooth = djr_flexion_history(0.0, -30.0, 1.0);
        let (a, b) = (smooth.units[&Unit::L4L5].vks[19].t, smooth.units[&Unit::L4L5].vks[20].t);
        let expected = ((b - a) + nalgebra::Vector3::new(0.2e-3, 0.0, 0.0)).norm();
        assert!((j[0].translation - expected).abs() < 1e-12);
        note_jumps(&mut h);
        note_jumps(&mut h);
        let notes: Vec<_> = h.notes.iter().filter(|n| n.starts_with(JUMP_NOTE_PREFIX)).collect();
        assert_eq!(notes.len(), 1);
        assert!(notes[0].contains("L4L5 at -19° → -20°"), "{}", notes[0]);
    }
}
