//! The deck parser: a nom grammar for keyword lines and a byte-level scanner for data lines.
//!
//! Data lines are the bulk of a deck (a million-node mesh is a few keyword lines and millions of
//! data lines), so they are split with `memchr` straight into [`Data`](super::Data); only keyword lines go
//! through nom. `*INCLUDE` is textual: the included lines continue the card that was open, which
//! is how ABAQUS/CAE puts material constants in side files.

use super::model::{canonical, trim_blanks, Card, Deck, Param, Span};
use crate::error::{Error, Result};
use crate::Location;
use nom::branch::alt;
use nom::bytes::complete::take_till;
use nom::character::complete::{char, space0};
use nom::combinator::{cut, opt};
use nom::multi::many0;
use nom::sequence::{preceded, terminated};
use nom::{IResult, Parser as _};
use std::path::{Path, PathBuf};

/// How the parser treats `*INCLUDE` cards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParseOptions {
    /// Read included files in place (`false` keeps `*INCLUDE` as an ordinary card, touching no file).
    pub resolve_includes: bool,
    /// Keep an `*INCLUDE` card whose file does not exist instead of failing.
    pub missing_includes_ok: bool,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions { resolve_includes: true, missing_includes_ok: false }
    }
}

/// Parse deck text; `name` is used in diagnostics and to resolve `*INCLUDE` paths.
pub fn parse_str(text: &str, name: &Path) -> Result<Deck> {
    parse_str_with(text, name, &ParseOptions::default())
}

/// Parse deck text with explicit options.
pub fn parse_str_with(text: &str, name: &Path, opts: &ParseOptions) -> Result<Deck> {
    let mut p = Parser::new(*opts);
    p.deck.files.push(name.to_path_buf());
    if let Ok(c) = std::fs::canonicalize(name) {
        p.stack.push(c);
    }
    let dir = name.parent().map(Path::to_path_buf).unwrap_or_default();
    p.parse_text(text, 0, &dir)?;
    p.finish()
}

/// Parse a deck file and every file it includes.
pub fn parse_file(path: &Path) -> Result<Deck> {
    parse_file_with(path, &ParseOptions::default())
}

/// Parse a deck file with explicit options.
pub fn parse_file_with(path: &Path, opts: &ParseOptions) -> Result<Deck> {
    let text = read_text(path)?;
    parse_str_with(&text, path, opts)
}

/// Read a file as text: UTF-8 (a byte-order mark is dropped), UTF-16 with its byte-order mark, else Latin-1
/// (old tools' comments). A file with NUL bytes and no UTF-16 mark is not text: an error says so.
fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode_text(&bytes).map_err(|m| Error::syntax(Location::new(path, 1, 1), m))
}

/// [`read_text`]'s decoding of the bytes of a file.
pub fn decode_text(bytes: &[u8]) -> std::result::Result<String, String> {
    let utf16 = |b: &[u8], le: bool| {
        if !b.len().is_multiple_of(2) {
            return Err("UTF-16 text with an odd number of bytes: the file is cut or not UTF-16".to_string());
        }
        let units =
            b.chunks_exact(2)
                .map(|p| if le { u16::from_le_bytes([p[0], p[1]]) } else { u16::from_be_bytes([p[0], p[1]]) });
        char::decode_utf16(units)
            .collect::<std::result::Result<String, _>>()
            .map_err(|e| format!("invalid UTF-16 ({e}): save the deck as UTF-8"))
    };
    match bytes {
        [0xEF, 0xBB, 0xBF, rest @ ..] => Ok(String::from_utf8_lossy(rest).into_owned()),
        [0xFF, 0xFE, rest @ ..] => utf16(rest, true),
        [0xFE, 0xFF, rest @ ..] => utf16(rest, false),
        _ if bytes.contains(&0) => Err(
            "not a text deck: the file holds NUL bytes (UTF-16 without a byte-order mark, or a binary file such as \
             an .odb or .frd); save the deck as UTF-8 text"
                .to_string(),
        ),
        _ => Ok(match std::str::from_utf8(bytes) {
            Ok(s) => s.to_string(),
            Err(_) => bytes.iter().map(|&b| b as char).collect(),
        }),
    }
}

#[inline]
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c')
}

