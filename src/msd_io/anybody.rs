//! AnyBody `AnyOutputFile` text (docs/reference/msd-inputs.md, AnyBody, variants A, B, C) and our
//! MSD output text, which uses the same layout.

use super::columns::{assemble, AngleUnits};
use super::text::{self, shown, Line, Sep, Table};
use super::{Kinematics, ReadOptions};
use crate::anatomy::Unit;
use crate::error::{Error, Location, Result};
use crate::kinematics::{NodePair, Pose};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;
use std::path::Path;
use std::str::FromStr;

/// One `Name = Value` line of the Constants block.
#[derive(Debug, Clone)]
struct Constant {
    name: String,
    value: String,
    line: usize,
    value_col: usize,
}

/// A line of three or more dashes closes a header section.
fn is_dashes(l: &str) -> bool {
    let t = l.trim();
    t.len() >= 3 && t.bytes().all(|b| b == b'-')
}

/// Undo the writer's C-style escaping of a quoted string; unquoted values are returned as they are.
pub(crate) fn unquote(v: &str) -> String {
    let Some(inner) = v.strip_prefix('"').and_then(|s| s.strip_suffix('"')).filter(|_| v.len() >= 2) else {
        return v.to_string();
    };
    let mut out = String::with_capacity(inner.len());
    let mut it = inner.chars();
    while let Some(c) = it.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match it.next() {
            Some('n') => out.push('\n'),
            Some('r') => out.push('\r'),
            Some('t') => out.push('\t'),
            Some(o) => out.push(o),
            None => out.push('\\'),
        }
    }
    out
}

/// Parse the AnyBody layout into a table plus initial poses, meta and notes from the constants.
pub(crate) fn parse(text: &str, file: &Path, opts: &ReadOptions) -> Result<Kinematics> {
    let ls = text::lines(text);
    let mut i = 0;
    let skip_blank = |i: &mut usize| {
        while *i < ls.len() && ls[*i].is_blank() {
            *i += 1;
        }
    };
    skip_blank(&mut i);
    if i >= ls.len() {
        return Err(Error::syntax(
            Location::new(file, 1, 1),
            "empty file; expected an AnyBody output file (header blocks or a column-name line, then data rows)",
        ));
    }
    let unterminated = |what: &str, start: usize| {
        Error::syntax(
            Location::new(file, ls.len(), 1),
            format!("end of file inside the {what} that starts on line {start}; expected a line of dashes closing it"),
        )
    };
    let mut study: Option<String> = None;
    if ls[i].text.trim_start().starts_with("----") && ls[i].text.contains("AnyBody Output File") {
        let start = ls[i].no;
        i += 1;
        loop {
            let Some(l) = ls.get(i) else { return Err(unterminated("title block", start)) };
            i += 1;
            if is_dashes(l.text) {
                break;
            }
            if let Some(s) = l.text.trim().strip_prefix("Study:") {
                study = Some(s.trim().to_string());
            }
        }
    }
    let mut constants: Vec<Constant> = Vec::new();
    let mut variables: Vec<(usize, String, usize)> = Vec::new();
    let mut var_line = 0;
    loop {
        skip_blank(&mut i);
        let Some(l) = ls.get(i) else { break };
        let head = l.text.trim();
        if head.starts_with("Constants (Name = Value):") {
            let start = l.no;
            i += 1;
            loop {
                let Some(c) = ls.get(i) else { return Err(unterminated("Constants block", start)) };
                i += 1;
                if is_dashes(c.text) {
                    break;
                }
                if c.is_blank() {
                    continue;
                }
                constants.push(constant(c, file)?);
            }
        } else if head.starts_with("Variables (Column# Name):") {
            let start = l.no;
            var_line = l.no;
            i += 1;
            loop {
                let Some(v) = ls.get(i) else { return Err(unterminated("Variables block", start)) };
                i += 1;
                if is_dashes(v.text) {
                    break;
                }
                if v.is_blank() {
                    continue;
                }
                variables.push(variable(v, file)?);
            }
        } else {
            break;
        }
    }

    let sep = constants
        .iter()
        .find(|c| c.name.ends_with(".SepSign"))
        .map(|c| unquote(&c.value))
        // A blank SepSign (`" "`, a tab) means whitespace-separated fields (variant B).
        .map(|s| s.trim().chars().next().map_or(Sep::Whitespace, Sep::Char));

    skip_blank(&mut i);
    let Some(first) = ls.get(i).copied() else {
        return Err(Error::syntax(
            Location::new(file, ls.len(), 1),
            "no column-name line and no data; expected the column names, then at least one row of numbers",
        ));
    };
    let sep = sep.unwrap_or_else(|| sniff(first.text));
    let first_is_data = text::split(first.text, sep).first().is_some_and(|f| f.text.parse::<f64>().is_ok());
    let (names, header_line, data_from) = if first_is_data {
        if variables.is_empty() {
            return Err(Error::syntax(
                Location::new(file, first.no, 1),
                "data row without column names; expected a column-name line (or a Variables block) before the data",
            ));
        }
        let names = variables.iter().map(|(_, n, col)| text::Name { text: n.clone(), col: *col }).collect::<Vec<_>>();
        (names, var_line, i)
    } else {
        (text::names(&first, sep, file)?, first.no, i + 1)
    };
    let rows = text::rows(&ls[data_from..], &names, header_line, &|_| sep, file)?;
    let table = Table { names, header_line, rows, last_line: ls.len() };
    let mut k = assemble(&table, file, AngleUnits::Native, opts, "AnyBody and kdfem files hold rotations in radians")?;

    let study = study.or_else(|| table.names[0].text.strip_suffix(".t").map(str::to_string));
    let (initial, meta, notes) = interpret_constants(&constants, study.as_deref(), file)?;
    match &mut k {
        Kinematics::SurfaceNodes(h) => {
            h.initial = initial;
            h.meta = meta;
            // Notes stored in the file first, then what this read found.
            let found = std::mem::take(&mut h.notes);
            h.notes = notes;
            h.notes.extend(found);
        }
        Kinematics::JointAngles(j) => {
            j.meta = meta;
            let found = std::mem::take(&mut j.notes);
            j.notes = notes;
            j.notes.extend(found);
        }
    }
    Ok(k)
}

