//! Adapter from an input deck to the solver's [`FeModel`].
//!
//! It maps what the solver models and lists everything else in [`FeModel::unmodelled`] instead of failing
//! silently: C3D8*/C3D4* solids; *ELASTIC, *HYPERELASTIC NEO HOOKE/YEOH/OGDEN N≤3, the annulus
//! `*ANISOTROPIC HYPERELASTIC, USER` (Yeoh + two fibre families, constants C10, C20, C30, a3, b3, D1) and
//! ccx's `ELASTIC_FIBER` user material (neo-Hooke + fibres); fibre directions from the section's
//! `*ORIENTATION` (rectangular or cylindrical); *EXPANSION; *RIGID BODY with REF NODE (and ccx's ROT NODE);
//! *TRANSFORM on driven nodes; *TIE (node-on-surface projection; slaves on a rigid surface join the body);
//! *FLUID CAVITY (pressure prescribed on the cavity's DOF 8, fluid mass held once the prescription is
//! removed); hydrostatic `*INITIAL CONDITIONS, TYPE=STRESS` (as a constant pressure on the region's
//! boundary, see docs/reference/fe-solve.md); temperatures (`*INITIAL CONDITIONS, TYPE=TEMPERATURE`, *TEMPERATURE, *BOUNDARY
//! on DOF 11); frictionless NODE TO SURFACE contact pairs with a LINEAR pressure-overclosure (penalty);
//! *STATIC steps; *BOUNDARY with amplitudes and OP=NEW.

pub mod geometry;
pub mod links;
pub mod loads;
mod pressure;

use crate::error::{Error, Location, Result};
use crate::fe::element::ElementKind;
use crate::fe::material::{FibreLaw, Material};
use crate::fe::model::{
    Amplitude, CavityControl, CavityMode, Dof, Element, ElementSet, FeModel, LoadTarget, Prescribed, RigidBody, Step,
    Temperature, ThermalRule,
};
use crate::fe_adapter::geometry::to_global;
use crate::inp::resolve::rectangular_axes;
use crate::inp::semantic::loads::{boundary, temperatures};
use crate::inp::semantic::orientation;
use crate::inp::semantic::{DofSpec, HyperForm, LawKind, Procedure};
use crate::inp::{self, Card, Deck, Span};
use links::Links;
use std::collections::{BTreeMap, HashMap, HashSet};

/// How the adapter treats what the solvers disagree on.
#[derive(Clone, Debug)]
pub struct DeckOptions {
    /// Honour hydrostatic `*INITIAL CONDITIONS, TYPE=STRESS` (ABAQUS does; ccx 2.20 ignores it on
    /// hyperelastic materials, so a ccx comparison turns it off).
    pub initial_stress: bool,
    /// K/μ0 used for materials declared incompressible (D = 0): ABAQUS solves them with hybrid elements,
    /// this solver with a penalty bulk modulus.
    pub incompressible_ratio: f64,
    /// How thermal strains enter hyperelastic materials: `Multiplicative` (objective, ABAQUS) or `Ccx`
    /// (CalculiX 2.20's F − εI, for a cross-check against ccx).
    pub thermal: ThermalRule,
    /// Solve C3D8I with its incompatible modes (ccx's and ABAQUS's element); false solves them as
    /// mean-dilatation C3D8, which stays stable where the modes' known large-strain compression instability
    /// stalls Newton (docs/reference/fe-solve.md, Elements).
    pub incompatible_modes: bool,
}

impl Default for DeckOptions {
    fn default() -> Self {
        DeckOptions {
            initial_stress: true,
            incompressible_ratio: 1000.0,
            thermal: ThermalRule::Multiplicative,
            incompatible_modes: true,
        }
    }
}

fn at(span: &Span) -> Location {
    Location::new(format!("<deck file {}>", span.file), span.line as usize, 0)
}

/// Where data line `line` of card `c` is.
pub(crate) fn at_line(c: &Card, line: usize) -> Location {
    Location::new(format!("<deck file {}>", c.span.file), line, 0)
}

fn kind_of(kind: &str, modes: bool) -> Option<ElementKind> {
    let k = kind.to_ascii_uppercase();
    if k == "C3D8I" && modes {
        Some(ElementKind::Hex8I)
    } else if k.starts_with("C3D8") {
        Some(ElementKind::Hex8)
    } else if k == "C3D4" || k == "C3D4H" {
        Some(ElementKind::Tet4)
    } else if k.starts_with("C3D10") {
        // The P2/P0 element does not lock at ν → 0.5, which is what the hybrid C3D10H is for.
        Some(ElementKind::Tet10)
    } else {
        None
    }
}

/// A deck material as the solver sees it.
struct MaterialOf {
    material: Material,
    alpha: f64,
    /// Fibre directions in the local frame, when the material itself carries them (ccx's ELASTIC_FIBER).
    local_dirs: Vec<[f64; 3]>,
    /// The fibre directions come from the section's orientation (`LOCAL DIRECTIONS`).
    dirs_from_orientation: bool,
}

