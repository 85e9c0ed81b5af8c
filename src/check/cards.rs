//! Card-level rules: missing includes, unknown keywords, undefined and duplicate names,
//! element connectivity and node counts. They need no resolved model, so they report every
//! problem of a deck that does not resolve, not just the first one.

use super::{Ctx, Severity};
use crate::inp::ids::IdSet;
use crate::inp::keywords::is_known;
use crate::inp::{Card, DataLine, Dialect};
use std::collections::{HashMap, HashSet};

/// Nodes per element type, for the types the checker knows (`None`: not checked).
pub fn node_count(kind: &str) -> Option<&'static [usize]> {
    let k = kind.trim_end_matches(['H', 'R', 'I', 'T', 'M']);
    let base = match kind {
        "C3D8" | "C3D8R" | "C3D8I" | "C3D8H" | "C3D8RH" | "C3D8IH" | "C3D8T" | "C3D8RT" | "SC8R" => 8,
        "C3D20" | "C3D20R" | "C3D20H" | "C3D20RH" | "C3D20T" | "C3D20RT" => 20,
        "C3D4" | "C3D4H" | "C3D4T" => 4,
        "C3D10" | "C3D10H" | "C3D10M" | "C3D10MH" | "C3D10T" => 10,
        "C3D6" | "C3D6H" | "C3D6T" | "SC6R" => 6,
        "C3D15" | "C3D15H" => 15,
        "S3" | "S3R" | "M3D3" | "R3D3" | "SFM3D3" | "STRI3" | "CPE3" | "CPS3" | "CAX3" => 3,
        "S4" | "S4R" | "M3D4" | "M3D4R" | "R3D4" | "SFM3D4" | "SFM3D4R" | "CPE4" | "CPS4" | "CAX4" | "CPE4R"
        | "CPS4R" | "CAX4R" => 4,
        "S6" | "M3D6" | "STRI65" | "CPE6" | "CPS6" | "CAX6" | "SFM3D6" => 6,
        "S8R" | "S8" | "M3D8" | "M3D8R" | "CPE8" | "CPS8" | "CAX8" | "CPE8R" | "CPS8R" | "CAX8R" | "SFM3D8" => 8,
        "B31" | "B21" | "T3D2" | "T2D2" | "SPRINGA" | "DASHPOTA" | "GAPUNI" | "CONN3D2" | "B31H" => 2,
        "B32" | "B22" | "T3D3" | "B32R" => 3,
        "MASS" | "ROTARYI" | "SPRING1" | "DASHPOT1" => 1,
        "SPRING2" | "DASHPOT2" => 2,
        _ => {
            let _ = k;
            return None;
        }
    };
    Some(match base {
        1 => &[1],
        2 => &[2],
        3 => &[3],
        4 => &[4],
        6 => &[6],
        8 => &[8],
        10 => &[10],
        15 => &[15],
        _ => &[20],
    })
}

fn parse_id(f: &str) -> Option<u64> {
    f.strip_prefix('+').unwrap_or(f).parse::<u64>().ok().filter(|&n| n > 0)
}

/// Names and numbers the deck defines, gathered in a first pass (ABAQUS does not require a
/// definition to come before its use in model data, so the check is order-independent).
#[derive(Default)]
struct Defs {
    nsets: HashSet<String>,
    elsets: HashSet<String>,
    surfaces: HashSet<String>,
    materials: HashSet<String>,
    amplitudes: HashSet<String>,
    orientations: HashSet<String>,
    interactions: HashSet<String>,
    distributions: HashSet<String>,
    other: HashSet<String>,
    nodes: IdSet,
    elements: IdSet,
}

