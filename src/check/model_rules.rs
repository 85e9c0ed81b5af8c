//! Rules on the resolved model: sections, rigid bodies, amplitudes, boundary conditions,
//! local systems, steps and output requests.

use super::{Ctx, Severity};
use crate::inp::semantic::loads::boundary;
use crate::inp::semantic::{DofSpec, Procedure};
use crate::inp::{real, Card, Model, Step};
use std::collections::{HashMap, HashSet};

/// Run the model rules (no-op when the deck did not resolve).
pub fn run(ctx: &mut Ctx<'_>) {
    let Some(m) = ctx.model else { return };
    sections(ctx, m);
    rigid_bodies(ctx, m);
    amplitudes(ctx, m);
    boundaries(ctx, m);
    local_systems(ctx, m);
    steps(ctx, m);
}

/// Element types that take their properties from another card than a `*... SECTION`.
fn needs_section(kind: &str) -> bool {
    !(kind.starts_with("R3D")
        || kind.starts_with("RAX")
        || kind.starts_with("R2D")
        || kind.starts_with("SPRING")
        || kind.starts_with("DASHPOT")
        || kind.starts_with("MASS")
        || kind.starts_with("ROTARYI")
        || kind.starts_with("GAP")
        || kind.starts_with("DCOUP")
        || kind.starts_with('D') && kind.len() <= 4
        || kind.starts_with('U'))
}

/// Element ids of set `name`, members repeated as listed.
pub fn elset_ids<'m>(m: &'m Model, name: &str) -> &'m [u64] {
    m.elsets.get(name).map(|s| s.ids.as_slice()).unwrap_or(&[])
}

fn sections(ctx: &mut Ctx<'_>, m: &Model) {
    let index = crate::inp::ids::IdMap::of(m.elements().iter().map(|e| e.id));
    // covered[i]: 1 + the section of element i of Model::elements(), 0 when none.
    let mut covered: Vec<u32> = vec![0; m.elements().len()];
    for (si, s) in m.sections.iter().enumerate() {
        let kind = s.kind.as_str();
        let wants_material = matches!(kind, "SOLID SECTION" | "MEMBRANE SECTION")
            || (kind == "SHELL SECTION" && !s.card.has("COMPOSITE"))
            || (kind == "BEAM SECTION");
        if wants_material && s.material.is_none() {
            ctx.push(
                "KD-E024",
                Severity::Error,
                ctx.at_card(&s.card),
                format!("*{kind}, ELSET={}: no MATERIAL= given; name the material of these elements", s.elset),
            );
        }
        let mut twice = None;
        for &e in elset_ids(m, &s.elset) {
            let Some(slot) = index.get(e).and_then(|i| covered.get_mut(i)) else { continue };
            if *slot == 0 {
                *slot = si as u32 + 1;
            } else if *slot != si as u32 + 1 {
                twice.get_or_insert((e, *slot as usize - 1));
            }
        }
        if let Some((e, prev)) = twice {
            let p = m.sections.get(prev).map(|p| ctx.at_card(&p.card)).unwrap_or_default();
            ctx.push(
                "KD-E025",
                Severity::Error,
                ctx.at_param(&s.card, "ELSET"),
                format!(
                    "*{kind}: element {e} of ELSET={} already has a section (at {p}); assign each element one section",
                    s.elset
                ),
            );
        }
    }
    // One finding per *ELEMENT card, naming the first element without a section.
    let mut by_card: HashMap<(u32, u32), (usize, u64, String)> = HashMap::new();
    for (e, c) in m.elements().iter().zip(&covered) {
        if needs_section(&e.kind) && *c == 0 {
            let k = by_card.entry((e.span.file, e.span.line)).or_insert((0, e.id, e.kind.to_string()));
            k.0 += 1;
        }
    }
    let mut v: Vec<_> = by_card.into_iter().collect();
    v.sort();
    for ((file, line), (n, first, kind)) in v {
        let at = ctx.deck.location(crate::inp::Span { file, line });
        ctx.push("KD-E023", Severity::Error, at, format!("{n} {kind} element(s) of this *ELEMENT card (first: {first}) have no section; add a *SOLID SECTION (or shell/membrane section) for their element set"));
    }
}