/// Comma if the column-name line has one, else whitespace (variant B).
fn sniff(line: &str) -> Sep {
    if line.contains(',') {
        Sep::Char(',')
    } else if line.contains(';') {
        Sep::Char(';')
    } else {
        Sep::Whitespace
    }
}

/// `Name = Value`.
fn constant(l: &Line<'_>, file: &Path) -> Result<Constant> {
    let Some(eq) = l.text.find('=') else {
        return Err(Error::syntax(
            Location::new(file, l.no, 1),
            format!("`{}` in the Constants block; expected `Name = Value`", shown(l.text.trim())),
        ));
    };
    let name = l.text[..eq].trim();
    if name.is_empty() {
        return Err(Error::syntax(
            Location::new(file, l.no, l.text[..eq].chars().count() + 1),
            "missing constant name; expected `Name = Value`",
        ));
    }
    let after = &l.text[eq + 1..];
    let lead = after.len() - after.trim_start().len();
    let value_col = l.text[..eq + 1 + lead].chars().count() + 1;
    Ok(Constant { name: name.to_string(), value: after.trim().to_string(), line: l.no, value_col })
}

/// `colN  name`.
fn variable(l: &Line<'_>, file: &Path) -> Result<(usize, String, usize)> {
    let f = text::split(l.text, Sep::Whitespace);
    let n = f.first().and_then(|c| c.text.strip_prefix("col")).and_then(|d| d.parse::<usize>().ok());
    match (n, f.get(1)) {
        (Some(n), Some(name)) if f.len() == 2 => Ok((n, name.text.to_string(), name.col)),
        _ => Err(Error::syntax(
            Location::new(file, l.no, f.first().map_or(1, |c| c.col)),
            format!("`{}` in the Variables block; expected `col<N>  <name>`", shown(l.text.trim())),
        )),
    }
}

