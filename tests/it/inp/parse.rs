//! Parser: every syntax feature, and error locations (file, line and column).

use kdfem::inp::{self, parse_file, parse_str, Deck, ParseOptions};
use kdfem::{Error, Location};
use std::path::Path;

fn p(text: &str) -> Deck {
    parse_str(text, Path::new("t.inp")).unwrap_or_else(|e| panic!("parse failed: {e}"))
}

fn err_at(r: kdfem::error::Result<Deck>) -> (Location, String) {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => {
            let msg = e.to_string();
            (e.location().cloned().unwrap_or_else(|| panic!("no location: {msg}")), msg)
        }
    }
}

fn fields(d: &Deck, card: usize, line: usize) -> Vec<String> {
    d.cards[card].data.get(line).map(|l| l.fields().map(str::to_string).collect()).unwrap_or_default()
}

#[test]
fn comments_blank_lines_and_crlf() {
    let d = p("** a comment\r\n*HEADING\r\nTitle line\r\n\r\n**\r\n*NODE\r\n1, 0., 1., 2.\r\n   \r\n2, 3., 4., 5.\r\n");
    assert_eq!(d.cards.len(), 2);
    assert_eq!(d.cards[0].keyword, "HEADING");
    assert_eq!(fields(&d, 0, 0), ["Title line"]);
    assert_eq!(d.cards[1].data.len(), 2);
    assert_eq!(fields(&d, 1, 1), ["2", "3.", "4.", "5."]);
    assert_eq!(d.cards[1].span.line, 6);
    assert_eq!(d.cards[1].data.get(1).map(|l| l.line()), Some(9));
}

#[test]
fn keywords_and_parameters_are_case_insensitive() {
    let d = p("*rigid  body, ref node=RP_a, Elset=Bone\n*Solid Section, elset=Disc, MATERIAL=Annulus\n");
    assert_eq!(d.cards[0].keyword, "RIGID BODY");
    assert_eq!(d.cards[0].params[0].name, "REF NODE");
    assert_eq!(d.cards[0].get("ref node"), Some("RP_a"), "value keeps its case");
    assert_eq!(d.cards[0].get("ELSET"), Some("Bone"));
    assert!(d.cards[1].is("solid section"));
    assert_eq!(d.cards[1].get("material"), Some("Annulus"));
}

#[test]
fn quoted_values_and_flags() {
    let d = p("*SURFACE, NAME=\"top face, left\" , TYPE=ELEMENT, internal\n*STEP, NLGEOM, INC=100\n");
    assert_eq!(d.cards[0].get("NAME"), Some("top face, left"));
    assert_eq!(d.cards[0].get("TYPE"), Some("ELEMENT"));
    assert!(d.cards[0].has("INTERNAL"));
    assert_eq!(d.cards[0].get("INTERNAL"), None);
    assert_eq!(d.cards[1].params.len(), 2);
}

#[test]
fn continued_keyword_line() {
    let d = p("*RIGID BODY, NSET=TOP,\n   REF NODE=9001,\n ROT NODE=9002\n*NODE\n9001, 0, 0, 0\n");
    assert_eq!(d.cards.len(), 2);
    let names: Vec<&str> = d.cards[0].params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["NSET", "REF NODE", "ROT NODE"]);
    assert_eq!(d.cards[0].get("ROT NODE"), Some("9002"));
    // Column of a parameter on a continuation line: ` ROT NODE` starts at column 2 of line 3.
    assert_eq!(d.cards[0].param_position("ROT NODE"), Some((3, 2)));
}

