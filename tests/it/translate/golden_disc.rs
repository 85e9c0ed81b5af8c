//! Golden decks of the default subject with the L4L5 disc (abaqus and calculix, plus the filled
//! UANISOHYPER_INV), compared with `tests/golden/`. Update deliberately with KDFEM_UPDATE_GOLDEN=1
//! (`make golden`) and review the diff. Each deck is also checked independently of its text:
//! parse(write(d)) == d, and the disc's cards are the ones docs/theory/disc.md asks for.

use kdfem::commands::{build_deck_with_tissue, TranslateArgs};
use kdfem::inp::{self, Dialect};
use kdfem::msd_io::Format;
use kdfem::tissue::disc::fortran::uanisohyper_source;
use kdfem::translate::Tissue;
use std::path::{Path, PathBuf};

const FIXTURE: &str = "fixtures/sample_flexion_djr.txt";

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(name)
}

fn compare(path: &Path, text: &str, mismatches: &mut Vec<String>) {
    if std::env::var("KDFEM_UPDATE_GOLDEN").is_ok() {
        std::fs::write(path, text).unwrap();
        return;
    }
    match std::fs::read_to_string(path) {
        Ok(g) if g == text => {}
        Ok(_) => mismatches.push(format!("{} differs", path.display())),
        Err(_) => mismatches.push(format!("{} is missing", path.display())),
    }
}

#[test]
fn default_subject_disc_decks_match_their_goldens() {
    let mut mismatches = Vec::new();
    let tissue = Tissue::L4L5Disc(Default::default());
    for (dialect, d) in [(Dialect::Abaqus, "abaqus"), (Dialect::Calculix, "calculix")] {
        let args = TranslateArgs {
            input: FIXTURE.into(),
            format: Format::Auto,
            mesh: vec![],
            stl_scale: 1000.0,
            dialect,
            axial: kdfem::translate::AxialDrive::Kinematic,
            output: PathBuf::new(),
        };
        let (deck, _, disc) = build_deck_with_tissue(&args, &tissue).unwrap();
        let disc = disc.unwrap();
        let text = inp::write(&deck, dialect).unwrap();
        let back = inp::parse_str(&text, Path::new(FIXTURE)).unwrap();
        assert!(back == deck, "{d}: parse(write(d)) != d");
        inp::resolve(&back).unwrap_or_else(|e| panic!("{d}: {e}"));
        let has = |kw: &str| deck.cards_named(kw).count();
        if dialect == Dialect::Abaqus {
            let a = deck.cards_named("ANISOTROPIC HYPERELASTIC").next().expect("annulus material");
            for (p, v) in [("FORMULATION", "INVARIANT"), ("TYPE", "INCOMPRESSIBLE"), ("LOCAL DIRECTIONS", "2")] {
                assert_eq!(a.get(p), Some(v), "{p}");
            }
            assert!(a.has("USER"));
            assert_eq!(has("FLUID CAVITY"), 1);
            assert_eq!(has("CONTACT PAIR"), 3);
            assert_eq!(has("TIE"), 5);
            let o = deck.cards_named("ORIENTATION").find(|c| c.get("NAME") == Some("AF_CYL")).unwrap();
            assert_eq!(o.get("SYSTEM"), Some("CYLINDRICAL"));
            // ±30° fibres: (0, cos30, ±sin30) in (radial, circumferential, axial).
            let f: Vec<f64> = o.data.get(2).unwrap().fields().map(|x| x.parse().unwrap()).collect();
            assert!((f[1] - 30f64.to_radians().cos()).abs() < 1e-12 && (f[2] - 0.5).abs() < 1e-12);
            // Step 2 releases the cavity pressure and the first step prescribes it (DOF 8).
            let b8 = deck.cards_named("BOUNDARY").find(|c| c.data.iter().any(|l| l.get(1) == Some("8"))).unwrap();
            let p0: f64 = b8.data.get(0).unwrap().get(3).unwrap().parse().unwrap();
            assert_eq!(p0, disc.pressure_mpa);
            assert_eq!(deck.cards_named("BOUNDARY").filter(|c| c.get("OP") == Some("NEW")).count(), 1);
            compare(
                &golden("sample_flexion_djr_txt.disc_uanisohyper_inv.f"),
                &uanisohyper_source(&disc.af),
                &mut mismatches,
            );
        } else {
            assert_eq!(has("FLUID CAVITY") + has("ANISOTROPIC HYPERELASTIC"), 0);
            // Frictionless contact as ccx 2.20 runs it: node to surface, linear penalty, no *FRICTION.
            assert_eq!(
                deck.cards_named("CONTACT PAIR").filter(|c| c.get("TYPE") == Some("NODE TO SURFACE")).count(),
                3
            );
            assert_eq!(has("FRICTION"), 0);
            let sb = deck.cards_named("SURFACE BEHAVIOR").next().unwrap();
            assert_eq!(sb.get("PRESSURE-OVERCLOSURE"), Some("LINEAR"));
            // The nucleus swells thermally in step 1 (ccx ignores initial stress on hyperelastic solids).
            let ic: Vec<_> = deck.cards_named("INITIAL CONDITIONS").collect();
            assert!(ic.len() == 1 && ic[0].get("TYPE") == Some("TEMPERATURE"), "{ic:?}");
            assert_eq!(has("EXPANSION"), 1);
            let np = deck.cards_named("ELEMENT").find(|c| c.get("ELSET") == Some("NP")).unwrap();
            assert_eq!(np.get("TYPE"), Some("C3D8R"));
            let mut np_nodes: Vec<u64> = np
                .data
                .iter()
                .flat_map(|l| l.fields().skip(1).map(|x| x.parse().unwrap()).collect::<Vec<_>>())
                .collect();
            np_nodes.sort_unstable();
            np_nodes.dedup();
            let set = deck.cards_named("NSET").find(|c| c.get("NSET") == Some("NP_NODES")).unwrap();
            let set: Vec<u64> =
                set.data.iter().flat_map(|l| l.fields().map(|x| x.parse().unwrap()).collect::<Vec<_>>()).collect();
            assert_eq!(set, np_nodes);
            let t = deck.cards_named("TEMPERATURE").next().unwrap();
            let dt: f64 = t.data.get(0).unwrap().get(1).unwrap().parse().unwrap();
            assert!(t.data.get(0).unwrap().get(0) == Some("NP_NODES") && dt > 0.0);
            let m = deck.cards_named("USER MATERIAL").next().unwrap();
            let v: Vec<f64> =
                m.data.iter().flat_map(|l| l.fields().map(|x| x.parse::<f64>().unwrap()).collect::<Vec<_>>()).collect();
            // k1 = 2·a3 = 0.06, k2 = b3 = 120 for both fibres.
            assert_eq!((v[4], v[5], v[8], v[9]), (0.06, 120.0, 0.06, 120.0));
            assert!(deck.cards_named("ELEMENT").all(|c| c.get("TYPE") != Some("C3D8H")));
        }
        compare(&golden(&format!("sample_flexion_djr_txt.disc.{d}.inp")), &text, &mut mismatches);
    }
    assert!(
        mismatches.is_empty(),
        "disc goldens out of date (KDFEM_UPDATE_GOLDEN=1, review):\n{}",
        mismatches.join("\n")
    );
}
