//! The vertebral chain from the sacrum up: which vertebrae a history moves and where they are.
//!
//! Each vertebra carries two surface nodes: its inferior endplate node (the upper node of the unit
//! below, where its reference point sits) and its superior endplate node (the lower node of the unit
//! above). Their relative pose is a constant of the bone, taken from the initial poses.

use crate::anatomy::{Segment, Unit};
use crate::error::{Error, Result};
use crate::kinematics::{Pose, Vks, VksHistory};
use crate::Location;
use nalgebra::{Matrix3, Vector3};

/// One vertebra of the chain, with the units below and above it.
#[derive(Debug, Clone, PartialEq)]
pub struct Vertebra {
    /// Which segment.
    pub segment: Segment,
    /// The unit whose upper node is this vertebra's inferior endplate node (`None` for the base).
    pub below: Option<Unit>,
    /// The unit whose lower node is this vertebra's superior endplate node (`None` for the top).
    pub above: Option<Unit>,
    /// Superior-node pose relative to the inferior node, in the inferior node's frame (bone constant).
    pub offset: Option<Vks>,
}

/// The chain of vertebrae moved by a history, base first (normally the sacrum, fixed).
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Vertebrae, caudal to cranial; `vertebrae[0]` is the fixed base.
    pub vertebrae: Vec<Vertebra>,
    /// Global pose of the base's superior endplate node (fixed).
    pub base_pose: Pose,
}

/// Global poses of one vertebra's surface nodes at one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertebraPose {
    /// Inferior endplate node (reference point), absent for the base.
    pub inferior: Option<Pose>,
    /// Superior endplate node, absent for the top vertebra.
    pub superior: Option<Pose>,
}

impl VertebraPose {
    /// The node that carries the vertebra's reference point: inferior, or superior for the base.
    pub fn reference(&self) -> Pose {
        self.inferior.or(self.superior).unwrap_or_else(Pose::identity)
    }
}

impl Chain {
    /// Build the chain of the disc units present in `h`: contiguous from the lowest one up.
    pub fn from_history(h: &VksHistory, source: &std::path::Path) -> Result<Chain> {
        let at = Location::new(source, 0, 0);
        let units: Vec<Unit> = Unit::DISCS.iter().copied().filter(|u| h.units.contains_key(u)).collect();
        let Some(&first) = units.first() else {
            return Err(Error::invalid(
                at,
                "the history has no disc unit (expected at least one of L5Sacrum, L4L5, L3L4, L2L3, L1L2, T12L1)",
            ));
        };
        // The units must be contiguous: a gap would leave the vertebrae above it unplaced.
        let start = Unit::DISCS.iter().position(|&u| u == first).unwrap_or(0);
        for (k, u) in units.iter().enumerate() {
            if Unit::DISCS.get(start + k) != Some(u) {
                let missing = Unit::DISCS[start + k];
                return Err(Error::invalid(
                    at,
                    format!("the units are not contiguous: {missing} is missing below {u}"),
                ));
            }
        }
        for u in &units {
            if !h.initial.contains_key(u) {
                return Err(Error::invalid(
                    at,
                    format!("unit {u} has no initial surface-node poses (Upper.r0/Axes0, Lower.r0/Axes0)"),
                ));
            }
        }
        let init = |u: &Unit| h.initial[u];
        let mut vertebrae = vec![Vertebra { segment: first.lower(), below: None, above: Some(first), offset: None }];
        for (k, u) in units.iter().enumerate() {
            let above = units.get(k + 1).copied();
            let offset = above.map(|a| init(u).upper.relative(&init(&a).lower));
            vertebrae.push(Vertebra { segment: u.upper(), below: Some(*u), above, offset });
        }
        Ok(Chain { vertebrae, base_pose: init(&first).lower })
    }

    /// Global node poses of every vertebra when each unit takes the VKS `vks(unit)`.
    pub fn place(&self, vks: impl Fn(Unit) -> Vks) -> Vec<VertebraPose> {
        let mut out = Vec::with_capacity(self.vertebrae.len());
        let mut below_superior = self.base_pose;
        out.push(VertebraPose { inferior: None, superior: Some(self.base_pose) });
        for v in &self.vertebrae[1..] {
            let unit = v.below.unwrap_or(Unit::L5Sacrum);
            let inferior = below_superior.then(&vks(unit));
            let superior = v.offset.map(|o| inferior.then(&o));
            if let Some(s) = superior {
                below_superior = s;
            }
            out.push(VertebraPose { inferior: Some(inferior), superior });
        }
        out
    }

    /// Node poses at frame `k` of `h`, as the deck prescribes them ([`VksHistory::deck_vks`]: the frame's
    /// change from the standing frame applied to the initial geometry).
    pub fn place_frame(&self, h: &VksHistory, k: usize) -> Vec<VertebraPose> {
        self.place(|u| h.deck_vks(u, k).unwrap_or_default())
    }

    /// Node poses at the standing posture given by the initial poses of `h`.
    pub fn place_initial(&self, h: &VksHistory) -> Vec<VertebraPose> {
        self.place(|u| h.initial.get(&u).map(|p| p.lower.relative(&p.upper)).unwrap_or_default())
    }
}

/// The rigid motion (rotation about the global origin, then shift) that takes pose `from` to `to`.
pub fn rigid_motion(from: &Pose, to: &Pose) -> (Matrix3<f64>, Vector3<f64>) {
    let rot = to.axes * from.axes.transpose();
    (rot, to.r - rot * from.r)
}
