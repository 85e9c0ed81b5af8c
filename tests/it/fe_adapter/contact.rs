//! The contact the decks write is modelled: HARD surface-to-surface pairs against a closed form, and no pair of
//! the disc decks kdfem writes left out.

use kdfem::fe::{solve, SolverOptions};
use kdfem::fe_adapter::{model_from_input, DeckOptions};
use std::path::Path;

/// Two unit cubes stacked along z, the lower one held in every node (a rigid foundation), the upper one's top
/// face a rigid body pushed down by `delta`; their touching faces are a contact pair of `behaviour` and `kind`.
fn stacked(delta: f64, kind: &str, behaviour: &str) -> String {
    let mut s = String::from("*NODE\n");
    let mut id = 1;
    for z in [0.0, 1.0, 1.0, 2.0] {
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            s.push_str(&format!("{id}, {x}, {y}, {z}\n"));
            id += 1;
        }
    }
    s.push_str(
        "*ELEMENT, TYPE=C3D8, ELSET=LOWER\n1, 1, 2, 3, 4, 5, 6, 7, 8\n\
         *ELEMENT, TYPE=C3D8, ELSET=UPPER\n2, 9, 10, 11, 12, 13, 14, 15, 16\n\
         *NSET, NSET=BASE\n1, 2, 3, 4, 5, 6, 7, 8\n*NSET, NSET=TOP\n13, 14, 15, 16\n\
         *MATERIAL, NAME=M\n*ELASTIC\n100., 0.\n*SOLID SECTION, ELSET=LOWER, MATERIAL=M\n\
         *SOLID SECTION, ELSET=UPPER, MATERIAL=M\n\
         *SURFACE, NAME=UNDER_UPPER, TYPE=ELEMENT\n2, S1\n*SURFACE, NAME=ON_LOWER, TYPE=ELEMENT\nLOWER, S2\n\
         *NODE, NSET=RP\n100, 0.5, 0.5, 2.\n*RIGID BODY, REF NODE=100, TIE NSET=TOP\n\
         *SURFACE INTERACTION, NAME=I\n",
    );
    s.push_str(behaviour);
    s.push_str(&format!(
        "*CONTACT PAIR, INTERACTION=I{kind}\nUNDER_UPPER, ON_LOWER\n*STEP, NLGEOM\n*STATIC\n0.25, 1.\n\
         *BOUNDARY\nBASE, ENCASTRE\n100, 1, 2, 0.\n100, 4, 6, 0.\n100, 3, 3, {}\n*END STEP\n",
        -delta
    ));
    s
}

/// The vertical reaction on the pushed top at the end of the solve (N).
fn reaction(text: &str) -> (f64, Vec<String>) {
    let deck = kdfem::inp::parse_str(text, Path::new("stacked.inp")).unwrap();
    let fe = model_from_input(&deck, &DeckOptions::default()).unwrap();
    assert!(fe.left_out.is_empty(), "{:?}", fe.left_out);
    assert_eq!(fe.contacts.len(), 1, "{:?}", fe.unmodelled);
    let sol = solve(&fe, &SolverOptions::default()).unwrap();
    let last = sol.increments.last().unwrap();
    (last.reactions[0].force[2], fe.unmodelled.clone())
}

