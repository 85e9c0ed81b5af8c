//! `--mesh`: a preliminary deck (its set and surface names kept) or STL files merged as the vertebrae.

use kdfem::commands::{build_deck, TranslateArgs};
use kdfem::inp::{self, Dialect};
use kdfem::msd_io::Format;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const SEGMENTS: [(&str, &str); 7] = [
    ("SACRUM", "Sacrum"),
    ("L5", "Lumbar5"),
    ("L4", "Lumbar4"),
    ("L3", "Lumbar3"),
    ("L2", "Lumbar2"),
    ("L1", "Lumbar1"),
    ("T12", "T12"),
];

/// RP positions (mm) of the sample deck, read from its `SURFACE_NODES` block.
fn rp_positions() -> Vec<[f64; 3]> {
    let deck = inp::parse_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/sample_flexion_djr_txt.abaqus.inp"),
        )
        .unwrap(),
        Path::new("g"),
    )
    .unwrap();
    let nodes = deck.cards_named("NODE").next().unwrap();
    let mut out = Vec::new();
    for l in nodes.data.iter() {
        let id: u64 = l.get(0).unwrap().parse().unwrap();
        // The RP of each vertebra ends in 1 (superior surface nodes end in 2).
        if id % 10 == 1 {
            out.push([1, 2, 3].map(|i| l.get(i).unwrap().parse::<f64>().unwrap()));
        }
    }
    assert_eq!(out.len(), 7);
    out
}

/// A modeller-style deck: one small C3D4 "vertebra" per level, a part-level surface, its own numbering.
fn prelim_deck() -> String {
    let mut s = String::from("** exported by a modeller\n");
    let rps = rp_positions();
    for (k, ((_, name), p)) in SEGMENTS.iter().zip(&rps).enumerate() {
        let n0 = 10 * k + 1;
        let _ = writeln!(
            s,
            "*NODE\n{}, {}, {}, {}\n{}, {}, {}, {}\n{}, {}, {}, {}\n{}, {}, {}, {}",
            n0,
            p[0] - 5.0,
            p[1] + 2.0,
            p[2] - 5.0,
            n0 + 1,
            p[0] + 8.0,
            p[1] + 2.0,
            p[2],
            n0 + 2,
            p[0] - 5.0,
            p[1] + 2.0,
            p[2] + 5.0,
            n0 + 3,
            p[0],
            p[1] + 12.0,
            p[2]
        );
        let _ = writeln!(
            s,
            "*ELEMENT, TYPE=C3D4, ELSET={name}_body\n{}, {}, {}, {}, {}",
            500 + k,
            n0,
            n0 + 2,
            n0 + 1,
            n0 + 3
        );
        let _ = writeln!(s, "*SURFACE, NAME={name}_endplate, TYPE=ELEMENT\n{name}_body, S1");
    }
    s
}

#[test]
fn a_preliminary_deck_keeps_its_names_and_becomes_the_rigid_vertebrae() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("prelim.inp");
    std::fs::write(&mesh, prelim_deck()).unwrap();
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt");
    for dialect in [Dialect::Abaqus, Dialect::Calculix] {
        let args = TranslateArgs {
            input: sample.clone(),
            format: Format::Auto,
            mesh: vec![mesh.clone()],
            stl_scale: 1000.0,
            dialect,
            axial: kdfem::translate::AxialDrive::Kinematic,
            output: PathBuf::new(),
        };
        let (deck, _) = build_deck(&args).unwrap();
        let text = inp::write(&deck, dialect).unwrap();
        assert!(text.contains("ELSET=Lumbar4_body") && text.contains("NAME=Lumbar4_endplate"), "names kept");
        // No parametric body when the modeller gave one.
        assert!(!text.contains("ELSET=VB_L4"));
        let rb: Vec<_> = deck.cards_named("RIGID BODY").collect();
        assert_eq!(rb.len(), 7);
        // Reference points are numbered above the mesh's numbers (max node 64, max element 506).
        let rp: u64 = rb[2].get("REF NODE").unwrap().parse().unwrap();
        assert!(rp > 1000, "{rp}");
        if dialect == Dialect::Abaqus {
            assert_eq!(rb[2].get("ELSET"), Some("VERT_L4"));
        } else {
            assert_eq!(rb[2].get("NSET"), Some("N_L4"));
        }
        let m = kdfem::translate::replay(&deck).unwrap();
        assert_eq!(m.vks().len(), 6);
        if dialect == Dialect::Calculix {
            if let Some(ccx) = kdfem::ccx::find() {
                let p = dir.path().join("merged.inp");
                std::fs::write(&p, &text).unwrap();
                let run = kdfem::ccx::run(&ccx, &p).unwrap();
                assert_eq!(run.status, 0, "{}", run.log);
                assert!(run.ignored.is_empty() && run.errors.is_empty(), "{:?} {:?}", run.ignored, run.errors);
            }
        }
    }
}

