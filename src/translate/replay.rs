//! Replay: compose the reference-point motions written in a kdfem deck back into VKS.
//!
//! It reads what the translator writes: the surface nodes (`RP_<V>`, `SN_<V>_SUP`), their local
//! systems (`CSYS_<V>_INF|SUP`), `*TRANSFORM` on an RP (abaqus dialect: BC components are local),
//! the rigid bodies' ROT NODE (calculix dialect: rotations on ROT NODE DOF 1-3), the amplitudes and
//! the `*BOUNDARY, AMPLITUDE=` lines of the last step.

use super::chain::VertebraPose;
use super::MM_PER_M;
use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Result};
use crate::inp::semantic::loads::boundary;
use crate::inp::semantic::DofSpec;
use crate::inp::{Card, Deck};
use crate::kinematics::{rotvec_to_matrix, Pose, Vks};
use nalgebra::{Matrix3, Vector3};
use std::collections::{BTreeMap, HashMap};

/// What a deck prescribes, composed back: per amplitude time, the global poses of the surface nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayedMotion {
    /// Step times of the motion step (s).
    pub times: Vec<f64>,
    /// Per vertebra (caudal to cranial) and time: (inferior node pose, superior node pose), metres.
    pub poses: BTreeMap<Segment, Vec<VertebraPose>>,
    /// Per vertebra and time: the prescribed RP motion in global components.
    pub prescribed: BTreeMap<Segment, Vec<RpMotion>>,
}

/// A reference point's prescribed motion at one time, global components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpMotion {
    /// Displacement (mm).
    pub disp: Vector3<f64>,
    /// Total rotation vector (rad).
    pub rot: Vector3<f64>,
}

impl ReplayedMotion {
    /// The VKS of every unit whose two vertebrae are in the deck, per time.
    pub fn vks(&self) -> BTreeMap<Unit, Vec<Vks>> {
        let mut out = BTreeMap::new();
        for u in Unit::DISCS {
            let (Some(lo), Some(up)) = (self.poses.get(&u.lower()), self.poses.get(&u.upper())) else { continue };
            let series: Option<Vec<Vks>> =
                lo.iter().zip(up).map(|(l, u)| Some(l.superior.as_ref()?.relative(u.inferior.as_ref()?))).collect();
            if let Some(s) = series {
                out.insert(u, s);
            }
        }
        out
    }
}

/// Segments in chain order with the labels the translator writes.
const SEGMENTS: [Segment; 7] =
    [Segment::Sacrum, Segment::L5, Segment::L4, Segment::L3, Segment::L2, Segment::L1, Segment::Thorax];

fn parse_f(s: &str, deck: &Deck, card: &Card) -> Result<f64> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| Error::invalid(deck.location(card.span), format!("expected a number, found `{s}`")))
}

fn parse_id(s: &str, deck: &Deck, card: &Card) -> Result<u64> {
    s.trim()
        .parse::<u64>()
        .map_err(|_| Error::invalid(deck.location(card.span), format!("expected a node number, found `{s}`")))
}

