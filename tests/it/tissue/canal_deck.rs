//! The canal tissues' deck, written and read back: the checker finds no error, measures the CSF cavity closed,
//! consistently oriented and of the swept polygonal annulus's volume less the nerve roots'; the reference dimensions come out of
//! the written node coordinates by set name (canal-model §10.1); the materials are table 4.1's with
//! K/μ = 1000 for the ν = 0.5 tissues (§10.9: μ = E/3).

use kdfem::anatomy::geometry::default_geometry;
use kdfem::check::{check_str, Options, Severity};
use kdfem::inp::{Card, Deck, Dialect};
use kdfem::tissue::canal::cards::{canal_cards, ring_node_set, NEARLY_INCOMPRESSIBLE_NU};
use kdfem::tissue::canal::geometry::{bones_of, Canal, CanalShape};
use kdfem::tissue::canal::mesh::{canal_mesh, CanalMeshOptions, CAP_MM};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

fn written() -> (String, f64, usize) {
    let bones = bones_of(&default_geometry()).unwrap();
    let canal = Canal::place(&bones, CanalShape::default()).unwrap();
    let o = CanalMeshOptions::default();
    let mesh = canal_mesh(&canal, &o);
    let cards = canal_cards(&mesh, 1_000_000);
    let mut deck = Deck::new();
    deck.push(Card::new("HEADING").line(["canal tissues"]));
    cards.mesh.into_iter().chain(cards.model).for_each(|c| deck.push(c));
    deck.push(Card::new("STEP").param("NLGEOM", "YES"));
    deck.push(Card::new("STATIC").line(["0.1", "1.", "1e-5", "0.1"]));
    // Without the vertebrae, the canal boundary and the ring's outer wall are held.
    deck.push(Card::new("BOUNDARY").line(["L4_RING_ON_L4", "1", "3"]));
    cards.step1.into_iter().for_each(|c| deck.push(c));
    deck.push(Card::new("END STEP"));
    let text = kdfem::inp::writer::write(&deck, Dialect::Abaqus).unwrap();
    (text, canal.centreline.length() - 2.0 * CAP_MM, 4 * o.quadrant)
}