/// Run the card-level rules.
pub fn run(ctx: &mut Ctx<'_>) {
    let deck = ctx.deck;
    let mut defs = Defs::default();
    let mut first_def: HashMap<(&'static str, String), usize> = HashMap::new();
    if ctx.dialect == Dialect::Abaqus {
        for (span, written) in &deck.respaced {
            let spaced = crate::inp::keywords::respace(written).unwrap_or_default();
            ctx.push(
                "KD-W081",
                Severity::Warning,
                deck.location(*span),
                format!("*{written}: read as *{spaced} (CalculiX strips blanks from keyword lines); ABAQUS spells multi-word keywords with single blanks: write *{spaced}"),
            );
        }
    }
    for (ci, c) in deck.cards.iter().enumerate() {
        let up = |s: &str| s.to_ascii_uppercase();
        if (c.is("NSET") || c.is("ELSET")) && !c.has("GENERATE") {
            let zero =
                c.data.iter().enumerate().find_map(|(li, l)| l.fields().position(|f| f.trim() == "0").map(|k| (li, k)));
            if let Some((li, k)) = zero {
                ctx.push(
                    "KD-I082",
                    Severity::Info,
                    ctx.at_field(c, li, k),
                    format!(
                        "*{}: `0` in the set's data is no node or element; ABAQUS skips it, and so does the checker",
                        c.keyword
                    ),
                );
            }
        }
        match c.keyword.as_str() {
            "INCLUDE" => {
                let f = c.get("INPUT").unwrap_or("");
                ctx.push(
                    "KD-E002",
                    Severity::Error,
                    ctx.at_param(c, "INPUT"),
                    format!("*INCLUDE: file `{f}` was not found (relative paths start at the including file's folder); nothing of it was checked"),
                );
            }
            "NODE" => {
                if let Some(n) = c.get("NSET") {
                    defs.nsets.insert(up(n));
                }
                let mut dups = 0usize;
                let mut first = None;
                for (li, l) in c.data.iter().enumerate() {
                    if let Some(id) = l.get(0).and_then(parse_id) {
                        if !defs.nodes.insert(id) {
                            dups += 1;
                            first.get_or_insert((li, id));
                        }
                    }
                }
                if let Some((li, id)) = first {
                    ctx.push("KD-W018", Severity::Warning, ctx.at_field(c, li, 0), format!("*NODE: node {id} is defined again ({dups} redefinition(s) on this card); the last coordinates win — renumber if these are different nodes"));
                }
            }
            "ELEMENT" => {
                if let Some(n) = c.get("ELSET") {
                    defs.elsets.insert(up(n));
                }
                let mut first = None;
                let mut dups = 0usize;
                for (li, l) in c.data.iter().enumerate() {
                    if let Some(id) = l.get(0).and_then(parse_id) {
                        if !defs.elements.insert(id) {
                            dups += 1;
                            first.get_or_insert((li, id));
                        }
                    }
                }
                if let Some((li, id)) = first {
                    ctx.push("KD-E019", Severity::Error, ctx.at_field(c, li, 0), format!("*ELEMENT: element {id} is already defined ({dups} duplicate number(s) on this card); give every element its own number"));
                }
            }
            "NSET" => {
                if let Some(n) = c.get("NSET") {
                    defs.nsets.insert(up(n));
                }
            }
            "ELSET" => {
                if let Some(n) = c.get("ELSET") {
                    defs.elsets.insert(up(n));
                }
            }
            kw @ ("SURFACE"
            | "MATERIAL"
            | "AMPLITUDE"
            | "ORIENTATION"
            | "SURFACE INTERACTION"
            | "DISTRIBUTION"
            | "PART"
            | "INSTANCE") => {
                let Some(n) = c.get("NAME").filter(|n| !n.is_empty()) else {
                    ctx.push(
                        "KD-E017",
                        Severity::Error,
                        ctx.at_card(c),
                        format!("*{kw} needs NAME= (missing or empty)"),
                    );
                    continue;
                };
                let key: &'static str = match kw {
                    "SURFACE" => "surface",
                    "MATERIAL" => "material",
                    "AMPLITUDE" => "amplitude",
                    "ORIENTATION" => "orientation",
                    "SURFACE INTERACTION" => "surface interaction",
                    "DISTRIBUTION" => "distribution",
                    "PART" => "part",
                    _ => "instance",
                };
                let table = match kw {
                    "SURFACE" => &mut defs.surfaces,
                    "MATERIAL" => &mut defs.materials,
                    "AMPLITUDE" => &mut defs.amplitudes,
                    "ORIENTATION" => &mut defs.orientations,
                    "SURFACE INTERACTION" => &mut defs.interactions,
                    "DISTRIBUTION" => &mut defs.distributions,
                    _ => &mut defs.other,
                };
                table.insert(up(n));
                match first_def.get(&(key, up(n))) {
                    Some(&prev) => {
                        let p = deck.cards.get(prev).map(|p| ctx.at_card(p)).unwrap_or_default();
                        ctx.push(
                            "KD-E016",
                            Severity::Error,
                            ctx.at_param(c, "NAME"),
                            format!("{key} `{n}` is defined twice (first at {p}); rename one of them"),
                        );
                    }
                    None => {
                        first_def.insert((key, up(n)), ci);
                    }
                }
            }
            _ => {}
        }
        if !is_known(&c.keyword) {
            ctx.push(
                "KD-I080",
                Severity::Info,
                ctx.at_card(c),
                format!("*{}: keyword not known to the checker; it was not checked", c.keyword),
            );
        }
    }
    // Distributions may stand in for orientations and section constants (ABAQUS/CAE decks).
    let dist = defs.distributions.clone();
    defs.orientations.extend(dist);
    references(ctx, &defs);
    elements(ctx, &defs);
    transforms_once(ctx);
}

