//! `translate --tissue canal`: the whole-lumbar canal deck. It checks clean; every node of the bony canal wall,
//! of the PLL on the bodies and of the L4 ring's outer wall is held by exactly one bone's rigid body, and the fat
//! slides on the wall; the root sleeves hang the sac on the vertebrae; the
//! three steps pressurise the CSF, heat the ring to the grade's temperature with the CSF holding its mass, and
//! flex along the VKS; the grade temperatures written are the ones that narrow the ring by the grade's reduction.

use crate::common::flexion_history;
use kdfem::anatomy::Segment;
use kdfem::check::{check_str, Options, Severity};
use kdfem::fe_adapter::{model_from_input, DeckOptions};
use kdfem::inp::Dialect;
use kdfem::tissue::canal::mesh::CanalMeshOptions;
use kdfem::translate::canal::{on_bone_set, CanalOptions};
use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

fn deck(temperature: f64) -> String {
    deck_with(temperature, CanalMeshOptions::coarse())
}

fn deck_with(temperature: f64, mesh: CanalMeshOptions) -> String {
    let h = flexion_history(4);
    let o = CanalOptions { mesh, grade: 1, temperature, ..CanalOptions::default() };
    let (d, _) = translate_with_tissue(&h, &TranslateOptions::default(), &Tissue::Canal(o)).unwrap();
    kdfem::inp::writer::write(&d, Dialect::Abaqus).unwrap()
}

/// Node sets of the text: name → labels (lists of labels only).
fn sets(text: &str) -> BTreeMap<String, BTreeSet<u64>> {
    let mut out: BTreeMap<String, BTreeSet<u64>> = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        if let Some(k) = line.strip_prefix('*') {
            current = k.strip_prefix("NSET, NSET=").map(str::to_string);
            continue;
        }
        if let Some(name) = &current {
            let ids = line.split(',').filter_map(|f| f.trim().parse::<u64>().ok());
            out.entry(name.clone()).or_default().extend(ids);
        }
    }
    out
}

/// Node labels of each element of the `*ELEMENT` card with `ELSET=name`.
fn element_rows(text: &str, name: &str) -> Vec<Vec<u64>> {
    let head = format!("ELSET={name}");
    let mut lines = text.lines().skip_while(|l| !(l.starts_with("*ELEMENT") && l.ends_with(&head)));
    lines.next().unwrap_or_else(|| panic!("no *ELEMENT card with ELSET={name}"));
    lines
        .take_while(|l| !l.starts_with('*'))
        .map(|l| l.split(',').skip(1).map(|f| f.trim().parse::<u64>().unwrap()).collect())
        .collect()
}

/// Node labels of the elements of the `*ELEMENT` card with `ELSET=name`.
fn element_nodes(text: &str, name: &str) -> BTreeSet<u64> {
    element_rows(text, name).into_iter().flatten().collect()
}

/// The deck's solver model and, by node label, the rigid bodies that hold each node.
fn model_and_holders(text: &str) -> (kdfem::fe::FeModel, BTreeMap<u64, Vec<String>>) {
    let parsed = kdfem::inp::parse_str(text, Path::new("canal.inp")).unwrap();
    let model = model_from_input(&parsed, &DeckOptions::default()).unwrap();
    let mut holders: BTreeMap<u64, Vec<String>> = BTreeMap::new();
    for rb in &model.rigid_bodies {
        for &n in &rb.nodes {
            holders.entry(model.node_label(n)).or_default().push(rb.name.clone());
        }
    }
    (model, holders)
}

