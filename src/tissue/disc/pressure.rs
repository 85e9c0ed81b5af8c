//! Mean nucleus pressure of a ccx run, per increment, from the `*EL PRINT` stresses in the `.dat`.
//!
//! The calculix dialect models the nucleus as a nearly incompressible solid (element set `NP`); its
//! pressure is p = −tr(σ)/3 averaged over every integration point of the set.

use crate::ccx::parse_dat;
use crate::error::Result;
use std::fmt::Write as _;
use std::path::Path;

/// Element set of the nucleus surrogate in the calculix dialect.
pub const NP_SET: &str = "NP";

/// (total time, mean pressure in MPa, integration points) for each stress table of set `NP`.
pub fn nucleus_pressure(dat: &str) -> Vec<(f64, f64, usize)> {
    parse_dat(dat)
        .into_iter()
        .filter(|t| t.quantity == "stresses" && t.set.eq_ignore_ascii_case(NP_SET))
        .filter_map(|t| {
            // Rows: element, then integration point, sxx, syy, szz, sxy, sxz, syz.
            let traces: Vec<f64> =
                t.rows.iter().filter(|(_, v)| v.len() >= 4).map(|(_, v)| v[1] + v[2] + v[3]).collect();
            (!traces.is_empty())
                .then(|| (t.time, -traces.iter().sum::<f64>() / (3.0 * traces.len() as f64), traces.len()))
        })
        .collect()
}

/// The pressure table as CSV text: `increment,time,pressure_mpa,integration_points`.
pub fn pressure_csv(rows: &[(f64, f64, usize)]) -> String {
    let mut s = String::from("increment,time,pressure_mpa,integration_points\n");
    for (i, (t, p, n)) in rows.iter().enumerate() {
        let _ = writeln!(s, "{},{t},{p},{n}", i + 1);
    }
    s
}

/// Write the nucleus pressure of a `.dat` text to `csv` (atomically); returns the rows.
pub fn write_pressure_csv(dat: &str, csv: &Path) -> Result<Vec<(f64, f64, usize)>> {
    let rows = nucleus_pressure(dat);
    crate::fsio::write_atomic(csv, pressure_csv(&rows).as_bytes())?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_pressure_is_minus_a_third_of_the_trace() {
        let dat = " stresses (elem, integ.pnt.,sxx,syy,szz,sxy,sxz,syz) for set NP and time  0.1000000E+01\n\n\
                   \x20      7   1 -3.000000E-01 -6.000000E-01 -9.000000E-01  0.0 0.0 0.0\n\
                   \x20      7   2 -1.000000E-01 -2.000000E-01 -3.000000E-01  0.0 0.0 0.0\n";
        let r = nucleus_pressure(dat);
        assert_eq!(r.len(), 1);
        // (1.8/3 + 0.6/3) / 2 = 0.4
        assert!((r[0].1 - 0.4).abs() < 1e-12 && r[0].2 == 2 && r[0].0 == 1.0);
    }
}