/// `{a, b, c}` → three numbers.
fn vec3(c: &Constant, s: &str, file: &Path) -> Result<Vector3<f64>> {
    let bad = || {
        Error::syntax(
            Location::new(file, c.line, c.value_col),
            format!(
                "value of `{}` is `{}`; expected `{{x, y, z}}` with three finite numbers",
                shown(&c.name),
                shown(s)
            ),
        )
    };
    let inner = s.trim().strip_prefix('{').and_then(|x| x.strip_suffix('}')).ok_or_else(bad)?;
    let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(bad)?;
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// `{{a, b, c}, {d, e, f}, {g, h, i}}` → the matrix, row by row.
fn mat3(c: &Constant, file: &Path) -> Result<Matrix3<f64>> {
    let bad = || {
        Error::syntax(
            Location::new(file, c.line, c.value_col),
            format!(
                "value of `{}` is not a 3×3 matrix; expected `{{{{..}},{{..}},{{..}}}}` written row by row",
                shown(&c.name)
            ),
        )
    };
    let inner = c.value.trim().strip_prefix('{').and_then(|x| x.strip_suffix('}')).ok_or_else(bad)?;
    let mut rows = Vec::new();
    let mut rest = inner.trim();
    while !rest.is_empty() {
        let open = rest.find('{').ok_or_else(bad)?;
        if !rest[..open].trim().trim_start_matches(',').trim().is_empty() {
            return Err(bad());
        }
        let close = rest[open..].find('}').ok_or_else(bad)? + open;
        rows.push(vec3(c, &rest[open..=close], file)?);
        rest = rest[close + 1..].trim();
    }
    if rows.len() != 3 {
        return Err(bad());
    }
    Ok(Matrix3::from_rows(&[rows[0].transpose(), rows[1].transpose(), rows[2].transpose()]))
}

type Interpreted = (BTreeMap<Unit, NodePair>, BTreeMap<String, String>, Vec<String>);

/// Initial surface-node poses (`…<Unit>.Upper.r0` etc.), meta (`<study>.<Key>`) and notes
/// (`<study>.Notes[i]`) from the constants; everything else (AnyBody's own settings) is ignored.
fn interpret_constants(cs: &[Constant], study: Option<&str>, file: &Path) -> Result<Interpreted> {
    #[derive(Default)]
    struct Partial {
        r: [Option<Vector3<f64>>; 2],
        a: [Option<Matrix3<f64>>; 2],
        line: usize,
    }
    let mut parts: BTreeMap<Unit, Partial> = BTreeMap::new();
    let mut meta = BTreeMap::new();
    let mut notes: Vec<(usize, String)> = Vec::new();
    for c in cs {
        let segs: Vec<&str> = c.name.rsplitn(4, '.').collect();
        // segs = [field, Upper|Lower, unit, rest…]
        if segs.len() >= 3 && (segs[1] == "Upper" || segs[1] == "Lower") && (segs[0] == "r0" || segs[0] == "Axes0") {
            let unit = match Unit::from_str(segs[2]) {
                Ok(u) => u,
                Err(e) => {
                    return Err(Error::invalid(
                        Location::new(file, c.line, 1),
                        format!("in constant `{}`: {e}", shown(&c.name)),
                    ))
                }
            };
            let which = usize::from(segs[1] == "Lower");
            let p = parts.entry(unit).or_default();
            p.line = p.line.max(c.line);
            if segs[0] == "r0" {
                p.r[which] = Some(vec3(c, &c.value, file)?);
            } else {
                let m = mat3(c, file)?;
                let pose = Pose { r: Vector3::zeros(), axes: m };
                if pose.orthonormality_error() > 1e-6 {
                    return Err(Error::invalid(
                        Location::new(file, c.line, c.value_col),
                        format!("`{}` is not a rotation; expected orthonormal right-handed axes", shown(&c.name)),
                    ));
                }
                p.a[which] = Some(m);
            }
            continue;
        }
        let Some(rest) = study.and_then(|s| c.name.strip_prefix(s)).and_then(|r| r.strip_prefix('.')) else {
            continue;
        };
        if let Some((base, ix)) = rest.strip_suffix(']').and_then(|r| r.split_once('[')) {
            if base == "Notes" {
                if let Ok(ix) = ix.parse::<usize>() {
                    notes.push((ix, unquote(&c.value)));
                }
            }
            continue;
        }
        if !rest.contains('.') && !rest.is_empty() {
            meta.insert(rest.to_string(), unquote(&c.value));
        }
    }
    let mut initial = BTreeMap::new();
    for (u, p) in parts {
        match (p.r, p.a) {
            ([Some(ru), Some(rl)], [Some(au), Some(al)]) => {
                initial.insert(u, NodePair { upper: Pose { r: ru, axes: au }, lower: Pose { r: rl, axes: al } });
            }
            _ => {
                let mut miss = Vec::new();
                for (k, w) in ["Upper", "Lower"].iter().enumerate() {
                    if p.r[k].is_none() {
                        miss.push(format!("`{u}.{w}.r0`"));
                    }
                    if p.a[k].is_none() {
                        miss.push(format!("`{u}.{w}.Axes0`"));
                    }
                }
                return Err(Error::invalid(
                    Location::new(file, p.line, 1),
                    format!("missing constant(s) {}; expected r0 and Axes0 for both surface nodes", miss.join(", ")),
                ));
            }
        }
    }
    notes.sort_by_key(|n| n.0);
    Ok((initial, meta, notes.into_iter().map(|n| n.1).collect()))
}