#[test]
fn every_canal_wall_node_is_held_by_exactly_one_bone() {
    let text = deck(0.1);
    let report = check_str(&text, Path::new("canal.inp"), &Options { dialect: Dialect::Abaqus });
    let errors: Vec<_> = report.diagnostics.iter().filter(|d| d.severity == Severity::Error).collect();
    assert!(errors.is_empty(), "{errors:#?}");
    let csf = report.cavities.iter().find(|c| c.name == "CSF").expect("the CSF cavity is measured");
    assert!(csf.closed && csf.oriented, "{csf:?}");

    let (_, holders) = model_and_holders(&text);
    let s = sets(&text);
    // The bony wall's elements, the PLL on the bodies and the L4 ring's outer wall are held, each node by one
    // body; the fat on the wall slides on it (frictionless contact), so no body holds it.
    let mut wall: BTreeSet<u64> =
        ["CANAL_PLL_ON_BONE_NODES", "L4_RING_ON_L4"].iter().flat_map(|n| s[*n].iter().copied()).collect();
    wall.extend(element_nodes(&text, "CANAL_WALL"));
    assert!(wall.len() > 500, "{} wall nodes", wall.len());
    for n in &wall {
        assert_eq!(holders.get(n).map(Vec::len), Some(1), "node {n} held by {:?}", holders.get(n));
    }
    assert!(s["FAT_ON_BONE_NODES"].iter().all(|n| !holders.contains_key(n)), "the fat on the wall is free");
    assert!(text.contains("*CONTACT PAIR, INTERACTION=CANAL_WALL, TYPE=NODE TO SURFACE\nFAT_ON_BONE, CANAL_WALL_INNER"));
    // Every bone holds part of the wall, and L4 holds its ring's outer wall.
    for seg in [Segment::L1, Segment::L2, Segment::L3, Segment::L4, Segment::L5, Segment::Sacrum] {
        assert!(!s[&on_bone_set(seg)].is_empty(), "{seg:?} holds nothing");
    }
    assert!(s["L4_RING_ON_L4"].is_subset(&s[&on_bone_set(Segment::L4)]));
    // The CE nodes are free: no rigid body holds the tissue inside the sac.
    let ce: BTreeSet<u64> = ["L4_CE_0", "L4_CE_90", "IVD_CE_180"].iter().flat_map(|n| s[*n].iter().copied()).collect();
    assert!(ce.iter().all(|n| !holders.contains_key(n)));
}

/// Each nerve root's sleeve crosses the fat from the dura to the canal wall on both sides, and its end on the
/// wall is held by the vertebra above the root's exit (canal-model §5.2: the root tips tied to the vertebra of
/// their level); the sleeve's inner end is the dura's own nodes, so the sac hangs on its roots.
#[test]
fn every_root_sleeve_is_held_by_its_vertebra_on_both_sides() {
    let text = deck_with(0.1, CanalMeshOptions { root_sleeves: true, ..CanalMeshOptions::coarse() });
    assert!(!deck(0.1).contains("ELSET=DURA_SLEEVE\n"), "no sleeves unless asked for");
    let (model, holders) = model_and_holders(&text);
    let xyz: BTreeMap<u64, [f64; 3]> = model.node_labels.iter().copied().zip(model.nodes.iter().copied()).collect();
    let s = sets(&text);
    let sleeve = element_nodes(&text, "DURA_SLEEVE");
    let held: BTreeSet<u64> = sleeve.iter().copied().filter(|n| holders.contains_key(n)).collect();
    assert!(held.iter().all(|n| holders[n].len() == 1), "each sleeve end is held by one body");
    assert!(!sleeve.is_disjoint(&element_nodes(&text, "DURA")), "the sleeves start on the dura");
    assert!(held.is_disjoint(&s["FAT_ON_BONE_NODES"]), "the held ends are not fat sliding on the wall");
    // The spine lies in the x-y plane, so the section's lateral axis is z. The canal boundary is the ellipse of
    // semi-axes a = 6.375 (AP) and b = 10 mm, and the sleeve's sectors span ±22.5° about the lateral axis: at
    // θ = 67.5° from anterior its radius is ab/√((b cos θ)² + (a sin θ)²) = 9.076 mm, so |z| ≥ 8.385 mm.
    assert!(held.iter().all(|n| xyz[n][2].abs() > 8.38), "the held ends lie on the canal wall");
    for seg in [Segment::L1, Segment::L2, Segment::L3, Segment::L4, Segment::L5] {
        let on = &s[&on_bone_set(seg)];
        let (left, right) =
            held.iter().filter(|n| on.contains(n)).fold(
                (0, 0),
                |(l, r), n| {
                    if xyz[n][2] < 0.0 {
                        (l + 1, r)
                    } else {
                        (l, r + 1)
                    }
                },
            );
        assert!(left >= 4 && right >= 4, "{seg:?} holds {left} left and {right} right sleeve ends");
    }
    assert!(held.is_disjoint(&s[&on_bone_set(Segment::Sacrum)]), "no root leaves below L5");
}

