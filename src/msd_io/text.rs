//! Line and field splitting shared by the readers, with 1-based line/column bookkeeping so every
//! error can point at `file:line:column`.

use crate::error::{Error, Location, Result};
use std::path::Path;

/// One line of the input, CR stripped, with its 1-based number.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Line<'a> {
    /// 1-based line number.
    pub no: usize,
    /// The text without the line terminator.
    pub text: &'a str,
}

impl Line<'_> {
    /// True when the line holds only whitespace.
    pub fn is_blank(&self) -> bool {
        self.text.trim().is_empty()
    }
}

/// Split `text` into lines; a leading BOM and a trailing `\r` on each line are dropped (CRLF files).
pub(crate) fn lines(text: &str) -> Vec<Line<'_>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.split('\n').enumerate().map(|(i, l)| Line { no: i + 1, text: l.strip_suffix('\r').unwrap_or(l) }).collect()
}

/// How the fields of a line are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sep {
    /// A single character (`,`, `;`, tab); fields are trimmed.
    Char(char),
    /// Runs of whitespace.
    Whitespace,
}

/// A trimmed field and the 1-based column of its first non-blank character.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Field<'a> {
    /// 1-based column (in characters).
    pub col: usize,
    /// The field text, trimmed.
    pub text: &'a str,
}

/// Split one line into fields. Linear in the line length (fuzzed with long lines).
pub(crate) fn split<'a>(line: &'a str, sep: Sep) -> Vec<Field<'a>> {
    let mut out = Vec::new();
    match sep {
        Sep::Whitespace => {
            let mut start: Option<(usize, usize)> = None;
            let mut col = 0;
            for (b, ch) in line.char_indices() {
                col += 1;
                if ch.is_whitespace() {
                    if let Some((s, c)) = start.take() {
                        out.push(Field { col: c, text: &line[s..b] });
                    }
                } else if start.is_none() {
                    start = Some((b, col));
                }
            }
            if let Some((s, c)) = start {
                out.push(Field { col: c, text: &line[s..] });
            }
        }
        Sep::Char(sc) => {
            let mut field_col = 1;
            let mut first: Option<(usize, usize)> = None;
            let mut col = 0;
            let push = |out: &mut Vec<Field<'a>>, first: Option<(usize, usize)>, field_col: usize, end: usize| {
                let f = match first {
                    Some((b, c)) => Field { col: c, text: line[b..end].trim_end() },
                    None => Field { col: field_col, text: "" },
                };
                out.push(f);
            };
            for (b, ch) in line.char_indices() {
                col += 1;
                if ch == sc {
                    push(&mut out, first.take(), field_col, b);
                    field_col = col + 1;
                } else if first.is_none() && !ch.is_whitespace() {
                    first = Some((b, col));
                }
            }
            push(&mut out, first, field_col, line.len());
        }
    }
    out
}

/// Number of characters of `line` plus one: the column just past its end.
pub(crate) fn end_col(line: &str) -> usize {
    line.chars().count() + 1
}

/// Shorten `s` for an error message (character-safe); keeps both ends, since a column name's
/// informative part is its suffix and a value's is its start.
pub(crate) fn shown(s: &str) -> String {
    const HEAD: usize = 16;
    const TAIL: usize = 40;
    let n = s.chars().count();
    if n <= HEAD + TAIL + 1 {
        return s.to_string();
    }
    let mut t: String = s.chars().take(HEAD).collect();
    t.push('…');
    t.extend(s.chars().skip(n - TAIL));
    t
}

/// Parse a finite number; `what` says what the field is (e.g. "the value of column `L4L5.T[0]`").
pub(crate) fn number(field: &Field<'_>, line: usize, file: &Path, what: &str) -> Result<f64> {
    let at = || Location::new(file, line, field.col);
    if field.text.is_empty() {
        return Err(Error::syntax(at(), format!("empty field; expected a number for {what}")));
    }
    match field.text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Error::invalid(
            at(),
            format!("non-finite value `{}`; expected a finite number for {what}", shown(field.text)),
        )),
        Err(_) => {
            Err(Error::syntax(at(), format!("`{}` is not a number; expected a number for {what}", shown(field.text))))
        }
    }
}

