//! Resolved view and flattening: sets, surfaces, materials, sections, rigid bodies, amplitudes,
//! steps, instances (placement, offsets, `Instance.Set` names) and the errors it reports.

use kdfem::inp::{parse_str, resolve, Deck, Model};
use kdfem::{Error, Location};
use std::path::Path;

fn p(text: &str) -> Deck {
    parse_str(text, Path::new("r.inp")).unwrap_or_else(|e| panic!("parse failed: {e}"))
}

fn r(text: &str) -> Model {
    resolve(&p(text)).unwrap_or_else(|e| panic!("resolve failed: {e}"))
}

fn invalid_at(text: &str) -> (Location, String) {
    match resolve(&p(text)) {
        Err(e @ Error::Invalid { .. }) => (e.location().cloned().unwrap_or_default(), e.to_string()),
        Err(e) => panic!("expected Error::Invalid, got {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

const MESH: &str = "*NODE, NSET=ALLN\n1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1, 0\n4, 0, 1, 0\n5, 0, 0, 1\n6, 1, 0, 1\n7, 1, 1, 1\n8, 0, 1, 1\n\
*ELEMENT, type=c3d8, ELSET=Block\n1, 1, 2, 3, 4, 5, 6, 7, 8\n";

#[test]
fn nodes_elements_and_sets() {
    let m = r(&format!(
        "{MESH}*NODE\n2, 5., 5., 5.\n*NSET, NSET=Bottom\n1, 2, 3, 4\n*NSET, NSET=Gen, GENERATE\n1, 7, 3\n\
         *NSET, NSET=Both\nbottom, GEN\n*NSET, NSET=FromEl, ELSET=block\n*ELSET, ELSET=E2\nBLOCK,\n"
    ));
    assert_eq!(m.nodes().len(), 8);
    assert_eq!(m.nodes()[1].id, 2, "a redefinition keeps the first position");
    assert_eq!(m.node(2).map(|n| n.xyz), Some([5.0, 5.0, 5.0]), "last definition wins");
    let e = m.element(1).unwrap();
    assert_eq!(&*e.kind, "C3D8");
    assert_eq!(e.nodes, [1, 2, 3, 4, 5, 6, 7, 8]);
    assert_eq!(e.elset.as_deref(), Some("Block"));
    assert_eq!(m.nsets.get("gen").unwrap().ids, [1, 4, 7]);
    assert_eq!(m.nsets.get("BOTH").unwrap().ids, [1, 2, 3, 4, 1, 4, 7]);
    assert_eq!(m.nsets.get("allN").unwrap().ids.len(), 8);
    assert_eq!(m.nsets.get("FROMEL").unwrap().ids, [1, 2, 3, 4, 5, 6, 7, 8]);
    assert_eq!(m.elsets.get("e2").unwrap().ids, [1]);
}

#[test]
fn surfaces_materials_sections_amplitudes_steps() {
    let m = r(&format!(
        "{MESH}*SURFACE, NAME=Top, TYPE=ELEMENT\nBlock, S2\n1, S1\n*SURFACE, NAME=TopN, TYPE=NODE\nALLN\n\
         *MATERIAL, NAME=Annulus\n*HYPERELASTIC, MOONEY-RIVLIN\n0.18, 0.045, 0.\n*DENSITY\n1e-9\n\
         *SOLID SECTION, ELSET=Block, MATERIAL=Annulus, ORIENTATION=Ori\n\
         *ORIENTATION, NAME=Ori, SYSTEM=CYLINDRICAL\n0,0,0, 0,0,1\n*TRANSFORM, NSET=ALLN, TYPE=C\n0,0,0,0,0,1\n\
         *AMPLITUDE, NAME=Ramp, TIME=TOTAL TIME\n0., 0., 1., 1.,\n2., 0.5\n\
         *STEP, NAME=Flex, NLGEOM\n*STATIC\n0.1, 1.\n*BOUNDARY\nALLN, 1, 3\n*CLOAD, AMPLITUDE=Ramp\n7, 3, -10.\n*NODE OUTPUT\nU\n*END STEP\n"
    ));
    let s = m.surfaces.get("top").unwrap();
    assert_eq!(s.kind, "ELEMENT");
    assert_eq!(s.entries.len(), 2);
    assert_eq!(s.entries[0].target, "Block");
    assert_eq!(s.entries[1].face.as_deref(), Some("S1"));
    assert_eq!(m.surfaces.get("TOPN").unwrap().entries[0].face, None);
    let mat = m.materials.get("ANNULUS").unwrap();
    let opts: Vec<&str> = mat.options.iter().map(|c| c.keyword.as_str()).collect();
    assert_eq!(opts, ["HYPERELASTIC", "DENSITY"]);
    assert_eq!(m.sections.len(), 1);
    assert_eq!(m.sections[0].material.as_deref(), Some("Annulus"));
    assert_eq!(m.sections[0].orientation.as_deref(), Some("Ori"));
    assert_eq!(m.orientations.get("ori").unwrap().system, "CYLINDRICAL");
    assert_eq!(m.transforms[0].kind, "C");
    assert_eq!(m.transforms[0].data, [0., 0., 0., 0., 0., 1.]);
    let a = m.amplitudes.get("ramp").unwrap();
    assert_eq!(a.pairs, [(0.0, 0.0), (1.0, 1.0), (2.0, 0.5)]);
    assert_eq!(a.time.as_deref(), Some("TOTAL TIME"));
    assert_eq!(m.steps.len(), 1);
    let st = &m.steps[0];
    assert_eq!(st.name.as_deref(), Some("Flex"));
    assert_eq!(st.procedure.as_ref().map(|c| c.keyword.as_str()), Some("STATIC"));
    let kws: Vec<&str> = st.cards.iter().map(|c| c.keyword.as_str()).collect();
    assert_eq!(kws, ["BOUNDARY", "CLOAD", "NODE OUTPUT"]);
    assert_eq!(st.span.line, 30);
}

#[test]
fn rigid_bodies_are_checked() {
    let m = r(&format!(
        "{MESH}*NSET, NSET=RP\n8\n*RIGID BODY, REF NODE=RP, ELSET=Block\n*RIGID BODY, REF NODE=1, PIN NSET=ALLN\n"
    ));
    assert_eq!(m.rigid_bodies.len(), 2);
    assert_eq!(m.rigid_bodies[0].ref_node.as_deref(), Some("RP"));
    assert_eq!(m.rigid_bodies[1].pin_nset.as_deref(), Some("ALLN"));
    // Line 12 is the rigid-body card; columns point at the parameter name.
    let (at, msg) = invalid_at(&format!("{MESH}*RIGID BODY, REF NODE=1, ELSET=NOPE\n"));
    assert_eq!((at.line, at.column), (12, 26), "{msg}");
    assert!(msg.contains("NOPE"), "{msg}");
    let (at, msg) = invalid_at(&format!("{MESH}*RIGID BODY, REF NODE=RP_L3, ELSET=Block\n"));
    assert_eq!((at.line, at.column), (12, 14), "{msg}");
    let (at, _) = invalid_at(&format!("{MESH}*RIGID BODY, REF NODE=99, ELSET=Block\n"));
    assert_eq!((at.line, at.column), (12, 14));
    assert_eq!(at.file, Path::new("r.inp"));
}

#[test]
fn undefined_references_are_errors() {
    let (at, msg) = invalid_at(&format!("{MESH}*NSET, NSET=B\n 1, Missing\n"));
    assert_eq!((at.line, at.column), (13, 5), "{msg}");
    let (at, _) = invalid_at(&format!("{MESH}*SOLID SECTION, MATERIAL=M, ELSET=NoSuch\n"));
    assert_eq!((at.line, at.column), (12, 29));
    let (at, msg) = invalid_at("*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=T3D2\n1, 1, 2\n");
    assert_eq!(at.line, 4);
    assert!(msg.contains("node 2"), "{msg}");
    let (at, _) = invalid_at(&format!("{MESH}*SURFACE, NAME=S\nNoSet, S1\n"));
    assert_eq!((at.line, at.column), (13, 1));
    let (at, _) = invalid_at("*ASSEMBLY, NAME=A\n*INSTANCE, NAME=I, PART=Ghost\n*END INSTANCE\n*END ASSEMBLY\n");
    assert_eq!((at.line, at.column), (2, 20));
    match resolve(&p(&format!("{MESH}*AMPLITUDE, NAME=A\n0., 1., 2.x, 3.\n"))) {
        Err(Error::Syntax { at, .. }) => assert_eq!((at.line, at.column), (13, 9)),
        other => panic!("{other:?}"),
    }
}

const PART: &str = "*PART, NAME=Cube\n*NODE\n1, 1., 0., 0.\n2, 0., 1., 0.\n3, 0., 0., 1.\n*ELEMENT, TYPE=C3D4, ELSET=All\n1, 1, 2, 3, 3\n\
*NSET, NSET=Tip\n1\n*SURFACE, NAME=Face\nAll, S1\n*END PART\n";

#[test]
fn instances_are_placed_and_scoped() {
    let m = r(&format!(
        "{PART}*ASSEMBLY, NAME=A\n*INSTANCE, NAME=C1, PART=cube\n*END INSTANCE\n\
         *INSTANCE, NAME=C2, PART=Cube\n1., 0., 0.\n0., 0., 0., 0., 0., 1., 90.\n*END INSTANCE\n\
         *NSET, NSET=Tips\nC1.Tip, C2.TIP\n*ELSET, ELSET=Second, INSTANCE=C2\n1\n*END ASSEMBLY\n"
    ));
    assert_eq!(m.nodes().len(), 6);
    // C1 keeps its numbers; C2 collides and is shifted past the largest number in use (3).
    assert_eq!(m.node(1).map(|n| n.xyz), Some([1., 0., 0.]));
    let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    // (1,0,0) + (1,0,0) = (2,0,0), then 90° about z → (0,2,0).
    assert!(close(m.node(4).unwrap().xyz, [0., 2., 0.]), "{:?}", m.node(4));
    // (0,1,0) + (1,0,0) = (1,1,0) → (-1,1,0).
    assert!(close(m.node(5).unwrap().xyz, [-1., 1., 0.]), "{:?}", m.node(5));
    assert_eq!(m.element(2).unwrap().nodes, [4, 5, 6, 6]);
    assert_eq!(m.nsets.get("c1.tip").unwrap().ids, [1]);
    assert_eq!(m.nsets.get("C2.TIP").unwrap().ids, [4]);
    assert_eq!(m.nsets.get("TIPS").unwrap().ids, [1, 4]);
    assert_eq!(m.elsets.get("second").unwrap().ids, [2]);
    assert_eq!(m.surfaces.get("C2.FACE").unwrap().entries[0].target, "C2.All");
}

#[test]
fn flattened_deck_uses_underscore_names() {
    let d = p(&format!(
        "{PART}*ASSEMBLY, NAME=A\n*INSTANCE, NAME=C1, PART=Cube\n*END INSTANCE\n*NSET, NSET=T\nC1.Tip\n*END ASSEMBLY\n\
         *STEP\n*STATIC\n*BOUNDARY\nC1.Tip, 1, 3\n*END STEP\n"
    ));
    let f = d.flattened().unwrap();
    let kws: Vec<&str> = f.cards.iter().map(|c| c.keyword.as_str()).collect();
    assert_eq!(kws, ["NODE", "ELEMENT", "NSET", "SURFACE", "NSET", "STEP", "STATIC", "BOUNDARY", "END STEP"]);
    assert_eq!(f.cards[1].get("ELSET"), Some("C1_All"));
    assert_eq!(f.cards[2].get("NSET"), Some("C1_Tip"));
    assert_eq!(f.cards[4].data.get(0).and_then(|l| l.get(0)), Some("C1_Tip"));
    assert_eq!(f.cards[7].data.get(0).and_then(|l| l.get(0)), Some("C1_Tip"));
    // Flat cards keep the spans they came from.
    assert_eq!(f.cards[0].span.line, 2);
    let m = resolve(&f).unwrap();
    assert_eq!(m.nsets.get("c1_tip").unwrap().ids, [1]);
}
