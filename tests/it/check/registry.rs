//! The rule registry is the one list of the checker's codes: docs/reference/check-codes.md shows exactly it, every code the
//! check modules emit is in it, every code in it is emitted somewhere, and each finding carries the
//! registry's severity.

use kdfem::check::registry::{rule_of, Table, RULES};
use kdfem::check::{check_file, Options, Severity};
use kdfem::inp::Dialect;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The rows of docs/reference/check-codes.md's rule tables: (code, severity, what it finds, table).
fn doc_rows() -> Vec<(String, String, String, Table)> {
    let doc = std::fs::read_to_string(root().join("docs/reference/check-codes.md")).unwrap();
    let mut table = None;
    let mut rows = Vec::new();
    for line in doc.lines() {
        if line.starts_with("| code | severity | rule |") {
            table = Some(Table::Rules);
        } else if line.starts_with("| code | severity | trap |") {
            table = Some(Table::Calculix);
        }
        let Some(inner) = line.strip_prefix("| KD-").and_then(|l| l.strip_suffix(" |")) else { continue };
        let mut cells = inner.splitn(3, " | ");
        let (code, sev, finds) = (cells.next().unwrap(), cells.next().unwrap(), cells.next().unwrap());
        rows.push((format!("KD-{code}"), sev.to_string(), finds.to_string(), table.expect("a row before a table")));
    }
    rows
}

#[test]
fn docs_show_the_registry_row_by_row() {
    let rows = doc_rows();
    let reg: Vec<_> = RULES
        .iter()
        .map(|r| (r.code.to_string(), r.severity.name().to_string(), r.finds.to_string(), r.table))
        .collect();
    for (i, (d, r)) in rows.iter().zip(&reg).enumerate() {
        assert_eq!(d, r, "row {i} of docs/reference/check-codes.md differs from the registry");
    }
    assert_eq!(
        rows.len(),
        reg.len(),
        "docs/reference/check-codes.md has {} rule rows, the registry {}",
        rows.len(),
        reg.len()
    );
    let codes: BTreeSet<_> = RULES.iter().map(|r| r.code).collect();
    assert_eq!(codes.len(), RULES.len(), "a code is registered twice");
    for r in RULES {
        let letter = r.code.as_bytes()[3];
        let expected = match r.table {
            Table::Calculix => b'C',
            Table::Rules => match r.severity {
                Severity::Error => b'E',
                Severity::Warning => b'W',
                Severity::Info => b'I',
            },
        };
        assert_eq!(letter, expected, "{}: the letter does not say its severity or table", r.code);
    }
}

/// Every `"KD-…"` literal of `src/` outside the registry, with the severity written right after it when
/// the call has the usual `push(code, Severity::…, …)` shape.
fn emitted() -> Vec<(PathBuf, String, Option<String>)> {
    let mut out = Vec::new();
    let mut stack = vec![root().join("src")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_none_or(|x| x != "rs") || p.ends_with("check/registry.rs") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            let mut rest = text.as_str();
            while let Some(i) = rest.find("\"KD-") {
                let lit = &rest[i + 1..];
                let code: String = lit.chars().take(7).collect();
                rest = &lit[7..];
                if !(code.len() == 7 && code[4..].chars().all(|c| c.is_ascii_digit())) {
                    continue;
                }
                let after = rest.trim_start_matches('"').trim_start_matches(',').trim_start();
                let sev =
                    after.strip_prefix("Severity::").map(|s| s.chars().take_while(char::is_ascii_alphabetic).collect());
                out.push((p.clone(), code, sev));
            }
        }
    }
    out
}

#[test]
fn every_emitted_code_is_registered_with_its_severity_and_every_rule_is_emitted() {
    let emitted = emitted();
    assert!(emitted.len() > 90, "only {} code literals found in src/", emitted.len());
    for (file, code, sev) in &emitted {
        let rule = rule_of(code).unwrap_or_else(|| panic!("{}: {code} is not in the registry", file.display()));
        if let Some(sev) = sev {
            assert_eq!(format!("{:?}", rule.severity), *sev, "{}: {code} emitted as {sev}", file.display());
        }
    }
    let used: BTreeSet<&str> = emitted.iter().map(|(_, c, _)| c.as_str()).collect();
    let unused: Vec<_> = RULES.iter().map(|r| r.code).filter(|c| !used.contains(c)).collect();
    assert!(unused.is_empty(), "registered but never emitted: {unused:?}");
}

#[test]
fn findings_on_real_decks_carry_the_registry_severity() {
    let mut decks: Vec<PathBuf> = Vec::new();
    for dir in [root().join("tests/golden"), root().join("../shared/corpus"), root().join("fixtures")] {
        let mut stack = vec![dir];
        while let Some(d) = stack.pop() {
            let Ok(rd) = std::fs::read_dir(&d) else { continue };
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("inp")) {
                    decks.push(p);
                }
            }
        }
    }
    assert!(decks.len() >= 14, "{} decks", decks.len());
    let mut findings = 0;
    for deck in &decks {
        for dialect in [Dialect::Abaqus, Dialect::Calculix] {
            for d in check_file(deck, &Options { dialect }).diagnostics {
                let rule =
                    rule_of(d.code).unwrap_or_else(|| panic!("{}: {} is not registered", deck.display(), d.code));
                assert_eq!(d.severity, rule.severity, "{}: {} {}", deck.display(), d.code, d.message);
                findings += 1;
            }
        }
    }
    assert!(findings > 0);
}
