//! One test per rule: a minimal deck that triggers the rule (and no other warning or error),
//! built from a clean one-element deck that triggers nothing in either dialect.

use kdfem::check::{check_str, Options, Severity};
use kdfem::inp::Dialect;
use std::path::Path;

const BASE: &str = "*HEADING
rule probe
*NODE, NSET=NALL
1, 0., 0., 0.
2, 1., 0., 0.
3, 1., 1., 0.
4, 0., 1., 0.
5, 0., 0., 1.
6, 1., 0., 1.
7, 1., 1., 1.
8, 0., 1., 1.
100, 0.5, 0.5, 2.
*ELEMENT, TYPE=C3D8, ELSET=EALL
1, 1, 2, 3, 4, 5, 6, 7, 8
*NSET, NSET=BOT
1, 2, 3, 4
*NSET, NSET=TOP
5, 6, 7, 8
*MATERIAL, NAME=STEEL
*ELASTIC
210000., 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL
*RIGID BODY, REF NODE=100, NSET=TOP
*AMPLITUDE, NAME=RAMP
0., 0., 1., 1.
*STEP, NLGEOM
*STATIC
0.1, 1.
*BOUNDARY
BOT, 1, 3
*BOUNDARY, AMPLITUDE=RAMP
100, 3, 3, 0.1
*NODE PRINT, NSET=TOP
U
*END STEP
";

fn run(text: &str, dialect: Dialect) -> kdfem::check::CheckReport {
    check_str(text, Path::new("probe.inp"), &Options { dialect })
}

/// Codes of the errors and warnings (info findings are reports, not faults).
fn faults(text: &str, dialect: Dialect) -> Vec<&'static str> {
    let r = run(text, dialect);
    r.diagnostics.iter().filter(|d| d.severity != Severity::Info).map(|d| d.code).collect()
}

fn only(text: &str, dialect: Dialect, code: &str) {
    let f = faults(text, dialect);
    assert!(!f.is_empty() && f.iter().all(|c| *c == code), "expected only {code}, got {f:?}");
}

fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "base lacks {from:?}");
    BASE.replacen(from, to, 1)
}

/// Insert model cards before the step.
fn model(extra: &str) -> String {
    edit("*STEP, NLGEOM", &format!("{extra}*STEP, NLGEOM"))
}

/// Insert step cards before *END STEP.
fn step(extra: &str) -> String {
    edit("*END STEP", &format!("{extra}*END STEP"))
}

const A: Dialect = Dialect::Abaqus;
const C: Dialect = Dialect::Calculix;

#[test]
fn base_deck_is_clean_in_both_dialects() {
    for d in [A, C] {
        let r = run(BASE, d);
        assert!(r.diagnostics.is_empty(), "{d:?}: {:?}", r.diagnostics);
        let s = r.summary.unwrap();
        assert_eq!(
            (s.nodes, s.element_total(), s.nsets, s.elsets, s.materials, s.rigid_bodies, s.amplitudes, s.steps),
            (9, 1, 3, 1, 1, 1, 1, 1)
        );
    }
}

#[test]
fn e000_unreadable_deck() {
    only(&edit("*MATERIAL, NAME=STEEL", "*MATERIAL, NAME=\"STEEL"), A, "KD-E000");
}

#[test]
fn e001_deck_that_does_not_resolve() {
    only(&edit("0., 0., 1., 1.", "0., 0., 1."), A, "KD-E001");
}

#[test]
fn e002_missing_include() {
    only(&model("*INCLUDE, INPUT=not_there.inp\n"), A, "KD-E002");
}

#[test]
fn e009_undefined_interaction() {
    let t = model("*SURFACE, NAME=SA\nEALL, S1\n*SURFACE, NAME=SB\nEALL, S2\n*CONTACT PAIR, INTERACTION=NOPE, TYPE=SURFACE TO SURFACE\nSA, SB\n");
    only(&t, A, "KD-E009");
}

#[test]
fn e010_undefined_node_set() {
    only(&step("*BOUNDARY\nNOSUCH, 1, 3\n"), A, "KD-E010");
}

#[test]
fn e011_undefined_element_set() {
    only(&model("*ELSET, ELSET=X\nNOSUCH\n"), A, "KD-E011");
}

#[test]
fn e012_undefined_surface() {
    only(&step("*DSLOAD\nNOSURF, P, 1.\n"), A, "KD-E012");
}

#[test]
fn e013_undefined_material() {
    only(&edit("ELSET=EALL, MATERIAL=STEEL", "ELSET=EALL, MATERIAL=STEAL"), A, "KD-E013");
}

#[test]
fn e014_undefined_amplitude() {
    only(&edit("*BOUNDARY, AMPLITUDE=RAMP", "*BOUNDARY, AMPLITUDE=RAMPE"), A, "KD-E014");
}

#[test]
fn e015_undefined_orientation() {
    only(&edit("ELSET=EALL, MATERIAL=STEEL", "ELSET=EALL, MATERIAL=STEEL, ORIENTATION=OR1"), A, "KD-E015");
}