/// Node ids of a rigid body (elements of ELSET, members of NSET / PIN NSET / TIE NSET).
pub fn body_nodes(m: &Model, rb: &crate::inp::RigidBody) -> HashSet<u64> {
    let mut s = HashSet::new();
    if let Some(es) = &rb.elset {
        for &e in elset_ids(m, es) {
            if let Some(el) = m.element(e) {
                s.extend(el.nodes.iter().copied().filter(|&n| n != 0));
            }
        }
    }
    for ns in [&rb.nset, &rb.pin_nset, &rb.tie_nset].into_iter().flatten() {
        if let Some(set) = m.nsets.get(ns) {
            s.extend(set.ids.iter().copied());
        }
    }
    s
}

/// The node a `REF NODE=`/`ROT NODE=` value names (a number or a one-node set).
pub fn node_of(m: &Model, v: &str) -> Option<u64> {
    match v.parse::<u64>() {
        Ok(n) => Some(n),
        Err(_) => m.nsets.get(v).and_then(|s| s.ids.first().copied()),
    }
}

fn rigid_bodies(ctx: &mut Ctx<'_>, m: &Model) {
    let mut owner: HashMap<u64, usize> = HashMap::new();
    let deck = ctx.deck;
    for (bi, rb) in m.rigid_bodies.iter().enumerate() {
        let card = deck.cards.iter().find(|c| c.span == rb.span && c.is("RIGID BODY"));
        let at = deck.location(rb.span);
        let nodes = body_nodes(m, rb);
        match &rb.ref_node {
            None if ctx.dialect == crate::inp::Dialect::Abaqus => {
                ctx.push(
                    "KD-E031",
                    Severity::Error,
                    at.clone(),
                    "*RIGID BODY without REF NODE=: ABAQUS needs the reference node that carries the body's motion",
                );
            }
            None => {}
            Some(r) => {
                if let Some(id) = node_of(m, r) {
                    if nodes.contains(&id) {
                        let a = card.map(|c| ctx.at_param(c, "REF NODE")).unwrap_or(at.clone());
                        ctx.push("KD-E032", Severity::Error, a, format!("*RIGID BODY: the reference node {id} is itself a member of the body; use a separate node (e.g. a new node at the same place)"));
                    }
                }
            }
        }
        if nodes.is_empty() {
            ctx.push(
                "KD-W033",
                Severity::Warning,
                at.clone(),
                "*RIGID BODY has no member nodes (its ELSET/NSET is empty); it constrains nothing",
            );
        }
        let mut clash = None;
        for &n in &nodes {
            match owner.get(&n) {
                Some(&other) if other != bi => {
                    clash.get_or_insert((n, other));
                }
                Some(_) => {}
                None => {
                    owner.insert(n, bi);
                }
            }
        }
        if let Some((n, other)) = clash {
            let o = m.rigid_bodies.get(other).map(|o| deck.location(o.span)).unwrap_or_default();
            let count = nodes.iter().filter(|x| owner.get(x).is_some_and(|&b| b != bi)).count();
            ctx.push("KD-E030", Severity::Error, at, format!("node {n} (and {} more) belongs to this rigid body and to the one at {o}; a node can be in only one rigid body — merge the bodies or split the node sets", count.saturating_sub(1)));
        }
    }
}

fn amplitudes(ctx: &mut Ctx<'_>, m: &Model) {
    for a in m.amplitudes.iter() {
        if a.pairs.is_empty() {
            continue;
        }
        let at = ctx.deck.location(a.span);
        if let Some(w) = a.pairs.windows(2).find(|w| w[1].0 < w[0].0) {
            ctx.push(
                "KD-E040",
                Severity::Error,
                at.clone(),
                format!("*AMPLITUDE {}: time {} comes after {}; times must increase", a.name, w[1].0, w[0].0),
            );
        } else if let Some(w) = a.pairs.windows(2).find(|w| w[1].0 == w[0].0) {
            ctx.push("KD-W042", Severity::Warning, at, format!("*AMPLITUDE {}: time {} is given twice (a jump); ABAQUS takes the later value, ccx may interpolate either", a.name, w[0].0));
        }
    }
}