/// The ligamentum flavum joins the laminae across each gap: its elements fall into five separate pieces, one per
/// interlaminar gap, each held at its upper end by one bone and at its lower end by the next one down (no node by
/// both), with any node inside the gap held by no body; the rest of the bony wall is still held node by node by
/// exactly one bone, and the deck checks clean.
#[test]
fn the_flavum_is_held_by_the_laminae_above_and_below_each_gap() {
    let text = deck_with(0.1, CanalMeshOptions { flavum: true, ..CanalMeshOptions::coarse() });
    assert!(!deck(0.1).contains("ELSET=CANAL_LF\n"), "no flavum unless asked for");
    let report = check_str(&text, Path::new("canal.inp"), &Options { dialect: Dialect::Abaqus });
    let errors: Vec<_> = report.diagnostics.iter().filter(|d| d.severity == Severity::Error).collect();
    assert!(errors.is_empty(), "{errors:#?}");
    let (_, holders) = model_and_holders(&text);
    for n in element_nodes(&text, "CANAL_WALL") {
        assert_eq!(holders.get(&n).map(Vec::len), Some(1), "wall node {n} held by {:?}", holders.get(&n));
    }
    // The flavum's elements, as lists of node labels, grouped into pieces that share nodes.
    let elements = element_rows(&text, "CANAL_LF");
    let mut pieces: Vec<BTreeSet<u64>> = Vec::new();
    for e in &elements {
        let mut piece: BTreeSet<u64> = e.iter().copied().collect();
        pieces.retain(|p| {
            let joined = !p.is_disjoint(&piece);
            if joined {
                piece.extend(p.iter().copied());
            }
            !joined
        });
        pieces.push(piece);
    }
    assert_eq!(pieces.len(), 5, "one flavum per gap");
    let s = sets(&text);
    let bones = [Segment::L1, Segment::L2, Segment::L3, Segment::L4, Segment::L5, Segment::Sacrum];
    let mut pairs = Vec::new();
    for p in &pieces {
        assert!(p.iter().all(|n| holders.get(n).map_or(0, Vec::len) <= 1), "a flavum node held twice");
        let by: Vec<usize> = (0..bones.len()).filter(|&k| !p.is_disjoint(&s[&on_bone_set(bones[k])])).collect();
        assert_eq!(by.len(), 2, "each flavum is held by two bones: {by:?}");
        assert_eq!(by[1], by[0] + 1, "the two bones are neighbours");
        pairs.push(by[0]);
    }
    pairs.sort_unstable();
    assert_eq!(pairs, vec![0, 1, 2, 3, 4], "L1L2 … L5S1");
}

