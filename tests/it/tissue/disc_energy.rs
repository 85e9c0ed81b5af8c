//! The annulus UANISOHYPER_INV: the Fortran compiles (gfortran -c), and a driver built here evaluates
//! energy and invariant derivatives that match the Rust `af_energy`; the derivatives of both match
//! central finite differences of the energy. Skips without gfortran unless CI=true.

use kdfem::tissue::disc::energy::{af_energy, packed, AfParams, I4_11, I4_22, N_INV};
use kdfem::tissue::disc::fortran::uanisohyper_source;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// Invariant sets [Ī1, Ī2, J, Ī4(11), Ī5(11), Ī4(12), Ī5(12), Ī4(22), Ī5(22)]: reference, both fibres
/// in tension, one compressed, and a large matrix strain.
const SETS: [[f64; N_INV]; 5] = [
    [3.0, 3.0, 1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0],
    [3.05, 3.04, 1.0, 1.06, 1.1, 0.55, 0.6, 1.03, 1.05],
    [3.2, 3.1, 1.0, 0.95, 0.9, 0.4, 0.5, 1.12, 1.2],
    [4.1, 3.9, 1.0, 1.15, 1.3, 0.6, 0.7, 0.97, 0.95],
    [3.01, 3.0, 1.02, 1.001, 1.0, 0.5, 0.5, 1.002, 1.0],
];

fn gfortran() -> Option<&'static str> {
    match Command::new("gfortran").arg("--version").output() {
        Ok(o) if o.status.success() => Some("gfortran"),
        _ if std::env::var("CI").as_deref() == Ok("true") => {
            panic!("gfortran is required in CI (apt-get install gfortran)")
        }
        _ => {
            eprintln!("skipping: gfortran not found");
            None
        }
    }
}

fn compile(dir: &Path, p: &AfParams) -> std::path::PathBuf {
    std::fs::write(dir.join("uanisohyper_inv.f"), uanisohyper_source(p)).unwrap();
    // ABAQUS supplies aba_param.inc; its double-precision content is the standard one.
    std::fs::write(dir.join("aba_param.inc"), "      implicit real*8(a-h,o-z)\n      parameter (nprecd=2)\n").unwrap();
    let driver = Path::new(env!("CARGO_MANIFEST_DIR")).join("templates/uanisohyper_test_driver.f");
    let c = Command::new("gfortran").current_dir(dir).args(["-c", "-Wall", "uanisohyper_inv.f"]).output().unwrap();
    assert!(c.status.success(), "gfortran -c failed:\n{}", String::from_utf8_lossy(&c.stderr));
    let exe = dir.join("driver");
    let l = Command::new("gfortran")
        .current_dir(dir)
        .arg("-o")
        .arg(&exe)
        .arg(&driver)
        .arg("uanisohyper_inv.o")
        .output()
        .unwrap();
    assert!(l.status.success(), "linking the driver failed:\n{}", String::from_utf8_lossy(&l.stderr));
    exe
}

/// Run the driver on `sets`; per set (U, UI1[9], UI2[45]).
fn evaluate(exe: &Path, sets: &[[f64; N_INV]]) -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    let mut child = Command::new(exe).stdin(Stdio::piped()).stdout(Stdio::piped()).spawn().unwrap();
    let mut input = String::new();
    for s in sets {
        input += &s.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(" ");
        input += "\n";
    }
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let vals: Vec<f64> = String::from_utf8_lossy(&out.stdout).split_whitespace().map(|t| t.parse().unwrap()).collect();
    assert_eq!(vals.len(), sets.len() * 55);
    vals.chunks(55).map(|c| (c[0], c[1..10].to_vec(), c[10..55].to_vec())).collect()
}

/// Away from the tension-only kink at Ī4 = 1, where one-sided differences are meaningless.
fn smooth(s: &[f64; N_INV]) -> bool {
    [I4_11, I4_22].iter().all(|&i| (s[i] - 1.0).abs() > 1e-4)
}

fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= abs + rel * a.abs().max(b.abs())
}