/// What the scanner checks in the data fields of the open card.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Check {
    /// Nothing; columns are kept for later checks.
    None,
    /// `*NODE`: an integer id, then real numbers.
    Node,
    /// `*ELEMENT`: integers only; a line ending with a comma continues.
    Element,
}

struct Parser {
    opts: ParseOptions,
    deck: Deck,
    current: Option<Card>,
    check: Check,
    /// The last `*ELEMENT` line ended with a comma: the next data line continues it.
    continued: bool,
    /// Canonical paths of the files being read, outermost first (include cycle detection).
    stack: Vec<PathBuf>,
}

impl Parser {
    fn new(opts: ParseOptions) -> Self {
        Parser { opts, deck: Deck::new(), current: None, check: Check::None, continued: false, stack: Vec::new() }
    }

    fn finish(mut self) -> Result<Deck> {
        self.close_card();
        Ok(self.deck)
    }

    fn close_card(&mut self) {
        if let Some(mut c) = self.current.take() {
            c.data.pop_empty_line();
            self.deck.cards.push(c);
        }
        self.continued = false;
        self.check = Check::None;
    }

    fn loc(&self, file: u32, line: usize, col: usize) -> Location {
        loc_at(&self.deck.files, file, line, col)
    }

    fn parse_text(&mut self, text: &str, file: u32, dir: &Path) -> Result<()> {
        let bytes = text.as_bytes();
        let n = bytes.len();
        let mut pos = 0usize;
        let mut line_no = 0usize;
        while pos < n {
            line_no += 1;
            let nl = memchr::memchr(b'\n', &bytes[pos..]).map(|i| pos + i).unwrap_or(n);
            let start = pos;
            pos = nl + 1;
            let mut end = nl;
            while end > start && is_blank(bytes[end - 1]) {
                end -= 1;
            }
            let mut p = start;
            while p < end && is_blank(bytes[p]) {
                p += 1;
            }
            if p == end {
                continue;
            }
            if bytes[p] == b'*' {
                if bytes.get(p + 1) == Some(&b'*') {
                    continue;
                }
                // Gather continuation lines: a keyword line ending with a comma goes on.
                let mut segs: Vec<(usize, usize, usize, usize)> = vec![(p + 1, end, line_no, p + 1 - start)];
                let mut last_end = end;
                while last_end > 0 && bytes[last_end - 1] == b',' && pos < n {
                    let nl2 = memchr::memchr(b'\n', &bytes[pos..]).map(|i| pos + i).unwrap_or(n);
                    let mut q = pos;
                    let mut e2 = nl2;
                    while e2 > q && is_blank(bytes[e2 - 1]) {
                        e2 -= 1;
                    }
                    while q < e2 && is_blank(bytes[q]) {
                        q += 1;
                    }
                    if q < e2 && bytes[q] == b'*' {
                        break;
                    }
                    line_no += 1;
                    segs.push((q, e2, line_no, q - pos));
                    last_end = e2;
                    pos = nl2 + 1;
                }
                self.keyword_line(text, &segs, file, dir)?;
            } else {
                self.data_line(text, start, p, end, line_no, file)?;
            }
        }
        Ok(())
    }

