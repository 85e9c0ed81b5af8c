//! The heated L4 foramen ring (canal-model §7.3, §10.4).
//!
//! A ring of bone lines the L4 vertebral foramen; its outer wall belongs to the rigid L4, its inner wall is the
//! canal boundary. Heated, it cannot grow outwards, so it grows inwards and the canal narrows: that is how the
//! model imposes the stenosis grades. The inward motion does not depend on E, so each grade's temperature is
//! calibrated here on the ring alone ([`calibrate_grade`]), with the plane-stress and plane-strain annulus
//! ([`annulus_change`]) as bounds and first guess (docs/theory/canal.md).

use super::{BONE_ALPHA, BONE_E_MPA, BONE_NU, GRADE_TOLERANCE_MM, ICD_MM, RING_WIDTH_MM, SCD_MM, STENOTIC_TPR, VBD_MM};
use crate::error::{Error, Result};
use crate::fe::{solve, SolverOptions};
use crate::fe_adapter::{model_from_input, DeckOptions};
use crate::inp::writer::num;
use crate::inp::{Card, Deck, Dialect};
use crate::tissue::disc::cards::nset;
use std::f64::consts::PI;
use std::path::Path;

/// Default ring height (mm; choice: canal-model §2.1's pedicle height, ~14–15 mm). The 70 % rule on a typical
/// 27 mm L4 body would give 18.9 mm, on which grade 2 cannot be reached with the whole ring heated
/// (docs/theory/canal.md).
pub const FORAMEN_HEIGHT_MM: f64 = 14.5;
/// Share of the body height the foramen ring spans, its middle part (choice, canal-model §2.1).
pub const FORAMEN_HEIGHT_FRACTION: f64 = 0.7;
/// FE solves a grade calibration may spend before it gives up (the secant needs 2–3 on the default ring).
pub const MAX_CALIBRATION_SOLVES: usize = 8;
/// Node sets of the inner-wall nodes at mid-height, at θ = 0°, 90°, 180°, 270° from anterior (x+) towards y+.
pub const INNER_SETS: [&str; 4] = ["INNER_0", "INNER_90", "INNER_180", "INNER_270"];
/// Most elements a ring mesh may have: far above any useful mesh, so a typo cannot exhaust memory.
const MAX_ELEMENTS: usize = 2_000_000;

/// The ring in its own frame: x anterior, y lateral, z the ring axis (cranial), centred on the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingGeometry {
    /// Inner ellipse semi-axis along x, the AP canal half-depth (mm).
    pub ap_semi: f64,
    /// Inner ellipse semi-axis along y, the lateral canal half-width (mm).
    pub lat_semi: f64,
    /// Radial width, measured along the inner wall's normal (mm).
    pub width: f64,
    /// Axial height (mm).
    pub height: f64,
    /// Where the ring is heated.
    pub heating: Heating,
}

/// Where the L4 foramen ring is heated (docs/theory/canal.md, "Where the ring is heated").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Heating {
    /// The AP walls, the posterior body wall and the lamina: a node at section angle θ from anterior takes
    /// cos²θ of the grade temperature, the pedicles none (choice: the grades narrow the AP depth).
    #[default]
    ApWalls,
    /// The whole ring at the grade temperature (the specification's literal reading; the closed forms' case).
    Uniform,
}

impl Heating {
    /// Share of the grade temperature at section coordinates (`u` anterior, `v` lateral, mm) from the canal's
    /// centre.
    pub fn weight(self, u: f64, v: f64) -> f64 {
        let r2 = u * u + v * v;
        match self {
            Heating::ApWalls if r2 > 0.0 => u * u / r2,
            _ => 1.0,
        }
    }

    /// Its name on the command line and in deck headings.
    pub fn name(self) -> &'static str {
        match self {
            Heating::ApWalls => "ap-walls",
            Heating::Uniform => "uniform",
        }
    }
}

