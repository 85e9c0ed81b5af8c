//! Writer: parse(write(d)) == d in both dialects, per-line limits, and content it refuses.

use kdfem::inp::{self, parse_str, write, Card, Deck, Dialect};
use std::path::Path;

fn p(text: &str) -> Deck {
    parse_str(text, Path::new("t.inp")).unwrap_or_else(|e| panic!("parse failed: {e}"))
}

fn round_trip(d: &Deck) {
    for dialect in [Dialect::Abaqus, Dialect::Calculix] {
        let s = write(d, dialect).unwrap_or_else(|e| panic!("write failed: {e}"));
        let back = parse_str(&s, Path::new("w.inp")).unwrap_or_else(|e| panic!("reparse failed: {e}\n{s}"));
        let want = if dialect == Dialect::Calculix { d.flattened().unwrap() } else { d.clone() };
        assert_eq!(back, want, "{dialect:?}:\n{s}");
        // The written text is a fixed point.
        assert_eq!(write(&back, dialect).unwrap(), s);
    }
}

const FLAT: &str = "*HEADING\nround trip\n*NODE, NSET=ALL\n1, 0., 0., 0.\n2, 1.e-3, 1E+000, .5\n3, -0., , \n\
*ELEMENT, TYPE=C3D20H, ELSET=E\n1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,\n16, 17, 18, 19, 20\n\
*NSET, NSET=N1, GENERATE\n1, 3, 1\n*ELSET, ELSET=E2\nE,\n\
*SURFACE, NAME=\"S, top\", TYPE=ELEMENT\nE, S2\n\
*MATERIAL, NAME=Disc\n*HYPERELASTIC, MOONEY-RIVLIN\n0.12, 0.03, 0.5\n\
*AMPLITUDE, NAME=A1, TIME=TOTAL TIME\n0., 0., 0.1, 0.2, 0.2, 0.4, 0.3, 0.6, 0.4, 0.8, 0.5, 1.0\n\
*STEP, NLGEOM=YES, INC=100\n*STATIC\n0.1, 1., 1e-05, 0.1\n*BOUNDARY, AMPLITUDE=A1\nN1, 1, 3, 0.\n*NODE OUTPUT\nU, \n*END STEP\n";

#[test]
fn flat_deck_round_trips() {
    round_trip(&p(FLAT));
}

#[test]
fn continued_keyword_lines_are_written_flat() {
    let d = p("*RIGID BODY, NSET=TOP,\n REF NODE=9001\n");
    let s = write(&d, Dialect::Calculix).unwrap();
    assert_eq!(s, "*RIGID BODY, NSET=TOP, REF NODE=9001\n");
    round_trip(&d);
}

#[test]
fn amplitude_lines_hold_at_most_four_pairs() {
    let d = p(FLAT);
    for dialect in [Dialect::Abaqus, Dialect::Calculix] {
        let s = write(&d, dialect).unwrap();
        let amp: Vec<&str> = s
            .lines()
            .skip_while(|l| !l.starts_with("*AMPLITUDE"))
            .skip(1)
            .take_while(|l| !l.starts_with('*'))
            .collect();
        assert_eq!(amp, ["0., 0., 0.1, 0.2, 0.2, 0.4, 0.3, 0.6", "0.4, 0.8, 0.5, 1.0"], "{dialect:?}");
    }
}

#[test]
fn set_lists_hold_at_most_sixteen_entries() {
    let ids: Vec<String> = (1..=40).map(|i| i.to_string()).collect();
    let d = p(&format!("*NSET, NSET=BIG\n{}\n", ids.join(",")));
    let s = write(&d, Dialect::Abaqus).unwrap();
    let counts: Vec<usize> = s.lines().skip(1).map(|l| l.split(',').count()).collect();
    assert_eq!(counts, [16, 16, 8]);
    round_trip(&d);
}

#[test]
fn long_element_lines_are_continued() {
    let conn: Vec<String> = (1..=27).map(|i| i.to_string()).collect();
    let d = p(&format!("*ELEMENT, TYPE=C3D27\n1, {}\n", conn.join(", ")));
    let s = write(&d, Dialect::Abaqus).unwrap();
    let lines: Vec<&str> = s.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[1].ends_with(','));
    assert_eq!(lines[1].split(',').filter(|f| !f.trim().is_empty()).count(), 16);
    round_trip(&d);
}