#[test]
fn element_data_line_continuation() {
    let text = "*ELEMENT, TYPE=C3D20H, ELSET=E\n 1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,\n** comment inside\n   16, 17, 18, 19, 20\n2, 1,2,3,4,5,6,7,8,\n9,10,11,12,13,14,15,16,\n17,18,19,20\n";
    let d = p(text);
    assert_eq!(d.cards[0].data.len(), 2);
    let l0 = fields(&d, 0, 0);
    assert_eq!(l0.len(), 21);
    assert_eq!(l0[0], "1");
    assert_eq!(l0[20], "20");
    assert_eq!(
        fields(&d, 0, 1),
        fields(&d, 0, 0)[..]
            .iter()
            .enumerate()
            .map(|(i, f)| if i == 0 { "2".into() } else { f.clone() })
            .collect::<Vec<_>>()
    );
    // Only *ELEMENT continues: a set line ending with a comma keeps its empty last entry.
    let d = p("*NSET, NSET=A\n1, 2,\n3\n");
    assert_eq!(d.cards[0].data.len(), 2);
    assert_eq!(fields(&d, 0, 0), ["1", "2", ""]);
}

#[test]
fn numbers_and_blank_fields_are_robust() {
    let d = p("*NODE\n1, 1.e-3, 1E+000 , .5\n2, -0., , \n3,2.\t,\t3.  ,4.\n");
    let m = inp::resolve(&d).unwrap();
    assert_eq!(m.node(1).map(|n| n.xyz), Some([0.001, 1.0, 0.5]));
    assert_eq!(m.node(2).map(|n| n.xyz), Some([-0.0, 0.0, 0.0]));
    assert_eq!(m.node(3).map(|n| n.xyz), Some([2.0, 3.0, 4.0]));
    assert_eq!(fields(&d, 0, 1), ["2", "-0.", "", ""]);
}

#[test]
fn unknown_keywords_are_kept() {
    let d = p("*FLUID CAVITY, NAME=NP, REF NODE=9100\n*WHATEVER, X=1\na, b\n");
    assert_eq!(d.cards.len(), 2);
    assert_eq!(d.cards[1].keyword, "WHATEVER");
    assert!(inp::resolve(&d).is_ok());
}

#[test]
fn malformed_node_number_has_line_and_column() {
    let (at, msg) = err_at(parse_str("*HEADING\n*NODE\n1, 0., 0., 0.\n2,  1.0, 2.x5, 0.\n", Path::new("m.inp")));
    assert_eq!(at, Location::new("m.inp", 4, 10), "{msg}");
    assert!(msg.contains("2.x5"), "{msg}");
    let (at, _) = err_at(parse_str("*NODE\n  x1, 0., 0., 0.\n", Path::new("m.inp")));
    assert_eq!((at.line, at.column), (2, 3));
    let (at, _) = err_at(parse_str("*ELEMENT, TYPE=C3D8\n1, 1, 2, 3, 4, 5, 6, 7, eight\n", Path::new("m.inp")));
    assert_eq!((at.line, at.column), (2, 25));
}

#[test]
fn unterminated_quote_is_a_syntax_error() {
    let (at, _) = err_at(parse_str("*NODE\n*SURFACE, NAME=\"abc\n", Path::new("q.inp")));
    assert_eq!(at.line, 2);
    assert!(matches!(parse_str("*SURFACE, NAME=\"abc\" x\n", Path::new("q.inp")), Err(Error::Syntax { .. })));
}

#[test]
fn include_windows_paths_and_files() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("MAT").join("HGO")).unwrap();
    std::fs::write(dir.path().join("MAT/HGO/elastic.inp"), "210000., 0.3").unwrap();
    std::fs::write(dir.path().join("nodes.inp"), "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n").unwrap();
    let main = dir.path().join("main.inp");
    std::fs::write(
        &main,
        "*HEADING\n*Include, input=nodes.inp\n*MATERIAL, NAME=Steel\n*ELASTIC\n *Include, input=.\\MAT\\HGO\\elastic.inp\n*NSET, NSET=ALL\n1, 2\n",
    )
    .unwrap();
    let d = parse_file(&main).unwrap();
    let kws: Vec<&str> = d.cards.iter().map(|c| c.keyword.as_str()).collect();
    assert_eq!(kws, ["HEADING", "NODE", "MATERIAL", "ELASTIC", "NSET"]);
    // The included data line continues the card that was open (*ELASTIC).
    assert_eq!(fields(&d, 3, 0), ["210000.", "0.3"]);
    assert_eq!(d.files.len(), 3);
    assert_eq!(d.files[d.cards[1].span.file as usize], dir.path().join("nodes.inp"));
    // Keep mode touches no file.
    let opts = ParseOptions { resolve_includes: false, ..ParseOptions::default() };
    let d = inp::parse_file_with(&main, &opts).unwrap();
    assert_eq!(d.cards_named("INCLUDE").count(), 2);
}