/// With the discs the deck holds L1L2 … L5S1: it checks clean with both cavities (the CSF and L4L5's nucleus)
/// closed; each disc's inferior endplate is held by the bone below it and its superior one by the bone above,
/// nothing else; the canal's PLL over each disc is tied to that disc's outer wall (every tie's slave a PLL node,
/// its masters the disc's nodes, no slave left untied); the other four nuclei carry their own unit's MSD pressure,
/// the standing frame's in step Pressurise, ramped to the last frame's over step Flexion.
#[test]
fn the_five_discs_sit_on_their_bones_and_carry_their_units_pressures() {
    use kdfem::anatomy::Unit;
    use kdfem::translate::canal_discs::{disc_prefix, CANAL_DISCS};
    let mut h = flexion_history(4);
    // Distinct pressures per unit and frame (Pa), so each load is traced to its own unit's series.
    for (k, unit) in CANAL_DISCS.iter().enumerate() {
        let series = h.units.get_mut(unit).expect("every lumbar unit");
        series.pressure = Some((0..4).map(|f| 1e5 * (3.0 + k as f64) + 2e4 * f as f64).collect());
    }
    let discs = kdfem::tissue::disc::mesh::MeshOptions { refine: 1, ..Default::default() };
    let o = CanalOptions { mesh: CanalMeshOptions::coarse(), discs: Some(discs), ..CanalOptions::default() };
    let (d, _) = translate_with_tissue(&h, &TranslateOptions::default(), &Tissue::Canal(o)).unwrap();
    let text = kdfem::inp::writer::write(&d, Dialect::Abaqus).unwrap();
    let report = check_str(&text, Path::new("canal.inp"), &Options { dialect: Dialect::Abaqus });
    let errors: Vec<_> = report.diagnostics.iter().filter(|d| d.severity == Severity::Error).collect();
    assert!(errors.is_empty(), "{errors:#?}");
    for name in ["CSF", "L4L5_NP"] {
        let c = report.cavities.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("cavity {name}"));
        assert!(c.closed && c.oriented, "{c:?}");
    }
    let (model, holders) = model_and_holders(&text);
    assert!(model.unmodelled.iter().all(|m| !m.contains("untied")), "{:#?}", model.unmodelled);
    let ids = kdfem::translate::deck::Numbering::default();
    let pll = element_nodes(&text, "CANAL_PLL");
    let label = |n: usize| model.node_label(n);
    for unit in CANAL_DISCS {
        let p = disc_prefix(unit);
        for (part, bone) in [("EP_INF", unit.lower()), ("EP_SUP", unit.upper())] {
            let nodes = element_nodes(&text, &format!("{p}{part}"));
            let held: Vec<&Vec<String>> = nodes.iter().filter_map(|n| holders.get(n)).collect();
            assert!(held.len() > 10, "{p}{part}: {} nodes held", held.len());
            let rp = ids.rp(bone).to_string();
            assert!(held.iter().all(|h| h.as_slice() == [rp.clone()]), "{p}{part} held by {held:?}, not {rp}");
        }
        // The annulus's outer wall, with its rim on the endplates.
        let disc: BTreeSet<u64> =
            ["AF", "EP_INF", "EP_SUP"].iter().flat_map(|part| element_nodes(&text, &format!("{p}{part}"))).collect();
        let tied = model.ties.iter().filter(|t| t.masters.iter().all(|(m, _)| disc.contains(&label(*m)))).count();
        // At least the coarse mesh's three PLL nodes round its station at mid-disc.
        assert!(tied >= 3, "{unit:?}: {tied} PLL nodes tied to its annulus");
    }
    assert!(model.ties.iter().all(|t| pll.contains(&label(t.slave))), "every tie's slave is a PLL node");
    // The pressure loads: `<surface>, P, value` in Pressurise, an amplitude from the standing to the last frame.
    let lines: Vec<&str> = text.lines().collect();
    for (k, unit) in CANAL_DISCS.iter().enumerate().filter(|(_, u)| **u != Unit::L4L5) {
        let p = disc_prefix(*unit);
        let (p0, p1) = ((3.0 + k as f64) * 0.1, (3.0 + k as f64) * 0.1 + 0.06);
        let load = format!("{p}NP_CAVITY, P, ");
        let values: Vec<f64> =
            lines.iter().filter_map(|l| l.strip_prefix(load.as_str())).map(|v| v.parse().unwrap()).collect();
        assert_eq!(values.len(), 2, "{unit:?}: a load in Pressurise and one in Flexion");
        assert!((values[0] - p0).abs() < 1e-9 && values[1] == 1.0, "{unit:?}: {values:?}");
        let amp = format!("*AMPLITUDE, NAME={p}NP_PRESSURE");
        let i = lines.iter().position(|l| *l == amp).unwrap_or_else(|| panic!("{amp}"));
        let v: Vec<f64> = lines[i + 1].split(',').map(|f| f.trim().parse().unwrap()).collect();
        assert!((v[1] - p0).abs() < 1e-9 && (v[3] - p1).abs() < 1e-9, "{unit:?}: {v:?}");
    }
    // A unit the MSD output gives no pressure for: the in vivo standing 0.5 MPa, held, and the heading says so.
    h.units.get_mut(&Unit::L1L2).unwrap().pressure = None;
    let (d, _) = translate_with_tissue(&h, &TranslateOptions::default(), &Tissue::Canal(o)).unwrap();
    let text = kdfem::inp::writer::write(&d, Dialect::Abaqus).unwrap();
    assert!(text.contains("L1L2_NP_CAVITY, P, 0.5\n"), "the standing default");
    assert!(text.contains("0., 0.5, 3., 0.5\n"), "held through the flexion");
    assert!(text.contains("no pressure for L1L2: the in vivo standing value"), "the heading names the unit");
}

