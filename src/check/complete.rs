//! Whether the file is a deck at all and whether it was cut: no keyword line (KD-E003), no nodes or no
//! elements (KD-E004), a card whose data stops short of what it needs (KD-E005).

use super::{Ctx, Severity};
use crate::inp::{real, Card};
use crate::Location;

/// Constants a `*HYPERELASTIC` form needs before its optional D terms (None: not counted here).
fn hyperelastic_constants(c: &Card) -> Option<usize> {
    if c.has("USER") || c.has("TEST DATA INPUT") {
        return None;
    }
    let n = c.get("N").and_then(|n| n.parse::<usize>().ok()).unwrap_or(1).clamp(1, 6);
    Some(if c.has("NEO HOOKE") {
        1
    } else if c.has("MOONEY-RIVLIN") {
        2
    } else if c.has("YEOH") {
        3
    } else if c.has("OGDEN") {
        2 * n
    } else if c.has("REDUCED POLYNOMIAL") {
        n
    } else if c.has("ARRUDA-BOYCE") || c.has("VAN DER WAALS") {
        2
    } else if c.has("MARLOW") {
        return None;
    } else {
        n * (n + 3) / 2
    })
}

/// The rules of the module docs.
pub fn run(ctx: &mut Ctx<'_>) {
    let deck = ctx.deck;
    let file = deck.files.first().cloned().unwrap_or_default();
    if deck.cards.is_empty() {
        ctx.push(
            "KD-E003",
            Severity::Error,
            Location::new(&file, 1, 1),
            "not an input deck: the file has no keyword line (`*NODE`, `*ELEMENT`, …); it is empty, another kind of file, or a data fragment meant for *INCLUDE (then check the deck that includes it)",
        );
        return;
    }
    let missing_include = deck.cards.iter().any(|c| c.is("INCLUDE"));
    // A restart analysis reads its model from the restart file.
    let restart = deck.cards.iter().any(|c| c.is("RESTART") && c.has("READ"));
    let with_data = |kw: &str| deck.cards.iter().any(|c| c.is(kw) && !c.data.is_empty());
    let generated = |kws: &[&str]| kws.iter().any(|k| deck.cards.iter().any(|c| c.is(k)));
    if !missing_include && !restart {
        let last = deck.cards.last().map(|c| deck.location(c.span)).unwrap_or_else(|| Location::new(&file, 1, 1));
        if !with_data("NODE") && !generated(&["NGEN", "NCOPY", "NFILL"]) {
            ctx.push("KD-E004", Severity::Error, last.clone(), "the deck defines no nodes (no *NODE data): it was cut before its mesh, the mesh is in a file it does not include, or this file is a fragment meant for *INCLUDE (then check the deck that includes it)");
        }
        if !with_data("ELEMENT") && !generated(&["ELGEN", "ELCOPY"]) {
            ctx.push("KD-E004", Severity::Error, last, "the deck defines no elements (no *ELEMENT data): it was cut before its elements, they are in a file it does not include, or this file is a fragment meant for *INCLUDE (then check the deck that includes it)");
        }
    }
    for c in &deck.cards {
        let values = || c.data.flow().filter(|f| real(f).is_some()).count();
        let (need, what) = match c.keyword.as_str() {
            "NODE" | "ELEMENT" if c.data.is_empty() => (1, "a data line".to_string()),
            "HYPERELASTIC" => match hyperelastic_constants(c) {
                Some(n) => (n, format!("{n} constant(s) for its form")),
                None => continue,
            },
            "ELASTIC" if c.get("TYPE").is_none_or(|t| t.eq_ignore_ascii_case("ISOTROPIC")) => {
                (2, "E and ν".to_string())
            }
            "DENSITY" | "EXPANSION" | "CONDUCTIVITY" => (1, "a value".to_string()),
            _ => continue,
        };
        let have = if c.keyword == "NODE" || c.keyword == "ELEMENT" { c.data.len() } else { values() };
        if have < need {
            ctx.push(
                "KD-E005",
                Severity::Error,
                ctx.at_card(c),
                format!(
                    "*{}: its data stops short: it needs {what}, the file gives {have} (cut, or a data line lost)",
                    c.keyword
                ),
            );
        }
    }
}
