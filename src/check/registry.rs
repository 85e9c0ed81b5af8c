//! The rule registry: every code the checker reports, its severity and what it finds, in one table.
//!
//! `kdfem check --list-rules` prints it, and docs/reference/check-codes.md's two rule tables are this table (a test compares
//! them row by row, and every code a check module emits must be here with the severity it is emitted with).

use super::Severity;

/// Which table of docs/reference/check-codes.md a rule belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Table {
    /// Rules of both dialects.
    Rules,
    /// Traps of CalculiX 2.20, checked with `--dialect calculix` only.
    Calculix,
}

/// One rule: its stable code, its severity and what it finds (markdown, as docs/reference/check-codes.md shows it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rule {
    /// Stable code, `KD-` then E (error), W (warning), I (info) or C (CalculiX trap) and three digits.
    pub code: &'static str,
    /// Severity of every finding of this rule.
    pub severity: Severity,
    /// What the rule finds.
    pub finds: &'static str,
    /// Where docs/reference/check-codes.md lists it.
    pub table: Table,
}

/// Shorthand for the table below.
const fn rule(code: &'static str, severity: Severity, finds: &'static str, table: Table) -> Rule {
    Rule { code, severity, finds, table }
}

use Severity::{Error as E, Info as I, Warning as W};
use Table::{Calculix as C, Rules as R};