    fn data_line(
        &mut self,
        text: &str,
        line_start: usize,
        p: usize,
        end: usize,
        line_no: usize,
        file: u32,
    ) -> Result<()> {
        let bytes = text.as_bytes();
        let check = self.check;
        let files = &self.deck.files;
        // Text before the first keyword line is a preamble (ccx skips it too, e.g. a stray `>`
        // in its beamfsh1 example); there is no card it could belong to.
        let Some(card) = self.current.as_mut() else {
            return Ok(());
        };
        if card.data.text_len() + (end - p) >= u32::MAX as usize {
            let at = loc_at(files, file, line_no, 1);
            return Err(Error::syntax(at, "card data larger than 4 GiB"));
        }
        let data = &mut card.data;
        let line_u32 = u32::try_from(line_no).unwrap_or(u32::MAX);
        if !(check == Check::Element && self.continued) {
            data.start_line(line_u32);
        }
        let ends_with_comma = bytes[end - 1] == b',';
        let mut f = p;
        let mut k = data.last_line_len();
        loop {
            let (fe, next) = match bytes[f..end].iter().position(|&c| c == b',') {
                Some(i) => (f + i, Some(f + i + 1)),
                None => (end, None),
            };
            let mut a = f;
            let mut b = fe;
            while a < b && is_blank(bytes[a]) {
                a += 1;
            }
            while b > a && is_blank(bytes[b - 1]) {
                b -= 1;
            }
            let field = text.get(a..b).unwrap_or("");
            match check {
                Check::None => {
                    data.push_trimmed(field);
                    data.push_col(a - line_start + 1);
                }
                Check::Node => {
                    let ok = if k == 0 { is_int(field.as_bytes()) } else { is_real(field.as_bytes()) };
                    if !ok {
                        let what = if k == 0 { "a node number (integer)" } else { "a coordinate (real number)" };
                        let at = loc_at(files, file, line_no, a - line_start + 1);
                        return Err(Error::syntax(at, format!("*NODE: `{field}` is not {what}")));
                    }
                    data.push_trimmed(field);
                }
                Check::Element => {
                    let last_empty = next.is_none() && ends_with_comma;
                    if !last_empty && !is_int(field.as_bytes()) {
                        let what = if k == 0 { "an element number" } else { "a node number" };
                        let at = loc_at(files, file, line_no, a - line_start + 1);
                        return Err(Error::syntax(at, format!("*ELEMENT: `{field}` is not {what} (integer)")));
                    }
                    if !last_empty {
                        data.push_trimmed(field);
                    }
                }
            }
            k += 1;
            match next {
                Some(nx) => f = nx,
                None => break,
            }
        }
        if check == Check::Element {
            self.continued = ends_with_comma;
        }
        Ok(())
    }

    fn keyword_line(&mut self, text: &str, segs: &[(usize, usize, usize, usize)], file: u32, dir: &Path) -> Result<()> {
        // Joined text of all segments; `map` turns a joined offset back into line and column.
        let mut joined = String::new();
        let mut map: Vec<(usize, usize, usize)> = Vec::with_capacity(segs.len());
        for &(a, b, line, col0) in segs {
            map.push((joined.len(), line, col0));
            joined.push_str(text.get(a..b).unwrap_or(""));
        }
        let locate = |off: usize| -> (usize, usize) {
            let mut best = (segs.first().map(|s| s.2).unwrap_or(1), 1);
            for &(o, line, col0) in &map {
                if o <= off {
                    best = (line, col0 + (off - o) + 1);
                }
            }
            best
        };
        let base = joined.as_ptr() as usize;
        let (kw, raw) = match keyword_grammar(&joined) {
            Ok(("", v)) => v,
            Ok((rest, _)) => {
                let off = rest.as_ptr() as usize - base;
                let (l, c) = locate(off);
                let at = self.loc(file, l, c);
                return Err(Error::syntax(at, "expected `,` or the end of the keyword line after a quoted value"));
            }
            Err(e) => {
                let off = match &e {
                    nom::Err::Error(x) | nom::Err::Failure(x) => x.input.as_ptr() as usize - base,
                    nom::Err::Incomplete(_) => joined.len(),
                };
                let (l, c) = locate(off);
                let at = self.loc(file, l, c);
                return Err(Error::syntax(at, "unterminated quoted parameter value (expected a closing `\"`)"));
            }
        };
        let mut keyword = canonical(kw);
        let line0 = segs.first().map(|s| s.2).unwrap_or(1);
        let span = Span { file, line: u32::try_from(line0).unwrap_or(u32::MAX) };
        if !super::keywords::is_known(&keyword) {
            if let Some(spaced) = super::keywords::respace(&keyword) {
                self.deck.respaced.push((span, keyword));
                keyword = spaced.to_string();
            }
        }
        let mut card = Card::new(&keyword);
        card.span = span;
        for rp in raw {
            let name = canonical(rp.name);
            if name.is_empty() && rp.value.is_none() {
                continue;
            }
            let lead = rp.name.len() - rp.name.trim_start_matches(|c: char| c.is_ascii_whitespace()).len();
            let (l, c) = locate(rp.name.as_ptr() as usize - base + lead);
            let value = rp.value.map(|v| if v.quoted { v.text.to_string() } else { trim_blanks(v.text).to_string() });
            card.params.push(Param { name, value });
            card.data.push_param_pos(u32::try_from(l).unwrap_or(u32::MAX), u32::try_from(c).unwrap_or(u32::MAX));
        }
        if card.keyword == "INCLUDE" && self.opts.resolve_includes {
            return self.include(card, file, dir, false);
        }
        self.close_card();
        self.check = match card.keyword.as_str() {
            "NODE" => Check::Node,
            "ELEMENT" => Check::Element,
            _ => Check::None,
        };
        if self.opts.resolve_includes && card.get("INPUT").is_some() {
            // `*NODE, INPUT=nodes.inp` and the like: the file holds this card's data lines.
            return self.include(card, file, dir, true);
        }
        self.current = Some(card);
        Ok(())
    }

