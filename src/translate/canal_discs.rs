//! The five lumbar discs of the canal deck (canal-model §2.1, §5; docs/theory/canal.md): each unit's disc,
//! L1L2 … L5S1, built between its bones' endplate nodes at the reference posture with table 3.1's thickness
//! ratios on the bones' endplate outlines and tied to the bones; L4L5's nucleus a fluid cavity, the other four's a
//! pressure on the annulus's inner wall ramped over the flexion between the unit's pressures at the standing and
//! the last frame; the canal's PLL over each disc tied to its annulus.

use super::chain::{Chain, VertebraPose};
use super::deck::{facing_faces, Numbering, DEFAULT_ENDPLATE};
use super::{TranslateOptions, MM_PER_M};
use crate::anatomy::Unit;
use crate::error::{Error, Location, Result};
use crate::inp::writer::num;
use crate::inp::{Card, Dialect};
use crate::kinematics::VksHistory;
use crate::tissue::disc::cards::{instance_cards, Instance, Masters};
use crate::tissue::disc::geometry::Outline;
use crate::tissue::disc::mesh::MeshOptions;
use crate::tissue::disc::{self, DiscOptions, WILKE_STANDING_MPA};

/// The canal deck's discs, top to bottom.
pub const CANAL_DISCS: [Unit; 5] = [Unit::L1L2, Unit::L2L3, Unit::L3L4, Unit::L4L5, Unit::L5Sacrum];

/// Position tolerance of the PLL-annulus ties (mm): the canal's elliptic anterior wall curves away from the
/// annulus's wider outline, so away from the midline the PLL lies a few millimetres behind the annulus.
pub const PLL_TIE_TOLERANCE_MM: f64 = 8.0;

/// The discs' cards and what the heading says of them.
#[derive(Debug, Clone, Default)]
pub struct CanalDiscs {
    /// Nodes, elements and node sets (before the vertebrae).
    pub mesh: Vec<Card>,
    /// Surfaces, sections, materials, ties, contact, L4L5's cavity and the pressure amplitudes.
    pub model: Vec<Card>,
    /// Cards of step Pressurise: L4L5's cavity pressure, the other nuclei's pressure loads.
    pub step1: Vec<Card>,
    /// Cards of step Flexion: the other nuclei's pressure ramps, L4L5's cavity output.
    pub flexion: Vec<Card>,
    /// Heading lines.
    pub notes: Vec<String>,
    /// Elements the deck holds for the five discs.
    pub elements: usize,
}

/// The set-name prefix of a unit's disc (`L3L4_`).
pub fn disc_prefix(unit: Unit) -> String {
    format!("{}_", unit.name().to_uppercase())
}