/// A column name with the column where it stands on the header line.
#[derive(Debug, Clone)]
pub(crate) struct Name {
    /// The name, trimmed (and unquoted).
    pub text: String,
    /// 1-based column on the header line.
    pub col: usize,
}

/// A data row: its line, the column of every field, the values.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column of each field.
    pub cols: Vec<usize>,
    /// The values, all finite.
    pub values: Vec<f64>,
}

/// A parsed numeric table: column names, where they stand, and the rows.
#[derive(Debug, Clone)]
pub(crate) struct Table {
    /// Column names; the first is the time column whatever its name.
    pub names: Vec<Name>,
    /// Line of the column names (or of the Variables block when the names come from it).
    pub header_line: usize,
    /// Data rows.
    pub rows: Vec<Row>,
    /// Number of lines in the file (for errors at end of file).
    pub last_line: usize,
}

/// Column names from a header line; quotes around a name are dropped, empty names are errors.
pub(crate) fn names(line: &Line<'_>, sep: Sep, file: &Path) -> Result<Vec<Name>> {
    let fields = split(line.text, sep);
    let mut out = Vec::with_capacity(fields.len());
    for f in fields {
        let t = f.text.strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or(f.text).trim();
        if t.is_empty() {
            return Err(Error::syntax(
                Location::new(file, line.no, f.col),
                "empty column name; expected a name between the separators",
            ));
        }
        out.push(Name { text: t.to_string(), col: f.col });
    }
    Ok(out)
}

/// Parse the data rows in `lines` (blank lines skipped), each with exactly `names.len()` numbers.
/// `sep_of` chooses the separator per line (OpenSim allows tab or whitespace).
pub(crate) fn rows(
    lines: &[Line<'_>],
    names: &[Name],
    header_line: usize,
    sep_of: &dyn Fn(&str) -> Sep,
    file: &Path,
) -> Result<Vec<Row>> {
    let n = names.len();
    let mut out = Vec::new();
    for l in lines {
        if l.is_blank() {
            continue;
        }
        let fields = split(l.text, sep_of(l.text));
        if fields.len() != n {
            let col = if fields.len() > n { fields[n].col } else { end_col(l.text) };
            return Err(Error::syntax(
                Location::new(file, l.no, col),
                format!("row has {} fields; expected {n} (one per column named on line {header_line})", fields.len()),
            ));
        }
        let mut values = Vec::with_capacity(n);
        let mut cols = Vec::with_capacity(n);
        for (f, name) in fields.iter().zip(names) {
            values.push(number(f, l.no, file, &format!("column `{}`", shown(&name.text)))?);
            cols.push(f.col);
        }
        out.push(Row { line: l.no, cols, values });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_comma_reports_first_nonblank_column() {
        let f = split("  1.0, -2e+000,,x ", Sep::Char(','));
        let got: Vec<(usize, &str)> = f.iter().map(|f| (f.col, f.text)).collect();
        assert_eq!(got, vec![(3, "1.0"), (8, "-2e+000"), (16, ""), (17, "x")]);
    }

    #[test]
    fn split_whitespace_columns() {
        let f = split("a\t bb  c", Sep::Whitespace);
        let got: Vec<(usize, &str)> = f.iter().map(|f| (f.col, f.text)).collect();
        assert_eq!(got, vec![(1, "a"), (4, "bb"), (8, "c")]);
    }

    #[test]
    fn three_digit_exponent_and_nan() {
        let p = Path::new("x");
        let f = Field { col: 1, text: "7.5e-003" };
        assert_eq!(number(&f, 1, p, "t").unwrap(), 0.0075);
        let f = Field { col: 4, text: "NaN" };
        let e = number(&f, 2, p, "t").unwrap_err().to_string();
        assert!(e.starts_with("x:2:4: non-finite"), "{e}");
    }

    #[test]
    fn crlf_and_bom_are_stripped() {
        let l = lines("\u{feff}a\r\nb\r\n");
        assert_eq!(l.iter().map(|l| l.text).collect::<Vec<_>>(), vec!["a", "b", ""]);
    }
}