#[test]
fn stl_meshes_become_r3d3_bodies_or_bare_ccx_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let rps = rp_positions();
    let mut paths = Vec::new();
    for ((_, name), p) in SEGMENTS.iter().zip(&rps) {
        // A closed tetrahedron surface in metres around the RP.
        let q = |dx: f64, dy: f64, dz: f64| {
            format!("{} {} {}", (p[0] + dx) / 1000.0, (p[1] + dy) / 1000.0, (p[2] + dz) / 1000.0)
        };
        let (a, b, c, d) = (q(-5.0, 2.0, -5.0), q(8.0, 2.0, 0.0), q(-5.0, 2.0, 5.0), q(0.0, 12.0, 0.0));
        let mut s = String::from("solid v\n");
        for (x, y, z) in [(&a, &c, &b), (&a, &b, &d), (&b, &c, &d), (&c, &a, &d)] {
            let _ =
                write!(s, "facet normal 0 0 0\nouter loop\nvertex {x}\nvertex {y}\nvertex {z}\nendloop\nendfacet\n");
        }
        s.push_str("endsolid v\n");
        let path = dir.path().join(format!("{}.stl", name.to_lowercase()));
        std::fs::write(&path, s).unwrap();
        paths.push(path);
    }
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt");
    let args = |dialect| TranslateArgs {
        input: sample.clone(),
        format: Format::Auto,
        mesh: paths.clone(),
        stl_scale: 1000.0,
        dialect,
        axial: kdfem::translate::AxialDrive::Kinematic,
        output: PathBuf::new(),
    };
    let (abq, _) = build_deck(&args(Dialect::Abaqus)).unwrap();
    let r3d3: usize = abq.cards_named("ELEMENT").filter(|c| c.get("TYPE") == Some("R3D3")).map(|c| c.data.len()).sum();
    assert_eq!(r3d3, 7 * 4);
    let (ccx_deck, _) = build_deck(&args(Dialect::Calculix)).unwrap();
    assert!(ccx_deck.cards_named("ELEMENT").all(|c| c.get("TYPE") == Some("C3D8")), "ccx has no R3D3");
    // The STL nodes are rigid-body nodes of their vertebra.
    let n_l4 = ccx_deck.cards_named("NSET").find(|c| c.get("NSET") == Some("N_L4")).unwrap();
    assert!(n_l4.data.iter().any(|l| l.get(0) == Some("VERT_L4_NODES")));
    if let Some(ccx) = kdfem::ccx::find() {
        let p = dir.path().join("stl.inp");
        std::fs::write(&p, inp::write(&ccx_deck, Dialect::Calculix).unwrap()).unwrap();
        let run = kdfem::ccx::run(&ccx, &p).unwrap();
        assert_eq!(run.status, 0, "{}", run.log);
        assert!(run.ignored.is_empty() && run.errors.is_empty(), "{:?} {:?}", run.ignored, run.errors);
    }
}

#[test]
fn a_preliminary_deck_without_vertebra_names_is_refused_with_the_names_found() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("bad.inp");
    std::fs::write(&mesh, "*NODE\n1,0,0,0\n2,1,0,0\n3,0,1,0\n4,0,0,1\n*ELEMENT, TYPE=C3D4, ELSET=BONE\n1,1,2,3,4\n")
        .unwrap();
    let sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/sample_flexion_djr.txt");
    let args = TranslateArgs {
        input: sample,
        format: Format::Auto,
        mesh: vec![mesh],
        stl_scale: 1000.0,
        dialect: Dialect::Abaqus,
        axial: kdfem::translate::AxialDrive::Kinematic,
        output: PathBuf::new(),
    };
    let e = build_deck(&args).unwrap_err().to_string();
    assert!(e.contains("bad.inp") && e.contains("BONE"), "{e}");
}

