//! The card-level deck model: keyword, parameters and data lines, each card with its source span.

use std::fmt;
use std::path::PathBuf;

/// The dialect a deck is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dialect {
    /// ABAQUS/Standard (parts and instances allowed).
    #[default]
    Abaqus,
    /// What CalculiX 2.20 runs as written (flat, ≤ 4 pairs per amplitude line, no continued keyword lines).
    Calculix,
}

impl std::str::FromStr for Dialect {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "abaqus" => Ok(Dialect::Abaqus),
            "calculix" | "ccx" => Ok(Dialect::Calculix),
            _ => Err(format!("unknown dialect `{s}` (expected abaqus or calculix)")),
        }
    }
}

/// Where a card came from: an index into [`Deck::files`] and the 1-based line of its keyword.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Span {
    /// Index into `Deck::files` (0 = the main file).
    pub file: u32,
    /// 1-based line of the keyword line (0 for generated cards).
    pub line: u32,
}

/// A keyword parameter: `NAME` or `NAME=value`. Names are stored upper-case with single blanks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Param {
    /// Canonical name (`REF NODE`, `NSET`, …).
    pub name: String,
    /// The value as written (case kept), `None` for a flag parameter.
    pub value: Option<String>,
}

/// The data lines of a card, stored compactly: one text buffer of trimmed fields, the end offset
/// of every field, and per line its first field and source line. A million-node `*NODE` block
/// then costs about its own size in memory instead of a heap string per field.
#[derive(Debug, Clone, Default)]
pub struct Data {
    text: String,
    ends: Vec<u32>,
    lines: Vec<(u32, u32)>,
}

impl Data {
    /// Number of data lines.
    pub fn len(&self) -> usize {
        self.lines.len()
    }
    /// True when there is no data line.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
    /// Reserve room for `lines` lines, `fields` fields and `bytes` bytes of text.
    pub fn reserve(&mut self, lines: usize, fields: usize, bytes: usize) {
        self.lines.reserve(lines);
        self.ends.reserve(fields);
        self.text.reserve(bytes);
    }
    /// Append a line from its fields (each trimmed) with its 1-based source line (0 if generated).
    pub fn push<I, S>(&mut self, fields: I, source_line: u32)
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        self.lines.push((self.ends.len() as u32, source_line));
        for f in fields {
            self.push_field(f.as_ref().trim());
        }
    }
    /// Start a new line (fields follow with [`Data::push_field`]).
    pub fn start_line(&mut self, source_line: u32) {
        self.lines.push((self.ends.len() as u32, source_line));
    }
    /// Append a field (already trimmed) to the last line.
    pub fn push_field(&mut self, field: &str) {
        self.text.push_str(field);
        self.ends.push(self.text.len() as u32);
    }
    /// Line `i`.
    pub fn get(&self, i: usize) -> Option<DataLine<'_>> {
        let &(first, src) = self.lines.get(i)?;
        let last = self.lines.get(i + 1).map(|l| l.0).unwrap_or(self.ends.len() as u32);
        Some(DataLine { data: self, first, last, source_line: src })
    }
    /// All lines in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = DataLine<'_>> + '_ {
        (0..self.lines.len()).map(move |i| self.get(i).expect("index in range"))
    }
    fn field(&self, k: u32) -> &str {
        let end = self.ends[k as usize] as usize;
        let start = if k == 0 { 0 } else { self.ends[k as usize - 1] as usize };
        &self.text[start..end]
    }
}

/// Data compare by fields; source lines are provenance, not content.
impl PartialEq for Data {
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().zip(other.iter()).all(|(a, b)| a.fields().eq(b.fields()))
    }
}

/// A borrowed view of one data line.
#[derive(Debug, Clone, Copy)]
pub struct DataLine<'a> {
    data: &'a Data,
    first: u32,
    last: u32,
    source_line: u32,
}

impl<'a> DataLine<'a> {
    /// Number of fields.
    pub fn len(&self) -> usize {
        (self.last - self.first) as usize
    }
    /// True when the line has no field.
    pub fn is_empty(&self) -> bool {
        self.last == self.first
    }
    /// Field `i` (trimmed text).
    pub fn get(&self, i: usize) -> Option<&'a str> {
        (i < self.len()).then(|| self.data.field(self.first + i as u32))
    }
    /// All fields in order.
    pub fn fields(&self) -> impl ExactSizeIterator<Item = &'a str> + 'a {
        let d = self.data;
        (self.first..self.last).map(move |k| d.field(k))
    }
    /// 1-based source line (0 for generated lines).
    pub fn line(&self) -> u32 {
        self.source_line
    }
}