#[test]
fn e016_duplicate_name() {
    only(&model("*MATERIAL, NAME=steel\n*ELASTIC\n210000., 0.3\n"), A, "KD-E016");
    only(
        &model("*TRANSFORM, NSET=TOP\n1., 0., 0., 0., 1., 0.\n*TRANSFORM, NSET=TOP\n1., 0., 0., 0., 1., 0.\n"),
        A,
        "KD-E016",
    );
}

#[test]
fn e017_missing_name() {
    only(
        &edit("*AMPLITUDE, NAME=RAMP\n0., 0., 1., 1.\n", "*AMPLITUDE\n0., 0., 1., 1.\n")
            .replace(", AMPLITUDE=RAMP", ""),
        A,
        "KD-E017",
    );
}

#[test]
fn w018_node_redefined() {
    only(&model("*NODE\n1, 0., 0., 0.\n"), A, "KD-W018");
}

#[test]
fn e019_element_number_reused() {
    only(&edit("1, 1, 2, 3, 4, 5, 6, 7, 8\n", "1, 1, 2, 3, 4, 5, 6, 7, 8\n1, 1, 2, 3, 4, 5, 6, 7, 8\n"), A, "KD-E019");
}

#[test]
fn e020_missing_node_with_its_column() {
    let t = edit("1, 1, 2, 3, 4, 5, 6, 7, 8", "1, 1, 2, 3, 4, 5, 6, 7, 99");
    only(&t, A, "KD-E020");
    let r = run(&t, A);
    let d = &r.diagnostics[0];
    // Line 15 of the deck; `99` starts at column 26.
    let line = t.lines().position(|l| l.ends_with(", 99")).unwrap() + 1;
    let col = t.lines().nth(line - 1).unwrap().find("99").unwrap() + 1;
    assert_eq!((d.location.line, d.location.column), (line, col), "{}", d.message);
    assert!(d.message.contains("99"));
}

#[test]
fn e021_element_without_type() {
    only(&edit("*ELEMENT, TYPE=C3D8, ELSET=EALL", "*ELEMENT, ELSET=EALL"), A, "KD-E021");
}

#[test]
fn e022_wrong_node_count() {
    only(&edit("1, 1, 2, 3, 4, 5, 6, 7, 8", "1, 1, 2, 3, 4, 5, 6, 7"), A, "KD-E022");
}

#[test]
fn e023_element_without_section() {
    only(&model("*ELEMENT, TYPE=C3D8, ELSET=E2\n2, 1, 2, 3, 4, 5, 6, 7, 8\n"), A, "KD-E023");
}

#[test]
fn e024_section_without_material() {
    only(&edit("*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL", "*SOLID SECTION, ELSET=EALL"), A, "KD-E024");
}

#[test]
fn e025_element_in_two_sections() {
    only(&model("*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n"), A, "KD-E025");
}

#[test]
fn e030_node_in_two_rigid_bodies() {
    only(&model("*NODE\n101, 0.5, 0.5, 3.\n*RIGID BODY, REF NODE=101, NSET=TOP\n"), A, "KD-E030");
}

#[test]
fn e031_reference_node_missing_or_undefined() {
    only(&edit("*RIGID BODY, REF NODE=100, NSET=TOP", "*RIGID BODY, REF NODE=999, NSET=TOP"), A, "KD-E031");
    only(&edit("*RIGID BODY, REF NODE=100, NSET=TOP", "*RIGID BODY, NSET=TOP"), A, "KD-E031");
}

#[test]
fn e032_reference_node_inside_its_body() {
    only(
        &edit("*RIGID BODY, REF NODE=100, NSET=TOP", "*RIGID BODY, REF NODE=5, NSET=TOP")
            .replace("100, 3, 3, 0.1", "5, 3, 3, 0.1"),
        A,
        "KD-E032",
    );
}

#[test]
fn w033_empty_rigid_body() {
    only(&model("*NODE\n101, 0.5, 0.5, 3.\n*NSET, NSET=EMPTY\n*RIGID BODY, REF NODE=101, NSET=EMPTY\n"), A, "KD-W033");
}

#[test]
fn e040_amplitude_time_goes_back() {
    only(&edit("0., 0., 1., 1.", "0., 0., 1., 1., 0.5, 2."), A, "KD-E040");
}

#[test]
fn w041_amplitude_does_not_cover_the_step() {
    only(&edit("0., 0., 1., 1.", "0., 0., 0.5, 1."), A, "KD-W041");
    // TIME=TOTAL TIME in a second step: the table must reach 1 … 2.
    let two = format!("{BASE}*STEP\n*STATIC\n0.1, 1.\n*BOUNDARY, AMPLITUDE=TT\n100, 3, 3, 0.1\n*END STEP\n");
    let t = two.replace("*STEP, NLGEOM", "*AMPLITUDE, NAME=TT, TIME=TOTAL TIME\n0., 0., 1., 1.\n*STEP, NLGEOM");
    only(&t, A, "KD-W041");
    assert!(faults(&t.replace("0., 0., 1., 1.\n*STEP, NLGEOM\n", "0., 0., 2., 1.\n*STEP, NLGEOM\n"), A).is_empty());
}

