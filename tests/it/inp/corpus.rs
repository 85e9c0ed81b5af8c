//! Real decks: the ABAQUS/CAE L4-L5 HGO disc deck and the CalculiX example decks.
//!
//! Expected counts are derived here from the raw text with simple line rules, independently of
//! the parser (the same numbers as `grep`/`awk` on the files).

use kdfem::inp::{self, parse_file, parse_file_with, parse_str_with, Deck, Dialect, ParseOptions};
use kdfem::Error;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

const HGO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/corpus/gruber2024-l4l5-hgo");
const CCX: &str = "/usr/share/doc/calculix-ccx-test/examples/test";

fn lenient() -> ParseOptions {
    ParseOptions { missing_includes_ok: true, ..ParseOptions::default() }
}

fn keyword_of(line: &str) -> Option<String> {
    let t = line.trim_start();
    (t.starts_with('*') && !t.starts_with("**")).then(|| inp::canonical(t.split(',').next().unwrap_or("")))
}

fn param_of(line: &str, name: &str) -> Option<String> {
    line.split(',').skip(1).find_map(|p| {
        let (k, v) = p.split_once('=')?;
        (inp::canonical(k) == name).then(|| v.trim().to_string())
    })
}

fn round_trip(d: &Deck, dialect: Dialect) {
    let s = inp::write(d, dialect).unwrap_or_else(|e| panic!("write: {e}"));
    // Unresolved *INCLUDE cards must stay cards on the way back.
    let keep = ParseOptions { resolve_includes: false, ..ParseOptions::default() };
    let back = parse_str_with(&s, Path::new("rt.inp"), &keep).unwrap_or_else(|e| panic!("reparse: {e}"));
    if dialect == Dialect::Calculix && inp::is_hierarchical(d) {
        assert!(back == d.flattened().unwrap(), "calculix round trip");
    } else {
        assert!(back == *d, "{dialect:?} round trip");
    }
}

#[test]
fn hgo_deck_parses_with_all_includes() {
    let dir = Path::new(HGO);
    if !dir.exists() {
        eprintln!("skipped: {HGO} not found");
        return;
    }
    let main = dir.join("JobHGO.inp");
    let raw = std::fs::read_to_string(&main).unwrap();
    let lines: Vec<&str> = raw.lines().collect();

    // Include targets (Windows paths) and which of them exist: the corpus ships without
    // ReferencePoints.inp, so a strict parse must stop there, naming file, line and column.
    let mut targets: Vec<(usize, String)> = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if keyword_of(l).as_deref() == Some("INCLUDE") {
            targets.push((i + 1, param_of(l, "INPUT").unwrap()));
        }
    }
    let exists = |t: &str| dir.join(t.replace('\\', "/")).exists();
    let missing: Vec<&(usize, String)> = targets.iter().filter(|(_, t)| !exists(t)).collect();
    match missing.as_slice() {
        [] => assert!(parse_file(&main).is_ok(), "all includes present: strict parse must succeed"),
        [(miss_line, miss_name)] => match parse_file(&main) {
            Err(Error::Invalid { at, message }) => {
                assert_eq!(at.file, main);
                assert_eq!(at.line, *miss_line);
                let col = lines[miss_line - 1].find("input").unwrap() + 1;
                assert_eq!(at.column, col);
                assert!(message.contains(miss_name.as_str()), "{message}");
            }
            other => panic!("expected the missing include error, got {other:?}"),
        },
        more => panic!("unexpected missing includes: {more:?}"),
    }

    let d = parse_file_with(&main, &lenient()).unwrap();
    let unique: HashSet<String> =
        targets.iter().filter(|(_, t)| exists(t)).map(|(_, t)| t.to_ascii_uppercase()).collect();
    assert_eq!(d.files.len(), 1 + unique.len());
    assert_eq!(d.cards_named("INCLUDE").count(), missing.len());

    // Raw counts: nodes are the data lines of NodesHGO.inp; an element ends on a line that does
    // not end with a comma; sets/materials/sections by their keyword lines.
    let nodes_raw = std::fs::read_to_string(dir.join("NodesHGO.inp")).unwrap();
    let n_nodes = nodes_raw.lines().filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('*')).count();
    let mut n_elems = 0;
    let mut in_el = false;
    let mut scope = "";
    let mut elsets = HashSet::new();
    let mut nsets = HashSet::new();
    let mut surfaces = HashSet::new();
    let count = |kw: &str| lines.iter().filter(|l| keyword_of(l).as_deref() == Some(kw)).count();
    let (n_mat, n_sec) = (count("MATERIAL"), count("SOLID SECTION"));
    for l in &lines {
        if let Some(kw) = keyword_of(l) {
            in_el = kw == "ELEMENT";
            match kw.as_str() {
                "PART" => scope = "IVD_L4L5.",
                "END PART" => scope = "",
                "ELSET" => _ = elsets.insert(format!("{scope}{}", param_of(l, "ELSET").unwrap().to_ascii_uppercase())),
                "NSET" => _ = nsets.insert(format!("{scope}{}", param_of(l, "NSET").unwrap().to_ascii_uppercase())),
                "SURFACE" => {
                    _ = surfaces.insert(format!("{scope}{}", param_of(l, "NAME").unwrap().to_ascii_uppercase()))
                }
                _ => {}
            }
        } else if in_el && !l.trim().is_empty() && !l.trim_start().starts_with("**") && !l.trim_end().ends_with(',') {
            n_elems += 1;
        }
    }
    let m = inp::resolve(&d).unwrap_or_else(|e| panic!("resolve: {e}"));
    assert_eq!(m.nodes().len(), n_nodes);
    assert_eq!(m.elements().len(), n_elems);
    assert!(m.elements().iter().all(|e| &*e.kind == "C3D20H" && e.nodes.len() == 20));
    assert_eq!(m.elsets.len(), elsets.len());
    assert_eq!(m.nsets.len(), nsets.len());
    assert_eq!(m.surfaces.len(), surfaces.len());
    assert_eq!(m.materials.len(), n_mat);
    assert_eq!(m.sections.len(), n_sec);
    for s in &m.sections {
        assert!(m.materials.contains(s.material.as_deref().unwrap_or("")), "{:?}", s.material);
        assert!(s.elset.starts_with("IVD_L4L5."), "{}", s.elset);
    }
    // Every *ANISOTROPIC HYPERELASTIC got its constants from an included side file.
    let hgo = m.materials.iter().flat_map(|x| &x.options).filter(|c| c.is("ANISOTROPIC HYPERELASTIC")).count();
    assert_eq!(hgo, count("ANISOTROPIC HYPERELASTIC"));
    assert!(m.materials.iter().flat_map(|x| &x.options).all(|c| !c.data.is_empty()));
    assert_eq!(m.steps.len(), 1);
    assert_eq!(m.steps[0].procedure.as_ref().map(|c| c.keyword.as_str()), Some("STATIC"));
    // The first element's 21 numbers span two source lines.
    let first = m.element(1).unwrap();
    assert_eq!(first.nodes[..3], [1, 43, 748]);
    assert_eq!(first.nodes[19], 24024);

    round_trip(&d, Dialect::Abaqus);
    round_trip(&d, Dialect::Calculix);
}