fn check_name(ctx: &mut Ctx<'_>, c: &Card, param: &str, table: &HashSet<String>, what: &str, code: &'static str) {
    if let Some(v) = c.get(param) {
        if !v.is_empty() && !table.contains(&v.to_ascii_uppercase()) {
            ctx.push(
                code,
                Severity::Error,
                ctx.at_param(c, param),
                format!("*{}: {param}={v} names no defined {what}; define it or correct the name", c.keyword),
            );
        }
    }
}

/// A node number or node set name in a data field.
fn check_node_ref(ctx: &mut Ctx<'_>, c: &Card, li: usize, fi: usize, f: &str, defs: &Defs) {
    if f.is_empty() {
        return;
    }
    match f.parse::<i64>() {
        Ok(n) => {
            if n <= 0 || !defs.nodes.contains(n as u64) {
                ctx.push(
                    "KD-E020",
                    Severity::Error,
                    ctx.at_field(c, li, fi),
                    format!("*{}: node {f} is not defined; define it with *NODE or correct the number", c.keyword),
                );
            }
        }
        Err(_) => {
            if !defs.nsets.contains(&f.to_ascii_uppercase()) {
                ctx.push(
                    "KD-E010",
                    Severity::Error,
                    ctx.at_field(c, li, fi),
                    format!("*{}: node set `{f}` is not defined; define it with *NSET or correct the name", c.keyword),
                );
            }
        }
    }
}