#[test]
fn a_motion_that_starts_elsewhere_is_ramped_from_standing_with_its_mesh_in_place() {
    use kdfem::anatomy::{Segment, Unit};
    use kdfem::translate::deck::QUASI_STATIC_PERIOD;
    use kdfem::translate::mesh::read_prelim;
    use kdfem::translate::{translate, TranslateOptions};
    // A flexion history whose first frame is already 10° into the motion: frame 0 is not standing.
    let mut h = kdfem::anatomy::sn_djr::djr_flexion_history(-10.0, -30.0, 5.0);
    let standing_l4 = h.initial[&Unit::L4L5].upper;
    let p = standing_l4.r * 1000.0;
    let deck_text = format!("*NODE\n1, {}, {}, {}\n2, {}, {}, {}\n3, {}, {}, {}\n4, {}, {}, {}\n*ELEMENT, TYPE=C3D4, ELSET=L4\n1, 1, 3, 2, 4\n", p.x - 5.0, p.y + 2.0, p.z - 5.0, p.x + 8.0, p.y + 2.0, p.z, p.x - 5.0, p.y + 2.0, p.z + 5.0, p.x, p.y + 12.0, p.z);
    let path = Path::new("prelim.inp");
    let prelim = read_prelim(&inp::parse_str(&deck_text, path).unwrap(), path).unwrap();
    h.notes.clear();
    let deck = translate(&h, &TranslateOptions { mesh: Some(prelim), ..Default::default() }).unwrap();
    // The deck starts at standing: the RP at the standing pose, the mesh where it was given, and one amplitude
    // time more than frames, the ramp's end at frame 1.
    let m = kdfem::translate::replay(&deck).unwrap();
    assert_eq!(m.times.len(), h.len() + 1);
    assert!((m.times[1] - QUASI_STATIC_PERIOD).abs() < 1e-12, "ramp ends at {}", m.times[1]);
    let rp0 = m.poses[&Segment::L4][0].inferior.unwrap();
    assert!((rp0.r - standing_l4.r).norm() < 1e-12, "the reference is standing");
    let rp1 = m.poses[&Segment::L4][1].inferior.unwrap();
    assert!((rp1.r - standing_l4.r).norm() > 1e-5, "frame 1 must differ from standing for this test");
    let node1 = deck
        .cards_named("NODE")
        .flat_map(|c| c.data.iter().collect::<Vec<_>>())
        .find(|l| l.get(0) == Some("1"))
        .unwrap();
    let q: Vec<f64> = (1..4).map(|i| node1.get(i).unwrap().parse::<f64>().unwrap()).collect();
    let given = [p.x - 5.0, p.y + 2.0, p.z - 5.0];
    assert!((0..3).all(|i| (q[i] - given[i]).abs() < 1e-9), "{q:?} vs {given:?}");
}

#[test]
fn a_held_flexed_posture_is_loaded_like_the_same_posture_given_once() {
    use kdfem::translate::{replay, translate, TranslateOptions};
    // A static posture 20° into flexion, as one frame and as 68 identical frames: both decks start at standing
    // and reach the posture at the ramp's end, so the tissue is loaded the same.
    let one = kdfem::anatomy::sn_djr::djr_flexion_history(-20.0, -20.0, 1.0);
    assert_eq!(one.len(), 1);
    let mut held = one.clone();
    held.times = (0..68).map(f64::from).collect();
    for s in held.units.values_mut() {
        s.vks = vec![s.vks[0]; 68];
    }
    if let Some(a) = held.input_angle_deg.as_mut() {
        *a = vec![a[0]; 68];
    }
    let opts = TranslateOptions::default();
    let (a, b) =
        (replay(&translate(&one, &opts).unwrap()).unwrap(), replay(&translate(&held, &opts).unwrap()).unwrap());
    assert_eq!((a.times.len(), b.times.len()), (2, 69));
    let (va, vb) = (a.vks(), b.vks());
    for (u, sa) in &va {
        let (start, end) = (&vb[u][0], &vb[u][1]);
        assert!((sa[0].t - start.t).norm() < 1e-12 && (sa[0].r - start.r).norm() < 1e-12, "{u}: both start standing");
        assert!((sa[1].t - end.t).norm() < 1e-12 && (sa[1].r - end.r).norm() < 1e-12, "{u}: both reach the posture");
        assert!(vb[u][1..].iter().all(|v| (v.r - end.r).norm() < 1e-12), "{u}: then held");
    }
    let moved = va.values().any(|s| (s[1].r - s[0].r).norm() > 1e-3);
    assert!(moved, "the posture is not standing");
}