/// Build the five discs on the reference vertebrae (m), numbering from `first_base`; `pll_over` names the canal
/// PLL's surface over each disc; `times` are the flexion step's amplitude times.
#[allow(clippy::too_many_arguments)]
pub fn discs_for_deck(
    h: &VksHistory,
    chain: &Chain,
    reference: &[VertebraPose],
    opts: &TranslateOptions,
    ids: &Numbering,
    first_base: u64,
    times: &[f64],
    pll_over: &[(Unit, String)],
    mesh: &MeshOptions,
) -> Result<CanalDiscs> {
    let at = || Location::new(&opts.source, 0, 0);
    let index = |s| chain.vertebrae.iter().position(|v| v.segment == s);
    let mut out = CanalDiscs::default();
    let mut base = first_base;
    let mut shapes = Vec::new();
    let mut ramps = Vec::new();
    let mut defaulted = Vec::new();
    for unit in CANAL_DISCS {
        let (upper, lower) = (unit.upper(), unit.lower());
        let missing = |what: &str| Error::invalid(at(), format!("--discs: {} {what}", unit.name()));
        let (Some(iu), Some(il)) = (index(upper), index(lower)) else {
            return Err(missing("is not in the history"));
        };
        let (Some(top_pose), Some(bottom_pose)) = (reference[iu].inferior, reference[il].superior) else {
            return Err(missing("has no surface nodes"));
        };
        let outline = |s| {
            let (w, d) = opts.endplates.get(&s).copied().unwrap_or(DEFAULT_ENDPLATE);
            Outline::from_ratios(w * MM_PER_M, d * MM_PER_M)
        };
        let (p0, p1) = match disc::standing_and_last_pressure(h, unit) {
            Some(p) => p,
            None => {
                defaulted.push(unit.name());
                (WILKE_STANDING_MPA, WILKE_STANDING_MPA)
            }
        };
        // L4L5's nucleus is a fluid cavity at the standing pressure, with its provenance (`disc::standing_pressure`).
        let cavity = unit == Unit::L4L5;
        let d = DiscOptions {
            mesh: *mesh,
            bottom: outline(lower),
            top: outline(upper),
            pressure_mpa: (!cavity).then_some(p0),
            ..DiscOptions::default()
        };
        let model = disc::build_between(h, &bottom_pose, &top_pose, &d).ok_or_else(|| missing("cannot be built"))?;
        let axis = model.mesh.axis.1;
        let (l5_top, l5_side) = facing_faces(opts, reference, ids, lower, il, &axis, 1.0);
        let (l4_bottom, l4_side) = facing_faces(opts, reference, ids, upper, iu, &axis, -1.0);
        let masters = Masters { l5_top, l5_side, l4_bottom, l4_side };
        let prefix = disc_prefix(unit);
        let inst = Instance { prefix: prefix.clone(), pll: false, cavity };
        let cards = instance_cards(&model, Dialect::Abaqus, base, &masters, &inst);
        out.mesh.extend(cards.mesh);
        out.model.extend(cards.model);
        out.step1.extend(cards.step1);
        out.flexion.extend(cards.step2);
        if !cavity {
            let (surface, amplitude) = (format!("{prefix}NP_CAVITY"), format!("{prefix}NP_PRESSURE"));
            out.step1.push(Card::new("DSLOAD").line([surface.clone(), "P".into(), num(p0)]));
            let (t0, t1) = (times.first().copied().unwrap_or(0.0), times.last().copied().unwrap_or(1.0));
            out.model.push(Card::new("AMPLITUDE").param("NAME", &amplitude).line([num(t0), num(p0), num(t1), num(p1)]));
            out.flexion.push(Card::new("DSLOAD").param("AMPLITUDE", &amplitude).line([surface, "P".into(), num(1.0)]));
            ramps.push(format!("{} {p0:.3} → {p1:.3}", unit.name()));
        }
        if let Some((_, pll)) = pll_over.iter().find(|(u, _)| *u == unit) {
            out.model.push(
                Card::new("TIE")
                    .param("NAME", format!("{prefix}PLL_AF"))
                    .param("POSITION TOLERANCE", num(PLL_TIE_TOLERANCE_MM))
                    .param("ADJUST", "NO")
                    .line([pll.clone(), format!("{prefix}DISC_OUTER")]),
            );
        }
        let (height, wedge) = model.height_wedge;
        shapes.push(format!("{} {height:.2} mm / {wedge:.1}°", unit.name()));
        out.elements += model.deck_elements(Dialect::Abaqus);
        let used = model.mesh.nodes.len().max(model.mesh.hexes.len()) as u64;
        base += (used + 2).div_ceil(1000) * 1000;
        if cavity {
            out.notes.push(format!("L4L5 nucleus: the fluid cavity L4L5_NP; {}", model.pressure_source));
        }
    }
    out.notes.insert(
        0,
        format!(
            "discs: the five lumbar discs ({} elements; sets L1L2_AF … L5SACRUM_AF) between their bones' endplate nodes, \
             table 3.1's thickness ratios on each bone's endplate outline, refine {}: centre height / wedge {}; tied to \
             the bones; the canal's PLL over each disc tied to its annulus (ADJUST=NO, position tolerance {} mm), no \
             PLL of their own",
            out.elements,
            mesh.refine,
            shapes.join(", "),
            PLL_TIE_TOLERANCE_MM
        ),
    );
    out.notes.push(format!(
        "the other four nuclei: a pressure on the annulus's inner wall, MPa, set in step Pressurise to the unit's \
         standing pressure in the MSD output and ramped over step Flexion to its pressure at the last frame: {}{}",
        ramps.join(", "),
        if defaulted.is_empty() {
            String::new()
        } else {
            format!(
                "; the MSD output has no pressure for {}: the in vivo standing value (Wilke 1999), held",
                defaulted.join(", ")
            )
        }
    ));
    Ok(out)
}
