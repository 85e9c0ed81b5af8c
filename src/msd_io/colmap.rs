//! The user's column map (`--columns MAP.json`): a flat JSON object from a file's column name to a kdfem
//! role, for layouts the readers do not recognise (format in docs/reference/msd-inputs.md).

use super::columns::{level_unit, Axis, Class, JointComp, Qty};
use super::text::shown;
use crate::error::{Error, Location, Result};
use std::path::{Path, PathBuf};

/// One `"column": "role"` pair with where its key and value stand in the map file.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    /// The file's column name, as written in the map.
    pub column: String,
    /// What the column is.
    pub class: Class,
    /// −1 when the role starts with `-` (the column is the negative of the role's quantity).
    pub sign: f64,
    /// Where the key stands in the map file.
    pub at: Location,
}

/// A parsed column map.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnMap {
    /// The map file.
    pub path: PathBuf,
    pub(crate) entries: Vec<Entry>,
}

/// The roles a map may give, quoted in its errors.
pub(crate) const ROLES: &str = "`<Unit>.FE`, `<Unit>.LB`, `<Unit>.AR` (joint angles), `<Unit>[0..2]` (joint rotation \
vector), `<Unit>.T[0..2]`, `<Unit>.R[0..2]`, `<Unit>.FE[0..2]`, `<Unit>.ME[0..2]`, `<Unit>.Pressure` (surface-node \
vertebral kinematics and loads), `ThoraxPelvis` or `ThoraxPelvis.FE|LB|AR` (the lumped pelvis-to-thorax angles), or `ignore`, \
optionally prefixed by `-` to negate; <Unit> one of SacrumPelvis, L5Sacrum, L4L5, L3L4, L2L3, L1L2, T12L1";

impl ColumnMap {
    /// Read and parse a map file.
    pub fn read(path: &Path) -> Result<ColumnMap> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        ColumnMap::parse(&text, path)
    }

    /// Parse a map from its text; every error names `path:line:column`.
    pub fn parse(text: &str, path: &Path) -> Result<ColumnMap> {
        let mut s =
            Scanner { chars: text.trim_start_matches('\u{feff}').chars().collect(), pos: 0, line: 1, col: 1, path };
        s.ws();
        s.expect('{', "`{` opening the column map (a JSON object of \"column\": \"role\" pairs)")?;
        let mut entries: Vec<Entry> = Vec::new();
        s.ws();
        if s.peek() == Some('}') {
            s.bump();
        } else {
            loop {
                s.ws();
                let key_at = s.here();
                let key = s.string("a column name in double quotes")?;
                s.ws();
                s.expect(':', "`:` after the column name")?;
                s.ws();
                let role_at = s.here();
                let role = s.string("a role in double quotes")?;
                let (class, sign) = parse_role(&role).ok_or_else(|| {
                    Error::invalid(
                        role_at.clone(),
                        format!("`{}` is not a kdfem role; expected one of {ROLES}", shown(&role)),
                    )
                })?;
                if let Some(e) = entries.iter().find(|e| e.column == key) {
                    return Err(Error::invalid(
                        key_at,
                        format!(
                            "column `{}` is mapped twice (first at {}); expected each column once",
                            shown(&key),
                            e.at
                        ),
                    ));
                }
                entries.push(Entry { column: key, class, sign, at: key_at });
                s.ws();
                match s.peek() {
                    Some(',') => s.bump(),
                    Some('}') => {
                        s.bump();
                        break;
                    }
                    _ => return Err(s.error("`,` or `}` after a pair")),
                }
            }
        }
        s.ws();
        if s.peek().is_some() {
            return Err(s.error("the end of the file after the closing `}`"));
        }
        Ok(ColumnMap { path: path.to_path_buf(), entries })
    }

    /// Number of mapped columns.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the map names no column.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// `[-]role` → (class, sign); `None` for what is not a role.
fn parse_role(role: &str) -> Option<(Class, f64)> {
    let r = role.trim();
    let (sign, r) = match r.strip_prefix('-') {
        Some(rest) => (-1.0, rest.trim_start()),
        None => (1.0, r),
    };
    let lower = r.to_ascii_lowercase();
    if lower == "ignore" {
        return Some((Class::Ignored, sign));
    }
    let axis = |q: &str| match q {
        "fe" => Some(Axis::Z),
        "lb" => Some(Axis::X),
        "ar" => Some(Axis::Y),
        _ => None,
    };
    if lower == "thoraxpelvis" {
        return Some((Class::Lumped(Axis::Z), sign));
    }
    if let Some(q) = lower.strip_prefix("thoraxpelvis.") {
        return Some((Class::Lumped(axis(q)?), sign));
    }
    let idx = |s: &str| -> Option<(String, usize)> {
        let inner = s.strip_suffix(']')?;
        let (b, d) = inner.rsplit_once('[')?;
        let i: usize = d.parse().ok()?;
        (i < 3).then(|| (b.to_string(), i))
    };
    if let Some((unit, q)) = r.rsplit_once('.') {
        let u = level_unit(unit)?;
        let ql = q.to_ascii_lowercase();
        if ql == "pressure" {
            return Some((Class::Sn(u, Qty::Pressure, 0), sign));
        }
        if let Some(a) = axis(&ql) {
            return Some((Class::Joint(u, JointComp::Osim(a)), sign));
        }
        let (base, i) = idx(&ql)?;
        let qty = match base.as_str() {
            "t" => Qty::T,
            "r" => Qty::R,
            "fe" => Qty::Fe,
            "me" => Qty::Me,
            _ => return None,
        };
        return Some((Class::Sn(u, qty, i), sign));
    }
    let (base, i) = idx(r)?;
    Some((Class::Joint(level_unit(&base)?, JointComp::Vec(i)), sign))
}