/// Compliance D giving K = ratio × μ0 (ABAQUS D1 = 2/K).
fn penalty_d(mu0: f64, ratio: f64) -> f64 {
    2.0 / (ratio * mu0.abs().max(1e-12))
}

/// The solver material of a deck material, or a note on why it is not modelled.
fn material_of(
    m: &inp::Material,
    opts: &DeckOptions,
    notes: &mut Vec<String>,
) -> std::result::Result<MaterialOf, String> {
    let mut out = None;
    let mut alpha = 0.0;
    let mut local_dirs = Vec::new();
    let mut dirs_from_orientation = false;
    let mut mixed_fibres = false;
    let mut expansion_table = false;
    let mut incompressible = |what: &str, mu0: f64| {
        let d = penalty_d(mu0, opts.incompressible_ratio);
        notes.push(format!(
            "material {}: {what} is incompressible in the deck; solved with D1 = {d:.4e} MPa⁻¹ (K = {} μ0)",
            m.name, opts.incompressible_ratio
        ));
        d
    };
    for law in &m.laws {
        let keyword = m.options.get(law.option).map(|c| c.keyword.as_str()).unwrap_or("");
        let need = |given: usize, n: usize| {
            if given >= n {
                Ok(())
            } else {
                Err(format!("*{keyword} of {} needs {n} constants", m.name))
            }
        };
        match &law.kind {
            LawKind::Elastic(e) => {
                let (Some(young), Some(nu)) = (e.e, e.nu) else {
                    return Err(format!("*{keyword} of {} needs 2 constants", m.name));
                };
                out = Some(Material::linear_elastic(young, nu));
            }
            LawKind::Hyperelastic(h) => match &h.form {
                HyperForm::NeoHooke { c10, d1 } => {
                    need(h.given, 1)?;
                    let d1 = if *d1 > 0.0 { *d1 } else { incompressible("*HYPERELASTIC, NEO HOOKE", 2.0 * c10) };
                    out = Some(Material::NeoHooke { mu: 2.0 * c10, kappa: 2.0 / d1 });
                }
                HyperForm::Yeoh { c10, c20, c30, d } => {
                    need(h.given, 3)?;
                    let d1 = if d[0] > 0.0 { d[0] } else { incompressible("*HYPERELASTIC, YEOH", 2.0 * c10) };
                    out = Some(Material::Yeoh { c: [*c10, *c20, *c30], d1, fibre: None });
                }
                HyperForm::Ogden { n, mu, alpha: alpha_i, d } => {
                    let n = *n;
                    if n == 0 || n > 3 {
                        return Err(format!("*HYPERELASTIC, OGDEN N={n} of {}: only N ≤ 3", m.name));
                    }
                    need(h.given, 2 * n)?;
                    let (mu, alpha_i, mut d) = (mu[..n].to_vec(), alpha_i[..n].to_vec(), d[..n].to_vec());
                    if d.iter().all(|&x| x <= 0.0) {
                        let mu0 = 0.5 * mu.iter().zip(&alpha_i).map(|(a, b)| a * b).sum::<f64>();
                        d[0] = incompressible("*HYPERELASTIC, OGDEN", mu0);
                    }
                    out = Some(Material::Ogden { mu, alpha: alpha_i, d });
                }
                _ => return Err(format!("*HYPERELASTIC form of {} not modelled", m.name)),
            },
            LawKind::AnisotropicHyperelastic(a) => {
                // The annulus law of docs/theory/disc.md as the disc module writes it for UANISOHYPER_INV:
                // PROPERTIES = C10, C20, C30, a3, b3, D1; fibre term (a3/b3)(exp(b3(Ī4−1)²) − 1) per family.
                if !a.user {
                    return Err(format!("*ANISOTROPIC HYPERELASTIC of {} without USER not modelled", m.name));
                }
                let v = &a.constants;
                need(v.len(), 5)?;
                let d1 = v.get(5).copied().unwrap_or(0.0);
                let d1 = if d1 > 0.0 && !a.incompressible {
                    d1
                } else {
                    incompressible("*ANISOTROPIC HYPERELASTIC (annulus)", 2.0 * v[0])
                };
                out = Some(Material::Yeoh { c: [v[0], v[1], v[2]], d1, fibre: Some(FibreLaw { k1: v[3], k2: v[4] }) });
                dirs_from_orientation = true;
            }
            LawKind::UserMaterial { constants: v } => {
                // ccx's built-in ELASTIC_FIBER: C10, D1, then per fibre (n1, n2, k1, k2), n3 = +√(1 − n1² − n2²);
                // energy Σ k1/(2 k2)[exp(k2⟨J̄4 − 1⟩²) − 1] (ccx's umat_elastic_fiber; docs/theory/fe.md), so k1_fe = k1/2.
                if !m.name.to_ascii_uppercase().starts_with("ELASTIC_FIBER") {
                    return Err(format!("*USER MATERIAL {} not modelled (only ccx's ELASTIC_FIBER)", m.name));
                }
                need(v.len(), 6)?;
                let mut fibre = None;
                for f in v[2..].chunks_exact(4) {
                    let n3 = (1.0 - f[0] * f[0] - f[1] * f[1]).max(0.0).sqrt();
                    local_dirs.push([f[0], f[1], n3]);
                    let law = FibreLaw { k1: 0.5 * f[2], k2: f[3] };
                    match fibre {
                        None => fibre = Some(law),
                        Some(l) if l != law => mixed_fibres = true,
                        Some(_) => {}
                    }
                }
                let d1 = if v[1] > 0.0 { v[1] } else { incompressible("ELASTIC_FIBER", 2.0 * v[0]) };
                out = Some(Material::Yeoh { c: [v[0], 0.0, 0.0], d1, fibre });
            }
            LawKind::Expansion(x) => {
                // With a constant α the thermal strain α(T − T₀) does not depend on ZERO (ABAQUS and ccx
                // write α(T)(T − Z) − α(T₀)(T₀ − Z)); a temperature table is read at its first line.
                alpha = x.alpha;
                expansion_table |= x.table;
            }
            LawKind::Density(_) | LawKind::Depvar => {}
            LawKind::Invalid(e) => return Err(format!("material {}: {e}", m.name)),
            LawKind::Other(other) => return Err(format!("*{other} in material {} not modelled", m.name)),
        }
    }
    if expansion_table {
        notes.push(format!("material {}: *EXPANSION read as isotropic with the constant α of its first line", m.name));
    }
    if mixed_fibres {
        notes.push(format!("material {}: fibre families with different k1/k2; the first family's are used", m.name));
    }
    let material = out.ok_or_else(|| format!("material {} has no elastic behaviour the solver models", m.name))?;
    Ok(MaterialOf { material, alpha, local_dirs, dirs_from_orientation })
}