#[test]
fn w042_amplitude_time_repeated() {
    only(&edit("0., 0., 1., 1.", "0., 0., 0.5, 0.5, 0.5, 0.7, 1., 1."), A, "KD-W042");
}

#[test]
fn e050_dof_that_does_not_exist() {
    only(&edit("BOT, 1, 3", "BOT, 7, 7"), A, "KD-E050");
    only(&edit("BOT, 1, 3", "BOT, 3, 1"), A, "KD-E050");
    assert!(faults(&edit("BOT, 1, 3", "BOT, ENCASTRE"), A).is_empty());
}

#[test]
fn e051_rotation_on_a_solid_node() {
    only(&edit("BOT, 1, 3", "BOT, 1, 6"), A, "KD-E051");
    // The rigid-body reference node has rotations in ABAQUS.
    assert!(faults(&edit("100, 3, 3, 0.1", "100, 3, 3, 0.1\n100, 4, 6, 0.01"), A).is_empty());
}

#[test]
fn e060_degenerate_local_system() {
    only(&model("*ORIENTATION, NAME=O1\n1., 0., 0., 2., 0., 0.\n"), A, "KD-E060");
    only(&model("*TRANSFORM, NSET=TOP\n0., 0., 0., 0., 1., 0.\n"), A, "KD-E060");
}

#[test]
fn w061_local_system_not_orthonormal() {
    only(&model("*ORIENTATION, NAME=O1\n1., 0., 0., 1., 1., 0.\n"), A, "KD-W061");
    assert!(faults(&model("*ORIENTATION, NAME=O1\n0.6, 0.8, 0., -0.8, 0.6, 0.\n"), A).is_empty());
}

#[test]
fn e070_step_without_procedure() {
    only(&edit("*STATIC\n0.1, 1.\n", ""), A, "KD-E070");
}

#[test]
fn w071_unknown_output_variable() {
    only(&edit("*NODE PRINT, NSET=TOP\nU\n", "*NODE PRINT, NSET=TOP\nU, UX\n"), A, "KD-W071");
    assert!(faults(&edit("*NODE PRINT, NSET=TOP\nU\n", "*NODE PRINT, NSET=TOP\nU1, RF, COORD\n"), A).is_empty());
}

#[test]
fn i080_unknown_keyword_is_info() {
    let r = run(&model("*FOOBAR, X=1\n1, 2\n"), A);
    assert_eq!(r.codes(), ["KD-I080"]);
    assert!(!r.has_errors());
}

/// ABAQUS reads only 7-bit ASCII on keyword and data lines, at most 256 characters (its input syntax rules): a
/// 257-character heading line is flagged at column 257, a `°` on a data line at its own column, and a `°` in a `**`
/// comment not at all; ccx has no such rule here.
#[test]
fn w083_lines_abaqus_cannot_read() {
    let long = "x".repeat(257);
    let t = edit("rule probe\n", &format!("rule probe\n{long}\n** a comment at 20°\n")).replacen(
        "0.1, 1.\n",
        "0.1, 1. ° \n",
        1,
    );
    let d = run(&t, A);
    let w: Vec<_> = d.diagnostics.iter().filter(|d| d.code == "KD-W083").collect();
    assert_eq!(w.len(), 2, "{:?}", d.diagnostics);
    assert_eq!((w[0].location.line, w[0].location.column), (3, 257));
    let static_line = t.lines().position(|l| l.starts_with("0.1, 1. °")).unwrap() + 1;
    assert_eq!((w[1].location.line, w[1].location.column), (static_line, 9));
    assert!(!faults(&t, C).contains(&"KD-W083"));
}

#[test]
fn w081_keyword_without_blanks() {
    let t = edit("*SOLID SECTION, ELSET=EALL", "*SOLIDSECTION, ELSET=EALL");
    only(&t, A, "KD-W081");
    let d = run(&t, A);
    let w = d.diagnostics.iter().find(|d| d.code == "KD-W081").expect("KD-W081");
    // The keyword line of the section: line 29 of BASE.
    assert_eq!(w.location.line, BASE.lines().position(|l| l.starts_with("*SOLID SECTION")).unwrap() + 1);
    assert!(w.message.contains("*SOLID SECTION"), "{}", w.message);
    // Read as the section: no KD-E023 (elements without a section), and ccx reads it the same way.
    assert!(faults(&t, Dialect::Calculix).is_empty());
    // Unknown run-together words stay unknown.
    assert!(run(&edit("*SOLID SECTION, ELSET=EALL", "*SOLIDSECTIONX, ELSET=EALL"), A).has_errors());
}

const HYPER_D0: &str = "*MATERIAL, NAME=RUBBER\n*HYPERELASTIC, NEO HOOKE\n0.5, 0.\n";

