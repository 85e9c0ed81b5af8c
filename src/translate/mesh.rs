//! Preliminary vertebra meshes merged into a deck: an `.inp` exported by a 3D modeller (its set and
//! surface names kept) or STL surfaces.

use crate::anatomy::Segment;
use crate::error::{Error, Result};
use crate::inp::{Card, Deck, Dialect};
use crate::Location;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

/// The vertebra meshes found in a preliminary deck, ready to be merged.
#[derive(Debug, Clone, Default)]
pub struct PrelimMesh {
    /// Model-data cards of the preliminary deck to copy (mesh, sets, surfaces, materials, sections).
    pub cards: Vec<Card>,
    /// Per vertebra: the element sets recognised as its mesh.
    pub elsets: BTreeMap<Segment, Vec<String>>,
    /// Per vertebra: every node of its elements.
    pub nodes: BTreeMap<Segment, BTreeSet<u64>>,
    /// Per vertebra: true when its elements are solids (they need a section; rigid elements don't).
    pub solid: BTreeMap<Segment, bool>,
    /// Per vertebra: true when ccx cannot hold its elements in a rigid body (R3D3/R3D4/shells).
    pub surface_only: BTreeMap<Segment, bool>,
    /// Element sets that already have a section.
    pub sectioned: BTreeSet<String>,
    /// Largest node number used.
    pub max_node: u64,
    /// Largest element number used.
    pub max_element: u64,
}

/// Name tokens that identify each vertebra in a modeller's set names (`L4`, `LUMBAR4`, `VB_L4`…).
fn aliases(s: Segment) -> &'static [&'static str] {
    match s {
        Segment::Sacrum => &["SACRUM", "S1"],
        Segment::L5 => &["L5", "LUMBAR5"],
        Segment::L4 => &["L4", "LUMBAR4"],
        Segment::L3 => &["L3", "LUMBAR3"],
        Segment::L2 => &["L2", "LUMBAR2"],
        Segment::L1 => &["L1", "LUMBAR1"],
        Segment::Thorax => &["T12", "THORACIC12", "THORACIC12S", "THORAX"],
        Segment::Pelvis => &["PELVIS"],
    }
}

const SEGMENTS: [Segment; 7] =
    [Segment::Sacrum, Segment::L5, Segment::L4, Segment::L3, Segment::L2, Segment::L1, Segment::Thorax];

/// The vertebra an element-set name refers to, when exactly one matches.
pub fn segment_of_name(name: &str) -> Option<Segment> {
    let upper = name.to_ascii_uppercase();
    let tokens: Vec<&str> = upper.split(|c: char| !c.is_ascii_alphanumeric()).filter(|t| !t.is_empty()).collect();
    let hits: Vec<Segment> =
        SEGMENTS.iter().copied().filter(|s| tokens.iter().any(|t| aliases(*s).contains(t))).collect();
    (hits.len() == 1).then(|| hits[0])
}

/// Element types that are rigid or surface elements (no section; ccx cannot use them in a rigid body).
fn is_surface_type(t: &str) -> bool {
    let t = t.to_ascii_uppercase();
    t.starts_with('R') || t.starts_with('S') || t.starts_with("M3D") || t.starts_with("SFM")
}

/// Keywords of step and history data that a preliminary mesh deck must not bring along.
fn is_history(kw: &str) -> bool {
    matches!(
        kw,
        "STEP"
            | "END STEP"
            | "STATIC"
            | "BOUNDARY"
            | "CLOAD"
            | "DLOAD"
            | "DSLOAD"
            | "NODE PRINT"
            | "EL PRINT"
            | "NODE FILE"
            | "EL FILE"
            | "OUTPUT"
            | "NODE OUTPUT"
            | "ELEMENT OUTPUT"
            | "HEADING"
            | "RIGID BODY"
            | "AMPLITUDE"
    )
}