/// Time period of a step from its procedure's data line (1.0 when not given).
pub fn step_period(s: &Step) -> Option<f64> {
    s.procedure.as_ref().map(Procedure::read)?.period()
}

fn steps(ctx: &mut Ctx<'_>, m: &Model) {
    let mut total = 0.0;
    for s in &m.steps {
        let at = ctx.deck.location(s.span);
        if s.procedure.is_none() {
            ctx.push(
                "KD-E070",
                Severity::Error,
                at.clone(),
                format!(
                    "*STEP {}has no procedure card; add *STATIC (or *DYNAMIC, *FREQUENCY…) right after *STEP",
                    s.name.as_deref().map(|n| format!("{n} ")).unwrap_or_default()
                ),
            );
        }
        let period = step_period(s);
        for c in &s.cards {
            if let (Some(name), Some(t)) = (c.get("AMPLITUDE"), period) {
                cover(ctx, m, c, name, total, t);
            }
            outputs(ctx, c);
        }
        total += period.unwrap_or(0.0);
    }
}

fn cover(ctx: &mut Ctx<'_>, m: &Model, c: &Card, name: &str, start: f64, period: f64) {
    let Some(a) = m.amplitudes.get(name) else { return };
    let (Some(first), Some(last)) = (a.pairs.first(), a.pairs.last()) else { return };
    if a.pairs.windows(2).any(|w| w[1].0 < w[0].0) {
        return; // KD-E040 already says the table is broken.
    }
    let total = a.time.as_deref() == Some("TOTAL TIME");
    let (t0, t1) = if total { (start, start + period) } else { (0.0, period) };
    let tol = 1e-9 * period.abs().max(1.0);
    if first.0 > t0 + tol || last.0 < t1 - tol {
        ctx.push("KD-W041", Severity::Warning, ctx.at_param(c, "AMPLITUDE"), format!("*{}: amplitude {name} covers {} … {} but the step runs over {t0} … {t1} ({} time); outside its range the end values are held — extend the table or shorten the step", c.keyword, first.0, last.0, if total { "total" } else { "step" }));
    }
}