/// A character scanner with 1-based line and column.
struct Scanner<'a> {
    chars: Vec<char>,
    pos: usize,
    line: usize,
    col: usize,
    path: &'a Path,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }
    fn bump(&mut self) {
        if let Some(c) = self.peek() {
            self.pos += 1;
            if c == '\n' {
                self.line += 1;
                self.col = 1;
            } else {
                self.col += 1;
            }
        }
    }
    fn here(&self) -> Location {
        Location::new(self.path, self.line, self.col)
    }
    fn ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.bump();
        }
    }
    fn error(&self, expected: &str) -> Error {
        let found = match self.peek() {
            Some(c) => format!("`{c}`"),
            None => "the end of the file".to_string(),
        };
        Error::syntax(self.here(), format!("{found} in the column map; expected {expected}"))
    }
    fn expect(&mut self, c: char, expected: &str) -> Result<()> {
        if self.peek() == Some(c) {
            self.bump();
            Ok(())
        } else {
            Err(self.error(expected))
        }
    }
    fn string(&mut self, expected: &str) -> Result<String> {
        self.expect('"', expected)?;
        let mut out = String::new();
        loop {
            let Some(c) = self.peek() else { return Err(self.error("`\"` closing the string")) };
            match c {
                '"' => {
                    self.bump();
                    return Ok(out);
                }
                '\n' => return Err(self.error("`\"` closing the string on the same line")),
                '\\' => {
                    self.bump();
                    let e = self.peek();
                    let ch = match e {
                        Some('"') => '"',
                        Some('\\') => '\\',
                        Some('/') => '/',
                        Some('n') => '\n',
                        Some('t') => '\t',
                        Some('r') => '\r',
                        Some('b') => '\u{8}',
                        Some('f') => '\u{c}',
                        Some('u') => {
                            self.bump();
                            let hex: String = self.chars.iter().skip(self.pos).take(4).collect();
                            let Some(ch) =
                                u32::from_str_radix(&hex, 16).ok().filter(|_| hex.len() == 4).and_then(char::from_u32)
                            else {
                                return Err(self
                                    .error("four hex digits of a `\\u` escape (a character outside the surrogates)"));
                            };
                            for _ in 0..3 {
                                self.bump();
                            }
                            ch
                        }
                        _ => {
                            return Err(self.error(
                                "an escape `\\\"`, `\\\\`, `\\/`, `\\n`, `\\t`, `\\r`, `\\b`, `\\f` or `\\uXXXX`",
                            ))
                        }
                    };
                    self.bump();
                    out.push(ch);
                }
                c => {
                    self.bump();
                    out.push(c);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::Unit;

    #[test]
    fn roles() {
        assert_eq!(parse_role("L4L5.FE"), Some((Class::Joint(Unit::L4L5, JointComp::Osim(Axis::Z)), 1.0)));
        assert_eq!(parse_role("-L1_T12.lb"), Some((Class::Joint(Unit::T12L1, JointComp::Osim(Axis::X)), -1.0)));
        assert_eq!(parse_role("L4L5.T[0]"), Some((Class::Sn(Unit::L4L5, Qty::T, 0), 1.0)));
        assert_eq!(parse_role("L4L5.FE[2]"), Some((Class::Sn(Unit::L4L5, Qty::Fe, 2), 1.0)));
        assert_eq!(parse_role("L3L4[1]"), Some((Class::Joint(Unit::L3L4, JointComp::Vec(1)), 1.0)));
        assert_eq!(parse_role("ThoraxPelvis"), Some((Class::Lumped(Axis::Z), 1.0)));
        assert_eq!(parse_role("ThoraxPelvis.AR"), Some((Class::Lumped(Axis::Y), 1.0)));
        assert_eq!(parse_role("L4L5.T[3]"), None);
        assert_eq!(parse_role("L9L5.FE"), None);
        assert_eq!(parse_role("time"), None);
    }

    #[test]
    fn syntax_errors_are_located() {
        let p = Path::new("m.json");
        let e = ColumnMap::parse("{\n  \"a\": \"L4L5.FE\",\n  \"b\" \"x\"\n}", p).unwrap_err().to_string();
        assert!(e.starts_with("m.json:3:7: `\"` in the column map; expected `:`"), "{e}");
        let e = ColumnMap::parse("{\"a\": \"L4L5.QQ\"}", p).unwrap_err().to_string();
        assert!(e.starts_with("m.json:1:7: `L4L5.QQ` is not a kdfem role"), "{e}");
        let m = ColumnMap::parse("{\"a\\u0041\": \"-L4L5.AR\"}", p).unwrap();
        assert_eq!(m.entries[0].column, "aA");
        assert_eq!(m.entries[0].sign, -1.0);
    }
}