/// Read the vertebra meshes of a preliminary deck (flat; ABAQUS parts are flattened first).
pub fn read_prelim(deck: &Deck, path: &Path) -> Result<PrelimMesh> {
    let mut m = PrelimMesh::default();
    let mut elset_elems: HashMap<String, Vec<u64>> = HashMap::new();
    let mut conn: HashMap<u64, (Vec<u64>, bool)> = HashMap::new();
    let mut in_step = false;
    for card in &deck.cards {
        let kw = card.keyword.as_str();
        if kw == "STEP" {
            in_step = true;
        }
        let keep = !in_step && !is_history(kw);
        if kw == "END STEP" {
            in_step = false;
        }
        if !keep {
            continue;
        }
        let loc = || deck.location(card.span);
        let int = |s: &str, l: u32| -> Result<u64> {
            s.parse::<u64>().map_err(|_| {
                Error::invalid(
                    Location { line: l as usize, ..loc() },
                    format!("expected a positive integer, found `{s}`"),
                )
            })
        };
        match kw {
            "NODE" => {
                for l in card.data.iter() {
                    if let Some(id) = l.get(0) {
                        m.max_node = m.max_node.max(int(id, l.line())?);
                    }
                }
            }
            "ELEMENT" => {
                let ty = card.get("TYPE").unwrap_or("");
                let surf = is_surface_type(ty);
                let set = card.get("ELSET").map(str::to_ascii_uppercase);
                for l in card.data.iter() {
                    let f: Vec<&str> = l.fields().filter(|s| !s.is_empty()).collect();
                    let Some((id, nodes)) = f.split_first() else { continue };
                    let id = int(id, l.line())?;
                    m.max_element = m.max_element.max(id);
                    let nodes = nodes.iter().map(|n| int(n, l.line())).collect::<Result<Vec<_>>>()?;
                    conn.insert(id, (nodes, surf));
                    if let Some(s) = &set {
                        elset_elems.entry(s.clone()).or_default().push(id);
                    }
                }
            }
            "ELSET" => {
                let Some(name) = card.get("ELSET") else { continue };
                let name = name.to_ascii_uppercase();
                let generate = card.has("GENERATE");
                let mut ids = Vec::new();
                for l in card.data.iter() {
                    let f: Vec<&str> = l.fields().filter(|s| !s.is_empty()).collect();
                    if generate {
                        let v = f.iter().map(|s| int(s, l.line())).collect::<Result<Vec<_>>>()?;
                        if let [a, b, rest @ ..] = v.as_slice() {
                            let step = rest.first().copied().unwrap_or(1).max(1);
                            ids.extend((*a..=*b).step_by(step as usize));
                        }
                    } else {
                        for s in f {
                            match s.parse::<u64>() {
                                Ok(id) => ids.push(id),
                                Err(_) => {
                                    ids.extend(elset_elems.get(&s.to_ascii_uppercase()).cloned().unwrap_or_default())
                                }
                            }
                        }
                    }
                }
                elset_elems.entry(name).or_default().extend(ids);
            }
            "SOLID SECTION" | "SHELL SECTION" | "MEMBRANE SECTION" | "SURFACE SECTION" => {
                if let Some(s) = card.get("ELSET") {
                    m.sectioned.insert(s.to_ascii_uppercase());
                }
            }
            _ => {}
        }
        m.cards.push(card.clone());
    }
    let mut names: Vec<&String> = elset_elems.keys().collect();
    names.sort();
    for name in names {
        let Some(seg) = segment_of_name(name) else { continue };
        m.elsets.entry(seg).or_default().push(name.clone());
        for e in &elset_elems[name] {
            if let Some((nodes, surf)) = conn.get(e) {
                m.nodes.entry(seg).or_default().extend(nodes.iter().copied());
                *m.solid.entry(seg).or_insert(false) |= !surf;
                *m.surface_only.entry(seg).or_insert(false) |= *surf;
            }
        }
    }
    if m.elsets.is_empty() {
        let mut found: Vec<&String> = elset_elems.keys().collect();
        found.sort();
        return Err(Error::invalid(
            Location::new(path, 0, 0),
            format!(
                "no element set names a vertebra (expected names containing SACRUM, L5…L1 or T12, e.g. `VB_L4` or `Lumbar4`); element sets found: {}",
                if found.is_empty() { "none".to_string() } else { found.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ") }
            ),
        ));
    }
    Ok(m)
}

/// In the calculix dialect, rigid or surface elements cannot form a rigid body (ccx rejects R3D3/R3D4
/// and crashes on shells): drop their element cards and keep their nodes as bare rigid-body nodes.
pub fn for_dialect(mut m: PrelimMesh, dialect: Dialect) -> PrelimMesh {
    if dialect != Dialect::Calculix {
        return m;
    }
    let dropped: BTreeSet<String> = m
        .elsets
        .iter()
        .filter(|(s, _)| m.surface_only.get(s) == Some(&true))
        .flat_map(|(_, v)| v.iter().cloned())
        .collect();
    let refers = |c: &Card| {
        c.get("ELSET").map(|e| dropped.contains(&e.to_ascii_uppercase())).unwrap_or(false)
            || (c.is("SURFACE")
                && c.data.iter().any(|l| l.get(0).map(|f| dropped.contains(&f.to_ascii_uppercase())).unwrap_or(false)))
    };
    m.cards.retain(|c| !(refers(c) || c.is("ELEMENT") && c.get("TYPE").map(is_surface_type).unwrap_or(false)));
    m
}

/// Move the nodes of each vertebra by its rigid motion (rotation about the origin, then shift; metres
/// converted to the deck's mm), for meshes given at a posture other than the deck's reference.
pub fn move_nodes(m: &mut PrelimMesh, motions: &BTreeMap<Segment, (nalgebra::Matrix3<f64>, nalgebra::Vector3<f64>)>) {
    let owner: HashMap<u64, Segment> = m.nodes.iter().flat_map(|(s, ids)| ids.iter().map(move |i| (*i, *s))).collect();
    for card in m.cards.iter_mut().filter(|c| c.is("NODE")) {
        let mut data = crate::inp::Data::default();
        for l in card.data.iter() {
            let f: Vec<&str> = l.fields().collect();
            let seg = f.first().and_then(|id| id.parse::<u64>().ok()).and_then(|id| owner.get(&id));
            let xyz: Option<Vec<f64>> = f.get(1..4).and_then(|c| c.iter().map(|v| v.parse::<f64>().ok()).collect());
            match (seg.and_then(|s| motions.get(s)), xyz) {
                (Some((rot, shift)), Some(p)) => {
                    let q = rot * nalgebra::Vector3::new(p[0], p[1], p[2]) + shift * super::MM_PER_M;
                    let mut out: Vec<String> = vec![
                        f[0].to_string(),
                        crate::inp::writer::num(q.x),
                        crate::inp::writer::num(q.y),
                        crate::inp::writer::num(q.z),
                    ];
                    out.extend(f[4..].iter().map(|s| s.to_string()));
                    data.push(out, l.line());
                }
                _ => data.push(f.iter(), l.line()),
            }
        }
        card.data = data;
    }
}

/// Vertebra surfaces from STL files as a preliminary mesh: triangles become R3D3 rigid elements
/// (abaqus) or bare rigid-body nodes (calculix, which has no R3D3). `scale` converts the STL's length
/// unit to mm (1000 for metres, as MSD models export them).
pub fn from_stl(meshes: &[(Segment, crate::stl::TriMesh)], scale: f64, dialect: Dialect) -> PrelimMesh {
    let mut m = PrelimMesh::default();
    let mut next_node = 1u64;
    let mut next_elem = 1u64;
    for (seg, tri) in meshes {
        let lbl = seg.label();
        let first = next_node;
        let mut nodes = Card::new("NODE").param("NSET", format!("STL_{lbl}_NODES"));
        for v in &tri.vertices {
            let p = v * scale;
            nodes.push_line([
                next_node.to_string(),
                crate::inp::writer::num(p.x),
                crate::inp::writer::num(p.y),
                crate::inp::writer::num(p.z),
            ]);
            m.nodes.entry(*seg).or_default().insert(next_node);
            next_node += 1;
        }
        m.cards.push(nodes);
        let elset = format!("STL_{lbl}");
        if dialect == Dialect::Abaqus {
            let mut el = Card::new("ELEMENT").param("TYPE", "R3D3").param("ELSET", &elset);
            for t in &tri.triangles {
                el.push_line([next_elem, first + t[0] as u64, first + t[1] as u64, first + t[2] as u64]);
                next_elem += 1;
            }
            m.cards.push(el);
            m.surface_only.insert(*seg, false);
        } else {
            m.surface_only.insert(*seg, true);
        }
        m.elsets.insert(*seg, vec![elset]);
        m.solid.insert(*seg, false);
    }
    m.max_node = next_node - 1;
    m.max_element = next_elem.saturating_sub(1);
    m
}