/// Output-variable identifiers accepted on the data lines of output requests (KD-W071), by root:
/// components are the root plus digits (`S11`, `U1`, `SDV3`), see `known_output`. The list follows the
/// ABAQUS Analysis User's Guide tables "Abaqus/Standard output variable identifiers" and "Abaqus/Explicit
/// output variable identifiers": element integration point, element section, whole element, whole element
/// energy density, nodal, modal, surface (contact), cavity radiation, section, whole and partial model
/// (energies, fluid cavity), connector and equivalent rigid body variables, and the magnitude forms (`…M`).
const OUTPUT_ROOTS: &[&str] = &[
    "U",
    "UR",
    "UT",
    "V",
    "VR",
    "VT",
    "A",
    "AR",
    "AT",
    "RF",
    "RM",
    "RT",
    "CF",
    "CM",
    "TF",
    "NT",
    "COORD",
    "S",
    "E",
    "LE",
    "NE",
    "EE",
    "PE",
    "PEEQ",
    "PEMAG",
    "ME",
    "ENER",
    "ELEN",
    "ELSE",
    "ELKE",
    "ELPD",
    "ELCD",
    "SENER",
    "EVOL",
    "IVOL",
    "EMAS",
    "SDV",
    "SVAVG",
    "MISES",
    "PRESS",
    "INV3",
    "TRESC",
    "SP",
    "CSTRESS",
    "CDISP",
    "CFORCE",
    "CSTATUS",
    "COPEN",
    "CSLIP",
    "CPRESS",
    "CSHEAR",
    "CNAREA",
    "CNORMF",
    "CSHEARF",
    "CAREA",
    "STATUS",
    "HFL",
    "RFL",
    "PU",
    "PNT",
    "PHS",
    "MAXU",
    "MAXS",
    "MAXE",
    "CDIS",
    "CSTR",
    "CELS",
    "CNT",
    "ZZS",
    "ERR",
    "EBHE",
    "CENT",
    "TT",
    "MF",
    "PT",
    "TS",
    "DEPF",
    "TURB",
    "MACH",
    "CP",
    "PS",
    "SEN",
    "VF",
    "PRF",
    "HER",
    "SF",
    "SVF",
    "SM",
    "ALLAE",
    "ALLIE",
    "ALLKE",
    "ALLSE",
    "ALLWK",
    "ETOTAL",
    "PCAV",
    "CVOL",
    "CFN",
    "CFS",
    "CFT",
    "ESF",
    "SE",
    "SK",
    "SECTION",
    "THE",
    "ESEDEN",
    "EENER",
    "IRF",
    "LOADS",
    "HFLA",
    "RFLA",
    "NFORC",
    "NFORCSO",
    "POR",
    "FLUXS",
    "TEMP",
    "EPG",
    "EPP",
    "EPS",
    "SS",
    "DMICRT",
    "DAMAGEC",
    "DAMAGET",
    "SDEG",
    "STATUSXFEM",
    "UVARM",
    "FV",
    "MFR",
    "ELASE",
    "ELCTE",
    "EFLX",
    "DG",
    "EP",
    "ESH",
    "CUR",
    "TRSHR",
    "VS",
    "DBT",
    "CSMAXSCRT",
    "EPEQ",
    "PEEQT",
    "SEQ",
    "RD",
    "SENERGY",
    "SOAREA",
    "SOF",
    "SOM",
    "SOP",
    "SOE",
    "ES",
    "ESV",
    "ECD",
    "THK",
    "STH",
    "SINV",
    "UN",
    "RBANG",
    "RBFOR",
    "RBROT",
    "CTF",
    "CEF",
    "CU",
    "CUE",
    "CV",
    "CA",
    "LOCALDIR",
    "PRESSONLY",
    "CSTRESSETOS",
    "CEAVG",
    "ERV",
    "GRAD",
    "TRIAX",
    "LODE",
    "PEP",
    "PEQC",
    "PEEQMAX",
    "PENER",
    "VEEQ",
    "VE",
    "CE",
    "CEEQ",
    "CEP",
    "CEMAG",
    "IE",
    "EEQUT",
    "ER",
    "LEP",
    "NEP",
    "EEP",
    "ERP",
    "IEP",
    "THEP",
    "VENER",
    "CENER",
    "DMENER",
    "DMENERA",
    "EVF",
    "DENSITY",
    "DENSITYVAVG",
    "SSAVG",
    "SVOL",
    "FLUVR",
    "FLVEL",
    "FLVELM",
    "VOIDR",
    "SAT",
    "GELVR",
    "FLUID",
    "RVF",
    "RVT",
    "NFLUX",
    "FLUX",
    "PORMX",
    "SATMX",
    "ALLCD",
    "ALLCW",
    "ALLDC",
    "ALLDMD",
    "ALLDTI",
    "ALLEE",
    "ALLFC",
    "ALLFD",
    "ALLHF",
    "ALLIHE",
    "ALLJD",
    "ALLKL",
    "ALLMW",
    "ALLPD",
    "ALLPW",
    "ALLQB",
    "ALLSD",
    "ALLVD",
    "ALLCCDW",
    "ALLCCE",
    "ALLCCEN",
    "ALLCCET",
    "ALLCCSD",
    "ALLCCSDN",
    "ALLCCSDT",
    "ALLCCSV",
    "ALLNE",
    "DMASS",
    "EMSF",
    "ELDMD",
    "ELEE",
    "ELFD",
    "ELIHE",
    "ELJD",
    "ELNE",
    "ELSD",
    "ELVD",
    "ELQB",
    "EKEDEN",
    "EASEDEN",
    "ECDDEN",
    "EPDDEN",
    "ESDDEN",
    "EVDDEN",
    "CDSTRESS",
    "CDSTRAIN",
    "CSDMG",
    "CSQUADSCRT",
    "CSMAXUCRT",
    "CSQUADUCRT",
    "CRSTS",
    "CTANDIR",
    "CMN",
    "CMS",
    "CMT",
    "CCU",
    "CMNS",
    "XN",
    "XC",
    "XS",
    "BDSTAT",
    "CRKSTATUS",
    "CRKSTS",
    "CRKDISP",
    "PHILSM",
    "PSILSM",
    "ENRRTXFEM",
    "LOADSXFEM",
    "CUF",
    "CUT",
    "CW",
    "DAMAGEFT",
    "DAMAGEFC",
    "DAMAGEMT",
    "DAMAGEMC",
    "DAMAGESHR",
    "HFLM",
    "RFLE",
    "CFL",
    "CFLE",
    "HTL",
    "HTLA",
    "FILM",
    "SFDR",
    "SINK",
    "RADFL",
    "RADFLA",
    "RADT",
    "RADTA",
    "VFTOT",
    "EPOT",
    "RCHG",
    "CECHG",
    "CECUR",
    "EPGM",
    "EME",
    "ECDM",
    "NCURS",
    "RECUR",
    "JENER",
    "PPOR",
    "PABS",
    "ACV",
    "INTEN",
    "PINC",
    "PRESSURE",
    "SOFORCE",
    "SOMOMENT",
    "SOCF",
    "SOL",
    "SOVF",
    "CFPS",
    "CMF",
    "PHEPG",
    "PHEMG",
    "PHMFL",
    "PHMFT",
    "PHCTM",
    "PHTCH",
    "PHCTN",
    "ISOL",
    "FTEMP",
    "LIFE",
    "UDAM",
    "TEMPMAVG",
    "TSHR",
    "TRNOR",
    "EFABRIC",
    "DMSENER",
    "DBS",
    "DBSF",
    "DBST",
    "DBFRC",
    "DBSTATUS",
    "ENRRT",
    "TENSION",
    "EEFAC",
    "SOH",
    "SOD",
    "VOLC",
    "TU",
    "TUR",
    "TV",
    "TVR",
    "TA",
    "TAR",
    "PTU",
    "PTUR",
    "CNF",
    "CNM",
    "CNFC",
    "CDMG",
    "CDMGR",
    "CDIF",
    "CDIFR",
    "CDIFC",
    "CDIM",
    "CDIMR",
    "CDIMC",
    "CDIP",
    "CDIPR",
    "CDIPC",
    "CSLST",
    "PHCU",
    "PHCUR",
    "PHCCU",
    "PHCCUR",
    "PHCV",
    "PHCVR",
    "PHCA",
    "PHCAR",
    "PHCNF",
    "PHCNM",
    "PHCNFC",
    "PHCIVC",
    "CFAILURE",
    "MSTRS",
    "TSAIH",
    "TSAIW",
    "AZZIT",
    "MSTRN",
    "MFL",
    "CSTRESSERI",
    "CPRESSERI",
    "CSHEARERI",
    "CPRESSETOS",
    "CSHEARETOS",
    "CDPRESS",
    "CDSHEAR",
    "CSLIPEQ",
    "CSL_NORMALIZED",
    "FOUND",
    "CFNM",
    "CFSM",
    "CFTM",
    "CMNM",
    "CMSM",
    "CMTM",
    "ELEDEN",
    "BF",
    "GRAV",
    "P",
    "HP",
];