/// Every rule, in the order docs/reference/check-codes.md lists them.
pub const RULES: &[Rule] = &[
    rule("KD-E000", E, "the deck cannot be parsed (syntax error, unreadable file, NUL bytes: UTF-16 without a byte-order mark or a binary file; UTF-8, UTF-16 with its mark and Latin-1 are read)", R),
    rule("KD-E001", E, "the deck does not resolve, for a reason no other rule names", R),
    rule("KD-E002", E, "`*INCLUDE` file not found", R),
    rule("KD-E003", E, "not a deck: no keyword line (an empty file, another kind of file, a data fragment for `*INCLUDE`)", R),
    rule("KD-E004", E, "no nodes or no elements: the deck was cut before its mesh (not raised for `*RESTART, READ` decks or when an include is missing)", R),
    rule("KD-E005", E, "a card's data stops short: `*NODE`/`*ELEMENT` without data lines, `*HYPERELASTIC` with fewer constants than its form needs, isotropic `*ELASTIC` without E and ν, `*DENSITY`/`*EXPANSION`/`*CONDUCTIVITY` without a value", R),
    rule("KD-E009", E, "undefined surface interaction (`*CONTACT PAIR, INTERACTION=`)", R),
    rule("KD-E010", E, "undefined node set (BCs, rigid bodies, outputs, transforms, set members, REF NODE)", R),
    rule("KD-E011", E, "undefined element set", R),
    rule("KD-E012", E, "undefined surface", R),
    rule("KD-E013", E, "undefined material", R),
    rule("KD-E014", E, "undefined amplitude", R),
    rule("KD-E015", E, "undefined orientation (or distribution)", R),
    rule("KD-E016", E, "duplicate name: material, amplitude, orientation, surface, interaction, distribution, part, instance, two transforms on one node set", R),
    rule("KD-E017", E, "`NAME=` missing on a card that needs it", R),
    rule("KD-W018", W, "node number defined twice (the last coordinates win)", R),
    rule("KD-E019", E, "element number defined twice", R),
    rule("KD-E020", E, "element connectivity or BC/load on an undefined node", R),
    rule("KD-E021", E, "`*ELEMENT` without `TYPE=`", R),
    rule("KD-E022", E, "wrong node count for the element type", R),
    rule("KD-E023", E, "elements without a section", R),
    rule("KD-E024", E, "solid/shell/membrane/beam section without `MATERIAL=`", R),
    rule("KD-E025", E, "element in two sections", R),
    rule("KD-E030", E, "node in two rigid bodies", R),
    rule("KD-E031", E, "rigid-body reference node missing (ABAQUS) or undefined", R),
    rule("KD-E032", E, "rigid-body reference node is a member of its own body", R),
    rule("KD-W033", W, "rigid body without member nodes", R),
    rule("KD-E040", E, "amplitude times decrease", R),
    rule("KD-W041", W, "amplitude does not cover the step (step time, or total time with `TIME=TOTAL TIME`)", R),
    rule("KD-W042", W, "amplitude time repeated (a jump)", R),
    rule("KD-E050", E, "BC on a DOF that does not exist (valid: 1-6, 8, 11; types ENCASTRE, PINNED, XSYMM…)", R),
    rule("KD-E051", E, "rotation BC (DOF 4-6) on a node of solid/membrane elements only", R),
    rule("KD-E060", E, "local system (`*ORIENTATION` rectangular, `*TRANSFORM` R) degenerate: zero or parallel axes", R),
    rule("KD-W061", W, "local system not orthonormal", R),
    rule("KD-E070", E, "step without a procedure", R),
    rule("KD-W071", W, "output request of an unknown variable", R),
    rule("KD-I080", I, "keyword not known to the checker (not checked)", R),
    rule("KD-I082", I, "`0` in `*NSET`/`*ELSET` data: no member; skipped, as ABAQUS does", R),
    rule("KD-W081", W, "multi-word keyword written without its blanks (`*SOLIDSECTION`): read as `*SOLID SECTION`, as ccx does; ABAQUS dialect only", R),
    rule("KD-W083", W, "a line ABAQUS cannot read: longer than 256 characters, or a character outside 7-bit ASCII on a keyword or data line (`**` comments may carry any); abaqus dialect only", R),
    rule("KD-E090", E, "fully incompressible hyperelastic (D1 = 0) on non-hybrid solids (ABAQUS dialect)", R),
    rule("KD-E092", E, "isotropic `*ELASTIC` with E ≤ 0 or ν outside (−1, 0.5)", R),
    rule("KD-E201", E, "inverted element: negative Jacobian at an integration point (C3D8/R/I, C3D20/R, C3D4, C3D10; H/T variants)", R),
    rule("KD-E202", E, "degenerate element: zero Jacobian at an integration point", R),
    rule("KD-W203", W, "aspect ratio (longest / shortest corner edge) above 20", R),
    rule("KD-W204", W, "coincident mesh nodes (grid of 1e-6 of the model size)", R),
    rule("KD-I205", I, "nodes in no element and referred to by no card", R),
    rule("KD-E206", E, "fluid-cavity surface not closed", R),
    rule("KD-E207", E, "fluid-cavity surface not consistently oriented", R),
    rule("KD-E208", E, "fluid-cavity surface encloses a non-positive volume (normals point the wrong way)", R),
    rule("KD-E209", E, "fluid cavity without a readable surface", R),
    rule("KD-I210", I, "fluid cavity closed and oriented; its volume", R),
    rule("KD-W301", W, "hyperelastic material not Drucker-stable over nominal strain −0.9 … 5 in some test (ranges in the message)", R),
    rule("KD-I302", I, "hyperelastic material stable in all six tests", R),
    rule("KD-W401", W, "`--vks`: the vertebral kinematics (VKS) the deck replays to differ from the musculoskeletal-model (MSD) output by more than 1e-6 (m, rad)", R),
    rule("KD-W402", W, "`--vks` given but the deck has no vertebra motions written by kdfem (amplitudes on reference points, RP)", R),
    rule("KD-C101", E, "rotations (DOF 4-6) on a rigid-body REF NODE: ccx ignores them; use the ROT NODE, DOF 1-3", C),
    rule("KD-C102", E, "`*RIGID BODY, TIE NSET=`: no rigid body is created, silently", C),
    rule("KD-C103", E, "`*RIGID BODY, PIN NSET=`: ccx stops (`increase nk_`)", C),
    rule("KD-C104", E, "more than 4 pairs on an `*AMPLITUDE` line: the rest is dropped silently", C),
    rule("KD-C105", E, "continued keyword line: the continuation is dropped", C),
    rule("KD-C106", E, "`*TRANSFORM, TYPE=S`: all displacements NaN", C),
    rule("KD-C107", E, "`*FRICTION` 0: fatal; omit it for frictionless contact", C),
    rule("KD-C108", E, "`*CONTACT PAIR` without `TYPE=`: fatal", C),
    rule("KD-C109", E, "parts / assembly / instances: not interpreted", C),
    rule("KD-C110", E, "element types ccx lacks (C3D8H, C3D20H…, C3D20P, R3D3, R3D4, SFM3D3)", C),
    rule("KD-C111", E, "shell/beam nodes in a rigid body: ccx crashes", C),
    rule("KD-C112", W, "zero D in `*HYPERELASTIC`: replaced by (0.1/μ0)^i (ν ≈ 0.475)", C),
    rule("KD-C113", E, "`*FLUID CAVITY`/`*FLUID BEHAVIOR`…: ignored, no cavity", C),
    rule("KD-C114", E, "`*ANISOTROPIC HYPERELASTIC`: not interpreted, fatal", C),
    rule("KD-C115", E, "REF/ROT NODE given as a set name: fatal in ccx 2.20", C),
    rule("KD-C116", W, "nearly incompressible (K/μ0 > 100) hyperelastic on fully integrated C3D8/C3D4: volumetric locking", C),
    rule("KD-C117", W, "predicted `umat_elastic_fiber` stop: with an `ELASTIC_FIBER` material, a thermally swelling step (`*TEMPERATURE`) with increments above 0.1 of the step, or a motion step whose increments exceed a twentieth of a frame across a jump of the prescribed kinematics (replayed reference-point motions, `kinematics::jumps`). ccx aborts without a cutback when an iterate reaches k2(J̄4 − 1)² > 227 (the message gives the fibre stretch for the deck's k2); both limits are where ccx stopped and ran on the default disc (docs/theory/disc.md)", C),
    rule("KD-C118", E, "a number field wider than 20 characters: ccx reads the first 20 (`100000000000000000000e-20` becomes 1e19)", C),
    rule("KD-C119", E, "an `INPUT=` path with backslashes (`.\\file.inp`): ccx on Linux takes them as part of the name and cannot open the file", C),
    rule("KD-C120", E, "plane or axisymmetric elements (CPS, CPE, CAX) with nodes off z = 0: ccx expands them from that plane", C),
    rule("KD-C121", I, "every element node is in a rigid body: ccx warns \"no degrees of freedom in the model\" and only moves the bodies", C),
    rule("KD-C122", W, "*STATIC, STABILIZE: ccx 2.20 ignores the parameter and solves the step undamped", C),
];

/// The rule with this code.
pub fn rule_of(code: &str) -> Option<&'static Rule> {
    RULES.iter().find(|r| r.code == code)
}

/// The `--list-rules` listing: code, severity and what each rule finds, one line per rule.
pub fn listing() -> String {
    let mut out = String::from("code      severity  rule (docs/reference/check-codes.md)\n");
    for r in RULES {
        out.push_str(&format!("{:<9} {:<9} {}\n", r.code, r.severity.name(), r.finds));
    }
    out.trim_end().to_string()
}
