//! CalculiX dialect traps (the KD-C rules of docs/reference/check-codes.md): what ccx 2.20 rejects, ignores or
//! silently changes in a deck written the ABAQUS way. Each message says what ccx does instead.

use super::model_rules::{body_nodes, node_of};
use super::{Ctx, Severity};
use crate::inp::{real, Dialect};
use std::collections::HashSet;

/// Element types ccx 2.20 rejects ("is an unknown element type").
const CCX_MISSING_TYPES: &[&str] =
    &["C3D8H", "R3D3", "R3D4", "SFM3D3", "C3D20H", "C3D4H", "C3D10H", "C3D8RH", "C3D20RH", "C3D6H", "C3D20P"];
/// Characters of a number field ccx reads; the rest of a longer field is dropped (measured: a coordinate
/// `100000000000000000000e-20` is read as 1e19).
const CCX_FIELD_WIDTH: usize = crate::inp::writer::MAX_FIELD;
/// Plane and axisymmetric element families ccx 2.20 expands into 3-D elements from the z = 0 plane.
const PLANE_PREFIXES: &[&str] = &["CPS", "CPE", "CAX"];

/// Rules on the deck as written (before parts are flattened): parts and instances, continued
/// keyword lines, amplitude lines; duplicate part and instance names for every dialect.
pub fn hierarchical_rules(ctx: &mut Ctx<'_>) {
    let deck = ctx.deck;
    let mut seen: HashSet<(String, String)> = HashSet::new();
    for c in deck.cards.iter().filter(|c| c.is("PART") || c.is("INSTANCE")) {
        if let Some(n) = c.get("NAME") {
            if !seen.insert((c.keyword.clone(), n.to_ascii_uppercase())) {
                ctx.push(
                    "KD-E016",
                    Severity::Error,
                    ctx.at_param(c, "NAME"),
                    format!("*{} `{n}` is defined twice; rename one of them", c.keyword),
                );
            }
        }
    }
    if ctx.dialect != Dialect::Calculix {
        abaqus_lines(ctx);
        return;
    }
    if let Some(c) = deck.cards.iter().find(|c| c.is("PART") || c.is("ASSEMBLY") || c.is("INSTANCE")) {
        ctx.push("KD-C109", Severity::Error, ctx.at_card(c), "parts/assembly/instances: ccx cannot interpret *PART, *ASSEMBLY or *INSTANCE and then misses every instance set (`DISC-1.TOP does not exist`); write the deck flat (`kdfem translate --dialect calculix` does)");
    }
    for c in &deck.cards {
        let cont = (0..c.params.len()).filter_map(|i| c.data.param_position(i)).find(|&(l, _)| l != c.span.line);
        if let Some((l, col)) = cont {
            let mut at = ctx.at_card(c);
            at.line = l as usize;
            at.column = col as usize;
            ctx.push("KD-C105", Severity::Error, at, format!("*{}: the keyword line is continued on the next line; ccx cannot interpret the continuation and drops those parameters silently — put the whole keyword line on one line", c.keyword));
        }
        if c.is("AMPLITUDE") {
            for (li, l) in c.data.iter().enumerate() {
                let n = l.fields().filter(|f| !f.is_empty()).count();
                if n > 8 {
                    ctx.push("KD-C104", Severity::Error, ctx.at_field(c, li, 8), format!("*AMPLITUDE {}: {} time/value pairs on one line; ccx reads only the first 4 pairs of a line and drops the rest without warning — put at most 4 pairs per line", c.get("NAME").unwrap_or(""), n / 2));
                }
            }
        }
    }
}

/// Longest keyword or data line ABAQUS reads.
pub const ABAQUS_LINE_CHARS: usize = 256;
/// Lines of one file KD-W083 names before it only counts the rest.
const LINE_FINDINGS: usize = 5;

