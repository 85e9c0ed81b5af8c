//! Model-level cards of a deck that link parts of the mesh: *TIE, *FLUID CAVITY (+ *FLUID BEHAVIOR),
//! *INITIAL CONDITIONS (stress, fluid pressure, temperature) and frictionless *CONTACT PAIRs (node to surface,
//! and surface to surface solved as node to surface) with a LINEAR or HARD *SURFACE BEHAVIOR; other contact
//! and constraints are reported as not modelled, and a contact pair left out is listed in `left_out`.

use crate::error::Result;
use crate::fe::cavity;
use crate::fe::model::{Cavity, ContactPair, FeModel, Prestress, Tie};
use crate::fe_adapter::geometry::{closest_on_triangle, face_of};
use crate::fe_adapter::{node_targets, DeckOptions};
use crate::inp::{self, Card, Deck};
use std::collections::{BTreeMap, HashMap, HashSet};

/// What the step mapping needs to know about the links.
#[derive(Clone, Debug, Default)]
pub struct Links {
    /// Cavity reference node (solver index) → cavity index: its DOF 8 is the cavity pressure.
    pub cavity_ref: HashMap<usize, usize>,
    /// Per cavity: initial fluid pressure (`*INITIAL CONDITIONS, TYPE=FLUID PRESSURE`).
    pub initial_pressure: Vec<Option<f64>>,
    /// (cavity, pressure) of the prestress cavities, held in every step.
    pub prestress: Vec<(usize, f64)>,
}

/// Element faces (deck node numbers, ABAQUS order) of an element-based surface; node surfaces give none.
pub fn surface_faces(m: &inp::Model, name: &str) -> Option<Vec<Vec<u64>>> {
    let s = m.surfaces.get(name)?;
    let mut faces = Vec::new();
    for en in &s.entries {
        let Some(label) = en.face.as_deref() else { continue };
        let ids: Vec<u64> = match en.target.parse::<u64>() {
            Ok(id) => vec![id],
            Err(_) => m.elsets.get(&en.target).map(|s| s.ids.clone()).unwrap_or_default(),
        };
        for id in ids {
            let Some(e) = m.element(id) else { continue };
            let Some(f) = face_of(&e.kind, label) else { continue };
            faces.push(f.iter().filter_map(|&k| e.nodes.get(k).copied()).collect());
        }
    }
    Some(faces)
}