fn references(ctx: &mut Ctx<'_>, defs: &Defs) {
    let deck = ctx.deck;
    for c in &deck.cards {
        let kw = c.keyword.as_str();
        if kw.ends_with(" SECTION") {
            check_name(ctx, c, "ELSET", &defs.elsets, "element set", "KD-E011");
            check_name(ctx, c, "MATERIAL", &defs.materials, "material", "KD-E013");
            check_name(ctx, c, "ORIENTATION", &defs.orientations, "orientation", "KD-E015");
        }
        match kw {
            "RIGID BODY" => {
                check_name(ctx, c, "ELSET", &defs.elsets, "element set", "KD-E011");
                for p in ["NSET", "PIN NSET", "TIE NSET"] {
                    check_name(ctx, c, p, &defs.nsets, "node set", "KD-E010");
                }
                for p in ["REF NODE", "ROT NODE"] {
                    if let Some(v) = c.get(p).filter(|v| !v.is_empty()) {
                        let ok = match parse_id(v) {
                            Some(id) => defs.nodes.contains(id),
                            None => defs.nsets.contains(&v.to_ascii_uppercase()),
                        };
                        if !ok {
                            ctx.push("KD-E031", Severity::Error, ctx.at_param(c, p), format!("*RIGID BODY: {p}={v} is not a defined node or node set; the body has no reference node to drive"));
                        }
                    }
                }
            }
            "NSET" => {
                check_name(ctx, c, "ELSET", &defs.elsets, "element set", "KD-E011");
                if !c.has("GENERATE") {
                    set_members(ctx, c, &defs.nsets, "node set", "KD-E010");
                }
            }
            "ELSET" if !c.has("GENERATE") => set_members(ctx, c, &defs.elsets, "element set", "KD-E011"),
            "SURFACE" if !c.has("COMBINE") => {
                let node = c.get("TYPE").map(|t| t.eq_ignore_ascii_case("NODE")).unwrap_or(false);
                for (li, l) in c.data.iter().enumerate() {
                    let f = l.get(0).unwrap_or("");
                    if f.is_empty() || parse_id(f).is_some() {
                        continue;
                    }
                    let (table, what, code) = if node {
                        (&defs.nsets, "node set", "KD-E010")
                    } else {
                        (&defs.elsets, "element set", "KD-E011")
                    };
                    if !table.contains(&f.to_ascii_uppercase()) {
                        ctx.push(
                            code,
                            Severity::Error,
                            ctx.at_field(c, li, 0),
                            format!("*SURFACE {}: {what} `{f}` is not defined", c.get("NAME").unwrap_or("")),
                        );
                    }
                }
            }
            "BOUNDARY" | "CLOAD" => {
                check_name(ctx, c, "AMPLITUDE", &defs.amplitudes, "amplitude", "KD-E014");
                if c.get("TYPE").is_none() || kw == "CLOAD" {
                    for (li, l) in c.data.iter().enumerate() {
                        check_node_ref(ctx, c, li, 0, l.get(0).unwrap_or(""), defs);
                    }
                }
            }
            "DLOAD" | "TEMPERATURE" | "DFLUX" | "CFLUX" | "FILM" => {
                check_name(ctx, c, "AMPLITUDE", &defs.amplitudes, "amplitude", "KD-E014");
            }
            "DSLOAD" => {
                check_name(ctx, c, "AMPLITUDE", &defs.amplitudes, "amplitude", "KD-E014");
                for (li, l) in c.data.iter().enumerate() {
                    surface_ref(ctx, c, li, 0, &l, defs);
                }
            }
            "TRANSFORM" | "NODE PRINT" | "NODE OUTPUT" | "NODE FILE" => {
                check_name(ctx, c, "NSET", &defs.nsets, "node set", "KD-E010");
            }
            "EL PRINT" | "ELEMENT OUTPUT" | "EL FILE" => {
                check_name(ctx, c, "ELSET", &defs.elsets, "element set", "KD-E011");
            }
            "FLUID CAVITY" | "COUPLING" => {
                check_name(ctx, c, "SURFACE", &defs.surfaces, "surface", "KD-E012");
                if let Some(v) = c.get("REF NODE").filter(|v| !v.is_empty()) {
                    let ok = match parse_id(v) {
                        Some(id) => defs.nodes.contains(id),
                        None => defs.nsets.contains(&v.to_ascii_uppercase()),
                    };
                    if !ok {
                        ctx.push(
                            "KD-E010",
                            Severity::Error,
                            ctx.at_param(c, "REF NODE"),
                            format!("*{kw}: REF NODE={v} is not a defined node or node set"),
                        );
                    }
                }
            }
            "CONTACT PAIR" => {
                check_name(ctx, c, "INTERACTION", &defs.interactions, "surface interaction", "KD-E009");
                for (li, l) in c.data.iter().enumerate() {
                    for fi in 0..l.len().min(2) {
                        surface_ref(ctx, c, li, fi, &l, defs);
                    }
                }
            }
            "TIE" => {
                for (li, l) in c.data.iter().enumerate() {
                    for fi in 0..l.len().min(2) {
                        surface_ref(ctx, c, li, fi, &l, defs);
                    }
                }
            }
            _ => {}
        }
    }
}

