//! Hyperelastic materials: Drucker stability in the six homogeneous tests (uniaxial,
//! equibiaxial, planar; tension and compression) over nominal strains −0.9 … +5, reported as
//! ABAQUS's material evaluation does (the strain beyond which the material is unstable), and
//! (nearly) incompressible materials on elements that cannot carry them.
//!
//! The check is on the incompressible (deviatoric) energy Ŵ(e1, e2) of the principal
//! logarithmic strains, e3 = −e1 − e2. With dτ:dε > 0 (Kirchhoff stress, log strain) and a
//! volume-preserving increment the pressure drops out, and the condition becomes: the Hessian
//! of Ŵ with respect to (e1, e2) is positive definite at the deformed state.

use super::{Ctx, Severity};
use crate::inp::semantic::materials::law;
use crate::inp::semantic::{HyperForm, Hyperelastic, LawKind};
use crate::inp::{Card, Deck, Dialect, Model};
use std::collections::BTreeSet;

/// A hyperelastic strain-energy form the checker evaluates.
#[derive(Debug, Clone, PartialEq)]
pub enum Energy {
    /// W = Σ Cij (Ī1−3)^i (Ī2−3)^j (neo-Hooke, Mooney-Rivlin, Yeoh, polynomial forms).
    Polynomial(Vec<(i32, i32, f64)>),
    /// W = Σ 2μk/αk² (λ1^αk + λ2^αk + λ3^αk − 3).
    Ogden(Vec<(f64, f64)>),
}

/// A parsed `*HYPERELASTIC` card.
#[derive(Debug, Clone, PartialEq)]
pub struct Hyper {
    /// Form name as written (`OGDEN N=3`, `YEOH`…).
    pub form: String,
    /// Deviatoric energy.
    pub energy: Energy,
    /// Compressibility constants D1…Dn (as given; missing ones are 0).
    pub d: Vec<f64>,
}

