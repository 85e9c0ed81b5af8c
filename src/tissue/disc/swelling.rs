//! The calculix nucleus's swelling: ccx's step-1 pressure against the nucleus's free linear swelling
//! strain, the default disc's measured curve, and a measurement of that curve on any calculix disc deck.
//!
//! ccx ignores initial stress on hyperelastic solids, so the calculix deck pressurises its nucleus by a
//! thermal swelling over step 1 (docs/theory/disc.md). The strain that gives a pressure p0 depends on how the
//! annulus and endplates between the held vertebrae confine the nucleus, so on the disc's shape and mesh:
//! the shipped curve holds for the default subject's disc at refine 1, and [`calibrate_with_ccx`] measures
//! the curve of the deck at hand.

use crate::ccx::CcxRun;
use crate::error::{Error, Result};
use crate::inp::writer::num;
use crate::inp::{Card, Deck, Dialect};
use crate::Location;
use std::path::Path;

/// calculix dialect, ccx's step-1 mean nucleus pressure (MPa) against the nucleus's free linear swelling
/// strain, measured with ccx 2.20 on the default subject's deck at refine 1 (table 3.1's L4L5 disc, C3D8R
/// nucleus, contact pairs in; one step-1 run to a strain of 0.1 in 25 equal increments, as
/// [`calibrate_with_ccx`] measures). It is the confinement of the nucleus by the annulus and
/// the endplates between the held vertebrae, which no closed form gives: soft while the annulus bulges,
/// stiffening as its fibres take the hoop load.
pub const CCX_SWELLING_CALIBRATION: [(f64, f64); 26] = [
    (0.0, 0.0),
    (0.0232, 0.004),
    (0.0466, 0.008),
    (0.0702, 0.012),
    (0.0944, 0.016),
    (0.1196, 0.020),
    (0.1461, 0.024),
    (0.1749, 0.028),
    (0.2068, 0.032),
    (0.2432, 0.036),
    (0.2854, 0.040),
    (0.3350, 0.044),
    (0.3931, 0.048),
    (0.4607, 0.052),
    (0.5382, 0.056),
    (0.6253, 0.060),
    (0.7219, 0.064),
    (0.8271, 0.068),
    (0.9399, 0.072),
    (1.0592, 0.076),
    (1.1838, 0.080),
    (1.3125, 0.084),
    (1.4441, 0.088),
    (1.5779, 0.092),
    (1.7129, 0.096),
    (1.8485, 0.100),
];
/// Centre height (mm), wedge (degrees) and mesh refinement of the disc [`CCX_SWELLING_CALIBRATION`] was
/// measured on (the default subject's L4L5 disc, table 3.1).
pub const CALIBRATED_DISC: (f64, f64, usize) = (9.55, 8.93, 1);
/// How far a disc's centre height (mm) and wedge (degrees) may be from [`CALIBRATED_DISC`] before the deck
/// header warns that the shipped curve may not hold: 5 % of the height, 1°.
pub const CALIBRATED_TOLERANCE: (f64, f64) = (0.5, 1.0);
/// Step-1 swelling strain the measurement ramps to first: above the default curve's 1.85 MPa.
const FIRST_RAMP: f64 = 0.1;
/// Equal increments of the measuring ramp (a strain step of 0.004 on the first ramp).
const RAMP_INCREMENTS: usize = 25;

/// A step-1 pressure–swelling curve: (mean nucleus pressure MPa, free linear swelling strain), rising.
#[derive(Debug, Clone, PartialEq)]
pub struct SwellingCurve {
    /// Points from (0, 0), pressure and strain both increasing.
    pub points: Vec<(f64, f64)>,
}

impl SwellingCurve {
    /// The shipped curve of the default subject's disc.
    pub fn default_disc() -> Self {
        SwellingCurve { points: CCX_SWELLING_CALIBRATION.to_vec() }
    }

    /// The strain that gives `p0` (MPa): linear interpolation, extrapolated with the last slope.
    pub fn strain_for(&self, p0: f64) -> f64 {
        let t = &self.points;
        if t.len() < 2 {
            return 0.0;
        }
        let k = t.windows(2).position(|w| p0 <= w[1].0).unwrap_or(t.len() - 2);
        let ((p_a, e_a), (p_b, e_b)) = (t[k], t[k + 1]);
        e_a + (p0 - p_a) * (e_b - e_a) / (p_b - p_a)
    }

