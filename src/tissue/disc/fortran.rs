//! The `UANISOHYPER_INV` Fortran source of the annulus, filled from `templates/uanisohyper_inv.f`.

use super::energy::AfParams;

/// The template as shipped (placeholders `@NAME@` for display, `@NAMEF@` for Fortran literals).
pub const TEMPLATE: &str = include_str!("../../../templates/uanisohyper_inv.f");

/// File name written next to the deck.
pub const FILE_NAME: &str = "uanisohyper_inv.f";

/// A double-precision Fortran literal that round-trips `x` (`1.46d-2`).
pub fn fortran_double(x: f64) -> String {
    let s = format!("{x:e}");
    match s.split_once('e') {
        Some((m, e)) => format!("{}{}d{e}", m, if m.contains('.') { "" } else { ".0" }),
        None => format!("{s}d0"),
    }
}

/// The Fortran source with the constants of `p` filled in.
pub fn uanisohyper_source(p: &AfParams) -> String {
    let mut s = TEMPLATE.to_string();
    for (name, v) in [("C10", p.c10), ("C20", p.c20), ("C30", p.c30), ("A3", p.a3), ("B3", p.b3), ("D1", p.d1)] {
        s = s.replace(&format!("@{name}F@"), &fortran_double(v));
        s = s.replace(&format!("@{name}@"), &format!("{v}"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_round_trip_and_every_placeholder_is_filled() {
        for x in [0.0146, -0.0189, 120.0, 0.0, 1.0 / 3.0] {
            let f = fortran_double(x);
            assert_eq!(f.replace('d', "e").parse::<f64>().unwrap(), x, "{f}");
        }
        let src = uanisohyper_source(&AfParams::default());
        assert!(!src.contains('@'));
        // Fixed form: statements end by column 72.
        assert!(src.lines().all(|l| l.len() <= 72), "a line is longer than 72 columns");
    }
}
