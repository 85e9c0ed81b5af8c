//! The resolved view of a deck: nodes, elements, sets, surfaces, materials, sections, rigid
//! bodies, amplitudes, orientations, transforms and steps, with parts and instances flattened.
//!
//! Instance-level names are `INSTANCE.NAME` (the ABAQUS reference form), so an assembly-level
//! `Disc-1.TOP` finds the part's set `TOP` of instance `Disc-1`. Lookups are case-insensitive.
//! Every item keeps the [`Span`] of the card it came from.

use super::flatten::flatten;
use super::ids::IdMap;
pub use super::keywords::{is_material_option, is_procedure};
use super::model::{canonical, Card, Data, Deck, Param, Span};
use super::parse::real;
use super::semantic::{self, Law};
use crate::error::{Error, Result};
use crate::Location;
use std::collections::HashMap;
use std::sync::Arc;

/// A name-indexed, insertion-ordered collection (keys are upper-case).
#[derive(Debug, Clone)]
pub struct Table<T> {
    items: Vec<T>,
    index: HashMap<String, usize>,
}

impl<T> Default for Table<T> {
    fn default() -> Self {
        Table { items: Vec::new(), index: HashMap::new() }
    }
}

impl<T> Table<T> {
    /// The item named `name` (case-insensitive).
    pub fn get(&self, name: &str) -> Option<&T> {
        self.index.get(&name.to_ascii_uppercase()).and_then(|&i| self.items.get(i))
    }
    /// True when `name` is defined (case-insensitive).
    pub fn contains(&self, name: &str) -> bool {
        self.index.contains_key(&name.to_ascii_uppercase())
    }
    /// Items in definition order.
    pub fn iter(&self) -> std::slice::Iter<'_, T> {
        self.items.iter()
    }
    /// Number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }
    /// True when there is no item.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    fn get_mut(&mut self, name: &str) -> Option<&mut T> {
        self.index.get(&name.to_ascii_uppercase()).and_then(|&i| self.items.get_mut(i))
    }
    fn insert(&mut self, name: &str, item: T) {
        let key = name.to_ascii_uppercase();
        match self.index.get(&key) {
            Some(&i) => {
                if let Some(slot) = self.items.get_mut(i) {
                    *slot = item;
                }
            }
            None => {
                self.index.insert(key, self.items.len());
                self.items.push(item);
            }
        }
    }
}

/// A node: number and global coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Node number (after any instance offset).
    pub id: u64,
    /// Global coordinates (instance placement applied; `SYSTEM=C` converted).
    pub xyz: [f64; 3],
    /// The `*NODE` card.
    pub span: Span,
}

/// An element: number, type, connectivity.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Element number (after any instance offset).
    pub id: u64,
    /// Element type, upper case (`C3D8H`); shared by the elements of one card.
    pub kind: Arc<str>,
    /// Node numbers in element order.
    pub nodes: Vec<u64>,
    /// The `ELSET=` of its `*ELEMENT` card, if any; shared by the elements of one card.
    pub elset: Option<Arc<str>>,
    /// The `*ELEMENT` card.
    pub span: Span,
    /// 1-based source line of its data line (in the file of `span`, unless it came by include).
    pub line: u32,
}

/// A node or element set.
#[derive(Debug, Clone, PartialEq)]
pub struct Set {
    /// The name as first written (instance sets: `INSTANCE.NAME`).
    pub name: String,
    /// Member numbers in definition order (duplicates kept, as ABAQUS lists them).
    pub ids: Vec<u64>,
    /// The first card that defined it.
    pub span: Span,
}

/// One `*SURFACE` data line: an element/node number or set, and a face label.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SurfaceEntry {
    /// Element or node number, or set name.
    pub target: String,
    /// Face label (`S1`…`S6`, `SPOS`, `SNEG`), `None` for all free faces / node surfaces.
    pub face: Option<String>,
}

/// A surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Name as written.
    pub name: String,
    /// `TYPE=`, upper case (`ELEMENT` by default).
    pub kind: String,
    /// Data lines in order.
    pub entries: Vec<SurfaceEntry>,
    /// The `*SURFACE` card.
    pub span: Span,
}

