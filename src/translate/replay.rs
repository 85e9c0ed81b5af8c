//! Replay: compose the reference-point motions written in a kdfem deck back into VKS.
//!
//! It reads what the translator writes: the surface nodes (`RP_<V>`, `SN_<V>_SUP`), their local
//! systems (`CSYS_<V>_INF|SUP`), `*TRANSFORM` on an RP (abaqus dialect: BC components are local),
//! the rigid bodies' ROT NODE (calculix dialect: rotations on ROT NODE DOF 1-3), the amplitudes and
//! the `*BOUNDARY, AMPLITUDE=` lines of the last step, all from the deck's resolved and semantic view.

use super::chain::VertebraPose;
use super::MM_PER_M;
use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Result};
use crate::inp::resolve::{resolve, Step};
use crate::inp::semantic::loads::boundary;
use crate::inp::semantic::{at_field, orientation, DofSpec};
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

fn parse_id(s: &str, deck: &Deck, card: &Card) -> Result<u64> {
    s.trim()
        .parse::<u64>()
        .map_err(|_| Error::invalid(deck.location(card.span), format!("expected a node number, found `{s}`")))
}

/// The last step's `*BOUNDARY, AMPLITUDE=` lines: (node, first DOF, amplitude, scale).
fn amplitude_bcs(deck: &Deck, step: &Step) -> Result<Vec<(u64, usize, String, f64)>> {
    let mut out = Vec::new();
    for card in step.cards.iter().filter(|c| c.keyword == "BOUNDARY") {
        let b = boundary(deck, card);
        let Some(a) = &b.amplitude else { continue };
        for l in b.lines.iter().filter(|l| l.fields >= 4) {
            let node = parse_id(&l.target, deck, card)?;
            let first = match l.dofs {
                Ok(DofSpec::Range { first, .. }) if first >= 0 => first as usize,
                Ok(_) => {
                    let found = card.data.get(l.index).and_then(|d| d.get(1)).unwrap_or("");
                    let at = at_field(deck, card, l.index, 1);
                    return Err(Error::invalid(at, format!("expected a DOF number from 1 to 6, found `{found}`")));
                }
                Err(ref e) => return Err(Error::invalid(e.at.clone(), e.message.clone())),
            };
            let scale = l.magnitude.clone().map_err(|e| Error::invalid(e.at, e.message))?;
            out.push((node, first, a.to_ascii_uppercase(), scale));
        }
    }
    Ok(out)
}

/// Replay the deck's prescribed RP motions (see the module docs for what is read).
pub fn replay(deck: &Deck) -> Result<ReplayedMotion> {
    let m = resolve(deck)?;
    let coords = |id: u64| m.node(id).map(|n| Vector3::from(n.xyz) / MM_PER_M);
    let frame = |name: &str| -> Option<Matrix3<f64>> {
        let rows = orientation::frame(m.orientations.get(name)?, &[0.0; 3]).unwrap_or([[f64::NAN; 3]; 3]);
        Some(Matrix3::from_fn(|i, j| rows[j][i]))
    };
    let transformed = |set: &str| m.transforms.iter().any(|t| t.nset.eq_ignore_ascii_case(set));
    let rot_of_ref: HashMap<u64, u64> = m
        .rigid_bodies
        .iter()
        .filter_map(|rb| {
            let r = rb.ref_node.as_deref()?.trim().parse().ok()?;
            let rot = rb.params.iter().find(|p| p.name == "ROT NODE")?.value.as_deref()?.trim().parse().ok()?;
            Some((rot, r))
        })
        .collect();
    let last_step_bcs = match m.steps.last() {
        Some(step) => amplitude_bcs(deck, step)?,
        None => Vec::new(),
    };
    let at = deck.location(deck.cards.first().map(|c| c.span).unwrap_or_default());
    let single_node = |name: &str| -> Option<u64> { m.nsets.get(name).and_then(|s| s.ids.first().copied()) };
    let pairs = |amp: &str| m.amplitudes.get(amp).map(|a| a.pairs.as_slice()).unwrap_or_default();
    let times: Vec<f64> = last_step_bcs.first().map(|b| pairs(&b.2).iter().map(|p| p.0).collect()).unwrap_or_default();
    if times.is_empty() {
        return Err(Error::invalid(at, "no `*BOUNDARY, AMPLITUDE=` in the last step: nothing to replay"));
    }
    let value_at = |amp: &str, k: usize| -> f64 { pairs(amp).get(k).map(|p| p.1).unwrap_or(0.0) };
    let mut poses = BTreeMap::new();
    let mut prescribed = BTreeMap::new();
    for seg in SEGMENTS {
        let lbl = seg.label();
        let Some(rp) = single_node(&format!("RP_{lbl}")) else { continue };
        let Some(r0) = coords(rp) else {
            return Err(Error::invalid(at.clone(), format!("node {rp} of RP_{lbl} is not defined")));
        };
        let inf_frame = frame(&format!("CSYS_{lbl}_INF"));
        let sup_frame = frame(&format!("CSYS_{lbl}_SUP"));
        let is_base = inf_frame.is_none();
        let ref_axes = inf_frame.or(sup_frame).unwrap_or_else(Matrix3::identity);
        let local = transformed(&format!("RP_{lbl}"));
        let sup0 = single_node(&format!("SN_{lbl}_SUP")).and_then(coords);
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
