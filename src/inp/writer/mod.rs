//! The deck writer: one canonical text form per deck, so that `parse(write(d)) == d`.
//!
//! Keyword lines are never continued (ccx misreads continuations, probe c8c); list cards are
//! re-flowed to the documented per-line limits; `*ELEMENT` lines longer than 16 entries use the
//! trailing-comma continuation the parser merges back. [`num`] formats the numbers of generated data lines
//! within the dialect's field width.

pub mod heading;
pub mod numbers;

pub use numbers::{num, MAX_FIELD};

use super::model::{canonical, trim_blanks, Card, Deck, Dialect};
use crate::error::{Error, Result};
use std::io::Write;

/// Entries per `*ELEMENT` data line before the writer continues it on the next line.
pub const ELEMENT_FIELDS_PER_LINE: usize = 16;

/// Write a deck as text in `dialect`. Fails on content no deck text can carry (a field with a
/// comma, a line starting with `*`, …) and, for the calculix dialect, when flattening fails.
pub fn write(deck: &Deck, dialect: Dialect) -> Result<String> {
    let mut out = String::with_capacity(estimate(deck));
    let mut sink = StringSink { out: &mut out };
    write_deck(&mut sink, deck, dialect)?;
    Ok(out)
}

/// Write a deck to `w` in `dialect` (buffered internally; `w` needs no `BufWriter`).
pub fn write_to<W: Write>(w: &mut W, deck: &Deck, dialect: Dialect) -> Result<()> {
    let mut sink = IoSink { w, buf: String::with_capacity(1 << 20) };
    write_deck(&mut sink, deck, dialect)?;
    sink.flush()
}

fn estimate(deck: &Deck) -> usize {
    deck.cards.iter().map(|c| c.data.text_len() + 2 * c.data.field_count() + 64).sum()
}

trait Sink {
    fn buf(&mut self) -> &mut String;
    fn maybe_flush(&mut self) -> Result<()>;
}

struct StringSink<'a> {
    out: &'a mut String,
}

impl Sink for StringSink<'_> {
    fn buf(&mut self) -> &mut String {
        self.out
    }
    fn maybe_flush(&mut self) -> Result<()> {
        Ok(())
    }
}

struct IoSink<'a, W: Write> {
    w: &'a mut W,
    buf: String,
}

impl<W: Write> IoSink<'_, W> {
    fn flush(&mut self) -> Result<()> {
        self.w.write_all(self.buf.as_bytes()).map_err(|e| Error::io("<deck writer>", e))?;
        self.buf.clear();
        self.w.flush().map_err(|e| Error::io("<deck writer>", e))
    }
}

impl<W: Write> Sink for IoSink<'_, W> {
    fn buf(&mut self) -> &mut String {
        &mut self.buf
    }
    fn maybe_flush(&mut self) -> Result<()> {
        if self.buf.len() >= 1 << 20 {
            self.w.write_all(self.buf.as_bytes()).map_err(|e| Error::io("<deck writer>", e))?;
            self.buf.clear();
        }
        Ok(())
    }
}

/// True when the deck uses parts, instances or an assembly (which the calculix dialect flattens).
pub fn is_hierarchical(deck: &Deck) -> bool {
    deck.cards.iter().any(|c| matches!(c.keyword.as_str(), "PART" | "INSTANCE" | "ASSEMBLY"))
}

fn write_deck(sink: &mut impl Sink, deck: &Deck, dialect: Dialect) -> Result<()> {
    if dialect == Dialect::Calculix && is_hierarchical(deck) {
        let flat = deck.flattened()?;
        return write_cards(sink, &flat);
    }
    write_cards(sink, deck)
}

fn write_cards(sink: &mut impl Sink, deck: &Deck) -> Result<()> {
    for card in &deck.cards {
        write_card(sink, deck, card)?;
        sink.maybe_flush()?;
    }
    Ok(())
}

fn bad(deck: &Deck, card: &Card, what: String) -> Error {
    Error::invalid(deck.location(card.span), format!("cannot write *{}: {what}", card.keyword))
}

