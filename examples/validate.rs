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
    ok &= pipeline_table();
    ok &= single_dof_table();
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// The single-DOF harness of the FE disc (refine 2, the pipeline's abaqus mesh) at the ESN standing nucleus
/// pressure; false when the axial stiffness is outside the in vitro 1-3 kN/mm (Gardner-Morse & Stokes 2004)
/// or a case does not solve.
fn single_dof_table() -> bool {
    use kdfem::commands::harness::{default_cases, run_case, table};
    let p0 = match kdfem::commands::pipeline::pipeline_history(&Subject::default_subject(), "standing") {
        Ok(h) => kdfem::tissue::disc::standing_pressure(&h).0,
        Err(e) => {
            eprintln!("ESN standing failed: {e}");
            return false;
        }
    };
    let mut results = Vec::new();
    let mut ok = true;
    for c in default_cases() {
        match run_case(&c, 2, p0) {
            Ok(r) => results.push(r),
            Err(e) => {
                eprintln!("single-DOF case {} {:+}: {e}", c.name, c.value);
                ok = false;
            }
        }
    }
    println!("\nSingle-DOF harness, L4L5 FE disc at refine 2 from standing, nucleus p0 = {p0:.3} MPa (ESN standing):");
    print!("{}", table(&results));
    for r in results.iter().filter(|r| r.dof == 1) {
        let k = r.fe_stiffness() / 1000.0;
        let inside = (1.0..=3.0).contains(&k);
        ok &= inside;
        println!(
            "axial stiffness at {:+} mm: {k:.2} kN/mm (in vitro 1-3 kN/mm, Gardner-Morse & Stokes 2004){}",
            r.value,
            if inside { "" } else { "  OFF" }
        );
    }
    ok
}

/// The default pipeline's figures (`kdfem pipeline`: ESN flexion, FE solve of the abaqus deck) beside the
/// dissertation's and Wilke's in vivo values, ±15 % as above; false when one is off or the pipeline fails.
fn pipeline_table() -> bool {
    let dir = std::env::temp_dir().join(format!("kdfem-validate-{}", std::process::id()));
    let args = kdfem::commands::pipeline::PipelineArgs::new("flexion", &dir);
    let report = kdfem::commands::pipeline::run(&args)
        .ok()
        .and_then(|r| (r.exit == 0).then(|| std::fs::read_to_string(dir.join("pipeline_report.json")).ok()).flatten());
    let _ = std::fs::remove_dir_all(&dir);
    let Some(json) = report.and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok()) else {
        eprintln!("the default pipeline did not run");
        return false;
    };
    println!("\nDefault pipeline (ESN flexion 0° → −30°, FE solve of the abaqus deck):");
    let mut ok = true;
    for c in json["comparisons"].as_array().into_iter().flatten() {
        let (Some(v), Some(t)) = (c["value"].as_f64(), c["target"].as_f64()) else { continue };
        let d = (v - t).abs() / v.abs().max(t.abs()) * 100.0;
        ok &= d <= 15.0;
        let name = c["figure"].as_str().unwrap_or("");
        let src = c["source"].as_str().unwrap_or("");
        println!("{name:<36} {v:>10.3} {t:>10.3} {d:>8.1}{}  {src}", if d > 15.0 { "  OFF" } else { "    " });
    }
    ok
}
