//! Flattening parts, instances and the assembly into one flat list of cards.
//!
//! Every `*INSTANCE` of a part gets a copy of the part's cards, with:
//! - set and surface names prefixed by the instance name (`Disc-1` + `TOP` → `Disc-1_TOP` in
//!   [`Deck::flattened`], `Disc-1.TOP` in the resolved view), so the ABAQUS reference
//!   `Disc-1.TOP` at assembly level is rewritten to the same name;
//! - node and element numbers offset when they would collide with numbers already used
//!   (the first instance of a part keeps its numbers; a later one is shifted past the largest
//!   number in use);
//! - node coordinates moved by the instance translation, then rotated by its rotation
//!   (ABAQUS applies the translation first).
//!
//! Limits: `*ORIENTATION`, `*DISTRIBUTION` and `*DISTRIBUTION TABLE` cards of a part keep their
//! names and are emitted once (for the first instance) and are not rotated with the instance;
//! `SYSTEM=C|S` node coordinates are moved as if they were Cartesian.

use super::model::{canonical, Card, Data, Deck};
use super::parse::real;
use crate::error::{Error, Result};
use std::collections::{HashMap, HashSet};

impl Deck {
    /// The deck without parts, instances or assembly: instance-prefixed names `INSTANCE_SET`,
    /// offset numbers where instances would collide, instance placement applied to nodes.
    pub fn flattened(&self) -> Result<Deck> {
        flatten(self, "_")
    }
}

/// Parameters whose value names a set or surface (scoped by instance when inside a part).
const SET_PARAMS: &[&str] = &[
    "ELSET",
    "NSET",
    "SURFACE",
    "PIN NSET",
    "TIE NSET",
    "SLAVE",
    "MASTER",
    "MAIN",
    "SECONDARY",
    "REF NODE",
    "ROT NODE",
    "NODE SET",
    "ELEMENT SET",
    "NAME",
];

/// Keywords whose `NAME=` is a set or surface name (other `NAME=`s are global: materials, steps…).
const NAMED_SETS: &[&str] = &["NSET", "ELSET", "SURFACE"];

/// Part cards that live in a global namespace and are emitted once.
const GLOBAL_ONCE: &[&str] = &["ORIENTATION", "DISTRIBUTION", "DISTRIBUTION TABLE"];

struct Instance<'a> {
    name: String,
    part: &'a [Card],
    inner: &'a [Card],
    translate: [f64; 3],
    rotate: Option<Rotation>,
    node_off: i64,
    elem_off: i64,
}

/// Rotation about the axis through `a` along `b - a` by `angle` degrees, as a matrix.
#[derive(Clone, Copy)]
struct Rotation {
    a: [f64; 3],
    m: [[f64; 3]; 3],
}