/// Nodes of a surface: the corner nodes of its faces, or the nodes of a node-based surface.
fn surface_nodes(m: &inp::Model, name: &str) -> Vec<u64> {
    let mut out: Vec<u64> = surface_faces(m, name).unwrap_or_default().into_iter().flatten().collect();
    if let Some(s) = m.surfaces.get(name) {
        for en in s.entries.iter().filter(|e| e.face.is_none()) {
            match en.target.parse::<u64>() {
                Ok(id) => out.push(id),
                Err(_) => out.extend(m.nsets.get(&en.target).map(|s| s.ids.clone()).unwrap_or_default()),
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn idx(node_ix: &HashMap<u64, usize>, faces: &[Vec<u64>]) -> Vec<Vec<usize>> {
    faces.iter().filter_map(|f| f.iter().map(|id| node_ix.get(id).copied()).collect::<Option<Vec<_>>>()).collect()
}

/// Map the model-level link cards into `fe`.
pub fn map(
    src: &Deck,
    m: &inp::Model,
    cards: &[Card],
    node_ix: &HashMap<u64, usize>,
    opts: &DeckOptions,
    fe: &mut FeModel,
) -> Result<Links> {
    let mut links = Links::default();
    let mut bulk_behaviours: HashSet<String> = HashSet::new();
    let mut behaviour: Option<String> = None;
    let mut contact = 0;
    // Surface interactions: name → pressure-overclosure law, friction given.
    let mut interactions: HashMap<String, (Overclosure, bool)> = HashMap::new();
    let mut interaction: Option<String> = None;
    let mut pairs: Vec<&Card> = Vec::new();
    for c in cards {
        match c.keyword.as_str() {
            "SURFACE INTERACTION" => {
                let name = c.get("NAME").unwrap_or("").to_ascii_uppercase();
                // ABAQUS's default pressure-overclosure law is hard contact.
                interactions.insert(name.clone(), (Overclosure::Hard, false));
                interaction = Some(name);
            }
            "SURFACE BEHAVIOR" => {
                let law = c.get("PRESSURE-OVERCLOSURE").map(str::to_ascii_uppercase);
                let k = c.data.iter().next().and_then(|l| l.fields().next().and_then(|f| inp::real(f.trim())));
                if let Some(i) = interaction.as_ref().and_then(|n| interactions.get_mut(n)) {
                    i.0 = match law.as_deref() {
                        None | Some("HARD") => Overclosure::Hard,
                        Some("LINEAR") => k.filter(|k| *k > 0.0).map_or(Overclosure::Other, Overclosure::Linear),
                        Some(_) => Overclosure::Other,
                    };
                }
            }
            "FRICTION" => {
                if let Some(i) = interaction.as_ref().and_then(|n| interactions.get_mut(n)) {
                    i.1 = true;
                }
            }
            "CONTACT PAIR" => pairs.push(c),
            "TIE" => tie(m, c, node_ix, fe),
            "FLUID BEHAVIOR" => behaviour = c.get("NAME").map(|s| s.to_ascii_uppercase()),
            "FLUID BULK MODULUS" | "FLUID EXPANSION" => {
                if let Some(b) = &behaviour {
                    bulk_behaviours.insert(b.clone());
                }
                fe.unmodelled
                    .push(format!("*{} (compressible fluid) not modelled: the fluid is incompressible", c.keyword));
            }
            "FLUID CAVITY" => fluid_cavity(src, m, c, node_ix, fe, &mut links),
            "INITIAL CONDITIONS" => initial_conditions(m, c, node_ix, opts, fe, &mut links),
            "CONTACT" | "CONTACT INCLUSIONS" => contact += c.data.len().max(1),
            "EQUATION"
            | "MPC"
            | "COUPLING"
            | "KINEMATIC COUPLING"
            | "DISTRIBUTING COUPLING"
            | "SPRING"
            | "DASHPOT"
            | "CONNECTOR SECTION"
            | "CLOAD"
            | "DLOAD"
            | "DSLOAD"
            | "BOUNDARY" => {
                fe.unmodelled.push(format!("model-level *{} (line {}) not modelled", c.keyword, c.span.line))
            }
            _ => {}
        }
    }
    for c in pairs {
        contact += contact_pair(m, c, node_ix, &interactions, fe);
    }
    if contact > 0 {
        let note = format!(
            "{contact} contact pair(s) not modelled: the surfaces may pass through each other (the solver models \
             frictionless node-to-surface and surface-to-surface pairs with PRESSURE-OVERCLOSURE=HARD or LINEAR)"
        );
        fe.unmodelled.push(note.clone());
        fe.left_out.push(note);
    }
    links.initial_pressure.resize(fe.cavities.len(), None);
    Ok(links)
}

/// A surface interaction's pressure-overclosure law.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Overclosure {
    /// `LINEAR`: pressure per overclosure k (MPa/mm).
    Linear(f64),
    /// `HARD` (ABAQUS's default): no penetration, enforced as a stiff penalty.
    Hard,
    /// A law the solver does not model (exponential, tabular…).
    Other,
}

/// The penalty a HARD pair is solved with: ABAQUS/Standard's default penalty for hard contact, 10 × a
/// representative stiffness of the elements under the slave surface, taken as E/h with E = 3μ0 of the stiffest
/// material there (nearly incompressible) and h the square root of the mean tributary area of a slave node.
fn hard_penalty(fe: &FeModel, area: &BTreeMap<usize, f64>) -> f64 {
    let mu = fe
        .elements
        .iter()
        .filter(|e| e.nodes.iter().any(|n| area.contains_key(n)))
        .map(|e| fe.materials.get(e.material).map_or(0.0, |m| m.shear_modulus().abs()))
        .fold(0.0, f64::max);
    let mean_area = area.values().sum::<f64>() / area.len().max(1) as f64;
    10.0 * 3.0 * mu / mean_area.sqrt().max(1e-9)
}

/// Map one *CONTACT PAIR card; returns how many of its pairs are left unmodelled.
fn contact_pair(
    m: &inp::Model,
    c: &Card,
    node_ix: &HashMap<u64, usize>,
    interactions: &HashMap<String, (Overclosure, bool)>,
    fe: &mut FeModel,
) -> usize {
    let inter = c.get("INTERACTION").unwrap_or("").to_ascii_uppercase();
    // Without TYPE= ABAQUS/Standard discretises node to surface; surface to surface is solved the same way
    // (each slave node against the master facets), which is what ccx does with the same pair.
    let discretised = match c.get("TYPE").map(str::to_ascii_uppercase).as_deref() {
        None | Some("NODE TO SURFACE") => true,
        Some("SURFACE TO SURFACE") => {
            fe.unmodelled
                .push(format!("*CONTACT PAIR (line {}): SURFACE TO SURFACE solved as node to surface", c.span.line));
            true
        }
        Some(_) => false,
    };
    let law = interactions.get(&inter).copied();
    let mut left = 0;
    for line in c.data.iter() {
        let f: Vec<&str> = line.fields().map(str::trim).collect();
        let (Some(slave), Some(master)) = (f.first(), f.get(1)) else { continue };
        let overclosure = match law {
            Some((o @ (Overclosure::Linear(_) | Overclosure::Hard), friction)) if discretised => {
                if friction {
                    fe.unmodelled.push(format!("contact {slave}/{master}: *FRICTION ignored (frictionless)"));
                }
                o
            }
            _ => {
                left += 1;
                continue;
            }
        };
        let sfaces = idx(node_ix, &surface_faces(m, slave).unwrap_or_default());
        let mfaces = idx(node_ix, &surface_faces(m, master).unwrap_or_default());
        if sfaces.is_empty() || mfaces.is_empty() {
            fe.unmodelled.push(format!("contact {slave}/{master}: a surface without element faces, not modelled"));
            continue;
        }
        // Each slave node carries an equal share of each of its faces' area.
        let mut area: BTreeMap<usize, f64> = BTreeMap::new();
        for face in &sfaces {
            let tris = cavity::triangulate(std::slice::from_ref(face));
            let a: f64 = tris
                .iter()
                .map(|t| {
                    let [p, q, r] = t.map(|n| fe.nodes[n]);
                    let e1 = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                    let e2 = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
                    let n = cavity::cross(&e1, &e2);
                    0.5 * cavity::dot(&n, &n).sqrt()
                })
                .sum();
            for &n in face {
                *area.entry(n).or_default() += a / face.len() as f64;
            }
        }
        // ABAQUS face order has its right-hand normal into the element: reversed, it points out of the master.
        let master_tris: Vec<[usize; 3]> =
            cavity::triangulate(&mfaces).into_iter().map(|[a, b, c]| [a, c, b]).collect();
        let k = match overclosure {
            Overclosure::Linear(k) => k,
            _ => {
                let k = hard_penalty(fe, &area);
                fe.unmodelled.push(format!(
                    "contact {slave}/{master}: HARD contact solved as a penalty of {k:.4} MPa/mm (10 × the slave \
                     side's element stiffness 3μ0/h)"
                ));
                k
            }
        };
        fe.contacts.push(ContactPair {
            name: format!("{slave}/{master}"),
            slaves: area.into_iter().collect(),
            master: master_tris,
            stiffness: k,
        });
    }
    left
}

fn tie(m: &inp::Model, c: &Card, node_ix: &HashMap<u64, usize>, fe: &mut FeModel) {
    let name = c.get("NAME").unwrap_or("").to_string();
    let tol = c.get("POSITION TOLERANCE").and_then(inp::real).filter(|t| *t > 0.0);
    let mut rigid_of: HashMap<usize, usize> = HashMap::new();
    for (b, body) in fe.rigid_bodies.iter().enumerate() {
        for &n in &body.nodes {
            rigid_of.insert(n, b);
        }
    }
    let mut tied: HashSet<usize> = fe.ties.iter().map(|t| t.slave).collect();
    for line in c.data.iter() {
        let f: Vec<&str> = line.fields().map(str::trim).collect();
        let (Some(slave), Some(master)) = (f.first(), f.get(1)) else { continue };
        let Some(mfaces) = surface_faces(m, master).filter(|f| !f.is_empty()) else {
            fe.unmodelled.push(format!("*TIE {name}: master surface {master} has no element faces; tie not modelled"));
            continue;
        };
        let tris: Vec<[usize; 3]> = cavity::triangulate(&idx(node_ix, &mfaces));
        let mut far = 0;
        for id in surface_nodes(m, slave) {
            let Some(&s) = node_ix.get(&id) else { continue };
            if rigid_of.contains_key(&s) || tied.contains(&s) {
                continue;
            }
            let p = fe.nodes[s];
            let mut best: Option<([f64; 3], f64, [usize; 3])> = None;
            for t in &tris {
                if t.contains(&s) {
                    continue;
                }
                let (w, d) = closest_on_triangle(&p, &fe.nodes[t[0]], &fe.nodes[t[1]], &fe.nodes[t[2]]);
                if best.as_ref().is_none_or(|b| d < b.1) {
                    best = Some((w, d, *t));
                }
            }
            let Some((w, d, t)) = best else { continue };
            if tol.is_some_and(|tol| d > tol) {
                far += 1;
                continue;
            }
            let masters: Vec<(usize, f64)> =
                t.iter().zip(w).filter(|(_, w)| *w > 1e-12).map(|(&n, w)| (n, w)).collect();
            let bodies: HashSet<Option<usize>> = masters.iter().map(|(n, _)| rigid_of.get(n).copied()).collect();
            match bodies.into_iter().collect::<Vec<_>>().as_slice() {
                // A node tied to a rigid surface moves with that body: exact, and no penalty needed.
                [Some(b)] => {
                    fe.rigid_bodies[*b].nodes.push(s);
                    rigid_of.insert(s, *b);
                }
                _ => {
                    // Once per slave, also when the card names it on two lines.
                    fe.ties.push(Tie { slave: s, masters });
                    tied.insert(s);
                }
            }
        }
        if far > 0 {
            fe.unmodelled.push(format!(
                "*TIE {name}: {far} slave node(s) of {slave} farther than the position tolerance from {master} left untied"
            ));
        }
    }
}

/// `faces` oriented out of the region they bound (reversed if their volume comes out negative).
fn outward(fe: &FeModel, faces: &[Vec<usize>]) -> (Vec<Vec<usize>>, f64) {
    let v = cavity::volume(&fe.nodes, faces);
    if v < 0.0 {
        (faces.iter().map(|f| cavity::reversed(f)).collect(), -v)
    } else {
        (faces.to_vec(), v)
    }
}

fn fluid_cavity(
    src: &Deck,
    m: &inp::Model,
    c: &Card,
    node_ix: &HashMap<u64, usize>,
    fe: &mut FeModel,
    links: &mut Links,
) {
    let name = c.get("NAME").unwrap_or("cavity").to_string();
    let Some(surface) = c.get("SURFACE") else {
        fe.unmodelled.push(format!("*FLUID CAVITY {name}: no SURFACE=, not modelled"));
        return;
    };
    let faces = idx(node_ix, &surface_faces(m, surface).unwrap_or_default());
    if faces.is_empty() {
        fe.unmodelled.push(format!("*FLUID CAVITY {name}: surface {surface} has no element faces, not modelled"));
        return;
    }
    // ABAQUS faces bounding a cavity have their normals into the fluid; the solver wants them out of it.
    let (faces, v) = outward(fe, &faces);
    if v <= 0.0 {
        fe.unmodelled.push(format!("*FLUID CAVITY {name}: surface {surface} encloses no volume, not modelled"));
        return;
    }
    let ci = fe.cavities.len();
    fe.cavities.push(Cavity { name: name.clone(), faces });
    let reference = c.get("REF NODE").and_then(|r| node_targets(m, node_ix, r).first().copied());
    match reference {
        Some(r) => {
            links.cavity_ref.insert(r, ci);
        }
        None => fe.unmodelled.push(format!(
            "*FLUID CAVITY {name}: REF NODE not found ({}), its pressure cannot be prescribed",
            src.location(c.span)
        )),
    }
}

fn initial_conditions(
    m: &inp::Model,
    c: &Card,
    node_ix: &HashMap<u64, usize>,
    opts: &DeckOptions,
    fe: &mut FeModel,
    links: &mut Links,
) {
    let kind = c.get("TYPE").unwrap_or("").to_ascii_uppercase();
    match kind.as_str() {
        "STRESS" => {}
        "FLUID PRESSURE" => {
            for line in c.data.iter() {
                let f: Vec<&str> = line.fields().map(str::trim).collect();
                let nodes = f.first().map(|s| node_targets(m, node_ix, s)).unwrap_or_default();
                let p = f.get(1).and_then(|s| inp::real(s)).unwrap_or(0.0);
                for n in nodes {
                    if let Some(&cav) = links.cavity_ref.get(&n) {
                        links.initial_pressure.resize(fe.cavities.len(), None);
                        links.initial_pressure[cav] = Some(p);
                    }
                }
            }
            return;
        }
        "TEMPERATURE" => {
            // T₀: the temperature the thermal strain α(T − T₀) is measured from, and the start of step 1.
            fe.initial_temperatures.resize(fe.nodes.len(), 0.0);
            for line in c.data.iter() {
                let f: Vec<&str> = line.fields().map(str::trim).collect();
                let t = f.get(1).and_then(|s| inp::real(s)).unwrap_or(0.0);
                for n in node_targets(m, node_ix, f.first().copied().unwrap_or("")) {
                    fe.initial_temperatures[n] = t;
                }
            }
            return;
        }
        other => {
            fe.unmodelled.push(format!("*INITIAL CONDITIONS, TYPE={other} not modelled"));
            return;
        }
    }
    if !opts.initial_stress {
        fe.unmodelled
            .push("*INITIAL CONDITIONS, TYPE=STRESS ignored (as ccx 2.20 does on hyperelastic materials)".to_string());
        return;
    }
    let elem_ix: HashMap<u64, usize> = fe.elements.iter().enumerate().map(|(i, e)| (e.label, i)).collect();
    // Per element its hydrostatic pressure; ccx lines are `elem, ip, s11…s23`, ABAQUS lines `elem|elset, s11…`.
    let mut p_of: BTreeMap<usize, f64> = BTreeMap::new();
    let mut not_hydrostatic = 0;
    for line in c.data.iter() {
        let f: Vec<&str> = line.fields().map(str::trim).collect();
        let (target, s) = match f.len() {
            8 => (f[0], &f[2..]),
            7 => (f[0], &f[1..]),
            _ => {
                not_hydrostatic += 1;
                continue;
            }
        };
        let s: Vec<f64> = s.iter().filter_map(|x| inp::real(x)).collect();
        if s.len() != 6 {
            not_hydrostatic += 1;
            continue;
        }
        let scale = s.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-30);
        if (s[0] - s[1]).abs() > 1e-9 * scale
            || (s[0] - s[2]).abs() > 1e-9 * scale
            || s[3..].iter().any(|x| x.abs() > 1e-9 * scale)
        {
            not_hydrostatic += 1;
            continue;
        }
        let ids: Vec<u64> = match target.parse::<u64>() {
            Ok(id) => vec![id],
            Err(_) => m.elsets.get(target).map(|s| s.ids.clone()).unwrap_or_default(),
        };
        for id in ids {
            if let Some(&e) = elem_ix.get(&id) {
                p_of.insert(e, -s[0]);
            }
        }
    }
    if not_hydrostatic > 0 {
        fe.unmodelled
            .push(format!("*INITIAL CONDITIONS, TYPE=STRESS: {not_hydrostatic} non-hydrostatic line(s) not modelled"));
    }
    let mut groups: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for (e, p) in p_of {
        groups.entry(p.to_bits()).or_default().push(e);
    }
    for (bits, elements) in groups {
        let p = f64::from_bits(bits);
        let set: HashSet<usize> = elements.iter().copied().collect();
        let name = fe
            .element_sets
            .iter()
            .find(|s| s.elements.len() == set.len() && s.elements.iter().all(|e| set.contains(e)))
            .map(|s| s.name.clone())
            .unwrap_or_else(|| format!("PRESTRESS-{}", fe.prestress.len() + 1));
        let faces = fe.boundary_faces(&elements);
        // Each quad split along both diagonals, at half the pressure: the mean of the two splits is the exact
        // volume of a bilinear face, so the carrier's v equals the elements' own volume Σ v_e and the
        // prestress cannot do work through face warping that the elements do not see.
        let both: Vec<Vec<usize>> = faces
            .iter()
            .flat_map(|f| {
                let mut r = f.clone();
                r.rotate_left(1);
                if f.len() == 4 {
                    vec![f.clone(), r]
                } else {
                    vec![f.clone(), f.clone()]
                }
            })
            .collect();
        let (faces, _) = outward(fe, &both);
        let cavity = fe.cavities.len();
        fe.cavities.push(Cavity { name: format!("{name}:initial-stress"), faces });
        links.prestress.push((cavity, 0.5 * p));
        fe.prestress.push(Prestress { name, elements, pressure: p, cavity });
    }
}