#[test]
fn the_three_steps_pressurise_stenose_and_flex() {
    let text = deck(0.125);
    let steps: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("*STEP, NAME=")).collect();
    let names: Vec<&str> = steps.iter().map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(names, ["Pressurise", "Stenose", "Flexion"]);
    let parsed = kdfem::inp::parse_str(&text, Path::new("canal.inp")).unwrap();
    let model = model_from_input(&parsed, &DeckOptions::default()).unwrap();
    assert_eq!(model.steps.len(), 3);
    // The ring: T = 0 in step 1 (its initial condition), in steps 2 and 3 every ring node at its share of the
    // grade's T, cos²θ from anterior: all of it at the SCD pair (θ = 0°, 180°), none on the lateral axis.
    let s = sets(&text);
    let ring = &s["L4_RING_NODES"];
    let scd: BTreeSet<u64> = s["L4_SCD_ANTERIOR"].union(&s["L4_SCD_POSTERIOR"]).copied().collect();
    for k in [1, 2] {
        let t: Vec<(u64, f64)> =
            model.steps[k].temperatures.iter().map(|t| (model.node_labels[t.node], t.value)).collect();
        assert_eq!(t.len(), ring.len(), "step {k}");
        assert!(t.iter().all(|(n, v)| ring.contains(n) && (0.0..=0.125).contains(v)), "step {k}");
        assert!(t.iter().filter(|(n, _)| scd.contains(n)).all(|&(_, v)| (v - 0.125).abs() < 1e-12), "step {k}");
        assert!(t.iter().any(|&(_, v)| v < 1e-12), "step {k}: no unheated pedicle node");
    }
    assert!(model.steps[0].temperatures.is_empty());
    // The CSF: prescribed to 1.76 kPa in step 1 only (a BC on its DOF 8), so it holds its mass from step 2 on.
    let pressurise = text.split("*STEP, NAME=Stenose").next().unwrap();
    assert!(pressurise.contains("CSF_REF, 8, 8, 0.00176"));
    assert!(!text.split("*STEP, NAME=Stenose").nth(1).unwrap().contains("CSF_REF"));
    // Step 3 drives every vertebra above the base by its six amplitudes.
    let flexion = text.split("*STEP, NAME=Flexion").nth(1).unwrap();
    assert_eq!(flexion.matches("*BOUNDARY, AMPLITUDE=").count(), 6 * 6);
}

/// `kdfem translate flexion.txt --tissue canal --canal-mesh coarse --grade-calibration CALIBRATION -o OUT` in
/// `dir` on a three-frame flexion written there: every grade's deck, or the test fails with translate's stderr.
fn translate_coarse_grades(dir: &std::path::Path, calibration: &str, out: &str) {
    kdfem::msd_io::write_anybody_file(&flexion_history(3), &dir.join("flexion.txt")).unwrap();
    let args = ["translate", "flexion.txt", "--tissue", "canal", "--canal-mesh", "coarse", "--grade-calibration"];
    let o = Command::new(env!("CARGO_BIN_EXE_kdfem"))
        .args(args)
        .args([calibration, "-o", out])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn grade_decks_carry_the_ring_temperatures_and_calculix_is_refused() {
    use kdfem::tissue::canal::ring::{solve_ring, RingMesh, Support};
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(dir.path()).output();
    translate_coarse_grades(dir.path(), "ring", "c.inp");
    let ring = CanalOptions::default().ring();
    for (g, reduction) in [(0, 0.0), (1, 1.57), (2, 2.80)] {
        let text = std::fs::read_to_string(dir.path().join(format!("c_grade{g}.inp"))).unwrap();
        // The grade's T is the AP walls' (the largest node temperature of step Stenose).
        let stenose = text.split("*STEP, NAME=Stenose").nth(1).unwrap().split("*END STEP").next().unwrap();
        let t = stenose
            .split("*TEMPERATURE\n")
            .nth(1)
            .expect("a temperature in step Stenose")
            .lines()
            .take_while(|l| !l.starts_with('*'))
            .filter_map(|l| l.split(',').nth(1)?.trim().parse::<f64>().ok())
            .fold(f64::NEG_INFINITY, f64::max);
        if g == 0 {
            assert_eq!(t, 0.0);
            continue;
        }
        // The ring alone at the written T narrows by the grade's reduction within the calibration tolerance.
        let r = solve_ring(&ring, &RingMesh::default(), Support::OuterHeld, t).unwrap();
        assert!((-r.ap_change_mm - reduction).abs() <= 0.011, "grade {g}: T {t}, {} mm", -r.ap_change_mm);
    }
    let out = run(&["translate", "flexion.txt", "--tissue", "canal", "--dialect", "calculix", "-o", "x.inp"]).unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!dir.path().join("x_grade0.inp").exists() && !dir.path().join("x.inp").exists());
}