/// A material and its option cards (`*ELASTIC`, `*HYPERELASTIC`, …) in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name as written.
    pub name: String,
    /// The option cards that follow `*MATERIAL`, with their data.
    pub options: Vec<Card>,
    /// The option cards read, one law per card in the same order.
    pub laws: Vec<Law>,
    /// The `*MATERIAL` card.
    pub span: Span,
}

/// A section card (`*SOLID SECTION`, `*SHELL SECTION`, …).
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// The keyword (`SOLID SECTION`).
    pub kind: String,
    /// `ELSET=`.
    pub elset: String,
    /// `MATERIAL=`, if given.
    pub material: Option<String>,
    /// `ORIENTATION=`, if given.
    pub orientation: Option<String>,
    /// The whole card (other parameters, data lines).
    pub card: Card,
    /// The section card.
    pub span: Span,
}

/// A `*RIGID BODY`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    /// `REF NODE=` (a node number or a one-node set); ccx decks may omit it.
    pub ref_node: Option<String>,
    /// `ELSET=`, if given.
    pub elset: Option<String>,
    /// `NSET=` (ccx), if given.
    pub nset: Option<String>,
    /// `PIN NSET=`, if given.
    pub pin_nset: Option<String>,
    /// `TIE NSET=`, if given.
    pub tie_nset: Option<String>,
    /// All parameters as written.
    pub params: Vec<Param>,
    /// The card.
    pub span: Span,
}

/// An `*AMPLITUDE`.
#[derive(Debug, Clone, PartialEq)]
pub struct Amplitude {
    /// Name as written.
    pub name: String,
    /// `DEFINITION=`, upper case (`TABULAR` by default).
    pub definition: String,
    /// `TIME=` (`STEP TIME` / `TOTAL TIME`), upper case, if given.
    pub time: Option<String>,
    /// (time, value) pairs for `TABULAR` and `SMOOTH STEP`; empty otherwise.
    pub pairs: Vec<(f64, f64)>,
    /// Every number of the data lines in order.
    pub values: Vec<f64>,
    /// The card.
    pub span: Span,
}

/// An `*ORIENTATION`.
#[derive(Debug, Clone, PartialEq)]
pub struct Orientation {
    /// Name as written.
    pub name: String,
    /// `SYSTEM=`, upper case (`RECTANGULAR` by default).
    pub system: String,
    /// The whole card.
    pub card: Card,
    /// The card.
    pub span: Span,
}

/// Orthonormal axes (rows e1, e2, e3, global components) of the rectangular system that `*ORIENTATION` and
/// `*TRANSFORM` define by a point `a` on local axis 1 and a point `b` in the local 1-2 plane, about `origin`;
/// None when the points are degenerate.
pub fn rectangular_axes(a: &[f64; 3], b: &[f64; 3], origin: &[f64; 3]) -> Option<[[f64; 3]; 3]> {
    use nalgebra::Vector3;
    let o = Vector3::from(*origin);
    let e1 = (Vector3::from(*a) - o).try_normalize(1e-14)?;
    let e3 = e1.cross(&(Vector3::from(*b) - o)).try_normalize(1e-14)?;
    let e2 = e3.cross(&e1);
    Some([e1.into(), e2.into(), e3.into()])
}

/// A `*TRANSFORM`.
#[derive(Debug, Clone, PartialEq)]
pub struct Transform {
    /// `NSET=`.
    pub nset: String,
    /// `TYPE=`, upper case (`R` by default).
    pub kind: String,
    /// The numbers of the first data line (`Xa, Ya, Za, Xb, Yb, Zb`).
    pub data: Vec<f64>,
    /// The card.
    pub span: Span,
}

/// A `*STEP` … `*END STEP` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// `NAME=`, if given.
    pub name: Option<String>,
    /// The parameters of `*STEP`.
    pub params: Vec<Param>,
    /// The procedure card (`*STATIC`, `*DYNAMIC`, …), if any.
    pub procedure: Option<Card>,
    /// The other cards of the step, in order (`*BOUNDARY`, `*CLOAD`, outputs…).
    pub cards: Vec<Card>,
    /// The `*STEP` card.
    pub span: Span,
}