#[test]
fn include_not_found_names_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let main = dir.path().join("main.inp");
    std::fs::write(&main, "*HEADING\n** x\n*INCLUDE,  INPUT=missing.inp\n").unwrap();
    let (at, msg) = err_at(parse_file(&main));
    assert_eq!(at, Location::new(&main, 3, 12), "{msg}");
    assert!(msg.contains("missing.inp"), "{msg}");
    let opts = ParseOptions { missing_includes_ok: true, ..ParseOptions::default() };
    let d = inp::parse_file_with(&main, &opts).unwrap();
    assert_eq!(d.cards.len(), 2);
    assert_eq!(d.cards[1].get("INPUT"), Some("missing.inp"));
}

#[test]
fn include_cycle_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.inp"), "*HEADING\n*INCLUDE, INPUT=b.inp\n").unwrap();
    std::fs::write(dir.path().join("b.inp"), "*NODE\n1,0,0,0\n*INCLUDE, INPUT=a.inp\n").unwrap();
    let (at, msg) = err_at(parse_file(&dir.path().join("a.inp")));
    assert!(msg.contains("cycle"), "{msg}");
    assert_eq!(at.file, dir.path().join("b.inp"));
    assert_eq!((at.line, at.column), (3, 11));
}

#[test]
fn never_panics_on_odd_input() {
    for t in [
        "",
        "*",
        "**",
        "*,",
        "*, =",
        "*K,,,",
        ",\n,",
        "*K, A=\"\"",
        "*ELEMENT, TYPE=C3D8\n,\n",
        "*ELEMENT\n1,\n",
        "*K\n\u{a0}*x",
        "*NODE\n1\n",
        "* *A\n",
        "\n\n\r\r\n*",
        "*K, A=\"x,\ny\"",
    ] {
        if let Ok(d) = parse_str(t, Path::new("odd.inp")) {
            let _ = inp::resolve(&d);
            for dialect in [inp::Dialect::Abaqus, inp::Dialect::Calculix] {
                if let Ok(s) = inp::write(&d, dialect) {
                    assert_eq!(parse_str(&s, Path::new("odd.inp")).ok().as_ref(), Some(&d), "{t:?} -> {s:?}");
                }
            }
        }
    }
}

#[test]
fn input_parameter_supplies_data_lines() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("Mesh")).unwrap();
    std::fs::write(dir.path().join("Mesh/Nodes.inp"), "1, 0., 0., 0.\n2, 1., 0., 0.\n").unwrap();
    let main = dir.path().join("main.inp");
    // Written on Windows: the case of the path differs from the file on disk.
    std::fs::write(&main, "*NODE, NSET=ALL, INPUT=mesh\\NODES.INP\n3, 2., 0., 0.\n").unwrap();
    let d = parse_file(&main).unwrap();
    assert_eq!(d.cards.len(), 1);
    assert_eq!(d.cards[0].params.len(), 1, "INPUT is consumed");
    assert_eq!(d.cards[0].data.len(), 3);
    assert_eq!(fields(&d, 0, 2), ["3", "2.", "0.", "0."]);
    assert_eq!(d.files.len(), 2);
}