#[test]
fn fortran_matches_rust_energy_and_derivatives() {
    if gfortran().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // The deck's constants, and a compressible variant so the J terms are exercised.
    for p in [AfParams::default(), AfParams { d1: 0.05, ..AfParams::default() }] {
        let exe = compile(dir.path(), &p);
        let f = evaluate(&exe, &SETS);
        for (s, (u, ui1, ui2)) in SETS.iter().zip(&f) {
            let r = af_energy(s, &p);
            assert!(close(*u, r.u, 1e-14, 1e-300), "U at {s:?}: fortran {u} rust {}", r.u);
            for (i, (f, r)) in ui1.iter().zip(&r.ui1).enumerate() {
                assert!(close(*f, *r, 1e-14, 1e-300), "UI1({}) at {s:?}", i + 1);
            }
            for (k, (f, r)) in ui2.iter().zip(&r.ui2).enumerate() {
                assert!(close(*f, *r, 1e-14, 1e-300), "UI2({}) at {s:?}", k + 1);
            }
        }
        // Central differences of the Fortran energy give its own first derivatives.
        let h = 1e-6;
        for s in SETS.iter().filter(|s| smooth(s)) {
            let mut batch = Vec::new();
            for i in 0..N_INV {
                let (mut a, mut b) = (*s, *s);
                a[i] += h;
                b[i] -= h;
                batch.push(a);
                batch.push(b);
            }
            let fd = evaluate(&exe, &batch);
            let base = af_energy(s, &p);
            for i in 0..N_INV {
                let d = (fd[2 * i].0 - fd[2 * i + 1].0) / (2.0 * h);
                assert!(close(d, base.ui1[i], 1e-6, 1e-9), "dU/dI{} at {s:?}: fd {d} vs {}", i + 1, base.ui1[i]);
            }
        }
    }
}

#[test]
fn rust_derivatives_match_finite_differences() {
    let p = AfParams { d1: 0.05, ..AfParams::default() };
    let h = 1e-6;
    for s in SETS.iter().filter(|s| smooth(s)) {
        let e = af_energy(s, &p);
        for i in 0..N_INV {
            let (mut a, mut b) = (*s, *s);
            a[i] += h;
            b[i] -= h;
            let (ea, eb) = (af_energy(&a, &p), af_energy(&b, &p));
            let d1 = (ea.u - eb.u) / (2.0 * h);
            assert!(close(d1, e.ui1[i], 1e-6, 1e-9), "dU/dI{} at {s:?}: {d1} vs {}", i + 1, e.ui1[i]);
            for j in 0..N_INV {
                let d2 = (ea.ui1[j] - eb.ui1[j]) / (2.0 * h);
                let k = packed(i, j);
                assert!(close(d2, e.ui2[k], 1e-5, 1e-7), "d2U/dI{}dI{} at {s:?}: {d2} vs {}", i + 1, j + 1, e.ui2[k]);
            }
        }
    }
}

#[test]
fn fibre_term_matches_the_dissertation_closed_form() {
    // W_f = a3/b3 (exp(b3 (I4−1)²) + exp(b3 (I6−1)²) − 2), I4 = aInv(4), I6 = aInv(8), by hand:
    let (a3, b3) = (0.03, 120.0);
    let (i4, i6) = (1.06, 1.03);
    let mut inv = [3.0, 3.0, 1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0];
    inv[I4_11] = i4;
    inv[I4_22] = i6;
    let w = a3 / b3 * ((b3 * 0.06f64 * 0.06).exp() + (b3 * 0.03f64 * 0.03).exp() - 2.0);
    let e = af_energy(&inv, &AfParams::default());
    assert!((e.u - w).abs() < 1e-15, "{} vs {w}", e.u);
    // Yeoh: C10 x + C20 x² + C30 x³ at Ī1 = 3.5 by hand: 0.0073 − 0.004725 + 0.005125 = 0.0077.
    let e = af_energy(&[3.5, 3.0, 1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0], &AfParams::default());
    assert!((e.u - 0.0077).abs() < 1e-15, "{}", e.u);
}
