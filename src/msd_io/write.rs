//! Writers: our MSD output text (AnyBody `AnyOutputFile` layout, docs/reference/msd-inputs.md) and our CSV.

use crate::error::{Error, Location, Result};
use crate::kinematics::VksHistory;
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write as _;
use std::path::Path;

/// The study path our files use; readers never rely on it.
const STUDY: &str = "Main.Study";
/// The dashes line AnyBody closes header sections with (58 characters).
const DASHES: &str = "----------------------------------------------------------";

/// A number with 17 significant digits (round-trips every f64 exactly) and a signed two-digit
/// exponent, `%22.15e`-like: `-7.4000000000000000e-03`.
pub(crate) fn num(x: f64) -> String {
    let s = format!("{x:.16e}");
    let Some((mant, exp)) = s.split_once('e') else { return s };
    let Ok(e) = exp.parse::<i32>() else { return s };
    format!("{mant}e{}{:02}", if e < 0 { '-' } else { '+' }, e.unsigned_abs())
}

/// C-style escaping inside a quoted constant, undone by the reader.
fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Meta keys become one name part: anything but letters, digits and `_` is replaced by `_`
/// (so such keys do not round-trip; document them plainly instead).
fn key(k: &str) -> String {
    let s: String = k.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if s.is_empty() || s == "Notes" {
        format!("_{s}")
    } else {
        s
    }
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{{{}, {}, {}}}", num(v.x), num(v.y), num(v.z))
}

fn mat3(m: &Matrix3<f64>) -> String {
    let row = |i: usize| format!("{{{}, {}, {}}}", num(m[(i, 0)]), num(m[(i, 1)]), num(m[(i, 2)]));
    format!("{{{}, {}, {}}}", row(0), row(1), row(2))
}

/// One output column: its name (without study prefix) and value per frame.
struct Column<'a> {
    name: String,
    value: Box<dyn Fn(usize) -> f64 + 'a>,
}

/// The columns of `h` in file order; missing values (an inconsistent history) become NaN rather
/// than a panic, and `write_anybody_file` refuses such histories before writing.
fn columns(h: &VksHistory) -> Vec<Column<'_>> {
    let mut cols: Vec<Column<'_>> = Vec::new();
    if let Some(a) = &h.input_angle_deg {
        cols.push(Column {
            name: "ThoraxPelvis".into(),
            value: Box::new(move |i| a.get(i).copied().unwrap_or(f64::NAN)),
        });
    }
    for (u, s) in &h.units {
        for k in 0..3 {
            cols.push(Column {
                name: format!("{u}.T[{k}]"),
                value: Box::new(move |i| s.vks.get(i).map_or(f64::NAN, |v| v.t[k])),
            });
        }
        for k in 0..3 {
            cols.push(Column {
                name: format!("{u}.R[{k}]"),
                value: Box::new(move |i| s.vks.get(i).map_or(f64::NAN, |v| v.r[k])),
            });
        }
        for (label, series) in [("FE", &s.force), ("ME", &s.moment)] {
            if let Some(f) = series {
                for k in 0..3 {
                    cols.push(Column {
                        name: format!("{u}.{label}[{k}]"),
                        value: Box::new(move |i| f.get(i).map_or(f64::NAN, |v| v[k])),
                    });
                }
            }
        }
        if let Some(p) = &s.pressure {
            cols.push(Column {
                name: format!("{u}.Pressure"),
                value: Box::new(move |i| p.get(i).copied().unwrap_or(f64::NAN)),
            });
        }
    }
    cols
}

