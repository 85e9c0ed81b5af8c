//! `*HEADING` text both solvers read: 7-bit ASCII (ABAQUS supports nothing else in keyword and data lines) and
//! lines no longer than CalculiX's 132 characters (ABAQUS's limit is 256), commas kept out (they would split a
//! line into fields).

/// Longest heading line written (CalculiX reads input lines up to 132 characters).
pub const HEADING_WIDTH: usize = 132;
/// Prefix of a heading line that continues the one before it (the writer trims a field's leading blanks).
pub const CONTINUATION: &str = "... ";

/// `text` in 7-bit ASCII: the symbols the notes use spelled out (° as " deg", θ as "theta", → as "->", …), any
/// other non-ASCII character as `?`.
pub fn ascii(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_ascii() {
            out.push(c);
            continue;
        }
        out.push_str(match c {
            '°' => " deg",
            'Δ' | 'δ' => "d",
            'θ' => "theta",
            'φ' => "phi",
            'α' => "alpha",
            'ε' => "eps",
            'σ' => "sigma",
            'τ' => "tau",
            'ν' => "nu",
            'μ' | 'µ' => "u",
            'π' => "pi",
            'ρ' => "rho",
            'λ' => "lambda",
            'Ø' | 'ø' => "dia ",
            '→' => "->",
            '←' => "<-",
            '×' => "x",
            '·' => "*",
            '−' | '–' | '—' => "-",
            '²' => "^2",
            '³' => "^3",
            '…' => "...",
            '≤' => "<=",
            '≥' => ">=",
            '≈' => "~",
            '±' => "+/-",
            '‘' | '’' | '“' | '”' => "'",
            _ => "?",
        });
    }
    out
}

/// One heading note as the lines to write: ASCII, commas as `;`, wrapped at spaces to [`HEADING_WIDTH`], each
/// continuation line starting with [`CONTINUATION`].
pub fn heading_lines(text: &str) -> Vec<String> {
    let text = ascii(text).replace(',', ";");
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let indent = if lines.is_empty() { "" } else { CONTINUATION };
        let room = HEADING_WIDTH - indent.len();
        if !line.is_empty() && line.len() + 1 + word.len() > room {
            lines.push(format!("{indent}{line}"));
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
        // A word longer than a line is cut.
        loop {
            let indent = if lines.is_empty() { "" } else { CONTINUATION };
            let room = HEADING_WIDTH - indent.len();
            if line.len() <= room {
                break;
            }
            let rest = line.split_off(room);
            lines.push(format!("{indent}{line}"));
            line = rest;
        }
    }
    if !line.trim().is_empty() || lines.is_empty() {
        let indent = if lines.is_empty() { "" } else { CONTINUATION };
        lines.push(format!("{indent}{line}"));
    }
    lines
}

/// The heading notes of `lines` (written by [`heading_lines`]) whole again: each line joined with the
/// continuation lines after it.
pub fn joined(lines: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in lines {
        match (l.strip_prefix(CONTINUATION), out.last_mut()) {
            (Some(rest), Some(last)) => {
                last.push(' ');
                last.push_str(rest);
            }
            _ => out.push(l.clone()),
        }
    }
    out
}

/// The notes of a `*HEADING` card, each whole again ([`joined`]).
pub fn notes_of(card: &crate::inp::Card) -> Vec<String> {
    joined(&card.data.iter().map(|l| l.fields().collect::<Vec<_>>().join(",")).collect::<Vec<_>>())
}

/// Append `notes` to a `*HEADING` card, each as its [`heading_lines`].
pub fn push_notes<S: AsRef<str>>(card: &mut crate::inp::Card, notes: impl IntoIterator<Item = S>) {
    for note in notes {
        heading_lines(note.as_ref()).into_iter().for_each(|l| card.push_line([l]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notes_become_ascii() {
        assert_eq!(ascii("-27° → -28° (ΔT 0.02 mm; θz = 0)"), "-27 deg -> -28 deg (dT 0.02 mm; thetaz = 0)");
        assert_eq!(ascii("naïve"), "na?ve");
    }

    #[test]
    fn long_notes_wrap_and_join_back() {
        let note = (0..60).map(|i| format!("word{i},")).collect::<Vec<_>>().join(" ");
        let lines = heading_lines(&note);
        assert!(lines.len() > 2);
        assert!(lines.iter().all(|l| l.len() <= HEADING_WIDTH && l.is_ascii() && !l.contains(',')), "{lines:?}");
        assert!(lines[1..].iter().all(|l| l.starts_with(CONTINUATION)));
        assert_eq!(joined(&lines), [note.replace(',', ";")]);
        let long = "x".repeat(300);
        let cut = heading_lines(&long);
        assert!(cut.iter().all(|l| l.len() <= HEADING_WIDTH));
        assert_eq!(cut.iter().map(|l| l.strip_prefix(CONTINUATION).unwrap_or(l)).collect::<String>(), long);
    }
}