impl RingGeometry {
    /// The model's ring on an L4 body of `body_height` mm: canal SCD × ICD, 4 mm wide, the middle 70 % high.
    pub fn for_body_height(body_height: f64) -> Self {
        RingGeometry {
            ap_semi: SCD_MM / 2.0,
            lat_semi: ICD_MM / 2.0,
            width: RING_WIDTH_MM,
            height: FORAMEN_HEIGHT_FRACTION * body_height,
            heating: Heating::default(),
        }
    }

    /// A circular ring of inner radius `a`, heated uniformly (the closed forms' case).
    pub fn circular(a: f64, width: f64, height: f64) -> Self {
        RingGeometry { ap_semi: a, lat_semi: a, width, height, heating: Heating::Uniform }
    }

    fn check(&self) -> Result<()> {
        let v =
            [("ap_semi", self.ap_semi), ("lat_semi", self.lat_semi), ("width", self.width), ("height", self.height)];
        match v.iter().find(|(_, x)| !(x.is_finite() && *x > 0.0)) {
            Some((name, x)) => Err(model_error(format!("ring geometry: {name} = {x} mm, expected a positive length"))),
            None => Ok(()),
        }
    }
}

impl Default for RingGeometry {
    /// The model's ring, [`FORAMEN_HEIGHT_MM`] high.
    fn default() -> Self {
        RingGeometry { height: FORAMEN_HEIGHT_MM, ..RingGeometry::for_body_height(1.0) }
    }
}

/// Element type of the ring deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RingElement {
    /// C3D8, solved as mean-dilatation hexahedra: the annulus's dilatation is uniform, so one volume per element fits.
    #[default]
    C3d8,
    /// C3D8I with incompatible modes: past the plane-strain bound on tall elements, unstable at finite strain.
    C3d8i,
}

impl RingElement {
    fn name(self) -> &'static str {
        match self {
            RingElement::C3d8 => "C3D8",
            RingElement::C3d8i => "C3D8I",
        }
    }
}

/// A structured hexahedral ring mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingMesh {
    /// Elements around the ring (a multiple of 4, so that 0°, 90°, 180° and 270° are nodes).
    pub around: usize,
    /// Elements across the width.
    pub through: usize,
    /// Elements along the axis (even, so that a node layer lies at mid-height).
    pub along: usize,
    /// Element type.
    pub element: RingElement,
}

impl Default for RingMesh {
    /// The calibration mesh: 48 × 4 × 8 C3D8 (the AP narrowing within 0.6 % of 64 × 8 × 16, docs/theory/canal.md).
    fn default() -> Self {
        RingMesh { around: 48, through: 4, along: 8, element: RingElement::C3d8 }
    }
}

impl RingMesh {
    fn check(&self) -> Result<()> {
        let bad = |what: String| Err(model_error(format!("ring mesh: {what}")));
        if self.around < 8 || !self.around.is_multiple_of(4) {
            return bad(format!("{} elements around, expected a multiple of 4 from 8", self.around));
        }
        if self.through == 0 {
            return bad("0 elements across the width, expected at least 1".into());
        }
        if self.along < 2 || !self.along.is_multiple_of(2) {
            return bad(format!("{} elements along the axis, expected an even number from 2", self.along));
        }
        let n = self.around.checked_mul(self.through).and_then(|n| n.checked_mul(self.along));
        if n.is_none_or(|n| n > MAX_ELEMENTS) {
            return bad(format!("more than {MAX_ELEMENTS} elements"));
        }
        Ok(())
    }
}

/// What holds the ring besides its heating.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Support {
    /// The model: outer wall held (the rigid L4), cranial and caudal faces free.
    #[default]
    OuterHeld,
    /// Outer wall held and both faces held along the axis: exactly plane strain, the upper bound.
    OuterHeldFacesAxial,
    /// Nothing held but the rigid-body motion (six DOFs the free expansion leaves at zero): the sign test.
    Free,
}

/// Which planar idealisation of the held annulus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// σ_z = 0: the thin ring, the lower bound on the narrowing.
    Stress,
    /// ε_z = 0: the ring with its faces held, the upper bound.
    Strain,
}

