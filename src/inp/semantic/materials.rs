//! Material option cards as laws with their coefficients (ABAQUS Keywords Reference order of constants).

use super::{constants, SemanticError};
use crate::inp::model::{canonical, Card, Deck, Span};
use crate::inp::parse::real;

/// One option card of a `*MATERIAL`, read.
#[derive(Debug, Clone, PartialEq)]
pub struct Law {
    /// What the card says.
    pub kind: LawKind,
    /// Index of the card in the material's `options`.
    pub option: usize,
    /// The option card.
    pub span: Span,
}

/// The behaviours kdfem reads; everything else is [`LawKind::Other`].
#[derive(Debug, Clone, PartialEq)]
pub enum LawKind {
    /// `*ELASTIC`.
    Elastic(Elastic),
    /// `*HYPERELASTIC`.
    Hyperelastic(Hyperelastic),
    /// `*ANISOTROPIC HYPERELASTIC` (with `USER`: the UANISOHYPER_INV constants).
    AnisotropicHyperelastic(AnisotropicHyperelastic),
    /// `*USER MATERIAL` with its constants.
    UserMaterial {
        /// The constants in order.
        constants: Vec<f64>,
    },
    /// `*DENSITY` (the first constant, 0 when none).
    Density(f64),
    /// `*DEPVAR`.
    Depvar,
    /// `*EXPANSION`.
    Expansion(Expansion),
    /// Any other option card (its keyword); the raw card is the material's `options[option]`.
    Other(String),
    /// A card of a law above whose data does not read.
    Invalid(SemanticError),
}

/// `*ELASTIC`: E and ν, the first two fields of the first data line (a blank field is 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Elastic {
    /// `TYPE=`, canonical, when given.
    pub kind: Option<String>,
    /// Young's modulus, `None` when the line has no such field.
    pub e: Option<f64>,
    /// Poisson's ratio, `None` when the line has no such field.
    pub nu: Option<f64>,
}

impl Elastic {
    /// True for `TYPE=ISOTROPIC`, the default.
    pub fn isotropic(&self) -> bool {
        self.kind.as_deref().is_none_or(|t| t == "ISOTROPIC")
    }
}

/// `*HYPERELASTIC`: the strain-energy form with its coefficients (missing ones are 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperelastic {
    /// The form and its coefficients.
    pub form: HyperForm,
    /// Number of constants written.
    pub given: usize,
    /// `TEST DATA INPUT`: the constants are fitted by the solver from test data cards.
    pub test_data: bool,
    /// `USER`: the energy is a user subroutine's.
    pub user: bool,
}