fn known_output(v: &str) -> bool {
    let u = v.trim().to_ascii_uppercase();
    if OUTPUT_ROOTS.contains(&u.as_str()) {
        return true;
    }
    // Components (U1, S11, SDV12, ENER…) carry digits after a known root.
    let root = u.trim_end_matches(|c: char| c.is_ascii_digit());
    root.len() < u.len() && OUTPUT_ROOTS.contains(&root)
}

fn outputs(ctx: &mut Ctx<'_>, c: &Card) {
    match c.keyword.as_str() {
        "NODE OUTPUT" | "ELEMENT OUTPUT" | "CONTACT OUTPUT" | "NODE PRINT" | "EL PRINT" | "NODE FILE" | "EL FILE"
        | "CONTACT PRINT" | "CONTACT FILE" | "ENERGY OUTPUT" | "SECTION PRINT" => {
            for (li, l) in c.data.iter().enumerate() {
                for (fi, f) in l.fields().enumerate() {
                    if !f.is_empty() && !known_output(f) {
                        ctx.push("KD-W071", Severity::Warning, ctx.at_field(c, li, fi), format!("*{}: `{f}` is not an output variable the checker knows; the solver may reject or skip it — check the spelling", c.keyword));
                    }
                }
            }
        }
        "OUTPUT" => {
            if let Some(v) = c.get("VARIABLE") {
                if !["PRESELECT", "ALL"].contains(&v.to_ascii_uppercase().as_str()) {
                    ctx.push(
                        "KD-W071",
                        Severity::Warning,
                        ctx.at_param(c, "VARIABLE"),
                        format!("*OUTPUT: VARIABLE={v} is not PRESELECT or ALL"),
                    );
                }
            }
        }
        _ => {}
    }
}