impl Hyper {
    /// Initial shear modulus μ0.
    pub fn mu0(&self) -> f64 {
        match &self.energy {
            Energy::Polynomial(c) => 2.0 * c.iter().filter(|(i, j, _)| i + j == 1).map(|t| t.2).sum::<f64>(),
            Energy::Ogden(t) => t.iter().map(|t| t.0).sum(),
        }
    }
    /// Deviatoric energy at principal log strains (e1, e2, −e1−e2).
    pub fn w(&self, e1: f64, e2: f64) -> f64 {
        let l = [e1.exp(), e2.exp(), (-e1 - e2).exp()];
        match &self.energy {
            Energy::Polynomial(c) => {
                let i1 = l.iter().map(|x| x * x).sum::<f64>() - 3.0;
                let i2 = l.iter().map(|x| 1.0 / (x * x)).sum::<f64>() - 3.0;
                c.iter().map(|&(i, j, cij)| cij * i1.powi(i) * i2.powi(j)).sum()
            }
            Energy::Ogden(t) => {
                t.iter().map(|&(mu, a)| 2.0 * mu / (a * a) * (l.iter().map(|x| x.powf(a)).sum::<f64>() - 3.0)).sum()
            }
        }
    }
    /// Gradient of Ŵ in (e1, e2): the principal Kirchhoff stress differences τ1 − τ3, τ2 − τ3.
    pub fn grad(&self, e1: f64, e2: f64) -> (f64, f64) {
        let l = [e1.exp(), e2.exp(), (-e1 - e2).exp()];
        match &self.energy {
            Energy::Polynomial(c) => {
                let i1 = l.iter().map(|x| x * x).sum::<f64>() - 3.0;
                let i2 = l.iter().map(|x| 1.0 / (x * x)).sum::<f64>() - 3.0;
                let p = |x: f64, n: i32| if n == 0 { 0.0 } else { n as f64 * x.powi(n - 1) };
                let w1: f64 = c.iter().map(|&(i, j, cij)| cij * p(i1, i) * i2.powi(j)).sum();
                let w2: f64 = c.iter().map(|&(i, j, cij)| cij * i1.powi(i) * p(i2, j)).sum();
                // ∂I1/∂ek = 2(λk² − λ3²), ∂I2/∂ek = 2(λ3⁻² − λk⁻²).
                let t = |k: usize| {
                    w1 * 2.0 * (l[k] * l[k] - l[2] * l[2]) + w2 * 2.0 * (1.0 / (l[2] * l[2]) - 1.0 / (l[k] * l[k]))
                };
                (t(0), t(1))
            }
            Energy::Ogden(t) => {
                let g = |k: usize| t.iter().map(|&(mu, a)| 2.0 * mu / a * (l[k].powf(a) - l[2].powf(a))).sum::<f64>();
                (g(0), g(1))
            }
        }
    }
    /// True when the Hessian of Ŵ in (e1, e2) is positive definite at (e1, e2) (central
    /// differences of the analytic gradient).
    pub fn stable_at(&self, e1: f64, e2: f64) -> bool {
        if let Energy::Ogden(t) = &self.energy {
            // Ŵ is a sum of functions of e1, e2 and e3 = −e1−e2 alone, so H = diag(k1, k2) + k3·11ᵀ
            // and det H = k1 k2 + k3 (k1 + k2) without the cancellation of H11 H22 − H12²
            // (λ^α reaches 1e11 for α = −18.5 in compression).
            let k = |e: f64| t.iter().map(|&(mu, a)| 2.0 * mu * (a * e).exp()).sum::<f64>();
            let (k1, k2, k3) = (k(e1), k(e2), k(-e1 - e2));
            let det = k1 * k2 + k3 * (k1 + k2);
            return det.is_finite() && k1 + k3 > 0.0 && k2 + k3 > 0.0 && det > 0.0;
        }
        let h = 1e-6;
        let (a1, a2) = self.grad(e1 + h, e2);
        let (b1, b2) = self.grad(e1 - h, e2);
        let (c1, c2) = self.grad(e1, e2 + h);
        let (d1, d2) = self.grad(e1, e2 - h);
        let h11 = (a1 - b1) / (2.0 * h);
        let h22 = (c2 - d2) / (2.0 * h);
        let h12 = 0.5 * ((c1 - d1) + (a2 - b2)) / (2.0 * h);
        h11.is_finite() && h22.is_finite() && h11 > 0.0 && h22 > 0.0 && h11 * h22 - h12 * h12 > 0.0
    }
}

/// The three homogeneous deformation modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// λ, λ^(−1/2), λ^(−1/2).
    Uniaxial,
    /// λ, λ, λ^(−2).
    Equibiaxial,
    /// λ, 1, 1/λ.
    Planar,
}

impl Mode {
    /// All three.
    pub const ALL: [Mode; 3] = [Mode::Uniaxial, Mode::Equibiaxial, Mode::Planar];
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Uniaxial => "uniaxial",
            Mode::Equibiaxial => "equibiaxial",
            Mode::Planar => "planar",
        }
    }
    /// Principal log strains (e1, e2) at nominal strain `eps`.
    pub fn strains(self, eps: f64) -> (f64, f64) {
        let e = (1.0 + eps).ln();
        match self {
            Mode::Uniaxial => (e, -0.5 * e),
            Mode::Equibiaxial => (e, e),
            Mode::Planar => (e, 0.0),
        }
    }
}

/// Lowest and highest nominal strain evaluated.
pub const STRAIN_RANGE: (f64, f64) = (-0.9, 5.0);

/// Stable range of one mode: the material is stable for nominal strains in (lower, upper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeRange {
    /// The mode.
    pub mode: Mode,
    /// Compression limit (`None`: stable down to −0.9).
    pub lower: Option<f64>,
    /// Tension limit (`None`: stable up to +5).
    pub upper: Option<f64>,
    /// False when even the undeformed state is unstable (μ0 ≤ 0).
    pub stable_at_zero: bool,
}

/// Stability of one material.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialStability {
    /// Material name.
    pub material: String,
    /// Form evaluated.
    pub form: String,
    /// Per mode.
    pub modes: Vec<ModeRange>,
}