/// The `*HYPERELASTIC` forms, with ABAQUS's constants.
#[derive(Debug, Clone, PartialEq)]
pub enum HyperForm {
    /// W = C10(Ī1 − 3) + (J − 1)²/D1.
    NeoHooke {
        /// C10.
        c10: f64,
        /// D1.
        d1: f64,
    },
    /// W = C10(Ī1 − 3) + C01(Ī2 − 3) + (J − 1)²/D1.
    MooneyRivlin {
        /// C10.
        c10: f64,
        /// C01.
        c01: f64,
        /// D1.
        d1: f64,
    },
    /// W = Σ Ci0(Ī1 − 3)^i + Σ (J − 1)^2i/Di, i = 1…3.
    Yeoh {
        /// C10.
        c10: f64,
        /// C20.
        c20: f64,
        /// C30.
        c30: f64,
        /// D1, D2, D3.
        d: [f64; 3],
    },
    /// W = Σ 2μi/αi² (λ̄1^αi + λ̄2^αi + λ̄3^αi − 3) + Σ (J − 1)^2i/Di.
    Ogden {
        /// `N=` as written (1 when not given or not a number).
        n: usize,
        /// μi for i = 1 … clamp(N, 1, 6).
        mu: Vec<f64>,
        /// αi.
        alpha: Vec<f64>,
        /// Di.
        d: Vec<f64>,
    },
    /// W = Σ Ci0(Ī1 − 3)^i + Σ (J − 1)^2i/Di, i = 1 … clamp(N, 1, 6).
    ReducedPolynomial {
        /// Ci0.
        c: Vec<f64>,
        /// Di.
        d: Vec<f64>,
    },
    /// W = Σ Cij(Ī1 − 3)^i(Ī2 − 3)^j, i + j = 1 … clamp(N, 1, 6) (the default form).
    Polynomial {
        /// (i, j, Cij) in ABAQUS's order C10, C01, C20, C11, C02, …
        c: Vec<(i32, i32, f64)>,
        /// Di.
        d: Vec<f64>,
    },
    /// ARRUDA-BOYCE, VAN DER WAALS or MARLOW (the form's name): not evaluated.
    Unevaluated(&'static str),
}

impl HyperForm {
    /// The form's name as the messages write it (`OGDEN N=3`).
    pub fn name(&self) -> String {
        match self {
            HyperForm::NeoHooke { .. } => "NEO HOOKE".into(),
            HyperForm::MooneyRivlin { .. } => "MOONEY-RIVLIN".into(),
            HyperForm::Yeoh { .. } => "YEOH".into(),
            HyperForm::Ogden { mu, .. } => format!("OGDEN N={}", mu.len()),
            HyperForm::ReducedPolynomial { c, .. } => format!("REDUCED POLYNOMIAL N={}", c.len()),
            HyperForm::Polynomial { d, .. } => format!("POLYNOMIAL N={}", d.len()),
            HyperForm::Unevaluated(n) => (*n).into(),
        }
    }
}

/// `*ANISOTROPIC HYPERELASTIC`; with `USER`, kdfem's annulus constants C10, C20, C30, a3, b3, D1.
#[derive(Debug, Clone, PartialEq)]
pub struct AnisotropicHyperelastic {
    /// `USER`: the energy is UANISOHYPER_INV's.
    pub user: bool,
    /// `TYPE=INCOMPRESSIBLE`.
    pub incompressible: bool,
    /// The constants in order.
    pub constants: Vec<f64>,
}

/// `*EXPANSION`: the thermal expansion coefficient.
#[derive(Debug, Clone, PartialEq)]
pub struct Expansion {
    /// α of the first data line (0 when none).
    pub alpha: f64,
    /// A temperature table or an anisotropic `TYPE=`: more than the constant α.
    pub table: bool,
}

/// Read the option cards of one material.
pub fn laws(deck: &Deck, options: &[Card]) -> Vec<Law> {
    options.iter().enumerate().map(|(i, c)| Law { kind: law(deck, c), option: i, span: c.span }).collect()
}

/// Read one material option card.
pub fn law(deck: &Deck, c: &Card) -> LawKind {
    let kw = c.keyword.as_str();
    if !matches!(
        kw,
        "ELASTIC" | "HYPERELASTIC" | "ANISOTROPIC HYPERELASTIC" | "USER MATERIAL" | "DENSITY" | "EXPANSION"
    ) {
        return if kw == "DEPVAR" { LawKind::Depvar } else { LawKind::Other(kw.to_string()) };
    }
    if kw == "ELASTIC" {
        // Positional: the first line's E and ν; later fields (temperature, other lines) are not read.
        let field = |k: usize| c.data.get(0).and_then(|l| l.get(k)).and_then(real);
        return LawKind::Elastic(Elastic { kind: c.get("TYPE").map(canonical), e: field(0), nu: field(1) });
    }
    let v = match constants(deck, c) {
        Ok(v) => v,
        Err(e) => return LawKind::Invalid(e),
    };
    let get = |i: usize| v.get(i).copied().unwrap_or(0.0);
    match kw {
        "HYPERELASTIC" => LawKind::Hyperelastic(Hyperelastic {
            form: hyper_form(c, &v),
            given: v.len(),
            test_data: c.has("TEST DATA INPUT"),
            user: c.has("USER"),
        }),
        "ANISOTROPIC HYPERELASTIC" => LawKind::AnisotropicHyperelastic(AnisotropicHyperelastic {
            user: c.has("USER"),
            incompressible: c.get("TYPE").is_some_and(|t| t.eq_ignore_ascii_case("INCOMPRESSIBLE")),
            constants: v,
        }),
        "USER MATERIAL" => LawKind::UserMaterial { constants: v },
        "DENSITY" => LawKind::Density(get(0)),
        _ => LawKind::Expansion(Expansion { alpha: get(0), table: c.data.len() > 1 || c.has("TYPE") }),
    }
}

fn hyper_form(c: &Card, v: &[f64]) -> HyperForm {
    let get = |i: usize| v.get(i).copied().unwrap_or(0.0);
    let written: usize = c.get("N").and_then(|n| n.trim().parse().ok()).unwrap_or(1);
    let n = written.clamp(1, 6);
    if c.has("NEO HOOKE") {
        HyperForm::NeoHooke { c10: get(0), d1: get(1) }
    } else if c.has("MOONEY-RIVLIN") {
        HyperForm::MooneyRivlin { c10: get(0), c01: get(1), d1: get(2) }
    } else if c.has("YEOH") {
        HyperForm::Yeoh { c10: get(0), c20: get(1), c30: get(2), d: [get(3), get(4), get(5)] }
    } else if c.has("OGDEN") {
        HyperForm::Ogden {
            n: written,
            mu: (0..n).map(|k| get(2 * k)).collect(),
            alpha: (0..n).map(|k| get(2 * k + 1)).collect(),
            d: (0..n).map(|k| get(2 * n + k)).collect(),
        }
    } else if c.has("REDUCED POLYNOMIAL") {
        HyperForm::ReducedPolynomial { c: (0..n).map(get).collect(), d: (0..n).map(|k| get(n + k)).collect() }
    } else if let Some(f) = ["ARRUDA-BOYCE", "VAN DER WAALS", "MARLOW"].into_iter().find(|f| c.has(f)) {
        HyperForm::Unevaluated(f)
    } else {
        let mut t = Vec::new();
        for order in 1..=n as i32 {
            for j in 0..=order {
                t.push((order - j, j, get(t.len())));
            }
        }
        let k = t.len();
        HyperForm::Polynomial { c: t, d: (0..n).map(|i| get(k + i)).collect() }
    }
}
