//! The typed deck layer: each card kind read once, with the file:line:column of a field that does not read.
//! Expected values are the deck text's own numbers.

use kdfem::inp::semantic::loads::{boundary, cload, distributed, temperatures, Procedure};
use kdfem::inp::semantic::materials::law;
use kdfem::inp::semantic::{Distributed, DofSpec, HyperForm, LawKind};
use kdfem::inp::{parse_str, Deck};
use std::path::Path;

const DECK: &str = "\
*MATERIAL, NAME=AF
*HYPERELASTIC, YEOH
0.0146, -0.0189, 0.041, 0.5
*ELASTIC
12., x
*STEP
*STATIC
0.1, 2., 1e-5, 0.5
*BOUNDARY, OP=NEW, AMPLITUDE=A1
RP, 1, 3, -0.25
BASE, ENCASTRE
*CLOAD, AMPLITUDE=F
RP, 2, -500.
RP, 7, 1.
RP, 2
*DSLOAD, OP=NEW
INNER, P, 0.5
*DLOAD
EALL, P3, abc
*TEMPERATURE, AMPLITUDE=T
NP_NODES, 0.02
*END STEP
";

fn deck() -> Deck {
    parse_str(DECK, Path::new("semantic.inp")).unwrap()
}

fn card<'a>(d: &'a Deck, kw: &str) -> &'a kdfem::inp::Card {
    d.cards_named(kw).next().unwrap_or_else(|| panic!("no *{kw}"))
}

#[test]
fn materials_read_as_laws_with_their_constants() {
    let d = deck();
    match law(&d, card(&d, "HYPERELASTIC")) {
        LawKind::Hyperelastic(h) => match h.form {
            HyperForm::Yeoh { c10, c20, c30, d: d1 } => {
                assert_eq!([c10, c20, c30], [0.0146, -0.0189, 0.041]);
                assert_eq!(d1[0], 0.5);
            }
            other => panic!("{other:?}"),
        },
        other => panic!("{other:?}"),
    }
    // `x` is no Poisson's ratio: the law keeps E and says ν is missing (the checker's KD-E005).
    match law(&d, card(&d, "ELASTIC")) {
        LawKind::Elastic(e) => assert_eq!((e.e, e.nu), (Some(12.0), None)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn boundaries_procedures_and_loads_read_once() {
    let d = deck();
    let b = boundary(&d, card(&d, "BOUNDARY"));
    assert!(b.op_new);
    assert_eq!(b.amplitude.as_deref(), Some("A1"));
    assert_eq!(b.lines[0].dofs, Ok(DofSpec::Range { first: 1, last: 3 }));
    assert_eq!(b.lines[0].magnitude, Ok(-0.25));
    assert_eq!(b.lines[1].dofs, Ok(DofSpec::Named("ENCASTRE".into())));
    let p = Procedure::read(card(&d, "STATIC"));
    assert_eq!(p.increments, [Some(0.1), Some(2.0), Some(1e-5), Some(0.5)]);
    assert_eq!(p.period(), Some(2.0));

    let c = cload(&d, card(&d, "CLOAD"));
    assert_eq!(c.amplitude.as_deref(), Some("F"));
    assert_eq!((c.lines[0].dof.clone(), c.lines[0].magnitude.clone()), (Ok(2), Ok(-500.0)));
    let bad_dof = c.lines[1].dof.clone().unwrap_err();
    assert!(bad_dof.message.contains("expected 1 to 6") && bad_dof.at.line == 14, "{bad_dof}");
    let no_value = c.lines[2].magnitude.clone().unwrap_err();
    assert!(no_value.message.contains("no magnitude") && no_value.at.line == 15, "{no_value}");

    let s = distributed(&d, card(&d, "DSLOAD")).unwrap();
    assert_eq!((s.kind, s.op_new), (Distributed::Surface, true));
    assert_eq!((s.lines[0].target.as_str(), s.lines[0].load.as_str()), ("INNER", "P"));
    assert_eq!(s.lines[0].magnitude, Ok(0.5));
    let e = distributed(&d, card(&d, "DLOAD")).unwrap();
    assert_eq!((e.kind, e.lines[0].load.as_str()), (Distributed::Element, "P3"));
    let abc = e.lines[0].magnitude.clone().unwrap_err();
    // `abc` is field 3 of line 19.
    assert_eq!((abc.at.line, abc.at.column), (19, 11), "{abc}");
    assert!(abc.at.file.ends_with("semantic.inp"));

    let t = temperatures(card(&d, "TEMPERATURE"));
    assert_eq!((t.amplitude.as_deref(), t.from_file), (Some("T"), false));
    assert_eq!(t.lines, vec![("NP_NODES".to_string(), 0.02)]);
}