/// One keyword card and its data lines.
#[derive(Debug, Clone)]
pub struct Card {
    /// Canonical keyword without the `*`: upper case, single blanks (`RIGID BODY`).
    pub keyword: String,
    /// Parameters in source order.
    pub params: Vec<Param>,
    /// Data lines in source order.
    pub data: Data,
    /// Source span of the keyword line.
    pub span: Span,
}

/// Cards compare by content; spans are where they came from, not what they are.
impl PartialEq for Card {
    fn eq(&self, other: &Self) -> bool {
        self.keyword == other.keyword && self.params == other.params && self.data == other.data
    }
}

impl Card {
    /// A generated card with keyword `keyword` (any case; stored canonical).
    pub fn new(keyword: &str) -> Self {
        Card { keyword: canonical(keyword), params: Vec::new(), data: Data::default(), span: Span::default() }
    }
    /// Builder: add `NAME=value`.
    pub fn param(mut self, name: &str, value: impl fmt::Display) -> Self {
        self.params.push(Param { name: canonical(name), value: Some(value.to_string()) });
        self
    }
    /// Builder: add a flag parameter (`NLGEOM`, `GENERATE`).
    pub fn flag(mut self, name: &str) -> Self {
        self.params.push(Param { name: canonical(name), value: None });
        self
    }
    /// Builder: append a data line.
    pub fn line<I, S>(mut self, fields: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: fmt::Display,
    {
        self.push_line(fields);
        self
    }
    /// Append a generated data line.
    pub fn push_line<I, S>(&mut self, fields: I)
    where
        I: IntoIterator<Item = S>,
        S: fmt::Display,
    {
        self.data.start_line(0);
        for f in fields {
            let s = f.to_string();
            self.data.push_field(s.trim());
        }
    }
    /// The value of parameter `name` (case-insensitive), if given with a value.
    pub fn get(&self, name: &str) -> Option<&str> {
        let n = canonical(name);
        self.params.iter().find(|p| p.name == n).and_then(|p| p.value.as_deref())
    }
    /// True when parameter `name` is present (flag or valued).
    pub fn has(&self, name: &str) -> bool {
        let n = canonical(name);
        self.params.iter().any(|p| p.name == n)
    }
    /// True when the keyword is `kw` (case- and blank-insensitive).
    pub fn is(&self, kw: &str) -> bool {
        self.keyword == canonical(kw)
    }
}

/// A deck: the cards of the main file with includes expanded in place, and the files they came from.
#[derive(Debug, Clone, Default)]
pub struct Deck {
    /// Cards in input order (includes expanded where they stood).
    pub cards: Vec<Card>,
    /// Source files; `Span::file` indexes this list.
    pub files: Vec<PathBuf>,
}

/// Decks compare by their cards.
impl PartialEq for Deck {
    fn eq(&self, other: &Self) -> bool {
        self.cards == other.cards
    }
}

impl Deck {
    /// An empty generated deck.
    pub fn new() -> Self {
        Deck::default()
    }
    /// Append a card.
    pub fn push(&mut self, card: Card) {
        self.cards.push(card);
    }
    /// Cards with keyword `kw`.
    pub fn cards_named<'a>(&'a self, kw: &str) -> impl Iterator<Item = &'a Card> + 'a {
        let k = canonical(kw);
        self.cards.iter().filter(move |c| c.keyword == k)
    }
    /// `file:line` of a card, for diagnostics.
    pub fn location(&self, span: Span) -> crate::Location {
        let file = self.files.get(span.file as usize).cloned().unwrap_or_else(|| PathBuf::from("<generated>"));
        crate::Location::new(file, span.line as usize, 1)
    }
}

/// Canonical keyword or parameter name: trimmed, upper case, inner blanks collapsed to one.
pub fn canonical(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for (i, w) in s.trim().trim_start_matches('*').split_whitespace().enumerate() {
        if i > 0 {
            out.push(' ');
        }
        out.push_str(&w.to_ascii_uppercase());
    }
    out
}