/// Replay the deck's prescribed RP motions (see the module docs for what is read).
pub fn replay(deck: &Deck) -> Result<ReplayedMotion> {
    let mut coords: HashMap<u64, Vector3<f64>> = HashMap::new();
    let mut nsets: HashMap<String, Vec<String>> = HashMap::new();
    let mut frames: HashMap<String, Matrix3<f64>> = HashMap::new();
    let mut transformed: Vec<String> = Vec::new();
    let mut rot_of_ref: HashMap<u64, u64> = HashMap::new();
    let mut amps: HashMap<String, Vec<(f64, f64)>> = HashMap::new();
    let mut last_step_bcs: Vec<(u64, usize, String, f64)> = Vec::new();
    for card in &deck.cards {
        match card.keyword.as_str() {
            "NODE" => {
                for l in card.data.iter() {
                    let f: Vec<&str> = l.fields().collect();
                    if f.len() >= 4 {
                        let id = parse_id(f[0], deck, card)?;
                        let p = Vector3::new(
                            parse_f(f[1], deck, card)?,
                            parse_f(f[2], deck, card)?,
                            parse_f(f[3], deck, card)?,
                        );
                        coords.insert(id, p / MM_PER_M);
                    }
                }
            }
            "NSET" => {
                if let Some(n) = card.get("NSET") {
                    let e = nsets.entry(n.to_ascii_uppercase()).or_default();
                    e.extend(card.data.iter().flat_map(|l| l.fields().map(str::to_string).collect::<Vec<_>>()));
                }
            }
            "ORIENTATION" => {
                if let (Some(n), Some(l)) = (card.get("NAME"), card.data.get(0)) {
                    let v: Vec<f64> = l.fields().map(|s| parse_f(s, deck, card)).collect::<Result<_>>()?;
                    if v.len() >= 6 {
                        frames.insert(n.to_ascii_uppercase(), frame_from_points(&v));
                    }
                }
            }
            "TRANSFORM" => {
                if let Some(n) = card.get("NSET") {
                    transformed.push(n.to_ascii_uppercase());
                }
            }
            "RIGID BODY" => {
                if let (Some(r), Some(rot)) = (card.get("REF NODE"), card.get("ROT NODE")) {
                    if let (Ok(r), Ok(rot)) = (r.parse::<u64>(), rot.parse::<u64>()) {
                        rot_of_ref.insert(rot, r);
                    }
                }
            }
            "AMPLITUDE" => {
                if let Some(n) = card.get("NAME") {
                    let v: Vec<f64> = card
                        .data
                        .iter()
                        .flat_map(|l| l.fields().collect::<Vec<_>>())
                        .filter(|s| !s.is_empty())
                        .map(|s| parse_f(s, deck, card))
                        .collect::<Result<_>>()?;
                    amps.insert(
                        n.to_ascii_uppercase(),
                        v.chunks(2).filter(|c| c.len() == 2).map(|c| (c[0], c[1])).collect(),
                    );
                }
            }
            "STEP" => last_step_bcs.clear(),
            "BOUNDARY" => {
                let b = boundary(deck, card);
                if let Some(a) = &b.amplitude {
                    for l in b.lines.iter().filter(|l| l.fields >= 4) {
                        let node = parse_id(&l.target, deck, card)?;
                        let d1 = match l.dofs {
                            Ok(DofSpec::Range { first, .. }) if first >= 0 => first as usize,
                            _ => {
                                let f1 = card.data.get(l.index).and_then(|d| d.get(1)).unwrap_or("");
                                parse_id(f1, deck, card)? as usize
                            }
                        };
                        let scale = match &l.magnitude {
                            Ok(v) => *v,
                            Err(_) => {
                                let f3 = card.data.get(l.index).and_then(|d| d.get(3)).unwrap_or("");
                                parse_f(f3, deck, card)?
                            }
                        };
                        last_step_bcs.push((node, d1, a.to_ascii_uppercase(), scale));
                    }
                }
            }
            _ => {}
        }
    }
    let at = deck.location(deck.cards.first().map(|c| c.span).unwrap_or_default());
    let single_node =
        |name: &str| -> Option<u64> { nsets.get(name).and_then(|v| v.first()).and_then(|s| s.parse().ok()) };
    let times: Vec<f64> =
        last_step_bcs.first().and_then(|b| amps.get(&b.2)).map(|a| a.iter().map(|p| p.0).collect()).unwrap_or_default();
    if times.is_empty() {
        return Err(Error::invalid(at, "no `*BOUNDARY, AMPLITUDE=` in the last step: nothing to replay"));
    }
    let value_at = |amp: &str, k: usize| -> f64 { amps.get(amp).and_then(|a| a.get(k)).map(|p| p.1).unwrap_or(0.0) };
    let mut poses = BTreeMap::new();
    let mut prescribed = BTreeMap::new();
    for seg in SEGMENTS {
        let lbl = seg.label();
        let Some(rp) = single_node(&format!("RP_{lbl}")) else { continue };
        let Some(&r0) = coords.get(&rp) else {
            return Err(Error::invalid(at.clone(), format!("node {rp} of RP_{lbl} is not defined")));
        };
        let inf_frame = frames.get(&format!("CSYS_{lbl}_INF")).copied();
        let sup_frame = frames.get(&format!("CSYS_{lbl}_SUP")).copied();
        let is_base = inf_frame.is_none();
        let ref_axes = inf_frame.or(sup_frame).unwrap_or_else(Matrix3::identity);
        let local = transformed.iter().any(|t| *t == format!("RP_{lbl}"));
        let sup0 = single_node(&format!("SN_{lbl}_SUP")).and_then(|n| coords.get(&n).copied());
        let mut series = Vec::with_capacity(times.len());
        let mut presc = Vec::with_capacity(times.len());
        for k in 0..times.len() {
            let mut d = Vector3::zeros();
            let mut phi = Vector3::zeros();
            for (node, dof, amp, scale) in &last_step_bcs {
                let v = value_at(amp, k) * scale;
                if *node == rp && (1..=6).contains(dof) {
                    if *dof <= 3 {
                        d[dof - 1] = v;
                    } else {
                        phi[dof - 4] = v;
                    }
                } else if rot_of_ref.get(node) == Some(&rp) && (1..=3).contains(dof) {
                    phi[dof - 1] = v;
                }
            }
            if local {
                d = ref_axes * d;
                phi = ref_axes * phi;
            }
            presc.push(RpMotion { disp: d, rot: phi });
            let rot = rotvec_to_matrix(&phi);
            let rp_pose = Pose { r: r0 + d / MM_PER_M, axes: rot * ref_axes };
            // The superior node moves with the body: rotation about the RP, then the RP's shift.
            let sup_pose = if is_base {
                Some(rp_pose)
            } else {
                match (sup0, sup_frame) {
                    (Some(s0), Some(sa)) => Some(Pose { r: rp_pose.r + rot * (s0 - r0), axes: rot * sa }),
                    _ => None,
                }
            };
            series.push(VertebraPose { inferior: if is_base { None } else { Some(rp_pose) }, superior: sup_pose });
        }
        poses.insert(seg, series);
        prescribed.insert(seg, presc);
    }
    Ok(ReplayedMotion { times, poses, prescribed })
}

/// Axes from the `*ORIENTATION`/`*TRANSFORM` points: a on local x, b in the local x-y plane.
/// Degenerate points give NaN axes, as the replay has no error path for them (the checker reports them).
fn frame_from_points(v: &[f64]) -> Matrix3<f64> {
    let origin = if v.len() >= 9 { [v[6], v[7], v[8]] } else { [0.0; 3] };
    match crate::inp::resolve::rectangular_axes(&[v[0], v[1], v[2]], &[v[3], v[4], v[5]], &origin) {
        Some(rows) => Matrix3::from_fn(|i, j| rows[j][i]),
        None => Matrix3::from_element(f64::NAN),
    }
}