/// The resolved model of a deck.
#[derive(Debug, Clone, Default)]
pub struct Model {
    nodes: Vec<Node>,
    node_index: IdMap,
    elements: Vec<Element>,
    element_index: IdMap,
    /// Node sets.
    pub nsets: Table<Set>,
    /// Element sets.
    pub elsets: Table<Set>,
    /// Surfaces.
    pub surfaces: Table<Surface>,
    /// Materials.
    pub materials: Table<Material>,
    /// Sections in order.
    pub sections: Vec<Section>,
    /// Rigid bodies in order.
    pub rigid_bodies: Vec<RigidBody>,
    /// Amplitudes.
    pub amplitudes: Table<Amplitude>,
    /// Orientations.
    pub orientations: Table<Orientation>,
    /// Transforms in order.
    pub transforms: Vec<Transform>,
    /// Steps in order.
    pub steps: Vec<Step>,
}

impl Model {
    /// Nodes in first-definition order (a redefinition updates the coordinates in place).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    /// The node numbered `id`.
    pub fn node(&self, id: u64) -> Option<&Node> {
        self.node_index.get(id).and_then(|i| self.nodes.get(i))
    }
    /// Elements in first-definition order.
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }
    /// The element numbered `id`.
    pub fn element(&self, id: u64) -> Option<&Element> {
        self.element_index.get(id).and_then(|i| self.elements.get(i))
    }
}

/// Build the resolved view of a deck (parts and instances flattened, `INSTANCE.SET` names).
pub fn resolve(deck: &Deck) -> Result<Model> {
    let (m, mut errors) = resolve_all(deck);
    if errors.is_empty() {
        Ok(m)
    } else {
        Err(errors.remove(0))
    }
}

/// [`resolve`] that goes on past a card it cannot resolve: the model of every other card, and every error in
/// deck order (for the checker, which reports them all in one pass).
pub fn resolve_all(deck: &Deck) -> (Model, Vec<Error>) {
    let flat;
    let d = if super::writer::is_hierarchical(deck) {
        match flatten(deck, ".") {
            Ok(f) => {
                flat = f;
                &flat
            }
            Err(e) => return (Model::default(), vec![e]),
        }
    } else {
        deck
    };
    let mut r = Resolver { deck: d, m: Model::default(), errors: Vec::new() };
    r.run();
    (r.m, r.errors)
}

/// Most members a set may have (far above any spine model; guards against runaway definitions).
pub const MAX_SET: usize = 20_000_000;

struct Resolver<'a> {
    deck: &'a Deck,
    m: Model,
    /// Errors of the cards skipped so far.
    errors: Vec<Error>,
}