#[test]
fn e090_incompressible_on_non_hybrid_elements() {
    let t = edit(
        "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL",
        &format!("{HYPER_D0}*SOLID SECTION, ELSET=EALL, MATERIAL=RUBBER"),
    );
    only(&t, A, "KD-E090");
    // Hybrid elements carry it.
    assert!(faults(&t.replace("TYPE=C3D8,", "TYPE=C3D8H,"), A).is_empty());
}

#[test]
fn e092_unstable_elastic_constants() {
    only(&edit("210000., 0.3", "210000., 0.5"), A, "KD-E092");
}

#[test]
fn e201_inverted_element() {
    only(&edit("1, 1, 2, 3, 4, 5, 6, 7, 8", "1, 5, 6, 7, 8, 1, 2, 3, 4"), A, "KD-E201");
}

#[test]
fn e202_degenerate_element() {
    let t = edit(
        "5, 0., 0., 1.\n6, 1., 0., 1.\n7, 1., 1., 1.\n8, 0., 1., 1.",
        "5, 2., 0., 0.\n6, 3., 0., 0.\n7, 3., 1., 0.\n8, 2., 1., 0.",
    );
    only(&t, A, "KD-E202");
}

#[test]
fn w203_extreme_aspect_ratio() {
    let t = edit("2, 1., 0., 0.\n3, 1., 1., 0.", "2, 30., 0., 0.\n3, 30., 1., 0.")
        .replace("6, 1., 0., 1.\n7, 1., 1., 1.", "6, 30., 0., 1.\n7, 30., 1., 1.");
    only(&t, A, "KD-W203");
}

#[test]
fn w204_coincident_mesh_nodes() {
    let t = edit("100, 0.5", "9, 0., 0., 0.\n100, 0.5")
        .replace("1, 1, 2, 3, 4, 5, 6, 7, 8\n", "1, 1, 2, 3, 4, 5, 6, 7, 8\n2, 9, 2, 3, 4, 5, 6, 7, 8\n");
    only(&t, A, "KD-W204");
}

#[test]
fn i205_unused_node_is_info() {
    let r = run(&edit("100, 0.5", "50, 5., 5., 5.\n100, 0.5"), A);
    assert_eq!(r.codes(), ["KD-I205"]);
}

/// Cavity decks: 3×3×3 unit hexahedra (nodes on a 4×4×4 grid), the centre one left out or kept.
fn cube_grid(keep_centre: bool, cavity_faces: &str) -> String {
    let id = |i: usize, j: usize, k: usize| 1 + i + 4 * j + 16 * k;
    let mut s = String::from("*NODE\n");
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                s += &format!("{}, {}., {}., {}.\n", id(i, j, k), i, j, k);
            }
        }
    }
    s += "999, 1.5, 1.5, 1.5\n*ELEMENT, TYPE=C3D8, ELSET=EALL\n";
    for k in 0..3 {
        for j in 0..3 {
            for i in 0..3 {
                if (i, j, k) == (1, 1, 1) && !keep_centre {
                    continue;
                }
                let e = 1 + i + 3 * j + 9 * k;
                s += &format!(
                    "{e}, {}, {}, {}, {}, {}, {}, {}, {}\n",
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1)
                );
            }
        }
    }
    s + "*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n"
        + &format!("*SURFACE, NAME=CAV\n{cavity_faces}*FLUID CAVITY, NAME=NP, SURFACE=CAV, REF NODE=999, BEHAVIOR=FB\n")
        + "*STEP\n*STATIC\n*BOUNDARY\n1, 1, 3\n*END STEP\n"
}

/// The six neighbours of the centre hexahedron and the face of each that looks at it.
const AROUND: &str = "5, S2\n23, S1\n11, S5\n17, S3\n13, S4\n15, S6\n";

#[test]
fn i210_cavity_volume_reported() {
    let r = run(&cube_grid(false, AROUND), A);
    assert!(r.diagnostics.iter().all(|d| d.severity == Severity::Info), "{:?}", r.diagnostics);
    assert!(r.codes().contains(&"KD-I210"));
    // The void is the unit cube left out of the grid.
    assert_eq!(r.cavities.len(), 1);
    assert!((r.cavities[0].volume - 1.0).abs() < 1e-12, "{}", r.cavities[0].volume);
}

#[test]
fn e206_cavity_not_closed() {
    only(&cube_grid(false, "5, S2\n23, S1\n11, S5\n17, S3\n13, S4\n"), A, "KD-E206");
}

#[test]
fn e207_cavity_not_consistently_oriented() {
    // The centre element's own bottom face S1 replaces its neighbour's top face S2 (flipped).
    only(&cube_grid(true, "14, S1\n23, S1\n11, S5\n17, S3\n13, S4\n15, S6\n"), A, "KD-E207");
}

#[test]
fn e208_cavity_normals_outward() {
    // The centre element's own faces: closed and consistent, but the normals point out of it.
    let r = run(&cube_grid(true, "14, S1\n14, S2\n14, S3\n14, S4\n14, S5\n14, S6\n"), A);
    only(&cube_grid(true, "14, S1\n14, S2\n14, S3\n14, S4\n14, S5\n14, S6\n"), A, "KD-E208");
    assert!((r.cavities[0].volume + 1.0).abs() < 1e-12);
}