/// KD-W083: lines ABAQUS cannot read, in every file of the deck as written: longer than
/// [`ABAQUS_LINE_CHARS`] characters, or with a character outside 7-bit ASCII on a keyword or data line
/// (`**` comment lines may carry any).
fn abaqus_lines(ctx: &mut Ctx<'_>) {
    for (fi, path) in ctx.deck.files.iter().enumerate() {
        let text = match (fi, ctx.main_text) {
            (0, Some(t)) => std::borrow::Cow::Borrowed(t),
            // Decoded as the parser decodes it: the rule is about the characters, not the encoding.
            _ => match std::fs::read(path).ok().and_then(|b| crate::inp::parse::decode_text(&b).ok()) {
                Some(t) => std::borrow::Cow::Owned(t),
                None => continue,
            },
        };
        let mut found = Vec::new();
        for (li, line) in text.lines().enumerate() {
            let line = line.trim_end_matches('\r');
            if line.starts_with("**") {
                continue;
            }
            let chars = line.chars().count();
            let (column, what) = if chars > ABAQUS_LINE_CHARS {
                (
                    ABAQUS_LINE_CHARS + 1,
                    format!("the line has {chars} characters; ABAQUS reads at most {ABAQUS_LINE_CHARS}"),
                )
            } else if let Some((k, c)) = line.chars().enumerate().find(|(_, c)| !c.is_ascii()) {
                (
                    k + 1,
                    format!("`{c}` is not 7-bit ASCII, the only characters ABAQUS supports on keyword and data lines"),
                )
            } else {
                continue;
            };
            found.push((li + 1, column, what));
        }
        let n = found.len();
        for (k, (line, column, what)) in found.into_iter().take(LINE_FINDINGS).enumerate() {
            let more = if k + 1 == LINE_FINDINGS && n > LINE_FINDINGS {
                format!(" ({} more such lines in this file)", n - LINE_FINDINGS)
            } else {
                String::new()
            };
            ctx.push(
                "KD-W083",
                Severity::Warning,
                crate::error::Location::new(path.clone(), line, column),
                format!(
                    "{what}; shorten the line or spell the character in ASCII (a `**` comment line may carry it){more}"
                ),
            );
        }
    }
}