impl Rotation {
    fn new(a: [f64; 3], b: [f64; 3], deg: f64) -> Option<Self> {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if n.is_nan() || n <= 0.0 || !deg.is_finite() {
            return None;
        }
        let (x, y, z) = (d[0] / n, d[1] / n, d[2] / n);
        let t = deg.to_radians();
        let (s, c) = t.sin_cos();
        let k = 1.0 - c;
        let m = [
            [c + x * x * k, x * y * k - z * s, x * z * k + y * s],
            [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
            [z * x * k - y * s, z * y * k + x * s, c + z * z * k],
        ];
        Some(Rotation { a, m })
    }
    fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let v = [p[0] - self.a[0], p[1] - self.a[1], p[2] - self.a[2]];
        let m = &self.m;
        [
            self.a[0] + m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            self.a[1] + m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            self.a[2] + m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }
}

fn err(deck: &Deck, card: &Card, param: &str, msg: String) -> Error {
    let mut at = deck.location(card.span);
    if let Some((l, c)) = card.param_position(param) {
        at.line = l as usize;
        at.column = c as usize;
    }
    Error::invalid(at, msg)
}

fn upper(s: &str) -> String {
    s.to_ascii_uppercase()
}

/// Flatten with `sep` between instance and set names.
pub(crate) fn flatten(deck: &Deck, sep: &str) -> Result<Deck> {
    let cards = &deck.cards;
    // Parts by upper-case name.
    let mut parts: HashMap<String, &[Card]> = HashMap::new();
    let mut i = 0;
    while i < cards.len() {
        if cards[i].keyword == "PART" {
            let name = cards[i].get("NAME").map(upper).unwrap_or_default();
            let end = find_end(cards, i, "END PART");
            parts.insert(name, cards.get(i + 1..end).unwrap_or(&[]));
            i = end + 1;
        } else {
            i += 1;
        }
    }
    // Numbers used outside parts: those never move.
    let mut used_nodes: HashSet<i64> = HashSet::new();
    let mut used_elems: HashSet<i64> = HashSet::new();
    let mut in_part = false;
    for c in cards {
        match c.keyword.as_str() {
            "PART" => in_part = true,
            "END PART" => in_part = false,
            "NODE" if !in_part => used_nodes.extend(first_ints(&c.data)),
            "ELEMENT" if !in_part => used_elems.extend(first_ints(&c.data)),
            _ => {}
        }
    }
    // Instances in input order.
    let mut instances: Vec<Instance> = Vec::new();
    let mut i = 0;
    while i < cards.len() {
        let c = &cards[i];
        if c.keyword == "PART" {
            i = find_end(cards, i, "END PART") + 1;
            continue;
        }
        if c.keyword == "INSTANCE" {
            let end = find_end(cards, i, "END INSTANCE");
            let name = c.get("NAME").unwrap_or("").to_string();
            if name.is_empty() {
                return Err(err(
                    deck,
                    c,
                    "NAME",
                    "*INSTANCE without NAME= (expected *INSTANCE, NAME=i, PART=p)".into(),
                ));
            }
            let Some(pname) = c.get("PART") else {
                return Err(err(deck, c, "NAME", format!("*INSTANCE {name}: no PART= (expected the part it copies)")));
            };
            let Some(part) = parts.get(&upper(pname)).copied() else {
                return Err(err(deck, c, "PART", format!("*INSTANCE {name}: part `{pname}` is not defined")));
            };
            let (translate, rotate) = placement(deck, c)?;
            let inner = cards.get(i + 1..end).unwrap_or(&[]);
            let mut inst = Instance { name, part, inner, translate, rotate, node_off: 0, elem_off: 0 };
            inst.node_off = offset_for(&mut used_nodes, part.iter().chain(inner).filter(|c| c.keyword == "NODE"));
            inst.elem_off = offset_for(&mut used_elems, part.iter().chain(inner).filter(|c| c.keyword == "ELEMENT"));
            instances.push(inst);
            i = end + 1;
            continue;
        }
        i += 1;
    }
    let by_name: HashMap<String, usize> = instances.iter().enumerate().map(|(k, x)| (upper(&x.name), k)).collect();
    let scope = Scope { sep, by_name: &by_name, instances: &instances };

    let mut out = Deck {
        cards: Vec::with_capacity(cards.len()),
        files: deck.files.clone(),
        respaced: deck.respaced.clone(),
        includes: deck.includes.clone(),
    };
    let mut emitted_global: HashSet<(String, String)> = HashSet::new();
    let mut next_inst = 0usize;
    let mut i = 0;
    while i < cards.len() {
        let c = &cards[i];
        match c.keyword.as_str() {
            "PART" => {
                i = find_end(cards, i, "END PART") + 1;
                continue;
            }
            "INSTANCE" => {
                let end = find_end(cards, i, "END INSTANCE");
                if let Some(inst) = instances.get(next_inst) {
                    for pc in inst.part.iter().chain(inst.inner) {
                        if GLOBAL_ONCE.contains(&pc.keyword.as_str()) {
                            let key = (pc.keyword.clone(), pc.get("NAME").map(upper).unwrap_or_default());
                            if !emitted_global.insert(key) {
                                continue;
                            }
                            out.cards.push(pc.clone());
                            continue;
                        }
                        out.cards.push(scope.part_card(inst, pc));
                    }
                }
                next_inst += 1;
                i = end + 1;
                continue;
            }
            "ASSEMBLY" | "END ASSEMBLY" | "END INSTANCE" | "END PART" => {}
            _ => out.cards.push(scope.global_card(deck, c)?),
        }
        i += 1;
    }
    Ok(out)
}

fn find_end(cards: &[Card], start: usize, end_kw: &str) -> usize {
    cards.iter().skip(start + 1).position(|c| c.keyword == end_kw).map(|k| start + 1 + k).unwrap_or(cards.len())
}

fn first_ints(d: &Data) -> impl Iterator<Item = i64> + '_ {
    d.iter().filter_map(|l| l.get(0).and_then(|f| f.parse::<i64>().ok()))
}