#[test]
fn e209_cavity_without_surface() {
    only(&cube_grid(false, AROUND).replace("SURFACE=CAV, ", ""), A, "KD-E209");
}

#[test]
fn w301_and_i302_hyperelastic_stability() {
    // dW/dI1 = C10 + 2 C20 x + 3 C30 x² has real roots (4 C20² > 12 C10 C30): unstable somewhere.
    let yeoh = "*MATERIAL, NAME=AF\n*HYPERELASTIC, YEOH\n0.0146, -0.05, 0.041, 0.1, 0., 0.\n";
    let t =
        edit("*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL", &format!("{yeoh}*SOLID SECTION, ELSET=EALL, MATERIAL=AF"));
    only(&t, A, "KD-W301");
    let neo = "*MATERIAL, NAME=NEO\n*HYPERELASTIC, NEO HOOKE\n0.5, 0.1\n";
    let t =
        edit("*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL", &format!("{neo}*SOLID SECTION, ELSET=EALL, MATERIAL=NEO"));
    assert_eq!(run(&t, A).codes(), ["KD-I302"]);
}

#[test]
fn c101_rotation_on_ref_node_without_rot_node() {
    let t = edit("100, 3, 3, 0.1", "100, 3, 3, 0.1\n100, 4, 6, 0.01");
    only(&t, C, "KD-C101");
    assert!(faults(&t, A).is_empty());
}

#[test]
fn c102_tie_nset_and_c103_pin_nset() {
    only(&edit("REF NODE=100, NSET=TOP", "REF NODE=100, TIE NSET=TOP"), C, "KD-C102");
    only(&edit("REF NODE=100, NSET=TOP", "REF NODE=100, PIN NSET=TOP"), C, "KD-C103");
    assert!(faults(&edit("REF NODE=100, NSET=TOP", "REF NODE=100, TIE NSET=TOP"), A).is_empty());
}

#[test]
fn c104_more_than_four_pairs_per_amplitude_line() {
    let t = edit("0., 0., 1., 1.", "0., 0., 0.2, 0.2, 0.4, 0.4, 0.6, 0.6, 0.8, 0.8, 1., 1.");
    only(&t, C, "KD-C104");
    assert!(faults(&t, A).is_empty());
}

#[test]
fn c105_continued_keyword_line() {
    let t = edit("*RIGID BODY, REF NODE=100, NSET=TOP", "*RIGID BODY, REF NODE=100,\nNSET=TOP");
    only(&t, C, "KD-C105");
    let r = run(&t, C);
    let line = t.lines().position(|l| l == "NSET=TOP").unwrap() + 1;
    assert_eq!(r.diagnostics[0].location.line, line);
    assert!(faults(&t, A).is_empty());
}

#[test]
fn c106_transform_type_s() {
    only(&model("*TRANSFORM, NSET=TOP, TYPE=S\n0., 0., 0., 0., 0., 1.\n"), C, "KD-C106");
}

#[test]
fn c107_zero_friction_and_c108_contact_without_type() {
    let surf = "*SURFACE, NAME=SA\nEALL, S1\n*SURFACE, NAME=SB\nEALL, S2\n*SURFACE INTERACTION, NAME=SI\n";
    only(
        &model(&format!("{surf}*FRICTION\n0.\n*CONTACT PAIR, INTERACTION=SI, TYPE=SURFACE TO SURFACE\nSA, SB\n")),
        C,
        "KD-C107",
    );
    only(&model(&format!("{surf}*CONTACT PAIR, INTERACTION=SI\nSA, SB\n")), C, "KD-C108");
}

#[test]
fn c109_parts_and_instances() {
    let t = "*PART, NAME=P\n*NODE\n1, 0., 0., 0.\n2, 1., 0., 0.\n3, 1., 1., 0.\n4, 0., 1., 0.\n5, 0., 0., 1.\n6, 1., 0., 1.\n7, 1., 1., 1.\n8, 0., 1., 1.\n*ELEMENT, TYPE=C3D8, ELSET=EALL\n1, 1, 2, 3, 4, 5, 6, 7, 8\n*NSET, NSET=BOT\n1, 2, 3, 4\n*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n*END PART\n*ASSEMBLY, NAME=A\n*INSTANCE, NAME=P-1, PART=P\n*END INSTANCE\n*END ASSEMBLY\n*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n*STEP\n*STATIC\n*BOUNDARY\nP-1.BOT, 1, 3\n*END STEP\n";
    only(t, C, "KD-C109");
    assert!(faults(t, A).is_empty(), "{:?}", faults(t, A));
}

#[test]
fn c110_element_type_ccx_lacks() {
    only(&edit("TYPE=C3D8,", "TYPE=C3D8H,"), C, "KD-C110");
}