/// Find where `stable` first fails going from 0 towards `end` (bisection to 1e-6 strain).
fn limit(h: &Hyper, mode: Mode, end: f64) -> Option<f64> {
    let steps = 2000;
    let mut prev = 0.0;
    for k in 1..=steps {
        let eps = end * k as f64 / steps as f64;
        let (a, b) = mode.strains(eps);
        if !h.stable_at(a, b) {
            let (mut lo, mut hi) = (prev, eps);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                let (a, b) = mode.strains(mid);
                if h.stable_at(a, b) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(lo);
        }
        prev = eps;
    }
    None
}

/// Evaluate the stable ranges of a material in the three modes.
pub fn evaluate(name: &str, h: &Hyper) -> MaterialStability {
    let modes = Mode::ALL
        .iter()
        .map(|&mode| {
            let stable_at_zero = h.stable_at(0.0, 0.0);
            let (lower, upper) = if stable_at_zero {
                (limit(h, mode, STRAIN_RANGE.0), limit(h, mode, STRAIN_RANGE.1))
            } else {
                (Some(0.0), Some(0.0))
            };
            ModeRange { mode, lower, upper, stable_at_zero }
        })
        .collect();
    MaterialStability { material: name.to_string(), form: h.form.clone(), modes }
}

/// The energy of a `*HYPERELASTIC` card; `None` for forms given by test data or not evaluated here.
pub fn parse_hyper(c: &Card) -> Option<Hyper> {
    if !c.is("HYPERELASTIC") {
        return None;
    }
    match law(&Deck::default(), c) {
        LawKind::Hyperelastic(h) => hyper_of(&h),
        _ => None,
    }
}

/// The energy the checker evaluates of a read `*HYPERELASTIC`; `None` for forms given by test data or not
/// evaluated here.
pub fn hyper_of(h: &Hyperelastic) -> Option<Hyper> {
    if h.test_data || h.user || h.given == 0 {
        return None;
    }
    let form = h.form.name();
    let (energy, d) = match &h.form {
        HyperForm::NeoHooke { c10, d1 } => (Energy::Polynomial(vec![(1, 0, *c10)]), vec![*d1]),
        HyperForm::MooneyRivlin { c10, c01, d1 } => (Energy::Polynomial(vec![(1, 0, *c10), (0, 1, *c01)]), vec![*d1]),
        HyperForm::Yeoh { c10, c20, c30, d } => {
            (Energy::Polynomial(vec![(1, 0, *c10), (2, 0, *c20), (3, 0, *c30)]), d.to_vec())
        }
        HyperForm::Ogden { mu, alpha, d, .. } => {
            (Energy::Ogden(mu.iter().copied().zip(alpha.iter().copied()).collect()), d.clone())
        }
        HyperForm::ReducedPolynomial { c, d } => {
            (Energy::Polynomial(c.iter().enumerate().map(|(k, &x)| (k as i32 + 1, 0, x)).collect()), d.clone())
        }
        HyperForm::Polynomial { c, d } => (Energy::Polynomial(c.clone()), d.clone()),
        HyperForm::Unevaluated(_) => return None,
    };
    Some(Hyper { form, energy, d })
}

fn describe(r: &ModeRange) -> String {
    if !r.stable_at_zero {
        return format!("{}: unstable even undeformed", r.mode.name());
    }
    let lo = r.lower.map(|x| format!("{x:.3}")).unwrap_or_else(|| format!("{}", STRAIN_RANGE.0));
    let hi = r.upper.map(|x| format!("{x:.3}")).unwrap_or_else(|| format!("{}", STRAIN_RANGE.1));
    format!("{} stable for nominal strain {lo} … {hi}", r.mode.name())
}

