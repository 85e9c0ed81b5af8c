//! Golden decks: every shipped MSD fixture translated in both dialects, compared with
//! `tests/golden/`. Update deliberately with `make golden` (KDFEM_UPDATE_GOLDEN=1) and review the diff.
//! Each golden is also checked independently of its text: parse(write(d)) == d, and the replayed
//! VKS equals the input's (so a golden cannot silently encode a wrong motion).

use kdfem::commands::{build_deck, TranslateArgs};
use kdfem::inp::{self, Dialect};
use kdfem::msd_io::Format;
use std::path::{Path, PathBuf};

const FIXTURES: [&str; 7] = [
    "fixtures/sample_flexion_djr.txt",
    "fixtures/msd/anybody_a.txt",
    "fixtures/msd/anybody_b.txt",
    "fixtures/msd/anybody_c_rotvec.txt",
    "fixtures/msd/opensim_legacy.mot",
    "fixtures/msd/opensim4.sto",
    "fixtures/msd/ours.csv",
];

fn golden_path(fixture: &str, dialect: Dialect) -> PathBuf {
    let stem = Path::new(fixture).file_name().unwrap().to_string_lossy().replace('.', "_");
    let d = if dialect == Dialect::Abaqus { "abaqus" } else { "calculix" };
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(format!("{stem}.{d}.inp"))
}

#[test]
fn fixtures_translate_to_their_golden_decks() {
    let update = std::env::var("KDFEM_UPDATE_GOLDEN").is_ok();
    let mut mismatches = Vec::new();
    for fixture in FIXTURES {
        for dialect in [Dialect::Abaqus, Dialect::Calculix] {
            let args = TranslateArgs {
                input: fixture.into(),
                format: Format::Auto,
                mesh: vec![],
                stl_scale: 1000.0,
                dialect,
                axial: kdfem::translate::AxialDrive::Kinematic,
                output: PathBuf::new(),
            };
            let (deck, h) = build_deck(&args).unwrap_or_else(|e| panic!("{fixture}: {e}"));
            let text = inp::write(&deck, dialect).unwrap();
            // Round trip: the written deck parses back to the same cards.
            let back = inp::parse_str(&text, Path::new(fixture)).unwrap();
            assert!(back == deck, "{fixture} ({dialect:?}): parse(write(d)) != d");
            // Replay of the written deck reproduces the input VKS.
            let m = kdfem::translate::replay(&back).unwrap();
            let vks = m.vks();
            // A history that does not start standing is ramped there first: one amplitude time more.
            let offset = usize::from(!kdfem::translate::deck::starts_standing(&h) || h.len() == 1);
            assert_eq!(m.times.len(), h.len() + offset, "{fixture}: amplitude times");
            let frames: Vec<(usize, usize)> = (0..h.len()).map(|k| (k + offset, k)).collect();
            for u in h.units.keys() {
                if !u.name().contains("Pelvis") {
                    for &(a, b) in &frames {
                        // The deck prescribes each frame's change from standing on the initial geometry.
                        let want = h.deck_vks(*u, b).unwrap();
                        assert!(
                            (vks[u][a].t - want.t).norm() < 1e-9 && (vks[u][a].r - want.r).norm() < 1e-9,
                            "{fixture}: replay of {u}"
                        );
                    }
                }
            }
            let path = golden_path(fixture, dialect);
            if update {
                std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                std::fs::write(&path, &text).unwrap();
            } else {
                match std::fs::read_to_string(&path) {
                    Ok(g) if g == text => {}
                    Ok(_) => mismatches.push(format!("{} differs", path.display())),
                    Err(_) => mismatches.push(format!("{} is missing", path.display())),
                }
            }
        }
    }
    assert!(
        mismatches.is_empty(),
        "golden decks out of date (run `make golden` and review):\n{}",
        mismatches.join("\n")
    );
}

#[test]
fn golden_decks_round_trip_through_the_parser() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().map(|x| x == "inp").unwrap_or(false) {
            let d = inp::parse_file(&p).unwrap();
            let dialect = if p.to_string_lossy().contains(".calculix.") { Dialect::Calculix } else { Dialect::Abaqus };
            let again = inp::parse_str(&inp::write(&d, dialect).unwrap(), &p).unwrap();
            assert!(again == d, "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 14, "expected the 14 golden decks, found {n}");
}