#[test]
fn hard_surface_to_surface_contact_carries_the_load_without_penetration() {
    // An E = 100 MPa, ν = 0 cube pressed by δ = 0.01 mm onto a rigid foundation needs σ A = E δ / L = 1 N
    // (1 % strain moves the large-strain value by < 1 %). Hard contact as ABAQUS's default penalty adds 1/k of
    // compliance: k = 10 · 3μ / h with μ = 50 MPa and h = √(1/4) mm (a node's quarter of the face), so
    // 1/k = 3.3e-4 mm/MPa against L/E = 0.01: at most 3.3 % less force, never more than the closed form.
    let (f, notes) =
        reaction(&stacked(0.01, ", TYPE=SURFACE TO SURFACE", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=HARD\n"));
    assert!(-f > 0.96 && -f < 1.01, "reaction {f} N, expected ≈ −1 N");
    assert!(notes.iter().any(|n| n.contains("HARD contact solved as a penalty")), "{notes:?}");
    // The default law of a *SURFACE INTERACTION without *SURFACE BEHAVIOR is hard too.
    let (f_default, _) = reaction(&stacked(0.01, "", ""));
    assert!((f_default - f).abs() < 1e-9 * f.abs(), "{f_default} against {f}");
}

#[test]
fn a_linear_penalty_adds_its_own_compliance() {
    // k = 10 MPa/mm in series with the cube on its rigid foundation: p = δ / (L/E + 1/k) = 0.01 / (0.01 + 0.1).
    let (f, _) = reaction(&stacked(
        0.01,
        ", TYPE=NODE TO SURFACE",
        "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n10., 1e-3\n",
    ));
    let expected = 0.01 / (0.01 + 0.1);
    assert!((-f - expected).abs() < 0.02 * expected, "reaction {f} N, expected ≈ −{expected} N");
}

#[test]
fn a_contact_law_the_solver_lacks_leaves_the_pair_out_and_needs_partial() {
    let text = stacked(0.01, "", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=EXPONENTIAL\n0.1, 1.\n");
    let deck = kdfem::inp::parse_str(&text, Path::new("stacked.inp")).unwrap();
    let fe = model_from_input(&deck, &DeckOptions::default()).unwrap();
    assert!(fe.contacts.is_empty());
    assert!(fe.left_out.iter().any(|l| l.contains("1 contact pair(s) not modelled")), "{:?}", fe.left_out);
}

#[test]
fn no_contact_pair_of_the_written_disc_decks_is_left_out() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, pairs) in
        [("sample_flexion_djr_txt.disc.abaqus.inp", 3), ("sample_flexion_djr_txt.disc.calculix.inp", 3)]
    {
        let path = root.join("tests/golden").join(name);
        let Ok(text) = std::fs::read_to_string(&path) else { panic!("{} missing", path.display()) };
        let written = text.lines().filter(|l| l.to_ascii_uppercase().starts_with("*CONTACT PAIR")).count();
        let deck = kdfem::inp::parse_file(&path).unwrap();
        let fe = model_from_input(&deck, &DeckOptions::default()).unwrap();
        assert_eq!(written, pairs, "{name}: pairs written");
        assert_eq!(fe.contacts.len(), pairs, "{name}: pairs modelled; {:?}", fe.unmodelled);
        assert!(!fe.unmodelled.iter().any(|n| n.contains("not modelled: the surfaces")), "{name}: {:?}", fe.unmodelled);
        assert!(!fe.left_out.iter().any(|n| n.contains("contact")), "{name}: {:?}", fe.left_out);
    }
}

#[test]
fn the_pair_reports_the_force_that_balances_the_pushed_top_and_the_whole_face_closed() {
    // The upper cube is held between the rigid top and the contact only, so the pair's normal force (on a flat
    // face every slave force is vertical) equals the top's reaction; all four slave nodes close, and their
    // tributary areas make up the unit face.
    let text = stacked(0.01, ", TYPE=NODE TO SURFACE", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n10., 1e-3\n");
    let deck = kdfem::inp::parse_str(&text, Path::new("stacked.inp")).unwrap();
    let fe = model_from_input(&deck, &DeckOptions::default()).unwrap();
    let sol = solve(&fe, &SolverOptions::default()).unwrap();
    for inc in &sol.increments {
        let (c, f) = (&inc.contacts[0], inc.reactions[0].force[2]);
        assert_eq!((c.closed, c.name.is_empty()), (4, false), "{c:?}");
        assert!((c.area - 1.0).abs() < 1e-12, "{c:?}");
        assert!((c.normal_force + f).abs() < 1e-6 * f.abs(), "contact {} N against the reaction {f} N", c.normal_force);
    }
}