/// Build the solver model of a resolved deck without its model-level constraint cards (ties, cavities,
/// initial conditions); see [`model_from_input`] for the whole deck.
pub fn model_from_deck(deck: &inp::Model) -> Result<FeModel> {
    build(deck, &[], &DeckOptions::default(), None)
}

/// Build the solver model of a whole input deck (parts and instances are flattened first).
pub fn model_from_input(deck: &Deck, opts: &DeckOptions) -> Result<FeModel> {
    model_and_resolved(deck, opts).map(|(m, _)| m)
}

/// [`model_from_input`], with the resolved deck it was built from (for callers that look up the deck's sets by
/// name afterwards, without resolving it again).
pub fn model_and_resolved(deck: &Deck, opts: &DeckOptions) -> Result<(FeModel, inp::Model)> {
    let flat;
    let d = if inp::is_hierarchical(deck) {
        flat = deck.flattened()?;
        &flat
    } else {
        deck
    };
    let model = inp::resolve(d)?;
    let end = d.cards.iter().position(|c| c.is("STEP")).unwrap_or(d.cards.len());
    Ok((build(&model, &d.cards[..end], opts, Some(d))?, model))
}

/// Mapped steps and the rest of the build state the links need.
fn build(deck: &inp::Model, model_cards: &[Card], opts: &DeckOptions, src: Option<&Deck>) -> Result<FeModel> {
    let mut fe = FeModel { thermal_rule: opts.thermal, ..Default::default() };
    let mut node_ix: HashMap<u64, usize> = HashMap::new();
    for n in deck.nodes() {
        node_ix.insert(n.id, fe.nodes.len());
        fe.nodes.push(n.xyz);
        fe.node_labels.push(n.id);
    }
    let mut mat_ix: HashMap<String, usize> = HashMap::new();
    let mut mat_info: Vec<(Vec<[f64; 3]>, bool)> = Vec::new();
    for m in deck.materials.iter() {
        let mut notes = Vec::new();
        match material_of(m, opts, &mut notes) {
            Ok(mo) => {
                mat_ix.insert(m.name.to_ascii_uppercase(), fe.materials.len());
                fe.materials.push(mo.material);
                fe.expansion.push(mo.alpha);
                mat_info.push((mo.local_dirs, mo.dirs_from_orientation));
            }
            Err(note) => {
                fe.left_out.push(note.clone());
                fe.unmodelled.push(note);
            }
        }
        fe.unmodelled.extend(notes);
    }
    let mut section_of: HashMap<u64, (usize, Option<String>)> = HashMap::new();
    for s in &deck.sections {
        if s.kind != "SOLID SECTION" {
            let note = format!("*{} on {} not modelled", s.kind, s.elset);
            fe.left_out.push(note.clone());
            fe.unmodelled.push(note);
            continue;
        }
        let Some(mi) = s.material.as_ref().and_then(|m| mat_ix.get(&m.to_ascii_uppercase())) else {
            continue;
        };
        if let Some(set) = deck.elsets.get(&s.elset) {
            for &id in &set.ids {
                section_of.insert(id, (*mi, s.orientation.clone()));
            }
        }
    }
    let mut rigid_elems: HashSet<u64> = Default::default();
    for rb in &deck.rigid_bodies {
        if let Some(set) = rb.elset.as_ref().and_then(|e| deck.elsets.get(e)) {
            rigid_elems.extend(set.ids.iter().copied());
        }
    }
    let mut skipped: BTreeMap<String, usize> = BTreeMap::new();
    let mut stand_in: BTreeMap<String, usize> = BTreeMap::new();
    let mut elem_ix: HashMap<u64, usize> = HashMap::new();
    for e in deck.elements() {
        if rigid_elems.contains(&e.id) {
            continue;
        }
        let (Some(kind), Some((material, orient))) = (kind_of(&e.kind, opts.incompatible_modes), section_of.get(&e.id))
        else {
            *skipped.entry(e.kind.to_string()).or_default() += 1;
            continue;
        };
        let upper = e.kind.to_ascii_uppercase();
        let as_written = match upper.as_str() {
            "C3D8" | "C3D8H" | "C3D4" | "C3D4H" | "C3D10" | "C3D10H" => true,
            "C3D8I" => kind == ElementKind::Hex8I,
            _ => false,
        };
        if !as_written {
            *stand_in.entry(upper).or_default() += 1;
        }
        let mut nodes = Vec::with_capacity(e.nodes.len());
        for id in &e.nodes {
            nodes.push(*node_ix.get(id).ok_or_else(|| {
                Error::invalid(at(&e.span), format!("element {} refers to undefined node {id}", e.id))
            })?);
        }
        if nodes.len() != kind.geometry_nodes() {
            return Err(Error::invalid(
                at(&e.span),
                format!("element {} ({}) needs {} nodes", e.id, e.kind, kind.geometry_nodes()),
            ));
        }
        let directions = fibre_directions(deck, &fe, &nodes, &mat_info[*material], orient.as_deref())
            .map_err(|m| Error::invalid(at(&e.span), format!("element {}: {m}", e.id)))?;
        elem_ix.insert(e.id, fe.elements.len());
        fe.elements.push(Element { kind, nodes, material: *material, label: e.id, directions });
    }
    for (k, n) in skipped {
        let note = format!("{n} element(s) of type {k} (or without a modelled section) left out");
        fe.left_out.push(note.clone());
        fe.unmodelled.push(note);
    }
    for (k, n) in stand_in {
        let how = match &k[..k.len().min(5)] {
            "C3D10" => "C3D10 (P2/P0)",
            _ if k.starts_with("C3D8") => "mean-dilatation C3D8",
            _ => "C3D4",
        };
        fe.unmodelled.push(format!("{n} {k} element(s) solved as {how}"));
    }
    for s in deck.elsets.iter() {
        let elements: Vec<usize> = s.ids.iter().filter_map(|id| elem_ix.get(id).copied()).collect();
        if !elements.is_empty() {
            fe.element_sets.push(ElementSet { name: s.name.clone(), elements });
        }
    }
    // Rigid bodies: the reference node is a node number or a one-node set; ccx's ROT NODE carries the rotations.
    let mut rp_body: HashMap<usize, usize> = HashMap::new();
    let mut rot_body: HashMap<usize, usize> = HashMap::new();
    for rb in &deck.rigid_bodies {
        let Some(rp) = rb.ref_node.as_ref().and_then(|r| node_or_set(deck, &node_ix, r)) else {
            return Err(Error::invalid(at(&rb.span), "*RIGID BODY: REF NODE is not a defined node or one-node set"));
        };
        let rot = rb
            .params
            .iter()
            .find(|p| p.name == "ROT NODE")
            .and_then(|p| p.value.as_deref())
            .and_then(|r| node_or_set(deck, &node_ix, r));
        let mut nodes: Vec<usize> = Vec::new();
        if let Some(set) = rb.elset.as_ref().and_then(|e| deck.elsets.get(e)) {
            for id in &set.ids {
                if let Some(el) = deck.element(*id) {
                    nodes.extend(el.nodes.iter().filter_map(|n| node_ix.get(n).copied()));
                }
            }
        }
        for ns in [&rb.nset, &rb.tie_nset, &rb.pin_nset].into_iter().flatten() {
            if let Some(set) = deck.nsets.get(ns) {
                nodes.extend(set.ids.iter().filter_map(|n| node_ix.get(n).copied()));
            }
        }
        nodes.sort_unstable();
        nodes.dedup();
        nodes.retain(|&n| n != rp && Some(n) != rot);
        let b = fe.rigid_bodies.len();
        rp_body.insert(rp, b);
        if let Some(r) = rot {
            rot_body.insert(r, b);
        }
        fe.rigid_bodies.push(RigidBody { name: fe.node_label(rp).to_string(), ref_point: fe.nodes[rp], nodes });
    }
    let links = match src {
        Some(src) => links::map(src, deck, model_cards, &node_ix, opts, &mut fe)?,
        None => Links::default(),
    };
    let frames = transforms(deck, &node_ix, &mut fe.unmodelled);
    let rigid_nodes: HashSet<usize> = fe.rigid_bodies.iter().flat_map(|b| b.nodes.iter().copied()).collect();
    let no_files = Deck::default();
    let ctx = StepCtx {
        deck,
        files: src.unwrap_or(&no_files),
        node_ix: &node_ix,
        rp_body: &rp_body,
        rot_body: &rot_body,
        rigid_nodes: &rigid_nodes,
        links: &links,
        frames: &frames,
    };
    let mut cavity_p: Vec<Option<f64>> = vec![None; fe.cavities.len()];
    let mut held_nodes: HashSet<Dof> = HashSet::new();
    let mut loaded: Vec<LoadTarget> = Vec::new();
    let mut pressures = pressure::Carried::default();
    for (si, s) in deck.steps.iter().enumerate() {
        let carried = (&mut loaded, &mut pressures);
        let st = step_of(&ctx, si, s, &mut cavity_p, &mut held_nodes, carried, &mut fe.unmodelled, &mut fe.left_out)?;
        fe.steps.push(st);
    }
    compact(&mut fe);
    fe.add_incompatible_modes();
    Ok(fe)
}