fn gunzip(src: &Path, dst: &Path) -> bool {
    std::process::Command::new("gzip")
        .arg("-dc")
        .arg(src)
        .stdout(match std::fs::File::create(dst) {
            Ok(f) => f,
            Err(_) => return false,
        })
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

#[test]
fn calculix_examples_parse() {
    let dir = Path::new(CCX);
    let Ok(rd) = std::fs::read_dir(dir) else {
        eprintln!("skipped: {CCX} not found (Debian package calculix-ccx-test)");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut decks: Vec<PathBuf> = Vec::new();
    let mut gz = 0;
    let mut names: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    names.sort();
    for p in names {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("").to_string();
        if name.ends_with(".inp") {
            decks.push(p);
        } else if let Some(stem) = name.strip_suffix(".inp.gz") {
            let out = tmp.path().join(format!("{stem}.inp"));
            if gunzip(&p, &out) {
                gz += 1;
                decks.push(out);
            }
        }
    }
    let (mut parsed, mut parse_fail, mut other_fail, mut resolved) = (0, Vec::new(), Vec::new(), 0);
    for p in &decks {
        match parse_file(p) {
            Ok(d) => {
                parsed += 1;
                round_trip(&d, Dialect::Abaqus);
                round_trip(&d, Dialect::Calculix);
                if inp::resolve(&d).is_ok() {
                    resolved += 1;
                }
            }
            Err(e @ Error::Syntax { .. }) => parse_fail.push(e.to_string()),
            Err(e) => other_fail.push(e.to_string()),
        }
    }
    eprintln!(
        "ccx examples: {} decks ({gz} from .gz), {parsed} parsed, {} parser failures, {} other (includes/io), {resolved} resolved",
        decks.len(),
        parse_fail.len(),
        other_fail.len()
    );
    for f in &other_fail {
        eprintln!("  other: {f}");
    }
    assert!(parse_fail.is_empty(), "parser failures: {parse_fail:#?}");
    assert!(parsed > 0);
}