#[test]
fn c111_shell_nodes_in_rigid_body() {
    let t = model("*ELEMENT, TYPE=S4, ELSET=SH\n2, 5, 6, 7, 8\n*SHELL SECTION, ELSET=SH, MATERIAL=STEEL\n0.1\n");
    only(&t, C, "KD-C111");
    assert!(faults(&t, A).is_empty());
}

#[test]
fn c112_zero_d_replaced() {
    let t = edit(
        "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL",
        &format!("{HYPER_D0}*SOLID SECTION, ELSET=EALL, MATERIAL=RUBBER"),
    );
    only(&t, C, "KD-C112");
}

#[test]
fn c113_fluid_cavity_ignored_by_ccx() {
    only(&model("*FLUID BEHAVIOR, NAME=FB\n*FLUID DENSITY\n1.e-9\n"), C, "KD-C113");
}

#[test]
fn c114_anisotropic_hyperelastic() {
    let t = edit(
        "*ELASTIC\n210000., 0.3\n",
        "*ELASTIC\n210000., 0.3\n*ANISOTROPIC HYPERELASTIC, HOLZAPFEL, LOCAL DIRECTIONS=2\n0.1, 0.1, 1., 1., 0.1\n",
    );
    only(&t, C, "KD-C114");
    assert!(faults(&t, A).is_empty());
}

#[test]
fn c115_reference_node_as_set_name() {
    let t = edit("*RIGID BODY, REF NODE=100, NSET=TOP", "*NSET, NSET=RP\n100\n*RIGID BODY, REF NODE=RP, NSET=TOP");
    only(&t, C, "KD-C115");
    assert!(faults(&t, A).is_empty());
}

#[test]
fn c116_nearly_incompressible_on_c3d8() {
    let mat = "*MATERIAL, NAME=RUBBER\n*HYPERELASTIC, NEO HOOKE\n0.5, 0.001\n";
    let t = edit(
        "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL",
        &format!("{mat}*SOLID SECTION, ELSET=EALL, MATERIAL=RUBBER"),
    );
    only(&t, C, "KD-C116");
    assert!(faults(&t.replace("TYPE=C3D8,", "TYPE=C3D8I,"), C).is_empty());
}

#[test]
fn c117_predicts_ccx_fibre_stops_on_the_default_pipeline_deck() {
    // The default pipeline's calculix deck: ESN flexion in 1° frames with its jump at −27° → −28°.
    let s = kdfem::anatomy::subject::Subject::default_subject();
    let h = kdfem::commands::pipeline::pipeline_history(&s, "flexion").unwrap();
    let opts = kdfem::translate::TranslateOptions { dialect: Dialect::Calculix, ..Default::default() };
    let disc = kdfem::tissue::disc::DiscOptions {
        mesh: kdfem::tissue::disc::mesh::MeshOptions { refine: 1, ..Default::default() },
        ..Default::default()
    };
    let (deck, _) =
        kdfem::translate::translate_with_tissue(&h, &opts, &kdfem::translate::Tissue::L4L5Disc(disc)).unwrap();
    let text = kdfem::inp::write(&deck, Dialect::Calculix).unwrap();
    let c117 = |t: &str| -> Vec<String> {
        run(t, Dialect::Calculix)
            .diagnostics
            .iter()
            .filter(|d| d.code == "KD-C117")
            .map(|d| d.message.clone())
            .collect()
    };
    // As written (a twentieth of a frame, a tenth of the swelling step) ccx runs it to the end: no warning.
    assert!(c117(&text).is_empty(), "{:?}", c117(&text));
    // With a quarter of a frame, where ccx stopped at −27° (measured), the jump is named.
    let coarse = text.replace("0.01, 30., 1.e-5, 0.05", "0.01, 30., 1.e-5, 0.25");
    assert_ne!(coarse, text);
    let w = c117(&coarse);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("t = 27 and 28") && w[0].contains("λ̄ > 1.54"), "{}", w[0]);
    // A swelling step in quarters, where ccx aborted on the default disc (measured).
    let swelling = text.replace("0.1, 1., 1.e-5, 0.1", "0.25, 1., 1.e-5, 0.25");
    assert_ne!(swelling, text);
    let w = c117(&swelling);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("swells"), "{}", w[0]);
    // The abaqus dialect has no ELASTIC_FIBER material: nothing to predict.
    assert!(run(&coarse, Dialect::Abaqus).diagnostics.iter().all(|d| d.code != "KD-C117"));
}

#[test]
fn e003_a_file_that_is_not_a_deck() {
    only("", A, "KD-E003");
    only("just some text\nno keyword line\n", A, "KD-E003");
}

#[test]
fn e004_a_deck_cut_before_its_mesh() {
    // Cut after the nodes: no element, so nothing to check the nodes against.
    let cut = &BASE[..BASE.find("*ELEMENT").unwrap()];
    let f = faults(cut, A);
    assert!(f.contains(&"KD-E004"), "{f:?}");
    let r = run(cut, A);
    assert!(r.diagnostics.iter().any(|d| d.code == "KD-E004" && d.message.contains("no elements")), "{f:?}");
}