/// Reference fibre directions of one element (global unit vectors) from its material and section orientation.
fn fibre_directions(
    deck: &inp::Model,
    fe: &FeModel,
    nodes: &[usize],
    info: &(Vec<[f64; 3]>, bool),
    orient: Option<&str>,
) -> std::result::Result<Vec<[f64; 3]>, String> {
    let (local, from_orientation) = info;
    if local.is_empty() && !from_orientation {
        return Ok(Vec::new());
    }
    let centroid: [f64; 3] =
        std::array::from_fn(|k| nodes.iter().map(|&n| fe.nodes[n][k]).sum::<f64>() / nodes.len() as f64);
    let o = orient.and_then(|name| deck.orientations.get(name));
    let frame = match o {
        Some(o) => orientation::frame(o, &centroid)?,
        None => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    let dirs: Vec<[f64; 3]> =
        if *from_orientation { o.map(orientation::directions).unwrap_or_default() } else { local.clone() };
    if dirs.is_empty() {
        return Err("the fibre material has no local directions (expected LOCAL DIRECTIONS on its *ORIENTATION)".into());
    }
    dirs.iter().map(|d| to_global(&frame, d).ok_or_else(|| "zero fibre direction".to_string())).collect()
}

/// Local frames (rows e1, e2, e3) of nodes with a rectangular *TRANSFORM.
fn transforms(
    deck: &inp::Model,
    node_ix: &HashMap<u64, usize>,
    notes: &mut Vec<String>,
) -> HashMap<usize, [[f64; 3]; 3]> {
    let mut out = HashMap::new();
    for t in &deck.transforms {
        let frame = (t.kind == "R" && t.data.len() >= 6)
            .then(|| {
                rectangular_axes(&[t.data[0], t.data[1], t.data[2]], &[t.data[3], t.data[4], t.data[5]], &[0.0; 3])
            })
            .flatten();
        let Some(frame) = frame else {
            notes.push(format!(
                "*TRANSFORM, TYPE={} on {} not modelled (its nodes' BCs read as global)",
                t.kind, t.nset
            ));
            continue;
        };
        for n in node_targets(deck, node_ix, &t.nset) {
            out.insert(n, frame);
        }
    }
    out
}

/// Solver nodes of a node number or node set name (unknown: none).
pub(crate) fn node_targets(deck: &inp::Model, node_ix: &HashMap<u64, usize>, target: &str) -> Vec<usize> {
    match target.trim().parse::<u64>() {
        Ok(id) => node_ix.get(&id).copied().into_iter().collect(),
        Err(_) => deck
            .nsets
            .get(target.trim())
            .map(|s| s.ids.iter().filter_map(|id| node_ix.get(id).copied()).collect())
            .unwrap_or_default(),
    }
}

fn node_or_set(deck: &inp::Model, node_ix: &HashMap<u64, usize>, r: &str) -> Option<usize> {
    if let Ok(id) = r.trim().parse::<u64>() {
        return node_ix.get(&id).copied();
    }
    let set = deck.nsets.get(r)?;
    (set.ids.len() == 1).then(|| node_ix.get(&set.ids[0]).copied()).flatten()
}

/// Everything a step needs to read its *BOUNDARY and *CLOAD cards.
pub(crate) struct StepCtx<'a> {
    pub(crate) deck: &'a inp::Model,
    /// The deck the model came from, naming the files in errors (empty for a bare model).
    pub(crate) files: &'a Deck,
    pub(crate) node_ix: &'a HashMap<u64, usize>,
    /// Solver node of a REF NODE → its rigid body.
    pub(crate) rp_body: &'a HashMap<usize, usize>,
    /// Solver node of a ROT NODE → its rigid body.
    pub(crate) rot_body: &'a HashMap<usize, usize>,
    /// Nodes that move with a rigid body.
    pub(crate) rigid_nodes: &'a HashSet<usize>,
    links: &'a Links,
    /// Local frames (rows e1, e2, e3) of nodes with a *TRANSFORM.
    pub(crate) frames: &'a HashMap<usize, [[f64; 3]; 3]>,
}

