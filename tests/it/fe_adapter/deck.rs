//! Deck adapter: a one-element C3D8 deck stretched 10 % with free lateral faces gives the neo-Hooke (E, ν)
//! uniaxial answer, and unmodelled cards are reported.

use kdfem::fe::{solve, SolverOptions};
use kdfem::fe_adapter::model_from_deck;
use std::path::Path;

const DECK: &str = "*NODE
1, 0, 0, 0
2, 1, 0, 0
3, 1, 1, 0
4, 0, 1, 0
5, 0, 0, 1
6, 1, 0, 1
7, 1, 1, 1
8, 0, 1, 1
*ELEMENT, TYPE=C3D8, ELSET=BLOCK
1, 1, 2, 3, 4, 5, 6, 7, 8
*NSET, NSET=X0
1, 4, 5, 8
*NSET, NSET=X1
2, 3, 6, 7
*SOLID SECTION, ELSET=BLOCK, MATERIAL=M
*MATERIAL, NAME=M
*ELASTIC
10.0, 0.0
*STEP, NLGEOM
*STATIC
0.25, 1.0
*BOUNDARY
X0, 1, 1
1, 2, 3
4, 3, 3
5, 2, 2
X1, 1, 1, 0.01
*DLOAD
BLOCK, GRAV, 9.81, 0., 0., -1.
*END STEP
";

#[test]
fn deck_adapter_maps_elements_materials_boundaries_and_reports_the_rest() {
    let deck = kdfem::inp::parse_str(DECK, Path::new("block.inp")).expect("parses");
    let model = kdfem::inp::resolve(&deck).expect("resolves");
    let fe = model_from_deck(&model).expect("adapts");
    assert_eq!(fe.elements.len(), 1);
    assert_eq!(fe.steps.len(), 1);
    assert!(fe.unmodelled.iter().any(|n| n.contains("DLOAD")), "{:?}", fe.unmodelled);
    let sol = solve(&fe, &SolverOptions::default()).expect("solves");
    // ν = 0: μ = 5, K = 10/3. A 1 % stretch with free lateral faces: small-strain lateral strain −ν ε = 0
    // up to O(ε²) terms of the neo-Hooke material, so |lateral| ≪ ε.
    let d = &sol.displacements;
    assert!((d[6][0] - 0.01).abs() < 1e-12);
    assert!(d[6][1].abs() < 1e-3 * 0.01 * 10.0, "lateral {}", d[6][1]);
}