/// The centreline's length change in the deck heading (percent at the first and the last amplitude time).
fn elongation_of(text: &str) -> (f64, f64) {
    let lines: Vec<String> = text.lines().map(str::to_string).collect();
    let notes = kdfem::inp::writer::heading::joined(&lines);
    let line = notes.iter().find(|l| l.starts_with("canal centreline with the centres carried rigidly")).unwrap();
    let pct: Vec<f64> = line
        .split(" % ")
        .filter_map(|p| p.rsplit(' ').next())
        .filter_map(|v| v.trim_start_matches('+').parse().ok())
        .collect();
    (pct[0], pct[1])
}

#[test]
fn the_centreline_keeps_its_length_when_the_bones_do_not_move_and_lengthens_in_flexion() {
    let o = CanalOptions { mesh: CanalMeshOptions::coarse(), ..CanalOptions::default() };
    let write = |h: &kdfem::kinematics::VksHistory| {
        let (d, _) = translate_with_tissue(h, &TranslateOptions::default(), &Tissue::Canal(o)).unwrap();
        kdfem::inp::writer::write(&d, Dialect::Abaqus).unwrap()
    };
    // Every frame at the standing VKS: no bone moves against another, so no canal centre does.
    let mut still = flexion_history(4);
    for s in still.units.values_mut() {
        let v0 = s.vks[0];
        s.vks.iter_mut().for_each(|v| *v = v0);
    }
    let (first, last) = elongation_of(&write(&still));
    assert!(first.abs() < 1e-9 && last.abs() < 1e-9, "{first} {last}");
    // Flexion opens the back of every unit: the canal behind the bodies lengthens.
    let (first, last) = elongation_of(&write(&flexion_history(4)));
    assert!(first.abs() < 1e-9 && last > 0.5, "{first} {last}");
}

/// Deliverable 2: each grade's temperature is found on the whole model (the ring's first, then a secant on the
/// deck's steps 1-2), so the deck narrows the canal by the grade's reduction within 0.01 mm. Measured here
/// independently of the calibration's own code: steps 1-2 of each written coarse deck (the flexion cut off),
/// solved by `check --solve`, which prints the SCD from the deck's node sets.
#[test]
#[ignore = "full tier (make test-all): eight stenosis solves, about 5 min"]
fn every_grade_narrows_the_whole_model_by_its_reduction() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(d).output().unwrap();
    translate_coarse_grades(d, "model", "g.inp");
    for g in ["0", "1", "2"] {
        std::fs::rename(d.join(format!("g_grade{g}.inp")), d.join(format!("g{g}.inp"))).unwrap();
    }
    let scd = |g: &str| -> f64 {
        let text = std::fs::read_to_string(d.join(format!("g{g}.inp"))).unwrap();
        let cut = text.split("*STEP, NAME=Flexion").next().unwrap();
        std::fs::write(d.join(format!("s{g}.inp")), cut).unwrap();
        let out = run(&["check", &format!("s{g}.inp"), "--solve"]);
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(out.status.success(), "{stdout}");
        let line = stdout.lines().find(|l| l.contains("canal L4 SCD")).expect("the SCD line").to_string();
        line.rsplit(' ').nth(1).unwrap().parse().unwrap()
    };
    let (scd0, scd1, scd2) = (scd("0"), scd("1"), scd("2"));
    assert!((scd0 - 12.75).abs() < 0.01, "grade 0 keeps the 12.75 mm canal: {scd0}");
    // The SCD line prints three decimals: 0.0005 mm of rounding on each SCD.
    assert!((scd0 - scd1 - 1.57).abs() <= 0.011, "grade 1: {scd0} - {scd1} against 1.57 mm");
    assert!((scd0 - scd2 - 2.80).abs() <= 0.011, "grade 2: {scd0} - {scd2} against 2.80 mm");
    let heading = std::fs::read_to_string(d.join("g2.inp")).unwrap();
    assert!(heading.contains("found on the whole model"), "the heading says how T was found");
}