/// Offset that keeps the numbers of `cards` clear of `used` (0 when they already are).
fn offset_for<'a>(used: &mut HashSet<i64>, cards: impl Iterator<Item = &'a Card> + Clone) -> i64 {
    let ids: Vec<i64> = cards.flat_map(|c| first_ints(&c.data)).collect();
    let collide = ids.iter().any(|i| used.contains(i));
    let off = if collide { used.iter().copied().max().unwrap_or(0).max(0) } else { 0 };
    used.extend(ids.iter().map(|i| i.saturating_add(off)));
    off
}

fn placement(deck: &Deck, c: &Card) -> Result<([f64; 3], Option<Rotation>)> {
    let mut t = [0.0; 3];
    let mut rot = None;
    let num = |line: &super::model::DataLine, k: usize| -> Result<f64> {
        let f = line.get(k).unwrap_or("");
        real(f).ok_or_else(|| {
            let mut at = deck.location(c.span);
            at.line = line.line() as usize;
            at.column = 0;
            Error::syntax(at, format!("*INSTANCE: `{f}` is not a real number"))
        })
    };
    if let Some(l) = c.data.get(0) {
        for (k, v) in t.iter_mut().enumerate() {
            *v = num(&l, k)?;
        }
    }
    if let Some(l) = c.data.get(1) {
        let mut v = [0.0; 7];
        for (k, x) in v.iter_mut().enumerate() {
            *x = num(&l, k)?;
        }
        rot = Rotation::new([v[0], v[1], v[2]], [v[3], v[4], v[5]], v[6]);
    }
    Ok((t, rot))
}

struct Scope<'a> {
    sep: &'a str,
    by_name: &'a HashMap<String, usize>,
    instances: &'a [Instance<'a>],
}