/// Node coordinates and one-node sets read straight from the text.
fn nodes_and_sets(text: &str) -> (BTreeMap<u64, [f64; 3]>, BTreeMap<String, u64>) {
    let (mut nodes, mut sets) = (BTreeMap::new(), BTreeMap::new());
    let mut card = String::new();
    for line in text.lines() {
        if let Some(k) = line.strip_prefix('*') {
            card = k.to_uppercase();
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if card.starts_with("NODE") {
            nodes.insert(f[0].parse().unwrap(), [1, 2, 3].map(|i| f[i].parse::<f64>().unwrap()));
        } else if let Some(name) = card.strip_prefix("NSET, NSET=") {
            if f.len() == 1 {
                sets.insert(name.to_string(), f[0].parse().unwrap());
            }
        }
    }
    (nodes, sets)
}

#[test]
fn written_deck_checks_clean_and_holds_the_reference_geometry() {
    let (text, tube, nc) = written();
    let report = check_str(&text, Path::new("canal.inp"), &Options { dialect: Dialect::Abaqus });
    let errors: Vec<_> = report.diagnostics.iter().filter(|d| d.severity == Severity::Error).collect();
    assert!(errors.is_empty(), "{errors:#?}");
    let csf = report.cavities.iter().find(|c| c.name == "CSF").expect("the CSF cavity is measured");
    assert!(csf.closed && csf.oriented, "{csf:?}");
    // The swept polygonal annulus less the ten nerve roots' passages (five levels, left and right), each two
    // elements of the 16 round (1.87 mm at mid-gap) by 2 mm along.
    let element = 0.5 * (2.0 * PI / nc as f64).sin() * (2.75f64.powi(2) - 4.0);
    let want = element * (nc as f64 * tube - 10.0 * 2.0 * 2.0);
    assert!((csf.volume - want).abs() < 2e-3 * want, "CSF {} mm³ against {want}", csf.volume);

    let (nodes, sets) = nodes_and_sets(&text);
    let at = |name: String| nodes[&sets[&name]];
    let dist =
        |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    for level in ["L4", "IVD"] {
        for (ring, d) in [("DURA_OUTER", 6.5), ("DURA_INNER", 5.5), ("CE", 4.0)] {
            let p = |a: &str| at(ring_node_set(level, ring, a));
            let (ap, lat) = (dist(p("0"), p("180")), dist(p("90"), p("270")));
            // The deck's numbers carry the dialect's field width; 1e-6 mm is far below it.
            assert!((ap - d).abs() < 1e-6 && (lat - d).abs() < 1e-6, "{level} {ring}: {ap} × {lat} against {d}");
        }
    }
    let scd = dist(at("L4_SCD_ANTERIOR".into()), at("L4_SCD_POSTERIOR".into()));
    assert!((scd - 12.75).abs() < 1e-6, "SCD {scd}");
    // ν of K/μ = 1000, and μ = E/(2(1 + ν)) = (E/3)·1.5/1.4995: E/3 within 0.04 %.
    assert!((NEARLY_INCOMPRESSIBLE_NU - 2998.0 / 6002.0).abs() < 1e-15);
    let mu_over_e = 1.0 / (2.0 * (1.0 + NEARLY_INCOMPRESSIBLE_NU));
    assert!((mu_over_e * 3.0 - 1.0).abs() < 4e-4);
    for card in ["*ELEMENT, TYPE=C3D8H, ELSET=CE", "*ELEMENT, TYPE=C3D8H, ELSET=DURA", "*FLUID CAVITY, NAME=CSF"] {
        assert!(text.contains(card), "{card}");
    }
}

#[test]
fn the_written_deck_names_both_measured_rings_at_both_levels() {
    use kdfem::tissue::canal::measures::{measured_rings, Level, Tissue};
    let (text, _, _) = written();
    let (_, sets) = nodes_and_sets(&text);
    let rings = measured_rings(|name| sets.get(name).map(|&id| id as usize));
    let found: Vec<(Level, Tissue)> = rings.iter().map(|r| (r.level, r.tissue)).collect();
    assert_eq!(
        found,
        [
            (Level::L4, Tissue::Dura),
            (Level::L4, Tissue::CaudaEquina),
            (Level::Ivd, Tissue::Dura),
            (Level::Ivd, Tissue::CaudaEquina)
        ]
    );
}

/// The CE axis set runs cap to cap along the centreline in order: its polyline is the centreline between the
/// caps' inner faces (length − 2 × CAP_MM), short of it only by the chords' sagitta (far below 0.1 %), in steps no
/// longer than the default mesh's 2 mm stations.
#[test]
fn the_ce_axis_runs_cap_to_cap_in_order() {
    let (text, tube, _) = written();
    let (nodes, _) = nodes_and_sets(&text);
    let block = text.split("*NSET, NSET=CE_AXIS\n").nth(1).unwrap();
    let ids: Vec<u64> = block
        .lines()
        .take_while(|l| !l.starts_with('*'))
        .flat_map(|l| l.split(',').map(|f| f.trim().parse::<u64>().unwrap()).collect::<Vec<_>>())
        .collect();
    let steps: Vec<f64> = ids
        .windows(2)
        .map(|w| {
            let (a, b) = (nodes[&w[0]], nodes[&w[1]]);
            (0..3).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt()
        })
        .collect();
    assert!(steps.iter().all(|&d| d > 1e-6 && d <= 2.0 + 1e-9), "{steps:?}");
    let length: f64 = steps.iter().sum();
    assert!(length <= tube + 1e-9 && length > tube * (1.0 - 1e-3), "{length} against {tube}");
}