#[test]
fn e005_a_card_cut_in_its_data() {
    // The file ends inside a *HYPERELASTIC card: YEOH needs C10, C20, C30 and gives one.
    let cut = model("*MATERIAL, NAME=SOFT\n*HYPERELASTIC, YEOH\n0.1,\n");
    let r = run(&cut, A);
    let e: Vec<_> = r.diagnostics.iter().filter(|d| d.code == "KD-E005").collect();
    assert_eq!(e.len(), 1, "{:?}", r.diagnostics);
    assert!(e[0].message.contains("3 constant(s)") && e[0].message.contains("gives 1"), "{}", e[0].message);
    // *ELASTIC without its data line.
    let r = run(&edit("210000., 0.3\n", ""), A);
    assert!(r.diagnostics.iter().any(|d| d.code == "KD-E005" && d.message.contains("E and ν")), "{:?}", r.diagnostics);
}

#[test]
fn utf16_decks_are_read_with_their_mark_and_refused_without() {
    let dir = tempfile::tempdir().unwrap();
    let with_bom = dir.path().join("utf16.inp");
    let mut bytes = vec![0xFF, 0xFE];
    bytes.extend(BASE.encode_utf16().flat_map(u16::to_le_bytes));
    std::fs::write(&with_bom, &bytes).unwrap();
    let r = kdfem::check::check_file(&with_bom, &Options { dialect: A });
    let f: Vec<_> = r.diagnostics.iter().filter(|d| d.severity != Severity::Info).map(|d| d.code).collect();
    assert!(f.is_empty(), "the UTF-16 deck reads as the UTF-8 one: {f:?}");
    let without = dir.path().join("nobom.inp");
    std::fs::write(&without, &bytes[2..]).unwrap();
    let r = kdfem::check::check_file(&without, &Options { dialect: A });
    let e = r.diagnostics.iter().find(|d| d.code == "KD-E000").expect("an error");
    assert!(e.message.contains("NUL bytes") && e.location.line == 1, "{e:?}");
}

#[test]
fn c110_pore_pressure_elements_ccx_lacks() {
    // ccx 2.20: `*ERROR reading *ELEMENT: C3D20P is an unknown element type` (measured).
    let t = edit(
        "*ELEMENT, TYPE=C3D8, ELSET=EALL\n1, 1, 2, 3, 4, 5, 6, 7, 8\n",
        "*ELEMENT, TYPE=C3D8, ELSET=EALL\n1, 1, 2, 3, 4, 5, 6, 7, 8\n*ELEMENT, TYPE=C3D20P, ELSET=EP\n",
    );
    let r = run(&t, C);
    assert!(r.diagnostics.iter().any(|d| d.code == "KD-C110" && d.message.contains("C3D20P")), "{:?}", r.diagnostics);
}

#[test]
fn c118_number_wider_than_ccx_reads() {
    // 1.0 written in 25 characters: ccx reads its first 20, 1e19 (measured: a nonpositive Jacobian).
    let t = edit("7, 1., 1., 1.", "7, 1., 1., 100000000000000000000e-20");
    only(&t, C, "KD-C118");
    let r = run(&t, C);
    let d = r.diagnostics.iter().find(|d| d.code == "KD-C118").unwrap();
    assert!(d.message.contains("100000000000000000000") && d.location.line == 10, "{d:?}");
    assert!(faults(&t, A).is_empty(), "ABAQUS reads it");
}

#[test]
fn c119_include_path_with_backslashes() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("mat.inp"), "*MATERIAL, NAME=SOFT\n*ELASTIC\n1., 0.3\n").unwrap();
    let main = dir.path().join("main.inp");
    std::fs::write(&main, model("*INCLUDE, INPUT=.\\mat.inp\n")).unwrap();
    let c = kdfem::check::check_file(&main, &Options { dialect: C });
    let codes: Vec<_> = c.diagnostics.iter().filter(|d| d.severity != Severity::Info).map(|d| d.code).collect();
    assert_eq!(codes, ["KD-C119"], "{:?}", c.diagnostics);
    let a = kdfem::check::check_file(&main, &Options { dialect: A });
    assert!(a.diagnostics.iter().all(|d| d.severity == Severity::Info), "ABAQUS takes both: {:?}", a.diagnostics);
}

#[test]
fn c120_plane_elements_off_z0() {
    let plane = "*NODE, NSET=N\n1, 0., 0., 1.\n2, 1., 0., 1.\n3, 1., 1., 1.\n4, 0., 1., 1.\n*ELEMENT, TYPE=CPS4, ELSET=E\n1, 1, 2, 3, 4\n*MATERIAL, NAME=M\n*ELASTIC\n100., 0.3\n*SOLID SECTION, ELSET=E, MATERIAL=M\n1.\n*STEP\n*STATIC\n*BOUNDARY\nN, 1, 2\n*END STEP\n";
    only(plane, C, "KD-C120");
    assert!(
        faults(&plane.replace(", 1.\n", ", 0.\n"), C).is_empty(),
        "{:?}",
        faults(&plane.replace(", 1.\n", ", 0.\n"), C)
    );
    assert!(faults(plane, A).is_empty());
}