fn write_card(sink: &mut impl Sink, deck: &Deck, card: &Card) -> Result<()> {
    let kw = canonical(&card.keyword);
    if kw.contains([',', '\n']) {
        return Err(bad(deck, card, "the keyword contains a comma or a line break".into()));
    }
    let out = sink.buf();
    out.push('*');
    out.push_str(&kw);
    for p in &card.params {
        let name = canonical(&p.name);
        if name.contains([',', '=', '\n']) {
            return Err(bad(deck, card, format!("parameter name `{}` contains `,`, `=` or a line break", p.name)));
        }
        if name.is_empty() && p.value.is_none() {
            return Err(bad(deck, card, "a parameter with neither name nor value".into()));
        }
        out.push_str(", ");
        out.push_str(&name);
        if let Some(v) = &p.value {
            if v.contains('\n') {
                return Err(bad(deck, card, format!("the value of {name} contains a line break")));
            }
            out.push('=');
            let needs_quotes = v.contains(',') || v.starts_with('"') || trim_blanks(v).len() != v.len();
            if needs_quotes {
                if v.contains('"') {
                    return Err(bad(deck, card, format!("the value of {name} needs quotes but contains `\"`")));
                }
                out.push('"');
                out.push_str(v);
                out.push('"');
            } else {
                out.push_str(v);
            }
        }
    }
    out.push('\n');
    let reflow = card.flow_limit().filter(|&lim| card.data.iter().any(|l| l.len() > lim));
    if let Some(lim) = reflow {
        let fields: Vec<&str> = card.data.flow().collect();
        for chunk in fields.chunks(lim) {
            check_fields(deck, card, chunk.iter().copied())?;
            push_line(out, chunk.iter().copied(), false);
        }
        return Ok(());
    }
    let element = card.keyword == "ELEMENT";
    for (i, line) in card.data.iter().enumerate() {
        if let Some((text, ends, base)) = card.data.raw_line(i) {
            if fast_line(out, text, ends, base, element) {
                continue;
            }
        }
        let n = line.len();
        let first = line.get(0).unwrap_or("");
        if n == 0 || (n == 1 && first.is_empty()) {
            return Err(bad(deck, card, format!("data line {} has no field (it would be a blank line)", line.line())));
        }
        check_fields(deck, card, line.fields())?;
        if element && n > ELEMENT_FIELDS_PER_LINE {
            if line.get(n - 1).is_some_and(str::is_empty) {
                return Err(bad(deck, card, "an *ELEMENT line ending with an empty field".into()));
            }
            let mut k = 0;
            while k < n {
                let m = (n - k).min(ELEMENT_FIELDS_PER_LINE);
                if line.get(k).is_some_and(|f| f.starts_with('*')) {
                    return Err(bad(deck, card, "a continuation line would start with `*`".into()));
                }
                push_line(out, line.fields().skip(k).take(m), k + m < n);
                k += m;
            }
        } else {
            if element && line.get(n - 1).is_some_and(str::is_empty) {
                return Err(bad(deck, card, "an *ELEMENT line ending with an empty field".into()));
            }
            push_line(out, line.fields(), false);
        }
    }
    Ok(())
}

/// Write a line that needs no care (the common case) straight from the field text: no comma or
/// line break anywhere, no field with surrounding blanks, no leading `*`, short enough for one
/// line. Returns false, writing nothing, when the careful path must handle it.
#[inline]
fn fast_line(out: &mut String, text: &str, ends: &[u32], base: u32, element: bool) -> bool {
    let n = ends.len();
    let b = text.as_bytes();
    if n == 0 || (element && n > ELEMENT_FIELDS_PER_LINE) || b.first() == Some(&b'*') {
        return false;
    }
    if memchr::memchr2(b',', b'\n', b).is_some() {
        return false;
    }
    let mut start = 0usize;
    for &e in ends {
        let end = e.saturating_sub(base) as usize;
        if end == start {
            // Empty fields: the careful path knows when they are writable.
            return false;
        }
        match (b.get(start), b.get(end - 1)) {
            (Some(&x), Some(&y)) if !is_blank(x) && !is_blank(y) => {}
            _ => return false,
        }
        start = end;
    }
    let mut start = 0usize;
    for (k, &e) in ends.iter().enumerate() {
        let end = e.saturating_sub(base) as usize;
        if k > 0 {
            out.push_str(", ");
        }
        out.push_str(text.get(start..end).unwrap_or(""));
        start = end;
    }
    out.push('\n');
    true
}

#[inline]
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\n' | b'\x0b' | b'\x0c')
}

fn check_fields<'a>(deck: &Deck, card: &Card, mut fields: impl Iterator<Item = &'a str>) -> Result<()> {
    let mut first = true;
    fields.try_for_each(|f| {
        if f.contains([',', '\n']) {
            return Err(bad(deck, card, format!("field `{f}` contains a comma or a line break")));
        }
        if first && f.starts_with('*') {
            return Err(bad(deck, card, format!("a data line would start with `*` (`{f}`)")));
        }
        if trim_blanks(f).len() != f.len() {
            return Err(bad(deck, card, format!("field `{f}` has surrounding blanks")));
        }
        first = false;
        Ok(())
    })
}

#[inline]
fn push_line<'a>(out: &mut String, fields: impl Iterator<Item = &'a str>, continued: bool) {
    let mut sep = false;
    for f in fields {
        if sep {
            out.push_str(", ");
        }
        out.push_str(f);
        sep = true;
    }
    if continued {
        out.push(',');
    }
    out.push('\n');
}