/// Rules on the flat deck and its model (calculix dialect only).
pub fn flat_rules(ctx: &mut Ctx<'_>) {
    if ctx.dialect != Dialect::Calculix {
        return;
    }
    let deck = ctx.deck;
    for c in &deck.cards {
        match c.keyword.as_str() {
            "RIGID BODY" => {
                for (p, code) in [("TIE NSET", "KD-C102"), ("PIN NSET", "KD-C103")] {
                    if c.has(p) {
                        let what = if p == "TIE NSET" {
                            "ccx does not recognise TIE NSET, creates no rigid body and still finishes, so those nodes do not move"
                        } else {
                            "ccx stops with `increase nk_`"
                        };
                        ctx.push(
                            code,
                            Severity::Error,
                            ctx.at_param(c, p),
                            format!("*RIGID BODY, {p}=: {what}; put the nodes into the body's NSET instead"),
                        );
                    }
                }
                for p in ["REF NODE", "ROT NODE"] {
                    if let Some(v) = c.get(p).filter(|v| v.parse::<u64>().is_err() && !v.is_empty()) {
                        ctx.push("KD-C115", Severity::Error, ctx.at_param(c, p), format!("*RIGID BODY, {p}={v}: ccx 2.20 stops on a node-set name here (fatal `*ERROR reading *RIGID BODY`); write the node number"));
                    }
                }
            }
            "TRANSFORM" if c.get("TYPE").is_some_and(|t| t.eq_ignore_ascii_case("S")) => {
                ctx.push("KD-C106", Severity::Error, ctx.at_param(c, "TYPE"), "*TRANSFORM, TYPE=S: ccx runs without a warning but every displacement comes out NaN; use TYPE=R or C, or rotate the data into global components");
            }
            "FRICTION" => {
                let mu = c.data.get(0).and_then(|l| l.get(0)).and_then(real);
                if mu == Some(0.0) {
                    ctx.push("KD-C107", Severity::Error, ctx.at_field(c, 0, 0), "*FRICTION 0.: ccx stops (`friction coefficient must be strictly positive`); omit *FRICTION for frictionless contact");
                }
            }
            "STATIC" if c.has("STABILIZE") => {
                ctx.push("KD-C122", Severity::Warning, ctx.at_param(c, "STABILIZE"), "*STATIC, STABILIZE: ccx 2.20 warns `parameter not recognized` and solves the step undamped (measured), so a step that needs the damping stops where kdfem's solve runs on");
            }
            "CONTACT PAIR" if !c.has("TYPE") => {
                ctx.push("KD-C108", Severity::Error, ctx.at_card(c), "*CONTACT PAIR without TYPE=: ccx stops (`no TYPE specified`); add TYPE=SURFACE TO SURFACE or NODE TO SURFACE");
            }
            "ELEMENT" => {
                let t = c.get("TYPE").unwrap_or("").to_ascii_uppercase();
                if CCX_MISSING_TYPES.contains(&t.as_str()) {
                    let alt = if t.starts_with("C3D") {
                        "use the non-hybrid type (C3D8I or C3D20R for nearly incompressible materials) with an explicit D"
                    } else {
                        "mesh the body with solids or put its nodes straight into the rigid-body NSET"
                    };
                    ctx.push(
                        "KD-C110",
                        Severity::Error,
                        ctx.at_param(c, "TYPE"),
                        format!("*ELEMENT, TYPE={t}: ccx stops (`{t} is an unknown element type`); {alt}"),
                    );
                }
            }
            "FLUID CAVITY" | "FLUID BEHAVIOR" | "FLUID DENSITY" | "FLUID BULK MODULUS" => {
                ctx.push("KD-C113", Severity::Error, ctx.at_card(c), format!("*{}: ccx cannot interpret it and runs without any cavity (the nucleus pressure is lost); use a nearly incompressible solid nucleus or a *DSLOAD pressure on the cavity faces", c.keyword));
            }
            "ANISOTROPIC HYPERELASTIC" => {
                ctx.push("KD-C114", Severity::Error, ctx.at_card(c), "*ANISOTROPIC HYPERELASTIC: ccx cannot interpret it and stops (`no elastic constants`); use the ELASTIC_FIBER user material (*USER MATERIAL, CONSTANTS=2+4n)");
            }
            "HYPERELASTIC" => zero_d(ctx, c),
            _ => {}
        }
    }
    fibre_stops(ctx);
    includes_and_fields(ctx);
    let Some(m) = ctx.model else { return };
    plane_elements_off_z0(ctx, m);
    rigid_only(ctx, m);
    // Rotations on the REF NODE: ccx ignores them; the ROT NODE carries rotations as DOF 1-3.
    let refs: Vec<(u64, bool)> = m
        .rigid_bodies
        .iter()
        .filter_map(|rb| {
            let r = node_of(m, rb.ref_node.as_deref()?)?;
            Some((r, rb.params.iter().any(|p| p.name == "ROT NODE")))
        })
        .collect();
    if !refs.is_empty() {
        for c in deck.cards_named("BOUNDARY") {
            for (li, l) in c.data.iter().enumerate() {
                let a = l.get(1).and_then(|f| f.parse::<i64>().ok());
                let b = l.get(2).and_then(|f| f.parse::<i64>().ok()).or(a);
                let (Some(a), Some(b)) = (a, b) else { continue };
                if b < 4 || a > 6 {
                    continue;
                }
                let t = l.get(0).unwrap_or("");
                let nodes: Vec<u64> = match t.parse::<u64>() {
                    Ok(n) => vec![n],
                    Err(_) => m.nsets.get(t).map(|s| s.ids.clone()).unwrap_or_default(),
                };
                if let Some(&(n, has_rot)) = refs.iter().find(|(r, _)| nodes.contains(r)) {
                    let fix = if has_rot {
                        "prescribe the rotation vector on the body's ROT NODE, DOF 1-3"
                    } else {
                        "add ROT NODE=<extra node> to the *RIGID BODY and prescribe the rotation vector on its DOF 1-3"
                    };
                    ctx.push("KD-C101", Severity::Error, ctx.at_field(c, li, 1), format!("*BOUNDARY: DOF {a}-{b} on rigid-body reference node {n}: ccx silently ignores rotations on the REF NODE (the body only translates); {fix}"));
                }
            }
        }
    }
    // Shell nodes in a rigid body crash ccx (munmap_chunk(): invalid pointer).
    for rb in &m.rigid_bodies {
        let nodes = body_nodes(m, rb);
        let shell = m.elements().iter().find(|e| {
            (e.kind.starts_with('S')
                && !e.kind.starts_with("SC")
                && !e.kind.starts_with("SFM")
                && !e.kind.starts_with("SPRING")
                || e.kind.starts_with('B'))
                && e.nodes.iter().any(|n| nodes.contains(n))
        });
        if let Some(e) = shell {
            ctx.push("KD-C111", Severity::Error, deck.location(rb.span), format!("*RIGID BODY includes nodes of {} element {}: ccx crashes (`munmap_chunk(): invalid pointer`) on shell or beam nodes in a rigid body; use solid elements or bare nodes", e.kind, e.id));
        }
    }
}

/// `*HYPERELASTIC` with D = 0: ccx replaces it by (0.1/μ0)^i (ν ≈ 0.475), not incompressible.
fn zero_d(ctx: &mut Ctx<'_>, c: &crate::inp::Card) {
    let Some(h) = super::hyper::parse_hyper(c) else { return };
    if h.d.contains(&0.0) {
        ctx.push("KD-C112", Severity::Warning, ctx.at_card(c), "*HYPERELASTIC with a zero D: ccx replaces it by (0.1/μ0)^i (about ν = 0.475), so the material is compressible, not incompressible; give the D you mean explicitly");
    }
}