    /// Read the file named by `INPUT=` in place: for `*INCLUDE` (`as_data` false) the card goes;
    /// for another card (`as_data` true) the card stays open and the file supplies its data lines.
    fn include(&mut self, mut card: Card, file: u32, dir: &Path, as_data: bool) -> Result<()> {
        let (line, col) = card.param_position("INPUT").unwrap_or((card.span.line, 1));
        let at = self.loc(file, line as usize, col as usize);
        let kw = card.keyword.clone();
        let Some(input) = card.get("INPUT").map(str::to_string) else {
            return Err(Error::invalid(at, "*INCLUDE without INPUT= (expected *INCLUDE, INPUT=file)"));
        };
        self.deck.includes.push((card.span, input.clone()));
        let path = find_path(&include_path(dir, &input));
        let canon = match std::fs::canonicalize(&path) {
            Ok(c) => c,
            Err(e) => {
                if self.opts.missing_includes_ok {
                    // Kept as the open card so the deck still says what it needed; data lines
                    // that follow it stay with it rather than being lost.
                    if !as_data {
                        self.close_card();
                    }
                    self.current = Some(card);
                    return Ok(());
                }
                return Err(Error::invalid(at, format!("*{kw}: cannot open INPUT file `{}` ({e})", path.display())));
            }
        };
        if as_data {
            if let Some(i) = card.params.iter().position(|p| p.name == "INPUT") {
                card.params.remove(i);
                card.data.remove_param_pos(i);
            }
            self.current = Some(card);
        }
        if let Some(i) = self.stack.iter().position(|p| *p == canon) {
            let chain: Vec<String> =
                self.stack[i..].iter().chain(std::iter::once(&canon)).map(|p| p.display().to_string()).collect();
            return Err(Error::invalid(at, format!("*INCLUDE cycle: {}", chain.join(" -> "))));
        }
        let text = read_text(&path)?;
        let idx = match self.deck.files.iter().position(|f| *f == path) {
            Some(i) => i,
            None => {
                self.deck.files.push(path.clone());
                self.deck.files.len() - 1
            }
        };
        let sub_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        self.stack.push(canon);
        let r = self.parse_text(&text, u32::try_from(idx).unwrap_or(u32::MAX), &sub_dir);
        self.stack.pop();
        r
    }
}

fn loc_at(files: &[PathBuf], file: u32, line: usize, col: usize) -> Location {
    Location::new(files.get(file as usize).cloned().unwrap_or_default(), line, col)
}

/// `p` if it exists, else the same path matched case-insensitively component by component
/// (decks written on Windows often differ in case from the files they name).
fn find_path(p: &Path) -> PathBuf {
    if p.exists() {
        return p.to_path_buf();
    }
    let mut cur = PathBuf::new();
    for comp in p.components() {
        let next = cur.join(comp);
        if next.exists() || !matches!(comp, std::path::Component::Normal(_)) {
            cur = next;
            continue;
        }
        let want = comp.as_os_str().to_string_lossy().to_lowercase();
        let dir = if cur.as_os_str().is_empty() { PathBuf::from(".") } else { cur.clone() };
        let found = std::fs::read_dir(&dir).ok().and_then(|rd| {
            rd.filter_map(|e| e.ok())
                .find(|e| e.file_name().to_string_lossy().to_lowercase() == want)
                .map(|e| e.file_name())
        });
        match found {
            Some(name) => cur.push(name),
            None => return p.to_path_buf(),
        }
    }
    cur
}

/// The path an `*INCLUDE, INPUT=` names, relative to the including file; Windows separators
/// from ABAQUS/CAE decks (`.\MAT\x.inp`) are accepted on every platform.
pub fn include_path(dir: &Path, input: &str) -> PathBuf {
    let norm: String = if std::path::MAIN_SEPARATOR == '\\' { input.to_string() } else { input.replace('\\', "/") };
    let p = Path::new(norm.trim());
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    }
}