impl Scope<'_> {
    fn local(&self, inst: &Instance, name: &str) -> String {
        format!("{}{}{}", inst.name, self.sep, name)
    }

    /// Rewrite an assembly-level reference `Inst.Name` to the flat name.
    fn global_name(&self, v: &str) -> String {
        if let Some((a, b)) = v.split_once('.') {
            if let Some(&k) = self.by_name.get(&upper(a)) {
                if let Some(inst) = self.instances.get(k) {
                    return self.local(inst, b);
                }
            }
        }
        v.to_string()
    }

    fn part_card(&self, inst: &Instance, c: &Card) -> Card {
        let kw = c.keyword.as_str();
        let mut out = Card {
            keyword: c.keyword.clone(),
            params: Vec::with_capacity(c.params.len()),
            data: Data::default(),
            span: c.span,
        };
        for p in &c.params {
            let mut p = p.clone();
            let set_param = SET_PARAMS.contains(&p.name.as_str()) && (p.name != "NAME" || NAMED_SETS.contains(&kw));
            if let (true, Some(v)) = (set_param, p.value.as_ref()) {
                p.value = Some(match v.parse::<i64>() {
                    Ok(n) if p.name.ends_with("NODE") => (n + inst.node_off).to_string(),
                    Ok(n) => n.to_string(),
                    Err(_) => self.local(inst, v),
                });
            }
            out.params.push(p);
        }
        let node_kind = c.get("TYPE").map(canonical).as_deref() == Some("NODE");
        out.data = match kw {
            "NODE" => self.nodes(inst, &c.data),
            "ELEMENT" => {
                map_data(&c.data, |k, f| Some(offset_int(f, if k == 0 { inst.elem_off } else { inst.node_off })))
            }
            "NSET" | "ELSET" | "SURFACE" => {
                let off = if kw == "NSET" || (kw == "SURFACE" && node_kind) { inst.node_off } else { inst.elem_off };
                let (generate, surface) = (c.has("GENERATE"), kw == "SURFACE");
                map_data(&c.data, |k, f| Some(self.member(inst, off, generate, surface, k, f)))
            }
            _ => c.data.clone(),
        };
        out
    }

    fn nodes(&self, inst: &Instance, d: &Data) -> Data {
        let moved = inst.translate != [0.0; 3] || inst.rotate.is_some();
        if !moved && inst.node_off == 0 {
            return d.clone();
        }
        let mut out = Data::default();
        out.reserve(d.len(), d.field_count(), d.text_len() + d.len() * 8);
        for l in d.iter() {
            out.start_line(l.line());
            out.push_field(&offset_int(l.get(0).unwrap_or(""), inst.node_off));
            let coords: Option<Vec<f64>> = (1..4).map(|k| real(l.get(k).unwrap_or(""))).collect();
            match (moved, coords) {
                (true, Some(c)) if moved_point(inst, &c).iter().all(|x| x.is_finite()) => {
                    let p = moved_point(inst, &c);
                    for x in p.iter() {
                        out.push_field(&format!("{x:?}"));
                    }
                    for f in l.fields().skip(4) {
                        out.push_field(f);
                    }
                }
                _ => {
                    for f in l.fields().skip(1) {
                        out.push_field(f);
                    }
                }
            }
        }
        out
    }

    fn global_card(&self, deck: &Deck, c: &Card) -> Result<Card> {
        let scoped = match c.get("INSTANCE") {
            Some(v) => match self.by_name.get(&upper(v)).and_then(|&k| self.instances.get(k)) {
                Some(inst) => Some(inst),
                None => return Err(err(deck, c, "INSTANCE", format!("*{}: instance `{v}` is not defined", c.keyword))),
            },
            None => None,
        };
        let kw = c.keyword.as_str();
        let mut out = Card {
            keyword: c.keyword.clone(),
            params: Vec::with_capacity(c.params.len()),
            data: Data::default(),
            span: c.span,
        };
        for p in &c.params {
            if p.name == "INSTANCE" {
                continue;
            }
            let mut p = p.clone();
            let set_param = SET_PARAMS.contains(&p.name.as_str()) && (p.name != "NAME" || NAMED_SETS.contains(&kw));
            if let (true, Some(v)) = (set_param && p.name != "NAME", p.value.as_ref()) {
                p.value = Some(self.global_name(v));
            }
            out.params.push(p);
        }
        let Some(inst) = scoped else {
            // Data fields may name `Inst.Set` (boundary conditions, loads, set lists).
            let has_ref = c.data.iter().any(|l| l.fields().any(|f| f.contains('.') && self.global_name(f) != f));
            out.data = if has_ref { map_data(&c.data, |_, f| Some(self.global_name(f))) } else { c.data.clone() };
            return Ok(out);
        };
        let node_kind = kw == "NSET" || c.get("TYPE").map(canonical).as_deref() == Some("NODE");
        let off = if node_kind { inst.node_off } else { inst.elem_off };
        let (generate, surface) = (c.has("GENERATE"), kw == "SURFACE");
        out.data = map_data(&c.data, |k, f| Some(self.member(inst, off, generate, surface, k, f)));
        Ok(out)
    }

    /// Field `k` of a set or surface data line of instance `inst`: numbers shifted by `off`
    /// (`GENERATE` shifts first and last only), names made instance-local, surface face labels
    /// kept.
    fn member(&self, inst: &Instance, off: i64, generate: bool, surface: bool, k: usize, f: &str) -> String {
        if generate {
            if k < 2 {
                offset_int(f, off)
            } else {
                f.to_string()
            }
        } else if (surface && k > 0) || f.is_empty() {
            f.to_string()
        } else if f.parse::<i64>().is_ok() {
            offset_int(f, off)
        } else {
            self.local(inst, f)
        }
    }
}

fn moved_point(inst: &Instance, c: &[f64]) -> [f64; 3] {
    let g = |k: usize| c.get(k).copied().unwrap_or(0.0);
    let mut p = [g(0) + inst.translate[0], g(1) + inst.translate[1], g(2) + inst.translate[2]];
    if let Some(r) = &inst.rotate {
        p = r.apply(p);
    }
    p
}

fn offset_int(f: &str, off: i64) -> String {
    if off == 0 {
        return f.to_string();
    }
    match f.parse::<i64>() {
        Ok(n) => n.saturating_add(off).to_string(),
        Err(_) => f.to_string(),
    }
}

fn map_data(d: &Data, mut f: impl FnMut(usize, &str) -> Option<String>) -> Data {
    let mut out = Data::default();
    for l in d.iter() {
        out.start_line(l.line());
        for (k, x) in l.fields().enumerate() {
            match f(k, x) {
                Some(s) => out.push_field(&s),
                None => out.push_field(x),
            }
        }
    }
    out
}
