//! Number formatting for deck data lines: exact (shortest round-trip) and readable by ccx and ABAQUS.

/// Format `x` so that parsing the text gives back exactly `x`, in a form Fortran list input accepts.
pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0.".to_string();
    }
    let a = x.abs();
    if (1e-3..1e7).contains(&a) {
        let s = format!("{x}");
        if s.contains('.') {
            s
        } else {
            s + "."
        }
    } else {
        // Rust's `{:e}` is the shortest round-trip mantissa; Fortran wants a decimal point in it.
        let s = format!("{x:e}");
        match s.split_once('e') {
            Some((m, e)) if !m.contains('.') => format!("{m}.e{e}"),
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn round_trips_exactly_and_keeps_a_decimal_point() {
        for &x in &[0.0, 1.0, -2.5, 7.36, 1e-3, 9.999e-4, 1.2345678901234567e-9, -3.0e-12, 123456.789, 2.0e8, 1.0 / 3.0]
        {
            let s = num(x);
            assert!(s.contains('.'), "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        }
        assert_eq!(num(1.0), "1.");
        assert_eq!(num(1e-5), "1.e-5");
    }
}