struct RawValue<'a> {
    text: &'a str,
    quoted: bool,
}

struct RawParam<'a> {
    name: &'a str,
    value: Option<RawValue<'a>>,
}

fn quoted(i: &str) -> IResult<&str, RawValue<'_>> {
    let (i, text) = preceded(char('"'), cut(terminated(take_till(|c| c == '"'), char('"')))).parse(i)?;
    let (i, _) = space0.parse(i)?;
    Ok((i, RawValue { text, quoted: true }))
}

fn unquoted(i: &str) -> IResult<&str, RawValue<'_>> {
    let (i, text) = take_till(|c| c == ',').parse(i)?;
    Ok((i, RawValue { text, quoted: false }))
}

fn param(i: &str) -> IResult<&str, RawParam<'_>> {
    let (i, name) = take_till(|c| c == ',' || c == '=').parse(i)?;
    let (i, value) = opt(preceded(char('='), preceded(space0, alt((quoted, unquoted))))).parse(i)?;
    Ok((i, RawParam { name, value }))
}

/// `KEYWORD {, NAME[=value]}` where a value is `"quoted"` or runs to the next comma.
fn keyword_grammar(i: &str) -> IResult<&str, (&str, Vec<RawParam<'_>>)> {
    let (i, kw) = take_till(|c| c == ',').parse(i)?;
    let (i, params) = many0(preceded(char(','), param)).parse(i)?;
    Ok((i, (kw, params)))
}

/// `[+-]digits`, or empty (an omitted field).
fn is_int(b: &[u8]) -> bool {
    let d = match b.first() {
        Some(b'+') | Some(b'-') => &b[1..],
        _ => b,
    };
    b.is_empty() || (!d.is_empty() && d.iter().all(u8::is_ascii_digit))
}

/// A real number as Rust's `f64::from_str` reads it (`1.e-3`, `.5`, `1E+000`, `-0.`), or empty.
pub(crate) fn is_real(b: &[u8]) -> bool {
    if b.is_empty() {
        return true;
    }
    let mut i = 0;
    if matches!(b.first(), Some(b'+') | Some(b'-')) {
        i = 1;
    }
    let s = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let int_digits = i - s;
    let mut frac_digits = 0;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let f = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        frac_digits = i - f;
    }
    if int_digits + frac_digits == 0 {
        return false;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            i += 1;
        }
        let e = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == e {
            return false;
        }
    }
    i == b.len()
}

/// Parse a real number field (empty = 0, as ABAQUS reads an omitted value).
pub fn real(s: &str) -> Option<f64> {
    if s.is_empty() {
        return Some(0.0);
    }
    if !is_real(s.as_bytes()) {
        return None;
    }
    s.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::super::model::Data;
    use super::*;

    #[test]
    fn reals() {
        for s in ["1.e-3", "1E+000", ".5", "-0.", "+3", "12", "1.5e10"] {
            assert!(real(s).is_some(), "{s}");
        }
        assert_eq!(real("1.e-3"), Some(0.001));
        assert_eq!(real(".5"), Some(0.5));
        for s in ["1.2.3", "e5", ".", "-", "1e", "nan", "inf", "1,2", "0x1"] {
            assert!(real(s).is_none(), "{s}");
        }
    }

    #[test]
    fn grammar() {
        let (rest, (kw, ps)) = keyword_grammar("Solid Section, elset=A, NAME=\"a, b\" , flag").unwrap();
        assert_eq!(rest, "");
        assert_eq!(kw, "Solid Section");
        assert_eq!(ps.len(), 3);
        assert_eq!(ps[1].value.as_ref().map(|v| v.text), Some("a, b"));
        assert!(keyword_grammar("K, A=\"x").is_err());
        let (rest, _) = keyword_grammar("K, A=\"x\" y").unwrap();
        assert_eq!(rest, "y");
    }

    #[test]
    fn data_is_compact() {
        let d = parse_str("*NODE\n1, 2., 3., 4.\n", Path::new("x.inp")).unwrap();
        let data: &Data = &d.cards[0].data;
        assert_eq!(data.field_count(), 4);
    }
}