/// ccx's `umat_elastic_fiber` aborts the run (no cutback) when k2·(J̄4 − 1)² exceeds this at any iterate.
pub const CCX_FIBRE_EXPONENT_LIMIT: f64 = 227.0;
/// Largest increment (fraction of the step) at which ccx swelled the default disc's nucleus (measured: 0.25 aborts).
const SWELLING_MAX_INCREMENT: f64 = 0.1;
/// Largest increment (fraction of a frame) with which ccx ran the default pipeline past its kinematic jump
/// (measured: a quarter and a tenth stopped, a twentieth ran).
const JUMP_MAX_INCREMENT: f64 = 0.05;

/// KD-C117: where ccx's ELASTIC_FIBER material can be predicted to stop the run: a swelling (`*TEMPERATURE`)
/// step or a motion step across a jump of the prescribed kinematics with increments above what ccx survived.
fn fibre_stops(ctx: &mut Ctx<'_>) {
    let deck = ctx.deck;
    let Some(mat) = deck.cards.iter().position(|c| {
        c.is("MATERIAL") && c.get("NAME").is_some_and(|n| n.to_ascii_uppercase().starts_with("ELASTIC_FIBER"))
    }) else {
        return;
    };
    // Its first fibre's k2 (constants C10, D1, then n1, n2, k1, k2 per fibre), for the message.
    let k2 = deck.cards[mat + 1..]
        .iter()
        .take_while(|c| !c.is("MATERIAL"))
        .find(|c| c.is("USER MATERIAL"))
        .and_then(|c| c.data.flow().nth(5).and_then(real));
    let limit = match k2.filter(|k| *k > 0.0) {
        Some(k) => format!(
            "k2·(J̄4 − 1)² > {CCX_FIBRE_EXPONENT_LIMIT}, a fibre stretch λ̄ > {:.2} with k2 = {k}",
            (1.0 + (CCX_FIBRE_EXPONENT_LIMIT / k).sqrt()).sqrt()
        ),
        None => format!("k2·(J̄4 − 1)² > {CCX_FIBRE_EXPONENT_LIMIT}"),
    };
    // Steps: their *STATIC card and whether they swell something thermally.
    let mut steps: Vec<(usize, bool)> = Vec::new();
    let mut current: Option<(Option<usize>, bool)> = None;
    for (i, c) in deck.cards.iter().enumerate() {
        if c.is("STEP") {
            current = Some((None, false));
        } else if c.is("END STEP") {
            if let Some((Some(k), t)) = current.take() {
                steps.push((k, t));
            }
        } else if let Some(cur) = current.as_mut() {
            if c.is("STATIC") {
                cur.0 = Some(i);
            } else if c.is("TEMPERATURE") {
                cur.1 = true;
            }
        }
    }
    let increments = |k: usize| {
        let l = deck.cards[k].data.get(0)?;
        let f = |i: usize| l.get(i).and_then(real);
        Some((f(1).unwrap_or(1.0), f(3).or(f(1)).unwrap_or(1.0)))
    };
    for &(k, _) in steps.iter().filter(|s| s.1) {
        if let Some((period, max)) = increments(k).filter(|(p, m)| *p > 0.0 && m / p > SWELLING_MAX_INCREMENT + 1e-12) {
            ctx.push("KD-C117", Severity::Warning, ctx.at_field(&deck.cards[k], 0, 3), format!("*STATIC: this step swells a material thermally (*TEMPERATURE) with increments up to {max} of its {period}; ccx's ELASTIC_FIBER material aborts the run without a cutback when an iterate reaches {limit}, as it did swelling the default disc's nucleus with increments of a quarter of the step — cap the increments at {SWELLING_MAX_INCREMENT} of the step"));
        }
    }
    // Jumps of the prescribed kinematics (a kdfem deck's RP motions composed back into VKS).
    let Some(r) = super::replay::replay_deck(deck, ctx.model) else { return };
    let mut h = crate::kinematics::VksHistory { times: r.times.clone(), ..Default::default() };
    for (u, v) in &r.vks {
        h.units.insert(*u, crate::kinematics::UnitSeries { vks: v.clone(), ..Default::default() });
    }
    let jumps = crate::kinematics::jumps::jumps(&h);
    let Some(&(k, _)) = steps.last() else { return };
    let Some((_, max)) = increments(k) else { return };
    if let Some(j) = jumps.iter().find(|j| max > JUMP_MAX_INCREMENT * (r.times[j.frame] - r.times[j.frame - 1]) + 1e-12)
    {
        let spacing = r.times[j.frame] - r.times[j.frame - 1];
        ctx.push("KD-C117", Severity::Warning, ctx.at_field(&deck.cards[k], 0, 3), format!("*STATIC: the prescribed kinematics jump between t = {} and {} ({} moves {:.3} mm and {:.2}° in that frame, {:.0}× its median step) and the increments go up to {max}; ccx's ELASTIC_FIBER material aborts the run without a cutback when an iterate reaches {limit}, as it did across such a jump with increments of a quarter and a tenth of a frame — cap them at {} ({JUMP_MAX_INCREMENT} of the {spacing} frame), or smooth the input", r.times[j.frame - 1], r.times[j.frame], j.unit.name(), j.translation * 1e3, j.rotation.to_degrees(), j.ratio, JUMP_MAX_INCREMENT * spacing));
    }
}