/// Change of the inner diameter Δ(2a) (mm) of an annulus a < r < b with the outer edge held and the inner edge
/// free under a uniform thermal strain `eps` (small strain, Lamé: u = C₁r + C₂/r with u(b) = 0, σ_r(a) = 0).
pub fn annulus_change(a: f64, b: f64, nu: f64, eps: f64, plane: Plane) -> f64 {
    let r2 = (b / a).powi(2);
    let c1 = match plane {
        Plane::Stress => (1.0 + nu) * eps / ((1.0 + nu) + (1.0 - nu) * r2),
        Plane::Strain => (1.0 + nu) * eps / (1.0 + (1.0 - 2.0 * nu) * r2),
    };
    2.0 * c1 * (a * a - b * b) / a
}

/// Change of the inner diameter (mm) of a free ring of inner radius `a`: it scales with its hole.
pub fn free_change(a: f64, eps: f64) -> f64 {
    2.0 * a * eps
}

/// Node numbering of the structured ring: label of (around k, across i, along j), 1-based.
struct Grid {
    around: usize,
    through: usize,
    along: usize,
}

impl Grid {
    fn label(&self, k: usize, i: usize, j: usize) -> u64 {
        let k = k % self.around;
        (1 + j * self.around * (self.through + 1) + k * (self.through + 1) + i) as u64
    }

    /// The inner-wall node at mid-height at each of the quarter angles, in [`INNER_SETS`] order.
    fn inner_quarters(&self) -> [u64; 4] {
        let q = self.around / 4;
        [0, 1, 2, 3].map(|m| self.label(m * q, 0, self.along / 2))
    }
}

/// The ring as an ABAQUS-dialect deck: bone (E, ν, α = [`BONE_ALPHA`]) at T = 0, heated to `temperature` (times
/// the geometry's [`Heating`] weight at each node) over one NLGEOM static step, held as `support` says, with the inner-wall node sets [`INNER_SETS`] at mid-height.
pub fn ring_deck(geometry: &RingGeometry, mesh: &RingMesh, support: Support, temperature: f64) -> Result<String> {
    ring_deck_with(geometry, mesh, support, temperature, BONE_E_MPA)
}

