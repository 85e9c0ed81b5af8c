//! The checker on real decks: the project's goldens (clean), the ABAQUS/CAE HGO disc deck
//! (summary counted independently from the raw text) and Debian's CalculiX examples (no panic,
//! every deck parses and gets a report).

use kdfem::check::{check_file, Options, Severity};
use kdfem::inp::{canonical, Dialect};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

const HGO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/corpus/gruber2024-l4l5-hgo");
const CCX: &str = "/usr/share/doc/calculix-ccx-test/examples";

#[test]
fn golden_decks_check_clean() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if !name.ends_with(".inp") {
            continue;
        }
        let dialect = if name.contains(".calculix.") { Dialect::Calculix } else { Dialect::Abaqus };
        let r = check_file(&p, &Options { dialect });
        n += 1;
        let faults: Vec<_> = r.diagnostics.iter().filter(|d| d.severity != Severity::Info).collect();
        assert!(faults.is_empty(), "{name}: {faults:#?}");
        assert!(r.replay.is_some(), "{name}: kdfem deck without replay");
    }
    // 7 MSD fixtures × 2 dialects, plus the disc decks.
    assert!(n >= 14, "{n} golden decks");
}

#[test]
fn golden_replay_matches_its_fixture() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let deck = root.join("tests/golden/sample_flexion_djr_txt.abaqus.inp");
    let mut r = check_file(&deck, &Options::default());
    let h =
        kdfem::msd_io::read_path(&root.join("fixtures/sample_flexion_djr.txt"), kdfem::msd_io::Format::Auto).unwrap();
    r.compare_with(&h, Path::new("sample"));
    let c = r.comparison.as_ref().unwrap();
    for d in c.iter() {
        if let Some((dt, dr)) = d.max {
            assert!(dt < 1e-9 && dr < 1e-9, "{:?}", d);
        }
    }
    assert!(!r.codes().contains(&"KD-W401"));
    // Another motion does not match: the comparison says so.
    let other =
        kdfem::msd_io::read_path(&root.join("fixtures/msd/anybody_b.txt"), kdfem::msd_io::Format::Auto).unwrap();
    let mut r2 = check_file(&deck, &Options::default());
    r2.compare_with(&other, Path::new("anybody_b"));
    assert!(r2.codes().contains(&"KD-W401"));
}

fn keyword_of(line: &str) -> Option<String> {
    let t = line.trim_start();
    (t.starts_with('*') && !t.starts_with("**")).then(|| canonical(t.split(',').next().unwrap_or("")))
}

fn param_of(line: &str, name: &str) -> Option<String> {
    line.split(',').skip(1).find_map(|p| {
        let (k, v) = p.split_once('=')?;
        (canonical(k) == name).then(|| v.trim().to_string())
    })
}