/// KD-C119 include paths with backslashes; KD-C118 number fields wider than ccx reads.
fn includes_and_fields(ctx: &mut Ctx<'_>) {
    let deck = ctx.deck;
    for (span, input) in &deck.includes {
        if input.contains('\\') {
            ctx.push("KD-C119", Severity::Error, deck.location(*span), format!("INPUT={input}: ccx on Linux and macOS takes the backslash as part of the file name and stops (`could not open file`); write the path with `/` (ABAQUS accepts both)"));
        }
    }
    for c in &deck.cards {
        if matches!(c.keyword.as_str(), "HEADING") {
            continue;
        }
        for (li, l) in c.data.iter().enumerate() {
            if let Some((fi, f)) = l.fields().enumerate().find(|(_, f)| f.len() > CCX_FIELD_WIDTH && real(f).is_some())
            {
                let read =
                    real(&f[..CCX_FIELD_WIDTH]).map(|v| format!("{v}")).unwrap_or_else(|| "something else".into());
                ctx.push("KD-C118", Severity::Error, ctx.at_field(c, li, fi), format!("*{}: the number `{f}` has {} characters; ccx reads only the first {CCX_FIELD_WIDTH} of a field, so it takes it as {read} — write it in at most {CCX_FIELD_WIDTH} characters (e.g. in exponent form)", c.keyword, f.len()));
                break;
            }
        }
    }
}

/// KD-C120: plane or axisymmetric elements with nodes off z = 0, which ccx requires for its expansion.
fn plane_elements_off_z0(ctx: &mut Ctx<'_>, m: &crate::inp::Model) {
    let nodes = m.nodes();
    let z: std::collections::HashMap<u64, f64> = nodes.iter().map(|n| (n.id, n.xyz[2])).collect();
    let scale = nodes.iter().flat_map(|n| n.xyz.iter()).fold(0.0f64, |a, v| a.max(v.abs())).max(1.0);
    let off = m.elements().iter().find(|e| {
        let k = e.kind.to_ascii_uppercase();
        PLANE_PREFIXES.iter().any(|p| k.starts_with(p))
            && e.nodes.iter().any(|n| z.get(n).is_some_and(|v| v.abs() > 1e-9 * scale))
    });
    if let Some(e) = off {
        ctx.push("KD-C120", Severity::Error, ctx.deck.location(e.span), format!("{} element {} has nodes off the z = 0 plane: ccx expands plane and axisymmetric elements from z = 0 and stops or builds wrong volumes otherwise; translate the mesh to z = 0", e.kind, e.id));
    }
}

/// KD-C121 (info): every element node is in a rigid body, so ccx has no unknown to solve for.
fn rigid_only(ctx: &mut Ctx<'_>, m: &crate::inp::Model) {
    let elements = m.elements();
    if elements.is_empty() || m.rigid_bodies.is_empty() {
        return;
    }
    let rigid: HashSet<u64> = m.rigid_bodies.iter().flat_map(|rb| body_nodes(m, rb)).collect();
    if elements.iter().all(|e| e.nodes.iter().all(|n| rigid.contains(n))) {
        let at = ctx.deck.location(m.rigid_bodies[0].span);
        ctx.push("KD-C121", Severity::Info, at, "every element node belongs to a rigid body: ccx prints `*WARNING: no degrees of freedom in the model` and only moves the bodies (measured), which is what a kinematics-only deck wants; add deformable tissue to get stresses");
    }
}