    /// The highest pressure measured.
    pub fn max_pressure(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.0)
    }
}

/// The nucleus's free linear swelling strain that ccx turns into a step-1 mean pressure `p0` (MPa) on the
/// default disc ([`CCX_SWELLING_CALIBRATION`]).
pub fn swelling_strain(p0: f64) -> f64 {
    SwellingCurve::default_disc().strain_for(p0)
}

/// Whether a disc of this centre height (mm), wedge (degrees) and refinement is the one the shipped curve
/// was measured on, within [`CALIBRATED_TOLERANCE`].
pub fn is_calibrated_disc(height_mm: f64, wedge_deg: f64, refine: usize) -> bool {
    let (h, w, r) = CALIBRATED_DISC;
    (height_mm - h).abs() <= CALIBRATED_TOLERANCE.0 && (wedge_deg - w).abs() <= CALIBRATED_TOLERANCE.1 && refine == r
}

/// The deck-header line saying where the swelling strain came from: starts with [`HEADING_PREFIX`].
pub fn heading_line(strain: f64, measured_on_this_deck: bool, height_mm: f64, wedge_deg: f64, refine: usize) -> String {
    let (h, w, r) = CALIBRATED_DISC;
    if measured_on_this_deck {
        format!("{HEADING_PREFIX} {strain:.6}: ccx's step-1 pressure curve measured on this deck (kdfem translate --ccx-calibrate)")
    } else if is_calibrated_disc(height_mm, wedge_deg, refine) {
        format!("{HEADING_PREFIX} {strain:.6}: the default disc's ccx calibration (centre height {h} mm; wedge {w} deg; refine {r})")
    } else {
        format!(
            "{HEADING_PREFIX} {strain:.6}: the default disc's ccx calibration (centre height {h} mm; wedge {w} deg; refine {r}), \
             not measured on this disc ({height_mm:.2} mm; {wedge_deg:.2} deg; refine {refine}): the step-1 pressure may differ; \
             kdfem translate --ccx-calibrate measures this deck's"
        )
    }
}

/// How the swelling line of a calculix deck's heading begins.
pub const HEADING_PREFIX: &str = "calculix nucleus swelling strain";

/// Where in a deck step 1's nucleus temperature card is (the swelling), or why the deck has none.
fn swelling_card(deck: &Deck, path: &Path) -> Result<usize> {
    let end = deck.cards.iter().position(|c| c.keyword == "END STEP");
    deck.cards
        .iter()
        .take(end.unwrap_or(0))
        .position(|c| c.keyword == "TEMPERATURE")
        .ok_or_else(|| {
            Error::invalid(
                Location::new(path, 0, 0),
                "expected a calculix disc deck (kdfem translate --tissue l4l5-disc --dialect calculix): no step-1 *TEMPERATURE swells its nucleus",
            )
        })
}

/// Set the swelling strain of a calculix disc deck's step 1 (its `*TEMPERATURE` on `NP_NODES`, α = 1).
fn set_swelling(deck: &mut Deck, k: usize, strain: f64) {
    deck.cards[k] = Card::new("TEMPERATURE").line(["NP_NODES".to_string(), num(strain)]);
}

/// Run ccx on step 1 of `deck` with the swelling ramped to `strain` in equal increments, in `work` (a
/// folder); the measured curve, and whether ccx reached the end of the ramp.
fn measure(ccx: &Path, deck: &Deck, k: usize, strain: f64, work: &Path) -> Result<(SwellingCurve, CcxRun)> {
    let mut d = deck.clone();
    let end = d.cards.iter().position(|c| c.keyword == "END STEP").unwrap_or(d.cards.len() - 1);
    d.cards.truncate(end + 1);
    set_swelling(&mut d, k, strain);
    if let Some(s) = d.cards[..end].iter().rposition(|c| c.keyword == "STATIC") {
        let dt = 1.0 / RAMP_INCREMENTS as f64;
        let mut c = Card::new("STATIC");
        c.params = d.cards[s].params.clone();
        d.cards[s] = c.line([num(dt), "1.".into(), "1.e-5".into(), num(dt)]);
    }
    let path = work.join("swelling_step1.inp");
    crate::fsio::write_atomic(&path, crate::inp::write(&d, Dialect::Calculix)?.as_bytes())?;
    let run = crate::ccx::run(ccx, &path)?;
    let mut points = vec![(0.0, 0.0)];
    for (t, p, _) in super::pressure::nucleus_pressure(&run.dat) {
        // Equal increments of a linear ramp: strain = t · strain at the step's end; keep the rising part.
        if t <= 1.0 + 1e-9 && p > points.last().map_or(0.0, |q: &(f64, f64)| q.0) {
            points.push((p, t * strain));
        }
    }
    Ok((SwellingCurve { points }, run))
}