/// Element types of the sections that use material `name`.
fn kinds_of(m: &Model, name: &str) -> BTreeSet<String> {
    let mut k = BTreeSet::new();
    for s in m.sections.iter().filter(|s| s.material.as_deref().is_some_and(|x| x.eq_ignore_ascii_case(name))) {
        for &e in super::model_rules::elset_ids(m, &s.elset) {
            if let Some(el) = m.element(e) {
                if !k.contains(&*el.kind) {
                    k.insert(el.kind.to_string());
                }
            }
        }
    }
    k
}

/// Run the material rules; returns the stability of every evaluated hyperelastic material.
pub fn run(ctx: &mut Ctx<'_>) -> Vec<MaterialStability> {
    let Some(m) = ctx.model else { return Vec::new() };
    let mut out = Vec::new();
    for mat in m.materials.iter() {
        for law in &mat.laws {
            let Some(c) = mat.options.get(law.option) else { continue };
            let h = match &law.kind {
                LawKind::Elastic(el) => {
                    let (Some(e), Some(nu)) = (el.e, el.nu) else { continue };
                    if el.isotropic() && (e <= 0.0 || nu <= -1.0 || nu >= 0.5) {
                        ctx.push("KD-E092", Severity::Error, ctx.at_field(c, 0, 0), format!("*ELASTIC of {}: E = {e}, ν = {nu} is not a stable isotropic material (needs E > 0 and −1 < ν < 0.5)", mat.name));
                    }
                    continue;
                }
                LawKind::Hyperelastic(h) => h,
                _ => continue,
            };
            let Some(h) = hyper_of(h) else { continue };
            let st = evaluate(&mat.name, &h);
            let unstable: Vec<&ModeRange> =
                st.modes.iter().filter(|r| !r.stable_at_zero || r.lower.is_some() || r.upper.is_some()).collect();
            let text = st.modes.iter().map(describe).collect::<Vec<_>>().join("; ");
            if unstable.is_empty() {
                ctx.push(
                    "KD-I302",
                    Severity::Info,
                    ctx.at_card(c),
                    format!(
                        "*HYPERELASTIC {} of {}: Drucker-stable in all six tests over nominal strain −0.9 … 5",
                        h.form, mat.name
                    ),
                );
            } else {
                ctx.push("KD-W301", Severity::Warning, ctx.at_card(c), format!("*HYPERELASTIC {} of {}: not Drucker-stable over the whole range −0.9 … 5 ({text}); keep the deformation inside these ranges or refit the constants", h.form, mat.name));
            }
            incompressibility(ctx, m, c, &mat.name, &h);
            out.push(st);
        }
    }
    out
}

fn incompressibility(ctx: &mut Ctx<'_>, m: &Model, c: &Card, name: &str, h: &Hyper) {
    let kinds = kinds_of(m, name);
    let d1 = h.d.first().copied().unwrap_or(0.0);
    match ctx.dialect {
        Dialect::Abaqus if d1 == 0.0 => {
            let bad: Vec<&String> =
                kinds.iter().filter(|k| k.starts_with('C') && !k.ends_with('H') && !k.ends_with("HT")).collect();
            if let Some(k) = bad.first() {
                ctx.push("KD-E090", Severity::Error, ctx.at_card(c), format!("*HYPERELASTIC of {name} is fully incompressible (D1 = 0) but is used on {k} elements; ABAQUS/Standard needs hybrid elements ({k}H) for it, or give a D1 > 0"));
            }
        }
        Dialect::Calculix => {
            let mu0 = h.mu0();
            // K = 2/D1; nearly incompressible when K/μ0 > 100 (ν > 0.495). A zero D1 becomes ≈ ν 0.475 in ccx.
            if d1 > 0.0 && mu0 > 0.0 && 2.0 / d1 / mu0 > 100.0 && kinds.iter().any(|k| k == "C3D8" || k == "C3D4") {
                ctx.push("KD-C116", Severity::Warning, ctx.at_card(c), format!("*HYPERELASTIC of {name} is nearly incompressible (K/μ0 = {:.0}) on fully integrated C3D8/C3D4 elements, which lock in ccx (2.6× too stiff in pressure measured); use C3D8I or C3D20R", 2.0 / d1 / mu0));
            }
        }
        _ => {}
    }
}