fn surface_ref(ctx: &mut Ctx<'_>, c: &Card, li: usize, fi: usize, l: &DataLine<'_>, defs: &Defs) {
    let f = l.get(fi).unwrap_or("");
    // A node set or element set may stand where a surface is expected (ccx node-to-surface).
    if f.is_empty() || parse_id(f).is_some() {
        return;
    }
    let u = f.to_ascii_uppercase();
    if !defs.surfaces.contains(&u) && !defs.nsets.contains(&u) && !defs.elsets.contains(&u) {
        ctx.push(
            "KD-E012",
            Severity::Error,
            ctx.at_field(c, li, fi),
            format!("*{}: surface `{f}` is not defined; define it with *SURFACE, NAME={f}", c.keyword),
        );
    }
}

fn set_members(ctx: &mut Ctx<'_>, c: &Card, table: &HashSet<String>, what: &str, code: &'static str) {
    for (li, l) in c.data.iter().enumerate() {
        for (fi, f) in l.fields().enumerate() {
            if f.is_empty() || f.parse::<i64>().is_ok() {
                continue;
            }
            if !table.contains(&f.to_ascii_uppercase()) {
                ctx.push(
                    code,
                    Severity::Error,
                    ctx.at_field(c, li, fi),
                    format!("*{}: `{f}` is neither a number nor a defined {what}", c.keyword),
                );
            }
        }
    }
}

fn elements(ctx: &mut Ctx<'_>, defs: &Defs) {
    let deck = ctx.deck;
    for c in deck.cards_named("ELEMENT") {
        let Some(kind) = c.get("TYPE").map(|t| t.trim().to_ascii_uppercase()) else {
            ctx.push("KD-E021", Severity::Error, ctx.at_card(c), "*ELEMENT without TYPE= (expected e.g. TYPE=C3D8)");
            continue;
        };
        let expect = node_count(&kind);
        let (mut missing, mut wrong) = (0usize, 0usize);
        for (li, l) in c.data.iter().enumerate() {
            let mut n = 0usize;
            for (fi, f) in l.fields().enumerate().skip(1) {
                if f.is_empty() {
                    continue;
                }
                n += 1;
                // Node 0 is ccx's "no node" in network elements.
                if f == "0" {
                    continue;
                }
                let ok = parse_id(f).map(|id| defs.nodes.contains(id)).unwrap_or(false);
                if !ok {
                    missing += 1;
                    if missing == 1 {
                        let e = l.get(0).unwrap_or("?");
                        ctx.push("KD-E020", Severity::Error, ctx.at_field(c, li, fi), format!("*ELEMENT: element {e} refers to node {f}, which is not defined; define the node or fix the connectivity"));
                    }
                }
            }
            if let Some(ex) = expect {
                if !ex.contains(&n) {
                    wrong += 1;
                    if wrong == 1 {
                        let e = l.get(0).unwrap_or("?");
                        ctx.push("KD-E022", Severity::Error, ctx.at_field(c, li, 0), format!("*ELEMENT, TYPE={kind}: element {e} lists {n} nodes where {kind} has {}; fix its connectivity or the element type", ex.first().copied().unwrap_or(0)));
                    }
                }
            }
        }
        for (n, code, what) in
            [(missing, "KD-E020", "undefined node references"), (wrong, "KD-E022", "elements with a wrong node count")]
        {
            if n > 1 {
                ctx.push(
                    code,
                    Severity::Error,
                    ctx.at_card(c),
                    format!("*ELEMENT, TYPE={kind}: {n} {what} on this card in all (the first is reported above)"),
                );
            }
        }
    }
}

/// Two `*TRANSFORM` cards on one node set: the last wins, silently.
fn transforms_once(ctx: &mut Ctx<'_>) {
    let deck = ctx.deck;
    let mut seen: HashMap<String, usize> = HashMap::new();
    for c in deck.cards_named("TRANSFORM") {
        let Some(n) = c.get("NSET") else { continue };
        if let Some(&line) = seen.get(&n.to_ascii_uppercase()) {
            ctx.push(
                "KD-E016",
                Severity::Error,
                ctx.at_param(c, "NSET"),
                format!(
                    "*TRANSFORM: node set `{n}` already has a transform (line {line}); give each node one local system"
                ),
            );
        } else {
            seen.insert(n.to_ascii_uppercase(), c.span.line as usize);
        }
    }
}