/// Measure ccx's step-1 pressure curve on `deck` (a calculix disc deck read from or written to `path`) and
/// set its swelling strain so that ccx's step-1 mean nucleus pressure is `p0` (MPa); the deck's heading says
/// so. Runs ccx on step 1 alone in `work`, once or a few times (ramping further when `p0` is beyond the
/// first ramp). Returns the strain and the measured curve.
pub fn calibrate_with_ccx(
    ccx: &Path,
    deck: &mut Deck,
    path: &Path,
    p0: f64,
    work: &Path,
) -> Result<(f64, SwellingCurve)> {
    let at = Location::new(path, 0, 0);
    if !(p0.is_finite() && p0 > 0.0) {
        return Err(Error::invalid(at, format!("expected a positive nucleus pressure, got {p0} MPa")));
    }
    let k = swelling_card(deck, path)?;
    let mut ramp = FIRST_RAMP.max(1.5 * swelling_strain(p0));
    for _ in 0..4 {
        let (curve, run) = measure(ccx, deck, k, ramp, work)?;
        if curve.max_pressure() >= p0 && curve.points.len() >= 3 {
            let strain = curve.strain_for(p0);
            set_swelling(deck, k, strain);
            set_heading(deck, &heading_line(strain, true, 0.0, 0.0, 0));
            return Ok((strain, curve));
        }
        let reached = run.log.contains("Job finished");
        if !reached || curve.points.len() < 3 {
            return Err(Error::invalid(
                at,
                format!(
                    "ccx stopped swelling the nucleus at {:.4} MPa, below the {p0} MPa asked for (exit {}{}): a lower pressure, a coarser mesh or a stiffer annulus may run",
                    curve.max_pressure(),
                    run.status,
                    run.errors.first().map(|e| format!(", {}", e.trim())).unwrap_or_default()
                ),
            ));
        }
        ramp = 1.5 * curve.strain_for(p0);
    }
    Err(Error::invalid(at, format!("ccx's step-1 nucleus pressure did not reach {p0} MPa within four ramps")))
}

/// Replace (or add) the heading line about the swelling.
fn set_heading(deck: &mut Deck, line: &str) {
    use crate::inp::writer::heading::{notes_of, push_notes};
    let Some(h) = deck.cards.iter_mut().find(|c| c.keyword == "HEADING") else { return };
    let mut notes = notes_of(h);
    match notes.iter_mut().find(|n| n.starts_with(HEADING_PREFIX)) {
        Some(n) => *n = line.to_string(),
        None => notes.push(line.to_string()),
    }
    let mut c = Card::new("HEADING");
    c.params = h.params.clone();
    push_notes(&mut c, notes);
    *h = c;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swelling_exceeds_the_rigid_container_strain_and_grows_with_the_pressure() {
        // In a rigid container p = K·3e, so any compliant confinement needs more than p/(3K).
        let k = 2.0 / super::super::cards::CCX_NP_D1;
        let e: Vec<f64> = (1..=20).map(|i| swelling_strain(0.1 * i as f64)).collect();
        for (i, v) in e.iter().enumerate() {
            assert!(*v > 0.1 * (i + 1) as f64 / (3.0 * k), "{v}");
        }
        assert!(e.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(swelling_strain(0.0), 0.0);
    }

    #[test]
    fn interpolation_is_exact_at_the_points_and_extrapolates_the_last_slope() {
        let c = SwellingCurve { points: vec![(0.0, 0.0), (1.0, 0.1), (3.0, 0.2)] };
        assert!((c.strain_for(1.0) - 0.1).abs() < 1e-15);
        assert!((c.strain_for(2.0) - 0.15).abs() < 1e-15);
        assert!((c.strain_for(5.0) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn the_default_disc_is_recognised_and_others_are_not() {
        assert!(is_calibrated_disc(9.55, 8.93, 1));
        assert!(!is_calibrated_disc(6.96, 4.8, 1));
        assert!(!is_calibrated_disc(9.55, 8.93, 2));
        assert!(heading_line(0.05, false, 6.96, 4.8, 1).contains("not measured on this disc"));
    }
}
