//! `translate --axial force`: the L4L5 axial DOF driven by the MSD output's compression force. The deck's
//! `*CLOAD` equals the input's `L4L5.FE[1]` at every frame, and the reduced solver's L4 reaction along L4's
//! standing axis balances it at every frame; refusals exit before writing anything.

use kdfem::anatomy::Unit;
use nalgebra::Vector3;
use std::path::Path;
use std::process::Command;

fn kdfem(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(cwd).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Data lines of the first card whose keyword line starts with `head` (case as written by kdfem).
fn card_lines<'a>(deck: &'a str, head: &str) -> Vec<&'a str> {
    let mut lines = deck.lines().skip_while(|l| !l.starts_with(head));
    lines.next().expect(head);
    lines.take_while(|l| !l.starts_with('*')).collect()
}

fn numbers(lines: &[&str]) -> Vec<f64> {
    lines.iter().flat_map(|l| l.split(',')).filter_map(|f| f.trim().parse().ok()).collect()
}

#[test]
fn the_solved_axial_force_equals_the_input_force_at_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (code, _, err) = kdfem(&["esn", "--from", "0", "--to", "-12", "--step", "3", "-o", "esn.txt"], d);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) =
        kdfem(&["translate", "esn.txt", "--tissue", "l4l5-disc", "--axial", "force", "-o", "ax.inp"], d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote ax.inp"), "{out}");
    let deck = std::fs::read_to_string(d.join("ax.inp")).unwrap();
    // The input's compression, read from the MSD file (N, Jaradat 2022, eq. 2.4's y component).
    let h = kdfem::msd_io::read_path(&d.join("esn.txt"), kdfem::msd_io::Format::Auto).unwrap();
    let input: Vec<f64> = h.units[&Unit::L4L5].force.as_ref().unwrap().iter().map(|f| f.y).collect();
    assert_eq!(input.len(), 5);
    let amp = numbers(&card_lines(&deck, "*AMPLITUDE, NAME=A_L4L5_COMPRESSION"));
    let (times, force): (Vec<f64>, Vec<f64>) = amp.chunks(2).map(|p| (p[0], p[1])).unzip();
    for (a, b) in force.iter().zip(&input) {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "amplitude {a} N vs input {b} N");
    }
    assert!(!deck.contains("A_L4_U2"), "L4's axial DOF must not also be prescribed");
    // L4's standing axis: the second point of its *TRANSFORM, orthogonalised against the first.
    let tr = numbers(&card_lines(&deck, "*TRANSFORM, NSET=RP_L4"));
    let (a, b) = (Vector3::new(tr[0], tr[1], tr[2]).normalize(), Vector3::new(tr[3], tr[4], tr[5]));
    let axis = (b - a * a.dot(&b)).normalize();
    let rp = card_lines(&deck, "*NSET, NSET=RP_L4")[0].trim().trim_end_matches(',').to_string();

    let (code, out, err) = kdfem(&["check", "ax.inp", "--solve"], d);
    assert_eq!(code, 0, "{out}\n{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("ax.solve.json")).unwrap()).unwrap();
    // The amplitude is piecewise linear between frames: the load at any increment is the frames' interpolation.
    let at = |t: f64| {
        let k = times.windows(2).position(|w| t <= w[1]).unwrap_or(times.len() - 2);
        let s = (t - times[k]) / (times[k + 1] - times[k]);
        force[k] + s * (force[k + 1] - force[k])
    };
    let mut checked = Vec::new();
    for inc in json["increments"].as_array().unwrap().iter().filter(|i| i["step"] == 3) {
        let t = inc["time"].as_f64().unwrap();
        let r = inc["reactions"].as_array().unwrap().iter().find(|r| r["name"] == rp.as_str()).unwrap();
        let f: Vec<f64> = r["force"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let along = Vector3::new(f[0], f[1], f[2]).dot(&axis);
        // The disc holds L4 up against the load that pushes it down its axis.
        let want = at(t);
        assert!((-along - want).abs() <= 0.01 * want, "t {t}: disc force {} N vs input {want} N", -along);
        checked.push(t);
    }
    assert!((checked.last().copied().unwrap_or(0.0) - times[times.len() - 1]).abs() < 1e-9, "ends at the last frame");
    assert!(checked.len() >= times.len() - 1, "{} increments for {} frames", checked.len(), times.len());
}

#[test]
fn axial_force_refuses_a_deck_without_tissue_and_an_input_without_forces() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let sample = fixtures.join("sample_flexion_djr.txt");
    let (code, _, err) = kdfem(&["translate", sample.to_str().unwrap(), "--axial", "force", "-o", "a.inp"], d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--tissue l4l5-disc"), "{err}");
    assert!(!d.join("a.inp").exists());
    let osim = fixtures.join("msd/opensim4.sto");
    let args = ["translate", osim.to_str().unwrap(), "--tissue", "l4l5-disc", "--axial", "force", "-o", "b.inp"];
    let (code, _, err) = kdfem(&args, d);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("L4L5.FE[1]"), "{err}");
    assert!(!d.join("b.inp").exists());
}