/// [`ring_deck`] with another Young's modulus (MPa): the narrowing must not depend on it.
pub fn ring_deck_with(
    geometry: &RingGeometry,
    mesh: &RingMesh,
    support: Support,
    temperature: f64,
    young: f64,
) -> Result<String> {
    geometry.check()?;
    mesh.check()?;
    if !temperature.is_finite() {
        return Err(model_error(format!("ring temperature {temperature}, expected a finite number")));
    }
    if !(young.is_finite() && young > 0.0) {
        return Err(model_error(format!("ring Young's modulus {young} MPa, expected a positive number")));
    }
    let g = Grid { around: mesh.around, through: mesh.through, along: mesh.along };
    let RingGeometry { ap_semi: a, lat_semi: b, width, height, heating } = *geometry;
    let mut deck = Deck::new();
    deck.push(Card::new("HEADING").line([crate::inp::writer::heading::ascii(&format!(
        "kdfem L4 foramen ring: inner ellipse {} x {} mm; width {} mm; height {} mm; T = {} ({} heating)",
        num(2.0 * a),
        num(2.0 * b),
        num(width),
        num(height),
        num(temperature),
        heating.name()
    ))]));
    let mut heated = Card::new("TEMPERATURE");

    let mut nodes = Card::new("NODE");
    for j in 0..=g.along {
        let z = height * (j as f64 / g.along as f64 - 0.5);
        for k in 0..g.around {
            let t = 2.0 * PI * k as f64 / g.around as f64;
            let (c, s) = (t.cos(), t.sin());
            // The outer wall is the inner ellipse offset along its normal, so the width is the same all round.
            let (nx, ny) = (c / a, s / b);
            let nn = nx.hypot(ny);
            for i in 0..=g.through {
                let d = width * i as f64 / g.through as f64;
                let (x, y) = (a * c + d * nx / nn, b * s + d * ny / nn);
                nodes.push_line([g.label(k, i, j).to_string(), num(x), num(y), num(z)]);
                if heating != Heating::Uniform {
                    heated.push_line([g.label(k, i, j).to_string(), num(temperature * heating.weight(x, y))]);
                }
            }
        }
    }
    deck.push(nodes);

    let mut elements = Card::new("ELEMENT").param("TYPE", mesh.element.name()).param("ELSET", "RING");
    let mut id = 0u64;
    for j in 0..g.along {
        for k in 0..g.around {
            for i in 0..g.through {
                id += 1;
                // 1→2 outwards, 2→3 towards larger θ, 1→5 along +z: e_r × e_θ = e_z, a positive Jacobian.
                let face = |j| [g.label(k, i, j), g.label(k, i + 1, j), g.label(k + 1, i + 1, j), g.label(k + 1, i, j)];
                let mut line = vec![id.to_string()];
                line.extend(face(j).into_iter().chain(face(j + 1)).map(|n| n.to_string()));
                elements.push_line(line);
            }
        }
    }
    deck.push(elements);

    let all = (0..=g.along).flat_map(|j| (0..g.around).flat_map(move |k| (0..=g.through).map(move |i| (k, i, j))));
    deck.push(nset("ALLNODES", all.map(|(k, i, j)| g.label(k, i, j))));
    deck.push(nset(
        "OUTER",
        (0..=g.along).flat_map(|j| (0..g.around).map(move |k| (k, j))).map(|(k, j)| g.label(k, g.through, j)),
    ));
    let faces =
        [0, g.along].into_iter().flat_map(|j| (0..g.around).flat_map(move |k| (0..=g.through).map(move |i| (k, i, j))));
    deck.push(nset("FACES", faces.map(|(k, i, j)| g.label(k, i, j))));
    for (name, n) in INNER_SETS.iter().zip(g.inner_quarters()) {
        deck.push(nset(name, [n]));
    }

    deck.push(Card::new("MATERIAL").param("NAME", "BONE"));
    deck.push(Card::new("ELASTIC").line([num(young), num(BONE_NU)]));
    deck.push(Card::new("EXPANSION").param("ZERO", "0.").line([num(BONE_ALPHA)]));
    deck.push(Card::new("SOLID SECTION").param("ELSET", "RING").param("MATERIAL", "BONE"));
    deck.push(Card::new("INITIAL CONDITIONS").param("TYPE", "TEMPERATURE").line(["ALLNODES", "0."]));

    deck.push(Card::new("STEP").param("NAME", "Heat").param("NLGEOM", "YES").param("INC", 1000));
    // Four increments: the solve is path-independent (hyperelastic), they only keep Newton in its basin.
    deck.push(Card::new("STATIC").line(["0.25", "1.", "1.e-5", "0.25"]));
    let mut bc = Card::new("BOUNDARY");
    match support {
        Support::OuterHeld => bc.push_line(["OUTER", "1", "3"]),
        Support::OuterHeldFacesAxial => {
            bc.push_line(["OUTER", "1", "3"]);
            bc.push_line(["FACES", "3", "3"]);
        }
        Support::Free => {
            // The free expansion u = εX leaves these at zero: on the x axis y and z, on the y axis x and z.
            for (set, first, last) in [("INNER_0", 2, 3), ("INNER_180", 2, 3), ("INNER_90", 1, 1), ("INNER_90", 3, 3)] {
                bc.push_line([set.to_string(), first.to_string(), last.to_string()]);
            }
        }
    }
    deck.push(bc);
    if heating == Heating::Uniform {
        heated.push_line(["ALLNODES".to_string(), num(temperature)]);
    }
    deck.push(heated);
    deck.push(Card::new("NODE PRINT").param("NSET", "INNER_0").line(["U"]));
    deck.push(Card::new("END STEP"));
    crate::inp::write(&deck, Dialect::Abaqus)
}