/// Translational-only element families (their nodes have DOF 1-3 only).
pub fn translational_only(kind: &str) -> bool {
    kind.starts_with("C3D")
        || kind.starts_with("CPE")
        || kind.starts_with("CPS")
        || kind.starts_with("CAX")
        || kind.starts_with("M3D")
        || kind.starts_with("SFM")
        || kind.starts_with("SC")
        || kind.starts_with("T3D")
        || kind.starts_with("T2D")
}

/// Nodes that carry rotational DOF 4-6 besides those of shells and beams: rigid-body and
/// coupling reference nodes (ABAQUS).
fn reference_nodes(ctx: &Ctx<'_>, m: &Model) -> HashSet<u64> {
    let mut s = HashSet::new();
    for rb in &m.rigid_bodies {
        if let Some(n) = rb.ref_node.as_deref().and_then(|r| node_of(m, r)) {
            s.insert(n);
        }
    }
    for c in ctx.deck.cards.iter().filter(|c| c.is("COUPLING") || c.is("KINEMATIC COUPLING") || c.is("FLUID CAVITY")) {
        if let Some(n) = c.get("REF NODE").and_then(|r| node_of(m, r)) {
            s.insert(n);
        }
    }
    s
}

fn boundaries(ctx: &mut Ctx<'_>, m: &Model) {
    let deck = ctx.deck;
    // (node, card index, line, dof) of every rotation DOF prescribed.
    let mut rot: Vec<(u64, usize, usize)> = Vec::new();
    for (ci, c) in deck.cards.iter().enumerate() {
        if !c.is("BOUNDARY") || c.get("TYPE").is_some_and(|t| !t.eq_ignore_ascii_case("DISPLACEMENT")) {
            continue;
        }
        for l in boundary(deck, c).lines {
            let li = l.index;
            let target = l.target.as_str();
            let (a, b) = match l.dofs {
                Ok(DofSpec::Blank) => continue,
                Ok(DofSpec::Range { first, last }) => (first, last),
                Err(e) => {
                    ctx.push("KD-E050", Severity::Error, ctx.at_field(c, li, 2), e.message);
                    continue;
                }
                Ok(DofSpec::Named(t)) => {
                    let ok = ["ENCASTRE", "PINNED", "XSYMM", "YSYMM", "ZSYMM", "XASYMM", "YASYMM", "ZASYMM"]
                        .contains(&t.as_str());
                    if !ok {
                        let f1 = c.data.get(li).and_then(|d| d.get(1)).unwrap_or("");
                        ctx.push(
                            "KD-E050",
                            Severity::Error,
                            ctx.at_field(c, li, 1),
                            format!(
                                "*BOUNDARY: `{f1}` is neither a DOF number nor a BC type (ENCASTRE, PINNED, XSYMM…)"
                            ),
                        );
                    }
                    continue;
                }
            };
            let valid = |d: i64| (1..=6).contains(&d) || d == 8 || d == 11 || d == 0;
            if b < a || !valid(a) || !valid(b) {
                ctx.push("KD-E050", Severity::Error, ctx.at_field(c, li, 1), format!("*BOUNDARY: DOF range {a} … {b} is not valid (DOFs are 1-3 translations, 4-6 rotations, 8 cavity pressure, 11 temperature; first ≤ last)"));
                continue;
            }
            if b >= 4 && a <= 6 {
                for n in bc_nodes(m, target) {
                    rot.push((n, ci, li));
                }
            }
        }
    }
    if rot.is_empty() {
        return;
    }
    let refs = reference_nodes(ctx, m);
    let wanted: HashSet<u64> = rot.iter().map(|r| r.0).filter(|n| !refs.contains(n)).collect();
    // Per wanted node: (has a rotational element, has a translational-only element).
    let mut kinds: HashMap<u64, (bool, bool)> = HashMap::new();
    for e in m.elements() {
        let t = translational_only(&e.kind);
        for n in &e.nodes {
            if wanted.contains(n) {
                let k = kinds.entry(*n).or_default();
                if t {
                    k.1 = true;
                } else {
                    k.0 = true;
                }
            }
        }
    }
    let mut reported = HashSet::new();
    for (n, ci, li) in rot {
        if refs.contains(&n) {
            continue;
        }
        let Some(&(r, t)) = kinds.get(&n) else { continue };
        if t && !r && reported.insert((ci, li)) {
            let Some(c) = deck.cards.get(ci) else { continue };
            ctx.push("KD-E051", Severity::Error, ctx.at_field(c, li, 1), format!("*BOUNDARY: node {n} is only on solid/membrane elements, which have no rotational DOF 4-6; prescribe rotations on a rigid-body or coupling reference node instead"));
        }
    }
}

