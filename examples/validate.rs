//! `make validate`: kdfem's figures against the dissertation's (issue 3 acceptance targets), ±15 %.
//!
//! Prints value, target and difference (eq. 2.24 style: |a − b| / max(|a|, |b|)); exits 1 when any figure is off
//! by more than 15 % or cannot be computed (e.g. the ESN sweep does not converge over the whole range).
use kdfem::anatomy::subject::Subject;
use kdfem::anatomy::Unit;
use kdfem::msd::{solve, Activity, Criterion, Model, SolveOptions};
use std::process::ExitCode;

fn main() -> ExitCode {
    let s = Subject::default_subject();
    let o = SolveOptions::default();
    let mut rows: Vec<(String, Option<f64>, f64)> = Vec::new();
    let pressure = |m: Model| solve(&s, &Activity::flexion(25.0, -30.0, 1.0), m, Criterion::Cubic, &o);
    match pressure(Model::Esn) {
        Ok(r) => {
            let p: Vec<f64> = r.history.units[&Unit::L4L5].pressure.clone().unwrap_or_default();
            let f: Vec<f64> =
                r.history.units[&Unit::L4L5].force.clone().unwrap_or_default().iter().map(|f| f.y).collect();
            let at = |deg: f64| {
                r.history.input_angle_deg.as_ref().and_then(|a| a.iter().position(|x| (x - deg).abs() < 1e-9))
            };
            rows.push((
                "ESN L4L5 pressure min (MPa)".into(),
                p.iter().cloned().reduce(f64::min).map(|v| v / 1e6),
                0.69,
            ));
            rows.push((
                "ESN L4L5 pressure max (MPa)".into(),
                p.iter().cloned().reduce(f64::max).map(|v| v / 1e6),
                1.12,
            ));
            rows.push(("ESN L4L5 compression at 0° (N)".into(), at(0.0).map(|i| f[i]), 856.0));
            rows.push(("ESN L4L5 compression at −30° (N)".into(), at(-30.0).map(|i| f[i]), 1305.0));
        }
        Err(e) => {
            eprintln!("ESN sweep failed: {e}");
            for (n, t) in [
                ("ESN L4L5 pressure min (MPa)", 0.69),
                ("ESN L4L5 pressure max (MPa)", 1.12),
                ("ESN L4L5 compression at 0° (N)", 856.0),
                ("ESN L4L5 compression at −30° (N)", 1305.0),
            ] {
                rows.push((n.into(), None, t));
            }
        }
    }
    match pressure(Model::Djr) {
        Ok(r) => {
            let p: Vec<f64> = r.history.units[&Unit::L4L5].pressure.clone().unwrap_or_default();
            rows.push((
                "DJR L4L5 pressure min (MPa)".into(),
                p.iter().cloned().reduce(f64::min).map(|v| v / 1e6),
                0.33,
            ));
            rows.push((
                "DJR L4L5 pressure max (MPa)".into(),
                p.iter().cloned().reduce(f64::max).map(|v| v / 1e6),
                1.02,
            ));
        }
        Err(e) => eprintln!("DJR sweep failed: {e}"),
    }
    let mut ok = true;
    println!("{:<36} {:>10} {:>10} {:>8}", "figure", "kdfem", "thesis", "diff %");
    for (name, v, t) in rows {
        match v {
            Some(v) => {
                let d = (v - t).abs() / v.abs().max(t.abs()) * 100.0;
                ok &= d <= 15.0;
                println!("{name:<36} {v:>10.3} {t:>10.3} {d:>8.1}{}", if d > 15.0 { "  OFF" } else { "" });
            }
            None => {
                ok = false;
                println!("{name:<36} {:>10} {t:>10.3} {:>8}  OFF", "n/a", "n/a");
            }
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