impl Resolver<'_> {
    fn at_card(&self, c: &Card) -> Location {
        self.deck.location(c.span)
    }
    fn at_param(&self, c: &Card, name: &str) -> Location {
        let mut at = self.deck.location(c.span);
        if let Some((l, col)) = c.param_position(name) {
            at.line = l as usize;
            at.column = col as usize;
        }
        at
    }
    fn at_field(&self, c: &Card, line: usize, field: usize) -> Location {
        let mut at = self.deck.location(c.span);
        if let Some(l) = c.data.get(line) {
            if l.line() > 0 {
                at.line = l.line() as usize;
            }
        }
        at.column = c.data.column(line, field).unwrap_or(0);
        at
    }

    fn run(&mut self) {
        let deck = self.deck;
        let cards = &deck.cards;
        let mut i = 0;
        // A card that does not resolve is recorded and skipped; the others still resolve.
        macro_rules! keep {
            ($e:expr) => {
                match $e {
                    Ok(v) => v,
                    Err(err) => {
                        self.errors.push(err);
                        i += 1;
                        continue;
                    }
                }
            };
        }
        while i < cards.len() {
            let c = &cards[i];
            match c.keyword.as_str() {
                "NODE" => keep!(self.node_card(c)),
                "ELEMENT" | "NSET" | "ELSET" => {
                    let r = match c.keyword.as_str() {
                        "ELEMENT" => self.element_card(c),
                        kw => self.set_card(c, kw == "NSET"),
                    };
                    if r.is_err() {
                        // The set the card names still exists (empty), so what refers to it is not a second error.
                        let nodes = c.keyword == "NSET";
                        let param = if nodes { "NSET" } else { "ELSET" };
                        if let Some(name) = c.get(param) {
                            let table = if nodes { &mut self.m.nsets } else { &mut self.m.elsets };
                            add_to(table, name, Vec::new(), c.span);
                        }
                    }
                    keep!(r)
                }
                "SURFACE" => keep!(self.surface_card(c)),
                "MATERIAL" => {
                    let name = keep!(self.required(c, "NAME"));
                    let mut options = Vec::new();
                    while let Some(o) = cards.get(i + 1).filter(|o| is_material_option(&o.keyword)) {
                        options.push(o.clone());
                        i += 1;
                    }
                    let laws = semantic::materials::laws(deck, &options);
                    self.m.materials.insert(&name, Material { name: name.clone(), options, laws, span: c.span });
                }
                kw if kw.ends_with(" SECTION") && kw != "PRE-TENSION SECTION" => {
                    let elset = keep!(self.required(c, "ELSET"));
                    if !self.m.elsets.contains(&elset) {
                        keep!(Err(Error::invalid(
                            self.at_param(c, "ELSET"),
                            format!(
                                "*{kw}: element set `{elset}` is not defined (expected an *ELSET defined before it)"
                            ),
                        )));
                    }
                    self.m.sections.push(Section {
                        kind: kw.to_string(),
                        elset,
                        material: c.get("MATERIAL").map(str::to_string),
                        orientation: c.get("ORIENTATION").map(str::to_string),
                        card: c.clone(),
                        span: c.span,
                    });
                }
                "RIGID BODY" => keep!(self.rigid_body(c)),
                "AMPLITUDE" => keep!(self.amplitude(c)),
                "ORIENTATION" => {
                    let name = keep!(self.required(c, "NAME"));
                    let system = c.get("SYSTEM").map(canonical).unwrap_or_else(|| "RECTANGULAR".into());
                    self.m
                        .orientations
                        .insert(&name, Orientation { name: name.clone(), system, card: c.clone(), span: c.span });
                }
                "TRANSFORM" => {
                    let nset = keep!(self.required(c, "NSET"));
                    let kind = c.get("TYPE").map(canonical).unwrap_or_else(|| "R".into());
                    let data = keep!(self.numbers(c, Some(0)));
                    self.m.transforms.push(Transform { nset, kind, data, span: c.span });
                }
                "STEP" => {
                    let end = cards
                        .iter()
                        .skip(i + 1)
                        .position(|c| c.keyword == "END STEP")
                        .map(|k| i + 1 + k)
                        .unwrap_or(cards.len());
                    let body = cards.get(i + 1..end).unwrap_or(&[]);
                    let mut procedure = None;
                    let mut rest = Vec::new();
                    for b in body {
                        if procedure.is_none() && is_procedure(&b.keyword) {
                            procedure = Some(b.clone());
                        } else {
                            rest.push(b.clone());
                        }
                    }
                    self.m.steps.push(Step {
                        name: c.get("NAME").map(str::to_string),
                        params: c.params.clone(),
                        procedure,
                        cards: rest,
                        span: c.span,
                    });
                    i = end;
                }
                _ => {}
            }
            i += 1;
        }
        if let Err(e) = self.check_connectivity() {
            self.errors.push(e);
        }
    }

    fn required(&self, c: &Card, name: &str) -> Result<String> {
        match c.get(name) {
            Some(v) if !v.is_empty() => Ok(v.to_string()),
            _ => Err(Error::invalid(self.at_card(c), format!("*{} needs {name}= (missing or empty)", c.keyword))),
        }
    }

    fn node_card(&mut self, c: &Card) -> Result<()> {
        let cyl = c.get("SYSTEM").map(canonical).as_deref() == Some("C");
        let mut ids = Vec::with_capacity(c.data.len());
        for (li, l) in c.data.iter().enumerate() {
            let f0 = l.get(0).unwrap_or("");
            let id = parse_id(f0).ok_or_else(|| {
                Error::syntax(self.at_field(c, li, 0), format!("*NODE: `{f0}` is not a node number (positive integer)"))
            })?;
            let mut xyz = [0.0; 3];
            for (k, x) in xyz.iter_mut().enumerate() {
                let f = l.get(k + 1).unwrap_or("");
                *x = real(f).ok_or_else(|| {
                    Error::syntax(self.at_field(c, li, k + 1), format!("*NODE: `{f}` is not a real number"))
                })?;
            }
            if cyl {
                let (r, t) = (xyz[0], xyz[1].to_radians());
                xyz = [r * t.cos(), r * t.sin(), xyz[2]];
            }
            let node = Node { id, xyz, span: c.span };
            match self.m.node_index.get(id) {
                Some(k) => {
                    if let Some(n) = self.m.nodes.get_mut(k) {
                        *n = node;
                    }
                }
                None => {
                    self.m.node_index.insert(id, self.m.nodes.len());
                    self.m.nodes.push(node);
                }
            }
            ids.push(id);
        }
        if let Some(n) = c.get("NSET") {
            add_to(&mut self.m.nsets, n, ids, c.span);
        }
        Ok(())
    }

    fn element_card(&mut self, c: &Card) -> Result<()> {
        let Some(kind) = c.get("TYPE").map(|t| Arc::<str>::from(t.trim().to_ascii_uppercase())) else {
            return Err(Error::invalid(self.at_card(c), "*ELEMENT without TYPE= (expected e.g. TYPE=C3D8)"));
        };
        let elset = c.get("ELSET").map(Arc::<str>::from);
        let mut ids = Vec::with_capacity(c.data.len());
        let mut nums = Vec::new();
        for (li, l) in c.data.iter().enumerate() {
            nums.clear();
            for (k, f) in l.fields().enumerate() {
                if f.is_empty() && k > 0 {
                    continue;
                }
                // Node 0 is ccx's "no node" in network elements (inlet/outlet of a D element).
                if k > 0 && f == "0" {
                    nums.push(0);
                    continue;
                }
                nums.push(parse_id(f).ok_or_else(|| {
                    Error::syntax(self.at_field(c, li, k), format!("*ELEMENT: `{f}` is not a positive integer"))
                })?);
            }
            let Some((&id, nodes)) = nums.split_first() else { continue };
            let e = Element {
                id,
                kind: kind.clone(),
                nodes: nodes.to_vec(),
                elset: elset.clone(),
                span: c.span,
                line: l.line(),
            };
            match self.m.element_index.get(id) {
                Some(k) => {
                    if let Some(x) = self.m.elements.get_mut(k) {
                        *x = e;
                    }
                }
                None => {
                    self.m.element_index.insert(id, self.m.elements.len());
                    self.m.elements.push(e);
                }
            }
            ids.push(id);
        }
        if let Some(n) = &elset {
            add_to(&mut self.m.elsets, n, ids, c.span);
        }
        Ok(())
    }

    fn set_card(&mut self, c: &Card, nodes: bool) -> Result<()> {
        let what = if nodes { "NSET" } else { "ELSET" };
        let name = self.required(c, what)?;
        let mut ids: Vec<u64> = Vec::new();
        if nodes {
            if let Some(es) = c.get("ELSET") {
                let Some(set) = self.m.elsets.get(es) else {
                    return Err(Error::invalid(
                        self.at_param(c, "ELSET"),
                        format!("*NSET {name}: element set `{es}` is not defined"),
                    ));
                };
                for e in &set.ids {
                    if let Some(el) = self.element(*e) {
                        ids.extend_from_slice(&el.nodes);
                    }
                }
            }
        }
        if c.has("GENERATE") {
            for (li, l) in c.data.iter().enumerate() {
                let num = |k: usize| -> Result<Option<u64>> {
                    match l.get(k) {
                        None | Some("") => Ok(None),
                        Some(f) => parse_id(f).map(Some).ok_or_else(|| {
                            Error::syntax(
                                self.at_field(c, li, k),
                                format!("*{what} {name}, GENERATE: `{f}` is not a positive integer"),
                            )
                        }),
                    }
                };
                let (Some(a), Some(b)) = (num(0)?, num(1)?) else {
                    return Err(Error::syntax(
                        self.at_field(c, li, 0),
                        format!("*{what} {name}, GENERATE: expected `first, last[, increment]`"),
                    ));
                };
                let inc = num(2)?.unwrap_or(1);
                if b < a || inc == 0 || ((b - a) / inc) as usize >= MAX_SET.saturating_sub(ids.len()) {
                    return Err(Error::invalid(self.at_field(c, li, 0), format!("*{what} {name}, GENERATE: bad range {a}, {b}, {inc} (expected first <= last, increment >= 1, at most {MAX_SET} members)")));
                }
                ids.extend((a..=b).step_by(usize::try_from(inc).unwrap_or(usize::MAX)));
            }
        } else {
            for (li, l) in c.data.iter().enumerate() {
                for (k, f) in l.fields().enumerate() {
                    if f.is_empty() {
                        continue;
                    }
                    if let Some(id) = parse_id(f) {
                        ids.push(id);
                        continue;
                    }
                    // ABAQUS skips a 0 in set data (CAE writes them as padding); so do we.
                    if f.trim() == "0" {
                        continue;
                    }
                    let table = if nodes { &self.m.nsets } else { &self.m.elsets };
                    match table.get(f) {
                        Some(s) if ids.len() + s.ids.len() > MAX_SET => {
                            return Err(Error::invalid(
                                self.at_field(c, li, k),
                                format!("*{what} {name}: more than {MAX_SET} members"),
                            ));
                        }
                        Some(s) => ids.extend_from_slice(&s.ids),
                        None => {
                            // The other members still make the set (so what uses it is checked on them).
                            let kind = if nodes { "node" } else { "element" };
                            self.errors.push(Error::invalid(
                                self.at_field(c, li, k),
                                format!("*{what} {name}: `{f}` is neither a {kind} number nor a defined {kind} set"),
                            ));
                        }
                    }
                }
            }
        }
        let table = if nodes { &mut self.m.nsets } else { &mut self.m.elsets };
        // A set listed in itself doubles with every card; cap it rather than exhaust memory.
        let have = table.get(&name).map(|s| s.ids.len()).unwrap_or(0);
        if have + ids.len() > MAX_SET {
            return Err(Error::invalid(self.at_card(c), format!("*{what} {name}: more than {MAX_SET} members")));
        }
        add_to(table, &name, ids, c.span);
        Ok(())
    }

    fn element(&self, id: u64) -> Option<&Element> {
        self.m.element_index.get(id).and_then(|i| self.m.elements.get(i))
    }

    fn surface_card(&mut self, c: &Card) -> Result<()> {
        let name = self.required(c, "NAME")?;
        let kind = c.get("TYPE").map(canonical).unwrap_or_else(|| "ELEMENT".into());
        let combine = c.has("COMBINE");
        let mut entries = Vec::with_capacity(c.data.len());
        for (li, l) in c.data.iter().enumerate() {
            let target = l.get(0).unwrap_or("").to_string();
            let face = l.get(1).filter(|f| !f.is_empty()).map(str::to_string);
            if !combine && !target.is_empty() && parse_id(&target).is_none() {
                let ok = match kind.as_str() {
                    "ELEMENT" => self.m.elsets.contains(&target),
                    "NODE" => self.m.nsets.contains(&target),
                    _ => true,
                };
                if !ok {
                    let set = if kind == "NODE" { "node set" } else { "element set" };
                    return Err(Error::invalid(
                        self.at_field(c, li, 0),
                        format!("*SURFACE {name}: {set} `{target}` is not defined"),
                    ));
                }
            }
            entries.push(SurfaceEntry { target, face });
        }
        match self.m.surfaces.get_mut(&name) {
            Some(s) => s.entries.extend(entries),
            None => self.m.surfaces.insert(&name, Surface { name: name.clone(), kind, entries, span: c.span }),
        }
        Ok(())
    }

    fn rigid_body(&mut self, c: &Card) -> Result<()> {
        // ABAQUS requires REF NODE; ccx creates one when it is missing (its damper1 example).
        let ref_node = c.get("REF NODE").filter(|v| !v.is_empty()).map(str::to_string);
        for (p, v) in [("REF NODE", &ref_node), ("ROT NODE", &c.get("ROT NODE").map(str::to_string))] {
            let Some(v) = v else { continue };
            let ok = match parse_id(v) {
                Some(id) => self.m.node_index.contains(id),
                None => self.m.nsets.contains(v),
            };
            if !ok {
                return Err(Error::invalid(
                    self.at_param(c, p),
                    format!("*RIGID BODY: {p} `{v}` is not a defined node or node set"),
                ));
            }
        }
        for (p, nodes) in [("ELSET", false), ("NSET", true), ("PIN NSET", true), ("TIE NSET", true)] {
            if let Some(v) = c.get(p) {
                let ok = if nodes { self.m.nsets.contains(v) } else { self.m.elsets.contains(v) };
                if !ok {
                    let kind = if nodes { "node set" } else { "element set" };
                    return Err(Error::invalid(
                        self.at_param(c, p),
                        format!("*RIGID BODY: {p} `{v}` is not a defined {kind}"),
                    ));
                }
            }
        }
        let opt = |p: &str| c.get(p).map(str::to_string);
        self.m.rigid_bodies.push(RigidBody {
            ref_node,
            elset: opt("ELSET"),
            nset: opt("NSET"),
            pin_nset: opt("PIN NSET"),
            tie_nset: opt("TIE NSET"),
            params: c.params.clone(),
            span: c.span,
        });
        Ok(())
    }

    fn numbers(&self, c: &Card, only_line: Option<usize>) -> Result<Vec<f64>> {
        let mut v = Vec::new();
        for (li, l) in c.data.iter().enumerate() {
            if only_line.is_some_and(|o| o != li) {
                continue;
            }
            for (k, f) in l.fields().enumerate() {
                if f.is_empty() {
                    continue;
                }
                v.push(real(f).ok_or_else(|| {
                    Error::syntax(self.at_field(c, li, k), format!("*{}: `{f}` is not a real number", c.keyword))
                })?);
            }
        }
        Ok(v)
    }

    fn amplitude(&mut self, c: &Card) -> Result<()> {
        let name = self.required(c, "NAME")?;
        let definition = c.get("DEFINITION").map(canonical).unwrap_or_else(|| "TABULAR".into());
        let values = self.numbers(c, None)?;
        let mut pairs = Vec::new();
        if definition == "TABULAR" || definition == "SMOOTH STEP" {
            if values.len() % 2 != 0 {
                return Err(Error::invalid(
                    self.at_card(c),
                    format!("*AMPLITUDE {name}: {} values, expected time/value pairs", values.len()),
                ));
            }
            pairs = values.chunks_exact(2).map(|p| (p[0], p[1])).collect();
        }
        let time = c.get("TIME").map(canonical);
        self.m
            .amplitudes
            .insert(&name, Amplitude { name: name.clone(), definition, time, pairs, values, span: c.span });
        Ok(())
    }

    fn check_connectivity(&self) -> Result<()> {
        for e in &self.m.elements {
            if let Some(n) = e.nodes.iter().find(|&&n| n != 0 && !self.m.node_index.contains(n)) {
                let mut at = self.deck.location(e.span);
                if e.line > 0 {
                    at.line = e.line as usize;
                    at.column = 0;
                }
                return Err(Error::invalid(
                    at,
                    format!("*ELEMENT: element {} refers to node {n}, which is not defined", e.id),
                ));
            }
        }
        Ok(())
    }
}

fn add_to(table: &mut Table<Set>, name: &str, ids: Vec<u64>, span: Span) {
    match table.get_mut(name) {
        Some(s) => s.ids.extend(ids),
        None => table.insert(name, Set { name: name.to_string(), ids, span }),
    }
}

fn parse_id(f: &str) -> Option<u64> {
    let f = f.strip_prefix('+').unwrap_or(f);
    f.parse::<u64>().ok().filter(|&n| n > 0)
}

/// Data lines as a flat list of reals, for callers that read numeric tables.
pub fn reals(data: &Data) -> Option<Vec<f64>> {
    data.iter().flat_map(|l| l.fields().filter(|f| !f.is_empty()).map(real).collect::<Vec<_>>()).collect()
}