fn bc_nodes(m: &Model, target: &str) -> Vec<u64> {
    match target.parse::<u64>() {
        Ok(n) => vec![n],
        Err(_) => m.nsets.get(target).map(|s| s.ids.clone()).unwrap_or_default(),
    }
}

fn local_systems(ctx: &mut Ctx<'_>, m: &Model) {
    for o in m.orientations.iter() {
        if o.system != "RECTANGULAR" && o.system != "R" {
            continue;
        }
        let Some(l) = o.card.data.get(0) else { continue };
        // Distribution-based orientations name a *DISTRIBUTION instead of giving numbers.
        let v: Option<Vec<f64>> = l.fields().take(6).map(real).collect();
        let Some(v) = v.filter(|v| v.len() == 6) else { continue };
        axes(ctx, &o.card, &v, &format!("*ORIENTATION {}", o.name));
    }
    for t in &m.transforms {
        if t.kind != "R" || t.data.len() < 6 {
            continue;
        }
        let Some(c) = ctx.deck.cards.iter().find(|c| c.span == t.span && c.is("TRANSFORM")) else { continue };
        let v = t.data.clone();
        axes(ctx, c, &v, &format!("*TRANSFORM, NSET={}", t.nset));
    }
}

fn axes(ctx: &mut Ctx<'_>, c: &Card, v: &[f64], what: &str) {
    let (a, b) = (nalgebra::Vector3::new(v[0], v[1], v[2]), nalgebra::Vector3::new(v[3], v[4], v[5]));
    let at = ctx.at_field(c, 0, 0);
    let (na, nb) = (a.norm(), b.norm());
    if na == 0.0 || nb == 0.0 || a.cross(&b).norm() <= 1e-9 * na * nb {
        ctx.push("KD-E060", Severity::Error, at, format!("{what}: the axis points a={a:?} and b={b:?} are zero or parallel, so they define no local system; give two independent directions"));
        return;
    }
    let dot = a.dot(&b) / (na * nb);
    if dot.abs() > 1e-6 || (na - 1.0).abs() > 1e-6 || (nb - 1.0).abs() > 1e-6 {
        ctx.push("KD-W061", Severity::Warning, at, format!("{what}: the axes are not orthonormal (|a|={na:.6}, |b|={nb:.6}, cos(a,b)={dot:.3e}); the solver re-orthogonalises them (y ⟂ x in the a-b plane) — give orthonormal direction cosines so the frame is the one you mean"));
    }
}