/// Our MSD output text: title, constants (separator, meta, notes, initial poses), variables,
/// column names, and one comma-separated row per frame.
pub fn write_anybody(h: &VksHistory) -> String {
    let cols = columns(h);
    let mut o = String::new();
    let _ = writeln!(o, "---- AnyBody Output File ---------------------------------");
    let _ = writeln!(o, "Study: {STUDY}");
    let _ = writeln!(o, "Operation: {STUDY}.kdfem");
    let _ = writeln!(o, "{DASHES}");
    // Trailing space as AnyBody writes it (docs/reference/msd-inputs.md, AnyBody).
    let _ = writeln!(o, "Constants (Name = Value): ");
    let _ = writeln!(o, "{STUDY}.Output.SepSign = \",\"");
    let _ = writeln!(o, "{STUDY}.Output.NumberFormat.FormatStr = \"%.16e\"");
    for (k, v) in &h.meta {
        let _ = writeln!(o, "{STUDY}.{} = {}", key(k), quote(v));
    }
    for (i, n) in h.notes.iter().enumerate() {
        let _ = writeln!(o, "{STUDY}.Notes[{i}] = {}", quote(n));
    }
    for (u, p) in &h.initial {
        for (w, pose) in [("Upper", &p.upper), ("Lower", &p.lower)] {
            let _ = writeln!(o, "{STUDY}.Output.{u}.{w}.r0 = {}", vec3(&pose.r));
            let _ = writeln!(o, "{STUDY}.Output.{u}.{w}.Axes0 = {}", mat3(&pose.axes));
        }
    }
    let _ = writeln!(o, "{DASHES}");
    let _ = writeln!(o, "Variables (Column# Name): ");
    let _ = writeln!(o, "col0  {STUDY}.t");
    for (i, c) in cols.iter().enumerate() {
        let _ = writeln!(o, "col{}  {STUDY}.Output.{}", i + 1, c.name);
    }
    let _ = writeln!(o, "{DASHES}");
    o.push_str(&format!("{STUDY}.t"));
    for c in &cols {
        let _ = write!(o, ",{STUDY}.Output.{}", c.name);
    }
    o.push('\n');
    for (i, t) in h.times.iter().enumerate() {
        let _ = write!(o, "{:>23}", num(*t));
        for c in &cols {
            let _ = write!(o, ",{:>23}", num((c.value)(i)));
        }
        o.push('\n');
    }
    o
}

/// Our CSV: `t`, then the same column names as the MSD output text without the study prefix.
/// Initial poses, meta and notes are not carried (use the MSD output text for those).
pub fn write_csv(h: &VksHistory) -> String {
    let cols = columns(h);
    let mut o = String::from("t");
    for c in &cols {
        o.push(',');
        o.push_str(&c.name);
    }
    o.push('\n');
    for (i, t) in h.times.iter().enumerate() {
        o.push_str(&num(*t));
        for c in &cols {
            o.push(',');
            o.push_str(&num((c.value)(i)));
        }
        o.push('\n');
    }
    o
}

/// Write our MSD output text to `path` atomically; an invalid history is refused before any file
/// is touched, and a failed write leaves no partial file (crate::fsio::write_atomic).
pub fn write_anybody_file(h: &VksHistory, path: &Path) -> Result<()> {
    if let Err(e) = h.validate() {
        return Err(Error::invalid(
            Location::new(path, 0, 0),
            format!("refusing to write the musculoskeletal-model (MSD) output: {e}; expected a valid history"),
        ));
    }
    crate::fsio::write_atomic(path, write_anybody(h).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_format_round_trips_and_looks_like_anybody() {
        assert_eq!(num(-0.0078125), "-7.8125000000000000e-03");
        assert_eq!(num(0.0), "0.0000000000000000e+00");
        assert_eq!(num(1024.0), "1.0240000000000000e+03");
        for x in [0.1, 1.0 / 3.0, -2.2250738585072014e-308, f64::MAX, 5e-324, 0.007_812_5] {
            assert_eq!(num(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
    }

    #[test]
    fn quoting_escapes_specials() {
        assert_eq!(quote("a\"b\\c\nd"), "\"a\\\"b\\\\c\\nd\"");
        assert_eq!(super::super::anybody::unquote(&quote("a\"b\\c\nd\te")), "a\"b\\c\nd\te");
    }
}