#[test]
fn two_independent_errors_are_reported_in_one_pass() {
    // An undefined member in one *NSET (a resolve error) and an isotropic *ELASTIC with ν = 0.6 elsewhere.
    let t = edit("*NSET, NSET=TOP\n5, 6, 7, 8", "*NSET, NSET=TOP\n5, 6, 7, 8, NOSUCHSET")
        .replace("210000., 0.3", "210000., 0.6");
    // Before, the set's resolve error stopped the model rules and the material went unreported.
    assert_eq!(faults(&t, A), ["KD-E010", "KD-E092"]);
}

#[test]
fn i082_zero_in_set_data_is_skipped_as_abaqus_does() {
    let t = edit("*NSET, NSET=BOT\n1, 2, 3, 4", "*NSET, NSET=BOT\n1, 2, 0, 3, 4");
    assert!(faults(&t, A).is_empty(), "{:?}", faults(&t, A));
    assert!(run(&t, A).diagnostics.iter().any(|d| d.code == "KD-I082"));
}

#[test]
fn w071_knows_the_abaqus_output_variables_users_request() {
    // Pore fluid, void ratio and energy identifiers ABAQUS accepts (issue 18).
    let t = step("*ELEMENT OUTPUT\nFLUVR, FLVEL, VOIDR\n*ENERGY OUTPUT\nALLFD, ALLCD\n");
    assert!(faults(&t, A).is_empty(), "{:?}", faults(&t, A));
    only(&step("*ELEMENT OUTPUT\nSTRES\n"), A, "KD-W071");
}

#[test]
fn w071_follows_the_manual_output_variable_tables() {
    // A sample from several tables of the manual: element integration point (SDV5, LE11, MISES), whole
    // element (ELSE, EVOL), energy density (ESEDEN), pore fluid (FLUVR, FLVEL, VOIDR, SAT), nodal (U1, RF2,
    // POR, RVF, TU1), whole model (ALLFD, ALLSE, ETOTAL), fluid cavity (PCAV, CVOL), contact (CSTATUS,
    // CPRESS, CSHEAR1, COPEN, CFNM), section (SOF, SOAREA), connector (CDMG, CTF1).
    let t = step(
        "*ELEMENT OUTPUT\nSDV5, LE11, MISES, ELSE, EVOL, ESEDEN, FLUVR, FLVEL, VOIDR, SAT\n\
         *NODE OUTPUT\nU1, RF2, POR, RVF, TU1, PCAV, CVOL\n*ENERGY OUTPUT\nALLFD, ALLSE, ETOTAL\n\
         *CONTACT OUTPUT\nCSTATUS, CPRESS, CSHEAR1, COPEN, CFNM\n*ELEMENT OUTPUT\nSOF, SOAREA, CDMG, CTF1\n",
    );
    assert!(faults(&t, A).is_empty(), "{:?}", faults(&t, A));
    for made_up in ["FOOBAR", "SXX", "SPOS", "ALLFOO"] {
        let r = run(&step(&format!("*ELEMENT OUTPUT\nS, {made_up}, PEEQ\n")), A);
        let w: Vec<_> = r.diagnostics.iter().filter(|d| d.code == "KD-W071").collect();
        assert_eq!(w.len(), 1, "{made_up}: {:?}", r.diagnostics);
        assert!(w[0].message.contains(made_up), "{:?}", w[0]);
    }
}

#[test]
fn c121_rigid_only_deck_is_noted() {
    // Every node of the element in the body (ccx 2.20: `*WARNING: no degrees of freedom in the model`, measured).
    let t =
        edit("*RIGID BODY, REF NODE=100, NSET=TOP", "*RIGID BODY, REF NODE=100, NSET=NALL").replace("BOT, 1, 3\n", "");
    let r = run(&t, C);
    assert!(r.diagnostics.iter().any(|d| d.code == "KD-C121" && d.severity == Severity::Info), "{:?}", r.diagnostics);
    assert!(run(BASE, C).diagnostics.iter().all(|d| d.code != "KD-C121"));
}

#[test]
fn c122_stabilize_is_ignored_by_ccx() {
    // ccx 2.20 on `*STATIC, STABILIZE=0.02`: `*WARNING reading *STATIC: parameter not recognized` (measured).
    let t = BASE.replacen("*STATIC", "*STATIC, STABILIZE=0.02", 1);
    assert_ne!(t, BASE);
    let r = run(&t, C);
    assert!(
        r.diagnostics.iter().any(|d| d.code == "KD-C122" && d.severity == Severity::Warning),
        "{:?}",
        r.diagnostics
    );
    assert!(run(&t, A).diagnostics.iter().all(|d| d.code != "KD-C122"));
    assert!(run(BASE, C).diagnostics.iter().all(|d| d.code != "KD-C122"));
}