/// One prescribed component as written (possibly in a node's local frame).
#[derive(Clone)]
struct Written {
    value: f64,
    amplitude: Option<Amplitude>,
}

/// The amplitude `name` (a card's `AMPLITUDE=`, as `inp::semantic` read it) of card `c`, if it names one.
pub(crate) fn amplitude_of(deck: &inp::Model, c: &Card, name: Option<&str>) -> Result<Option<Amplitude>> {
    let Some(a) = name else { return Ok(None) };
    let amp = deck
        .amplitudes
        .get(a)
        .ok_or_else(|| Error::invalid(at(&c.span), format!("*{}: amplitude {a} is not defined", c.keyword)))?;
    Ok(Some(Amplitude {
        points: amp.pairs.clone(),
        total_time: amp.time.as_deref().map(|t| t.eq_ignore_ascii_case("TOTAL TIME")).unwrap_or(false),
    }))
}

#[allow(clippy::too_many_arguments)]
fn step_of(
    ctx: &StepCtx,
    si: usize,
    s: &inp::Step,
    cavity_p: &mut [Option<f64>],
    held: &mut HashSet<Dof>,
    (loaded, pressures): (&mut Vec<LoadTarget>, &mut pressure::Carried),
    notes: &mut Vec<String>,
    left_out: &mut Vec<String>,
) -> Result<Step> {
    let name = s.name.clone().unwrap_or_else(|| format!("Step-{}", si + 1));
    let mut st = Step::new(&name, 10);
    match s.procedure.as_ref().map(Procedure::read) {
        Some(p) if p.keyword == "STATIC" => {
            let positive = |k: usize| p.increments[k].filter(|&x| x > 0.0);
            let period = positive(1).unwrap_or(1.0);
            st.duration = period;
            st.initial_increment = positive(0).unwrap_or(period).min(period);
            st.min_increment = positive(2).unwrap_or(st.initial_increment * 1e-5);
            st.max_increment = positive(3).unwrap_or(period);
            let card = s.procedure.as_ref();
            if let Some(c) = card.filter(|c| c.has("STABILIZE")) {
                // Without a value, ABAQUS's default dissipated energy fraction.
                st.stabilize = Some(c.get("STABILIZE").and_then(inp::real).filter(|f| *f > 0.0).unwrap_or(2e-4));
            }
            // Options that change what is solved, which the solver does not do: say so rather than succeed
            // silently on another problem.
            for (option, what) in [
                ("RIKS", "solved load-controlled, not by arc length"),
                ("DIRECT", "solved with automatic increments, not fixed ones"),
            ] {
                if card.is_some_and(|c| c.has(option)) {
                    notes.push(format!("step {name}: *STATIC, {option} not modelled: {what}"));
                }
            }
        }
        Some(p) => notes.push(format!("step {name}: *{} solved as static", p.keyword)),
        None => notes.push(format!("step {name}: no procedure card, solved as static")),
    }
    // (node, 0 = translations | 1 = rotations) → written local components, for nodes with a *TRANSFORM.
    let mut local: BTreeMap<(usize, usize), [Option<Written>; 3]> = BTreeMap::new();
    let mut first_boundary = true;
    let mut cloads = Vec::new();
    pressures.begin();
    for c in &s.cards {
        match c.keyword.as_str() {
            // Read once the step's boundary conditions are known (a held DOF takes no load).
            "CLOAD" => cloads.push(c),
            "DSLOAD" | "DLOAD" => pressures.read(ctx, c, &st, notes)?,
            "BOUNDARY" => {
                let b = boundary(ctx.files, c);
                if first_boundary && b.op_new {
                    // OP=NEW (read on the step's first *BOUNDARY, as ABAQUS and ccx do) drops earlier BCs.
                    cavity_p.iter_mut().for_each(|p| *p = None);
                    if held.iter().any(|d| matches!(d, Dof::Node { .. })) {
                        notes.push(format!(
                            "step {name}: *BOUNDARY, OP=NEW releases node BCs of earlier steps; the solver keeps \
                             them at their values"
                        ));
                    }
                    held.clear();
                }
                first_boundary = false;
                let amp = amplitude_of(ctx.deck, c, b.amplitude.as_deref())?;
                for line in &b.lines {
                    let loc = at_line(c, line.line as usize);
                    let target = line.target.as_str();
                    let nodes: Vec<usize> = match target.parse::<u64>() {
                        Ok(id) => vec![*ctx.node_ix.get(&id).ok_or_else(|| {
                            Error::invalid(loc.clone(), format!("*BOUNDARY: node {id} is not defined"))
                        })?],
                        Err(_) => ctx
                            .deck
                            .nsets
                            .get(target)
                            .ok_or_else(|| {
                                Error::invalid(
                                    loc.clone(),
                                    format!("*BOUNDARY: {target} is neither a node nor a node set"),
                                )
                            })?
                            .ids
                            .iter()
                            .filter_map(|id| ctx.node_ix.get(id).copied())
                            .collect(),
                    };
                    let dof = |d: i64| usize::try_from(d).unwrap_or(0);
                    let (first, last, value) = match &line.dofs {
                        Ok(DofSpec::Range { first, last }) => {
                            (dof(*first), dof(*last), line.magnitude.clone().unwrap_or(0.0))
                        }
                        Ok(DofSpec::Named(t)) if t == "ENCASTRE" => (1, 6, 0.0),
                        Ok(DofSpec::Named(t)) if t == "PINNED" => (1, 3, 0.0),
                        Ok(DofSpec::Named(t)) => {
                            notes.push(format!("step {name}: *BOUNDARY type '{t}' not modelled"));
                            continue;
                        }
                        Ok(DofSpec::Blank) => {
                            notes.push(format!("step {name}: *BOUNDARY type '' not modelled"));
                            continue;
                        }
                        Err(e) => {
                            notes.push(format!("step {name}: {e}; the line is not modelled"));
                            continue;
                        }
                    };
                    if (first..=last).contains(&11) {
                        for &n in &nodes {
                            st.temperatures.push(Temperature { node: n, value, amplitude: amp.clone() });
                        }
                    }
                    for &n in &nodes {
                        if let Some(&cav) = ctx.links.cavity_ref.get(&n) {
                            if (first..=last).contains(&8) {
                                cavity_p[cav] = Some(value * amp.as_ref().map(|a| a.at(st.duration)).unwrap_or(1.0));
                            }
                            continue;
                        }
                        for dof in first.max(1)..=last.min(6) {
                            let (d, group, comp) = match (ctx.rp_body.get(&n), ctx.rot_body.get(&n)) {
                                (Some(&body), _) => (Dof::Rigid { body, dof: dof - 1 }, (dof - 1) / 3, (dof - 1) % 3),
                                (None, Some(&body)) if dof <= 3 => (Dof::Rigid { body, dof: dof + 2 }, 1, dof - 1),
                                (None, None) if dof <= 3 => (Dof::Node { node: n, dir: dof - 1 }, 0, dof - 1),
                                _ => continue,
                            };
                            held.insert(d);
                            let w = Written { value, amplitude: amp.clone() };
                            // A ROT NODE shares its REF NODE's frame only through its own *TRANSFORM.
                            if ctx.frames.contains_key(&n) {
                                local.entry((n, group)).or_insert([None, None, None])[comp] = Some(w);
                            } else {
                                st.prescribed.push(Prescribed { dof: d, value, amplitude: w.amplitude });
                            }
                        }
                    }
                }
            }
            "TEMPERATURE" => {
                let card = temperatures(c);
                let amp = amplitude_of(ctx.deck, c, card.amplitude.as_deref())?;
                if card.from_file {
                    notes.push(format!("step {name}: *TEMPERATURE read from a file not modelled"));
                }
                for (target, value) in &card.lines {
                    for n in node_targets(ctx.deck, ctx.node_ix, target) {
                        st.temperatures.push(Temperature { node: n, value: *value, amplitude: amp.clone() });
                    }
                }
            }
            "OUTPUT" | "NODE OUTPUT" | "ELEMENT OUTPUT" | "NODE PRINT" | "EL PRINT" | "NODE FILE" | "EL FILE"
            | "CONTACT OUTPUT" | "RESTART" | "MONITOR" | "CONTROLS" | "CONTACT PRINT" | "ENERGY PRINT" => {}
            other => notes.push(format!("step {name}: *{other} not modelled")),
        }
    }
    for c in cloads {
        crate::fe_adapter::loads::read(ctx, c, held, loaded, &mut st, notes, left_out)?;
    }
    st.pressures = pressures.finish(st.duration);
    for ((n, group), comps) in local {
        let frame = ctx.frames[&n];
        let base = |i: usize| match (ctx.rp_body.get(&n), ctx.rot_body.get(&n)) {
            (Some(&body), _) => Dof::Rigid { body, dof: 3 * group + i },
            (None, Some(&body)) => Dof::Rigid { body, dof: 3 + i },
            _ => Dof::Node { node: n, dir: i },
        };
        // A component a *CLOAD frees is not prescribed: the load's direction carries it.
        let loaded_comp = |i: usize| {
            let d = frame[i];
            st.loads.iter().any(|l| match l.target {
                LoadTarget::Rigid { body, direction } => {
                    group == 0
                        && ctx.rp_body.get(&n) == Some(&body)
                        && (0..3).all(|k| (direction[k] - d[k]).abs() < 1e-12)
                }
                _ => false,
            })
        };
        if comps.iter().enumerate().any(|(i, c)| c.is_none() && !loaded_comp(i)) {
            notes.push(format!(
                "step {name}: node {} has a *TRANSFORM but only some local components prescribed; the others are \
                 taken as 0",
                ctx.deck.nodes().get(n).map(|x| x.id).unwrap_or(0)
            ));
        }
        for (i, p) in global_from_local(&frame, &comps, st.duration, notes, &name).into_iter().enumerate() {
            st.prescribed.push(Prescribed { dof: base(i), value: p.value, amplitude: p.amplitude });
        }
    }
    for (c, p) in cavity_p.iter().enumerate() {
        // *INITIAL CONDITIONS, TYPE=FLUID PRESSURE acts in the first step only, unless a BC prescribes it.
        let initial = if si == 0 { ctx.links.initial_pressure.get(c).copied().flatten() } else { None };
        if let Some(p) = p.or(initial) {
            st.cavities.push(CavityControl { cavity: c, mode: CavityMode::Pressure(p) });
        }
    }
    for &(c, p) in &ctx.links.prestress {
        st.cavities.push(CavityControl { cavity: c, mode: CavityMode::Pressure(p) });
    }
    Ok(st)
}