fn model_error(message: String) -> Error {
    Error::Model { message, source: None }
}

/// How the heated ring's inner wall moved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingResult {
    /// AP inner diameter, deformed minus reference, between the θ = 0° and 180° mid-height nodes (mm).
    pub ap_change_mm: f64,
    /// Lateral inner diameter change, between the θ = 90° and 270° nodes (mm).
    pub lateral_change_mm: f64,
    /// Converged increments of the solve.
    pub increments: usize,
}

/// Heat the ring to `temperature` and solve it with kdfem's solver (E = [`BONE_E_MPA`]).
pub fn solve_ring(geometry: &RingGeometry, mesh: &RingMesh, support: Support, temperature: f64) -> Result<RingResult> {
    solve_ring_with(geometry, mesh, support, temperature, BONE_E_MPA)
}

/// [`solve_ring`] with another Young's modulus (MPa).
pub fn solve_ring_with(
    geometry: &RingGeometry,
    mesh: &RingMesh,
    support: Support,
    temperature: f64,
    young: f64,
) -> Result<RingResult> {
    let text = ring_deck_with(geometry, mesh, support, temperature, young)?;
    let deck = crate::inp::parse_str(&text, Path::new("<foramen ring>"))?;
    let fe = model_from_input(&deck, &DeckOptions::default())?;
    if let Some(what) = fe.unmodelled.first().or(fe.left_out.first()) {
        return Err(model_error(format!("foramen ring deck: the solver leaves out part of it: {what}")));
    }
    let sol = solve(&fe, &SolverOptions::default())?;
    let g = Grid { around: mesh.around, through: mesh.through, along: mesh.along };
    let mut at = [([0.0; 3], [0.0; 3]); 4];
    for (slot, label) in at.iter_mut().zip(g.inner_quarters()) {
        let ix = fe.node_labels.iter().position(|&l| l == label);
        let (Some(x), Some(u)) = (ix.and_then(|i| fe.nodes.get(i)), ix.and_then(|i| sol.displacements.get(i))) else {
            return Err(model_error(format!("foramen ring: inner-wall node {label} is not in the solved model")));
        };
        *slot = (*x, *u);
    }
    let dist = |p: [f64; 3], q: [f64; 3]| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>().sqrt();
    let moved = |(x, u): ([f64; 3], [f64; 3])| [x[0] + u[0], x[1] + u[1], x[2] + u[2]];
    let change = |m: usize, n: usize| dist(moved(at[m]), moved(at[n])) - dist(at[m].0, at[n].0);
    Ok(RingResult { ap_change_mm: change(0, 2), lateral_change_mm: change(1, 3), increments: sol.increments.len() })
}

/// The temperature (= free thermal strain, α = 1) that narrows the ring's AP inner diameter by a grade's reduction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradeTemperature {
    /// The temperature found.
    pub temperature: f64,
    /// The AP reduction it gives (mm, positive = narrower).
    pub achieved_reduction_mm: f64,
    /// FE solves spent.
    pub solves: usize,
}

