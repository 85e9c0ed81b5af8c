//! `kdfem check` from the command line: exit codes, the JSON report, `--vks`, `--solve`.

use std::path::Path;
use std::process::Command;

fn kdfem(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr),
    )
}

const CLEAN: &str = "*NODE, NSET=N\n1, 0., 0., 0.\n2, 1., 0., 0.\n3, 0., 1., 0.\n4, 0., 0., 1.\n*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n*MATERIAL, NAME=M\n*ELASTIC\n100., 0.3\n*SOLID SECTION, ELSET=E, MATERIAL=M\n*STEP\n*STATIC\n*BOUNDARY\nN, 1, 3\n*END STEP\n";

#[test]
fn clean_deck_exits_0_and_broken_deck_exits_3_with_a_json_report() {
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.inp");
    std::fs::write(&ok, CLEAN).unwrap();
    let (code, text) = kdfem(&["check", ok.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    // The summary comes first: nodes, then elements per type.
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[2].contains("nodes: 4") && lines[3].contains("1 C3D4"), "{text}");

    let bad = dir.path().join("bad.inp");
    std::fs::write(&bad, CLEAN.replace("1, 1, 2, 3, 4", "1, 1, 2, 3, 44")).unwrap();
    let report = dir.path().join("r.json");
    let (code, text) = kdfem(&["check", bad.to_str().unwrap(), "--report", report.to_str().unwrap()]);
    assert_eq!(code, 3, "{text}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(v["schema"], "kdfem-check/1");
    assert_eq!(v["counts"]["error"], 1);
    let d = &v["diagnostics"][0];
    assert_eq!(d["code"], "KD-E020");
    assert_eq!(d["line"], 7);
    assert_eq!(d["column"], CLEAN.lines().nth(6).unwrap().rfind('4').unwrap() + 1);
    assert!(Path::new(d["file"].as_str().unwrap()).ends_with("bad.inp"));
    assert_eq!(v["summary"]["nodes"], 4);
}

#[test]
fn solve_writes_its_tables_next_to_the_deck() {
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.inp");
    std::fs::write(&ok, CLEAN).unwrap();
    let out = dir.path().join("res");
    std::fs::create_dir(&out).unwrap();
    let (code, text) = kdfem(&["check", ok.to_str().unwrap(), "--solve", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("increments converged"), "{text}");
    for ext in ["solve.json", "increments.csv", "cavity.csv", "pressure.svg"] {
        assert!(out.join(format!("ok.{ext}")).is_file(), "{ext} missing: {text}");
    }
}

#[test]
fn solve_with_vtu_writes_one_file_per_increment_and_the_series() {
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.inp");
    std::fs::write(&ok, CLEAN).unwrap();
    let (code, text) = kdfem(&["check", ok.to_str().unwrap(), "--solve", "--vtu"]);
    assert_eq!(code, 0, "{text}");
    // *STATIC without data: one increment of the whole step.
    assert!(text.contains("1 increments converged") && text.contains("1 VTU files"), "{text}");
    let vtu = std::fs::read_to_string(dir.path().join("ok_0001.vtu")).unwrap();
    assert!(vtu.contains("NumberOfPoints=\"4\" NumberOfCells=\"1\""), "{vtu}");
    let pvd = std::fs::read_to_string(dir.path().join("ok.pvd")).unwrap();
    assert!(pvd.contains("file=\"ok_0001.vtu\""), "{pvd}");
    // --vtu needs --solve.
    let (code, _) = kdfem(&["check", ok.to_str().unwrap(), "--vtu"]);
    assert_ne!(code, 0);
}

#[test]
fn vks_comparison_on_a_golden_deck() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let deck = root.join("tests/golden/sample_flexion_djr_txt.calculix.inp");
    let vks = root.join("fixtures/sample_flexion_djr.txt");
    let (code, text) =
        kdfem(&["check", deck.to_str().unwrap(), "--dialect", "calculix", "--vks", vks.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("max |ΔT| (m)") && text.contains("L4L5"), "{text}");
    // A deck without RP motions: the comparison says it compared nothing.
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.inp");
    std::fs::write(&ok, CLEAN).unwrap();
    let (code, text) = kdfem(&["check", ok.to_str().unwrap(), "--vks", vks.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(text.contains("KD-W402"), "{text}");
}

#[test]
fn unknown_dialect_is_a_usage_error() {
    let (code, text) = kdfem(&["check", "x.inp", "--dialect", "nastran"]);
    assert_ne!(code, 0);
    assert!(text.contains("nastran"), "{text}");
}

#[test]
fn solve_runs_c3d8i_with_its_modes_unless_told_mean_dilatation() {
    let dir = tempfile::tempdir().unwrap();
    let deck = dir.path().join("i.inp");
    let cube = "*NODE, NSET=N\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n\
        *ELEMENT, TYPE=C3D8I, ELSET=E\n1,1,2,3,4,5,6,7,8\n*MATERIAL, NAME=M\n*ELASTIC\n100., 0.3\n\
        *SOLID SECTION, ELSET=E, MATERIAL=M\n*STEP\n*STATIC\n*BOUNDARY\n1, 1, 3\n2, 2, 3\n3, 3\n4, 1\n4, 3\n\
        5, 1, 2\n5, 3, 3, -0.01\n6, 2\n6, 3, 3, -0.01\n7, 3, 3, -0.01\n8, 1\n8, 3, 3, -0.01\n*END STEP\n";
    std::fs::write(&deck, cube).unwrap();
    let note = "1 C3D8I element(s) solved as mean-dilatation C3D8";
    let (code, text) = kdfem(&["check", deck.to_str().unwrap(), "--solve"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("increments converged") && !text.contains(note), "{text}");
    let (code, text) = kdfem(&["check", deck.to_str().unwrap(), "--solve", "--c3d8i", "mean-dilatation"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("increments converged") && text.contains(note), "{text}");
    let (code, _) = kdfem(&["check", deck.to_str().unwrap(), "--solve", "--c3d8i", "reduced"]);
    assert_eq!(code, 2, "clap rejects an unknown treatment");
}

#[test]
fn solve_takes_a_force_tolerance_and_rejects_one_outside_0_to_1() {
    let dir = tempfile::tempdir().unwrap();
    let deck = dir.path().join("t.inp");
    // A neo-Hooke tetrahedron stretched 20 %: nonlinear, so a tighter tolerance needs more Newton iterations.
    let text = "*NODE, NSET=N\n1, 0., 0., 0.\n2, 1., 0., 0.\n3, 0., 1., 0.\n4, 0., 0., 1.\n\
        *ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n*MATERIAL, NAME=M\n*HYPERELASTIC, NEO HOOKE\n1., 0.1\n\
        *SOLID SECTION, ELSET=E, MATERIAL=M\n*STEP, NLGEOM\n*STATIC\n1., 1.\n*BOUNDARY\n1, 1, 3\n2, 2, 3\n3, 3\n\
        4, 1, 2\n4, 3, 3, 0.2\n*END STEP\n";
    std::fs::write(&deck, text).unwrap();
    let iterations = |tol: &str| {
        let out = dir.path().join(tol);
        let args = ["check", deck.to_str().unwrap(), "--solve", "--force-tol", tol, "-o", out.to_str().unwrap()];
        let (code, text) = kdfem(&args);
        assert_eq!(code, 0, "{text}");
        let csv = std::fs::read_to_string(out.join("t.increments.csv")).unwrap();
        let col = csv.lines().next().unwrap().split(',').position(|h| h == "iterations").unwrap();
        csv.lines().skip(1).map(|l| l.split(',').nth(col).unwrap().parse::<usize>().unwrap()).sum::<usize>()
    };
    let (loose, tight) = (iterations("1e-2"), iterations("1e-12"));
    assert!(tight > loose && loose >= 1, "{tight} iterations at 1e-12, {loose} at 1e-2");
    for bad in ["0", "1.5", "tight"] {
        let (code, text) = kdfem(&["check", deck.to_str().unwrap(), "--solve", "--force-tol", bad]);
        assert_eq!(code, 2, "{text}");
        assert!(text.contains("--force-tol") && text.contains(bad), "{text}");
    }
}

#[test]
fn a_missing_deck_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere.inp");
    let report = dir.path().join("r.json");
    let (code, text) = kdfem(&["check", missing.to_str().unwrap(), "--report", report.to_str().unwrap()]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("nowhere.inp"), "{text}");
    assert!(!report.exists(), "a report was written for a deck that does not exist");
}

#[test]
fn an_empty_or_cut_file_fails_the_check() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.inp");
    std::fs::write(&empty, "").unwrap();
    let (code, text) = kdfem(&["check", empty.to_str().unwrap()]);
    assert_eq!(code, 3, "{text}");
    assert!(text.contains("empty.inp:1:1") && text.contains("KD-E003"), "{text}");
    let cut = dir.path().join("cut.inp");
    std::fs::write(&cut, &CLEAN[..CLEAN.find("*ELEMENT").unwrap()]).unwrap();
    let (code, text) = kdfem(&["check", cut.to_str().unwrap()]);
    assert_eq!(code, 3, "{text}");
    assert!(text.contains("KD-E004"), "{text}");
}

#[test]
fn solve_never_succeeds_on_what_it_did_not_model() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let written = |stem: &str| {
        ["solve.json", "increments.csv", "cavity.csv", "pressure.svg"]
            .iter()
            .filter(|x| dir.path().join(format!("{stem}.{x}")).exists())
            .count()
    };
    // Only 2-D elements: nothing the solver models.
    let plane = "*NODE, NSET=N\n1, 0., 0.\n2, 1., 0.\n3, 1., 1.\n4, 0., 1.\n*ELEMENT, TYPE=CPS4, ELSET=E\n1, 1, 2, 3, 4\n*MATERIAL, NAME=M\n*ELASTIC\n100., 0.3\n*SOLID SECTION, ELSET=E, MATERIAL=M\n1.\n*STEP\n*STATIC\n*BOUNDARY\nN, 1, 2\n*END STEP\n";
    let p = dir.path().join("plane.inp");
    std::fs::write(&p, plane).unwrap();
    let (code, text) = kdfem(&["check", p.to_str().unwrap(), "--solve", "-o", d]);
    assert_eq!(code, 3, "{text}");
    assert!(text.contains("nothing to solve") && text.contains("CPS4"), "{text}");
    assert_eq!(written("plane"), 0, "files written for a solve that did not run");
    // The clean tetrahedron plus a 2-D element: refused unless --partial, which solves the tetrahedron.
    let mixed = CLEAN.replace(
        "*MATERIAL, NAME=M",
        "*NODE\n9, 0., 0., 5.\n10, 1., 0., 5.\n11, 1., 1., 5.\n12, 0., 1., 5.\n*ELEMENT, TYPE=CPS4, ELSET=P\n2, 9, 10, 11, 12\n*SOLID SECTION, ELSET=P, MATERIAL=M\n1.\n*MATERIAL, NAME=M",
    );
    let p = dir.path().join("mixed.inp");
    std::fs::write(&p, mixed).unwrap();
    let (code, text) = kdfem(&["check", p.to_str().unwrap(), "--solve", "-o", d]);
    assert_eq!(code, 3, "{text}");
    assert!(text.contains("not solved") && text.contains("--partial"), "{text}");
    assert_eq!(written("mixed"), 0);
    let (code, text) = kdfem(&["check", p.to_str().unwrap(), "--solve", "--partial", "-o", d]);
    assert_eq!(code, 0, "{text}");
    let json = std::fs::read_to_string(dir.path().join("mixed.solve.json")).unwrap();
    assert!(json.contains("\"left_out\"") && json.contains("CPS4"), "{json}");
}

#[test]
fn rules_are_listed_and_a_code_can_be_allowed() {
    let (code, text) = kdfem(&["check", "--list-rules"]);
    assert_eq!(code, 0, "{text}");
    for c in ["KD-E000", "KD-E005", "KD-W071", "KD-I082", "KD-C117", "KD-C120"] {
        assert!(text.lines().any(|l| l.starts_with(c)), "{c} not listed:\n{text}");
    }
    // The deck without its elements fails on KD-E004 only; allowing that code passes it.
    let dir = tempfile::tempdir().unwrap();
    let cut = dir.path().join("cut.inp");
    std::fs::write(&cut, &CLEAN[..CLEAN.find("*ELEMENT").unwrap()]).unwrap();
    let (code, text) = kdfem(&["check", cut.to_str().unwrap(), "--allow", "KD-E004"]);
    assert_eq!(code, 0, "{text}");
    assert!(!text.contains("KD-E004"), "{text}");
    // `--output` and the older `--out` both name the solve folder.
    let ok = dir.path().join("ok.inp");
    std::fs::write(&ok, CLEAN).unwrap();
    for flag in ["--output", "--out"] {
        let out = dir.path().join(flag.trim_start_matches('-'));
        let (code, text) = kdfem(&["check", ok.to_str().unwrap(), "--solve", flag, out.to_str().unwrap()]);
        assert_eq!(code, 0, "{flag}: {text}");
        assert!(out.join("ok.solve.json").is_file(), "{flag}: {text}");
    }
}