/// Global components of a vector prescribed by local components (each value × amplitude): exact for
/// piecewise-linear amplitudes, which are merged on the union of their time points.
fn global_from_local(
    frame: &[[f64; 3]; 3],
    comps: &[Option<Written>; 3],
    duration: f64,
    notes: &mut Vec<String>,
    step: &str,
) -> Vec<Written> {
    let zero = Written { value: 0.0, amplitude: None };
    let c: Vec<&Written> = comps.iter().map(|w| w.as_ref().unwrap_or(&zero)).collect();
    if c.iter().all(|w| w.amplitude.is_none()) {
        return (0..3)
            .map(|i| Written { value: (0..3).map(|k| frame[k][i] * c[k].value).sum(), amplitude: None })
            .collect();
    }
    let total = c.iter().filter_map(|w| w.amplitude.as_ref()).any(|a| a.total_time);
    if c.iter().filter_map(|w| w.amplitude.as_ref()).any(|a| a.total_time != total) {
        notes.push(format!("step {step}: local components mix step- and total-time amplitudes; read as one time"));
    }
    let mut times: Vec<f64> =
        c.iter().filter_map(|w| w.amplitude.as_ref()).flat_map(|a| a.points.iter().map(|p| p.0)).collect();
    times.extend([0.0, duration]);
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * (1.0 + b.abs()));
    // A component without an amplitude ramps over the step (ABAQUS's default RAMP), from 0 here.
    let factor = |w: &Written, t: f64| match &w.amplitude {
        Some(a) => w.value * a.at(t),
        None => w.value * if duration > 0.0 { (t / duration).clamp(0.0, 1.0) } else { 1.0 },
    };
    (0..3)
        .map(|i| Written {
            value: 1.0,
            amplitude: Some(Amplitude {
                points: times.iter().map(|&t| (t, (0..3).map(|k| frame[k][i] * factor(c[k], t)).sum())).collect(),
                total_time: total,
            }),
        })
        .collect()
}