#[test]
fn generated_decks_round_trip() {
    let mut d = Deck::new();
    d.push(Card::new("heading").line(["built in code"]));
    d.push(Card::new("node").param("nset", "RP").line(["9001", "0.5", "-1.25", "3"]));
    d.push(Card::new("rigid body").param("ref node", 9001).param("elset", "L3 bone").flag("isothermal"));
    d.push(Card::new("step").param("name", "Step 1").flag("nlgeom"));
    d.push(Card::new("end step"));
    round_trip(&d);
    let s = write(&d, Dialect::Abaqus).unwrap();
    assert!(s.contains("*RIGID BODY, REF NODE=9001, ELSET=L3 bone, ISOTHERMAL\n"), "{s}");
}

#[test]
fn unwritable_content_is_an_error() {
    let bad = [
        Card::new("nset").param("nset", "A").line(["1,2"]),
        Card::new("heading").line(["*not a keyword"]),
        Card::new("surface").param("name", "a\"b, c"),
        Card::new("x").line([""]),
    ];
    for c in bad {
        let mut d = Deck::new();
        d.push(c);
        assert!(write(&d, Dialect::Abaqus).is_err());
    }
    let mut d = Deck::new();
    d.push(Card::new("surface").param("name", "has, comma"));
    let s = write(&d, Dialect::Abaqus).unwrap();
    assert_eq!(s, "*SURFACE, NAME=\"has, comma\"\n");
}

#[test]
fn write_to_matches_write() {
    let d = p(FLAT);
    let mut buf = Vec::new();
    inp::write_to(&mut buf, &d, Dialect::Abaqus).unwrap();
    assert_eq!(String::from_utf8(buf).unwrap(), write(&d, Dialect::Abaqus).unwrap());
}

const PARTS: &str = "*HEADING\n*PART, NAME=Disc\n*NODE\n1, 0., 0., 0.\n2, 1., 0., 0.\n3, 1., 1., 0.\n4, 0., 1., 0.\n\
5, 0., 0., 1.\n6, 1., 0., 1.\n7, 1., 1., 1.\n8, 0., 1., 1.\n*ELEMENT, TYPE=C3D8, ELSET=ALL\n1, 1, 2, 3, 4, 5, 6, 7, 8\n\
*NSET, NSET=TOP\n5, 6, 7, 8\n*SOLID SECTION, ELSET=ALL, MATERIAL=M\n*END PART\n\
*ASSEMBLY, NAME=A\n*INSTANCE, NAME=D1, PART=Disc\n*END INSTANCE\n*INSTANCE, NAME=D2, PART=Disc\n0., 0., 10.\n*END INSTANCE\n\
*NODE\n9001, 0.5, 0.5, 5.\n*NSET, NSET=RP\n9001\n*RIGID BODY, REF NODE=RP, ELSET=D2.ALL\n*END ASSEMBLY\n\
*MATERIAL, NAME=M\n*ELASTIC\n1., 0.3\n*STEP\n*STATIC\n*BOUNDARY\nD1.TOP, 1, 3\n*END STEP\n";

#[test]
fn parts_round_trip_and_calculix_is_flat() {
    let d = p(PARTS);
    round_trip(&d);
    let s = write(&d, Dialect::Calculix).unwrap();
    for kw in ["*PART", "*INSTANCE", "*ASSEMBLY", "*END"] {
        assert!(!s.lines().any(|l| l.starts_with(kw) && l != "*END STEP"), "{kw} in\n{s}");
    }
    assert!(s.contains("*RIGID BODY, REF NODE=RP, ELSET=D2_ALL\n"), "{s}");
    assert!(s.contains("\nD1_TOP, 1, 3\n"), "{s}");
    // The abaqus dialect keeps the hierarchy.
    assert!(write(&d, Dialect::Abaqus).unwrap().contains("*INSTANCE, NAME=D2, PART=Disc\n0., 0., 10.\n"));
}