#[test]
fn hgo_deck_summary_counts_what_it_holds() {
    let dir = Path::new(HGO);
    if !dir.exists() {
        eprintln!("skipped: {HGO} not found");
        return;
    }
    let main = dir.join("JobHGO.inp");
    let r = check_file(&main, &Options::default());
    let raw = std::fs::read_to_string(&main).unwrap();
    let lines: Vec<&str> = raw.lines().collect();
    // Independent counts from the raw text: node lines of NodesHGO.inp; an element ends on a
    // data line not ending with a comma; names by keyword line.
    let nodes_raw = std::fs::read_to_string(dir.join("NodesHGO.inp")).unwrap();
    let n_nodes = nodes_raw.lines().filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('*')).count();
    let (mut n_elems, mut in_el, mut kind) = (0, false, String::new());
    let mut per_type: BTreeMap<String, usize> = BTreeMap::new();
    let (mut elsets, mut nsets, mut surfaces) = (HashSet::new(), HashSet::new(), HashSet::new());
    let count = |kw: &str| lines.iter().filter(|l| keyword_of(l).as_deref() == Some(kw)).count();
    for l in &lines {
        if let Some(kw) = keyword_of(l) {
            in_el = kw == "ELEMENT";
            if in_el {
                kind = param_of(l, "TYPE").unwrap().to_ascii_uppercase();
            }
            match kw.as_str() {
                "ELSET" => _ = elsets.insert(param_of(l, "ELSET").unwrap().to_ascii_uppercase()),
                "NSET" => _ = nsets.insert(param_of(l, "NSET").unwrap().to_ascii_uppercase()),
                "SURFACE" => _ = surfaces.insert(param_of(l, "NAME").unwrap().to_ascii_uppercase()),
                _ => {}
            }
        } else if in_el && !l.trim().is_empty() && !l.trim_start().starts_with("**") && !l.trim_end().ends_with(',') {
            n_elems += 1;
            *per_type.entry(kind.clone()).or_default() += 1;
        }
    }
    let s = r.summary.as_ref().expect("summary");
    assert_eq!(s.nodes, n_nodes);
    assert_eq!(s.element_total(), n_elems);
    assert_eq!(s.elements, per_type);
    assert_eq!(s.elsets, elsets.len());
    assert_eq!(s.nsets, nsets.len());
    assert_eq!(s.surfaces, surfaces.len());
    assert_eq!(s.materials, count("MATERIAL"));
    assert_eq!(s.sections, count("SOLID SECTION"));
    assert_eq!(s.steps, count("STEP"));
    assert_eq!(s.amplitudes, count("AMPLITUDE"));
    // The corpus ships without ReferencePoints.inp: reported as KD-E002 at its line, nothing else fatal.
    let includes: Vec<(usize, String)> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| keyword_of(l).as_deref() == Some("INCLUDE"))
        .map(|(i, l)| (i + 1, param_of(l, "INPUT").unwrap()))
        .collect();
    let missing: Vec<_> = includes.iter().filter(|(_, t)| !dir.join(t.replace('\\', "/")).exists()).collect();
    let e002: Vec<_> = r.diagnostics.iter().filter(|d| d.code == "KD-E002").collect();
    assert_eq!(e002.len(), missing.len());
    assert_eq!(e002[0].location.line, missing[0].0);
    assert!(!r.codes().contains(&"KD-E000") && !r.codes().contains(&"KD-E001"), "{:?}", r.codes());
    let unique: HashSet<String> = includes
        .iter()
        .filter(|(_, t)| dir.join(t.replace('\\', "/")).exists())
        .map(|(_, t)| t.to_ascii_uppercase())
        .collect();
    assert_eq!(s.files, 1 + unique.len());
    // Constraints and fields, counted from the raw text of the main file and its includes.
    let mut all_lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    for (_, t) in includes.iter().filter(|(_, t)| dir.join(t.replace('\\', "/")).exists()) {
        let text = std::fs::read_to_string(dir.join(t.replace('\\', "/"))).unwrap();
        all_lines.extend(text.lines().map(str::to_string));
    }
    for kw in ["COUPLING", "DISTRIBUTION", "ORIENTATION"] {
        let raw = all_lines.iter().filter(|l| keyword_of(l).as_deref() == Some(kw)).count();
        assert!(raw > 0, "{kw}");
        assert_eq!(s.constraints.get(kw).copied().unwrap_or(0), raw, "{kw}");
    }
    // C3D20H elements all pass the Jacobian check (the published model runs in ABAQUS).
    assert!(!r.codes().contains(&"KD-E201"), "{}", r.text());
    // In the calculix dialect the HGO materials, parts and hybrid elements are all flagged.
    let rc = check_file(&main, &Options { dialect: Dialect::Calculix });
    for code in ["KD-C109", "KD-C110", "KD-C114"] {
        assert!(rc.codes().contains(&code), "{code} missing");
    }
    eprintln!("{}", r.text().lines().take(8).collect::<Vec<_>>().join("\n"));
}