/// Drop nodes nothing refers to (reference points, ROT nodes, vertebra-only nodes) and renumber.
fn compact(fe: &mut FeModel) {
    let nn = fe.nodes.len();
    let mut used = vec![false; nn];
    let mut mark = |n: usize| {
        if let Some(u) = used.get_mut(n) {
            *u = true;
        }
    };
    fe.elements.iter().flat_map(|e| e.nodes.iter()).for_each(|&n| mark(n));
    for t in &fe.ties {
        mark(t.slave);
        t.masters.iter().for_each(|m| mark(m.0));
    }
    fe.cavities.iter().flat_map(|c| c.faces.iter().flatten()).for_each(|&n| mark(n));
    for c in &fe.contacts {
        c.slaves.iter().for_each(|s| mark(s.0));
        c.master.iter().flatten().for_each(|&n| mark(n));
    }
    for s in &fe.steps {
        s.pressures.iter().flat_map(|p| p.faces.iter().flatten()).for_each(|&n| mark(n));
    }
    let mut new = vec![usize::MAX; nn];
    let mut k = 0;
    for (i, u) in used.iter().enumerate() {
        if *u {
            new[i] = k;
            k += 1;
        }
    }
    if k == nn {
        return;
    }
    keep_used(&mut fe.nodes, &used);
    if fe.initial_temperatures.len() == nn {
        keep_used(&mut fe.initial_temperatures, &used);
    }
    keep_used(&mut fe.node_labels, &used);
    for e in &mut fe.elements {
        e.nodes.iter_mut().for_each(|n| *n = new[*n]);
    }
    for t in &mut fe.ties {
        t.slave = new[t.slave];
        t.masters.iter_mut().for_each(|m| m.0 = new[m.0]);
    }
    for c in &mut fe.cavities {
        c.faces.iter_mut().flatten().for_each(|n| *n = new[*n]);
    }
    for c in &mut fe.contacts {
        c.slaves.iter_mut().for_each(|s| s.0 = new[s.0]);
        c.master.iter_mut().flatten().for_each(|n| *n = new[*n]);
    }
    for b in &mut fe.rigid_bodies {
        b.nodes = b.nodes.iter().filter(|&&n| new[n] != usize::MAX).map(|&n| new[n]).collect();
    }
    for s in &mut fe.steps {
        s.prescribed.retain(|p| match p.dof {
            Dof::Node { node, .. } => new[node] != usize::MAX,
            Dof::Rigid { .. } => true,
        });
        for p in &mut s.prescribed {
            if let Dof::Node { node, dir } = p.dof {
                p.dof = Dof::Node { node: new[node], dir };
            }
        }
        s.pressures.iter_mut().flat_map(|p| p.faces.iter_mut().flatten()).for_each(|n| *n = new[*n]);
        s.temperatures.retain(|t| new[t.node] != usize::MAX);
        s.temperatures.iter_mut().for_each(|t| t.node = new[t.node]);
    }
}

/// Keep the entries of a per-node list whose node is used (entries beyond `used` are dropped).
fn keep_used<T>(v: &mut Vec<T>, used: &[bool]) {
    let mut it = used.iter();
    v.retain(|_| it.next().copied().unwrap_or(false));
}