/// Find the temperature at which the held ring (faces free) narrows its AP inner diameter by `target_reduction_mm`
/// within [`GRADE_TOLERANCE_MM`]: a secant on T from the plane-stress closed form's guess and the exact T = 0,
/// kept inside the bracket it has found, bisecting where the narrowing has passed its peak.
pub fn calibrate_grade(geometry: &RingGeometry, mesh: &RingMesh, target_reduction_mm: f64) -> Result<GradeTemperature> {
    geometry.check()?;
    mesh.check()?;
    let target = target_reduction_mm;
    if !(target.is_finite() && target >= 0.0) {
        return Err(model_error(format!("grade reduction {target} mm, expected a finite reduction ≥ 0")));
    }
    if target <= GRADE_TOLERANCE_MM {
        return Ok(GradeTemperature { temperature: 0.0, achieved_reduction_mm: 0.0, solves: 0 });
    }
    // The thin (plane-stress) ring narrows least, so its slope on the AP half-axis overestimates T at small strain.
    let a = geometry.ap_semi;
    let slope = -annulus_change(a, a + geometry.width, BONE_NU, 1.0, Plane::Stress);
    let reduction = |t: f64| solve_ring(geometry, mesh, Support::OuterHeld, t).map(|r| -r.ap_change_mm);
    // Under NLGEOM the neo-Hooke bone's bulk resistance saturates in compression (p = K(1 − J) ≤ K), so the
    // narrowing rises, peaks and falls with T: `lo` is the last point found still rising below the target, `hi`
    // one above it, `past` a temperature beyond the peak.
    let mut lo = (0.0, 0.0);
    let mut rising = [(0.0, 0.0), (0.0, 0.0)];
    let (mut hi, mut past): (Option<(f64, f64)>, Option<f64>) = (None, None);
    let mut best = (0.0, 0.0);
    let mut t = target / slope;
    for solves in 1..=MAX_CALIBRATION_SOLVES {
        let r = reduction(t)?;
        if (r - target).abs() <= GRADE_TOLERANCE_MM {
            return Ok(GradeTemperature { temperature: t, achieved_reduction_mm: r, solves });
        }
        if r > best.1 {
            best = (t, r);
        }
        if r > target {
            hi = Some((t, r));
            rising = [rising[1], (t, r)];
        } else if t > lo.0 && r > lo.1 {
            lo = (t, r);
            rising = [rising[1], (t, r)];
        } else {
            past = Some(past.map_or(t, |p| p.min(t)));
        }
        let [(t0, r0), (t1, r1)] = rising;
        let secant = t1 + (target - r1) * (t1 - t0) / (r1 - r0);
        let upper = hi.map(|h| h.0).or(past).unwrap_or(f64::INFINITY);
        t = if secant.is_finite() && secant > lo.0 && secant < upper && (past.is_none() || hi.is_some()) {
            secant
        } else if upper.is_finite() {
            0.5 * (lo.0 + upper)
        } else {
            2.0 * lo.0.max(t)
        };
    }
    let why = if hi.is_none() && past.is_some() {
        "the narrowing peaks below the target (NLGEOM neo-Hooke bone, docs/theory/canal.md): a shorter or wider \
         ring, or a smaller grade"
    } else {
        "the secant did not settle"
    };
    Err(Error::failed(format!(
        "grade calibration: {MAX_CALIBRATION_SOLVES} solves without an AP reduction within {GRADE_TOLERANCE_MM} mm of \
         {target} mm; the largest was {:.4} mm at T = {:.5}: {why}",
        best.1, best.0
    )))
}

/// A grade's canal numbers: SCD, VBD, the Torg-Pavlov ratio and whether it is stenotic (canal-model §7.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradeReport {
    /// AP canal depth (mm).
    pub scd_mm: f64,
    /// AP vertebral body distance (mm).
    pub vbd_mm: f64,
    /// Torg-Pavlov ratio SCD / VBD.
    pub tpr: f64,
    /// TPR below [`STENOTIC_TPR`]; grade 1 sits exactly on it, so it is not.
    pub stenotic: bool,
}

impl GradeReport {
    /// The model's canal (SCD0 = [`SCD_MM`], VBD = [`VBD_MM`]) narrowed by `reduction_mm`.
    pub fn from_reduction(reduction_mm: f64) -> Self {
        GradeReport::of(SCD_MM, VBD_MM, reduction_mm)
    }

    /// A subject's canal: grade-0 depth `scd0_mm` and body distance `vbd_mm`, narrowed by `reduction_mm`.
    pub fn of(scd0_mm: f64, vbd_mm: f64, reduction_mm: f64) -> Self {
        let scd_mm = scd0_mm - reduction_mm;
        let tpr = scd_mm / vbd_mm;
        GradeReport { scd_mm, vbd_mm, tpr, stenotic: tpr < STENOTIC_TPR }
    }
}
