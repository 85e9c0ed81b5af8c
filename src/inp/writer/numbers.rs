//! Number formatting for deck data lines, readable by ccx and ABAQUS: the field-width rule of the dialects.
//!
//! ccx reads every data field with a 20-character Fortran format: a longer number stops the run
//! ("ERROR reading *AMPLITUDE. Card image: …", measured with ccx 2.20). So a field never exceeds 20
//! characters: the shortest round-trip text when it fits, otherwise the most digits that fit
//! (≥ 13 significant digits, relative error < 1e-12).

/// Widest field ccx reads (the checker's KD-C118 flags longer numbers).
pub const MAX_FIELD: usize = 20;

/// Format `x` for a data line: exact when the shortest round-trip text fits in [`MAX_FIELD`].
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return "0.".to_string();
    }
    let a = x.abs();
    let plain = if (1e-3..1e7).contains(&a) {
        let s = format!("{x}");
        if s.contains('.') {
            s
        } else {
            s + "."
        }
    } else {
        sci(&format!("{x:e}"))
    };
    if plain.len() <= MAX_FIELD {
        return plain;
    }
    (0..17).rev().map(|p| sci(&format!("{x:.p$e}"))).find(|s| s.len() <= MAX_FIELD).unwrap_or(plain)
}

/// Fortran wants a decimal point in the mantissa of `1e-5`.
fn sci(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) if !m.contains('.') => format!("{m}.e{e}"),
        _ => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers_round_trip_exactly_with_a_decimal_point() {
        for &x in &[1.0, -2.5, 7.36, 1e-3, 9.999e-4, -3.0e-12, 123456.789, 2.0e8, 0.25] {
            let s = num(x);
            assert!(s.contains('.'), "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        }
        assert_eq!(num(1.0), "1.");
        assert_eq!(num(1e-5), "1.e-5");
        assert_eq!(num(0.0), "0.");
    }

    #[test]
    fn long_numbers_fit_ccx_fields_with_13_digits() {
        for &x in
            &[1.0 / 3.0, -2.0176006153054446e-4, -0.0014493800760896705, 123.45678901234567, -1.2345678901234567e-100]
        {
            let s = num(x);
            assert!(s.len() <= MAX_FIELD, "{s}");
            let back: f64 = s.parse().unwrap();
            assert!(((back - x) / x).abs() < 1e-12, "{s}");
        }
    }
}