/// The published deck includes `ReferencePoints.inp`, which the corpus does not ship. With a
/// stand-in written here (two reference nodes 20 mm above and below the disc's node cloud, named
/// as the deck's couplings and BCs use them), every include resolves and the deck checks clean.
#[test]
fn hgo_deck_with_its_reference_points_checks_clean() {
    let src = Path::new(HGO);
    if !src.exists() {
        eprintln!("skipped: {HGO} not found");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    copy_tree(src, dir);
    let nodes_raw = std::fs::read_to_string(src.join("NodesHGO.inp")).unwrap();
    let pts: Vec<[f64; 3]> = nodes_raw
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('*'))
        .map(|l| {
            let f: Vec<f64> = l.split(',').skip(1).map(|x| x.trim().parse().unwrap()).collect();
            [f[0], f[1], f[2]]
        })
        .collect();
    let mean = |a: usize| pts.iter().map(|p| p[a]).sum::<f64>() / pts.len() as f64;
    let (zlo, zhi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p[2]), hi.max(p[2])));
    let (cx, cy) = (mean(0), mean(1));
    let rp = format!(
        "*Node\n1, {cx}, {cy}, {}\n*Node\n2, {cx}, {cy}, {}\n*Nset, nset=RP-Load\n1,\n*Nset, nset=RP-Encastre\n2,\n",
        zhi + 20.0,
        zlo - 20.0
    );
    std::fs::write(dir.join("ReferencePoints.inp"), rp).unwrap();
    let main = dir.join("JobHGO.inp");
    let r = check_file(&main, &Options::default());
    assert!(!r.has_errors(), "{}", r.text());
    assert!(r.diagnostics.iter().all(|d| d.severity == Severity::Info), "{}", r.text());
    let raw = std::fs::read_to_string(&main).unwrap();
    let includes: HashSet<String> = raw
        .lines()
        .filter(|l| keyword_of(l).as_deref() == Some("INCLUDE"))
        .map(|l| param_of(l, "INPUT").unwrap().to_ascii_uppercase())
        .collect();
    let s = r.summary.as_ref().expect("summary");
    assert_eq!(s.files, 1 + includes.len(), "every include read");
    // The assembly's two reference nodes come on top of the part's nodes.
    assert_eq!(s.nodes, pts.len() + 2);
    assert_eq!(s.constraints.get("COUPLING"), Some(&2));
}

fn copy_tree(src: &Path, dst: &Path) {
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        let to = dst.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            std::fs::create_dir_all(&to).unwrap();
            copy_tree(&e.path(), &to);
        } else {
            std::fs::copy(e.path(), &to).unwrap();
        }
    }
}

fn gunzip(src: &Path, dst: &Path) -> bool {
    let Ok(f) = std::fs::File::create(dst) else { return false };
    std::process::Command::new("gzip").arg("-dc").arg(src).stdout(f).status().map(|s| s.success()).unwrap_or(false)
}

fn collect(dir: &Path, tmp: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    let mut names: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    names.sort();
    for p in names {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("").to_string();
        if p.is_dir() {
            collect(&p, tmp, out);
        } else if name.ends_with(".inp") {
            out.push(p);
        } else if let Some(stem) = name.strip_suffix(".inp.gz") {
            let o = tmp.join(format!("{stem}.inp"));
            if gunzip(&p, &o) {
                out.push(o);
            }
        }
    }
}

#[test]
fn calculix_examples_get_a_report() {
    let tmp = tempfile::tempdir().unwrap();
    let mut decks = Vec::new();
    collect(Path::new(CCX), tmp.path(), &mut decks);
    if decks.is_empty() {
        eprintln!("skipped: {CCX} not found (Debian package calculix-ccx-test)");
        return;
    }
    let (mut parsed, mut clean, mut with_errors) = (0, 0, 0);
    let mut fired: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut unreadable = Vec::new();
    for p in &decks {
        let r = check_file(p, &Options { dialect: Dialect::Calculix });
        assert!(!r.text().is_empty());
        let _ = serde_json::to_string(&r.to_json()).unwrap();
        if r.codes().contains(&"KD-E000") {
            unreadable.push(format!("{}: {}", p.display(), r.diagnostics[0].message));
            continue;
        }
        parsed += 1;
        if r.has_errors() {
            with_errors += 1;
        } else {
            clean += 1;
        }
        for c in r.codes() {
            *fired.entry(c).or_default() += 1;
        }
    }
    eprintln!(
        "ccx examples: {} decks, {parsed} parsed, {clean} without errors, {with_errors} with errors",
        decks.len()
    );
    eprintln!("rules fired (findings per code): {fired:?}");
    assert!(unreadable.is_empty(), "{unreadable:#?}");
}
