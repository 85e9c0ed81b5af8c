//! `kdfem pipeline --tissue canal` and the canal deck's solve: three checked decks from the ESN flexion, and
//! a short grade-0 flexion solved by our solver with the CSF prescribed to 1.76 kPa in step 1 and holding its
//! mass afterwards (canal-model §10.5).

use kdfem::commands::canal::{CanalMesh, CanalRun, Grades};
use kdfem::commands::pipeline::{run, PipelineArgs};
use kdfem::commands::TissueName;
use std::path::Path;
use std::process::Command;

#[test]
fn canal_pipeline_without_the_solve_writes_a_checked_deck_per_grade() {
    let dir = tempfile::tempdir().unwrap();
    let canal = CanalRun { grades: Grades::All, mesh: CanalMesh::Coarse, ..CanalRun::default() };
    let args =
        PipelineArgs { tissue: TissueName::Canal, solve: false, canal, ..PipelineArgs::new("flexion", dir.path()) };
    let r = run(&args).unwrap();
    assert_eq!(r.exit, 0, "{}", r.text);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pipeline_report.json")).unwrap()).unwrap();
    let grades = report["canal_grades"].as_array().unwrap();
    assert_eq!(grades.len(), 3);
    let mut previous = -1.0;
    for (g, e) in grades.iter().enumerate() {
        assert_eq!(e["grade"], g);
        assert_eq!(e["check_errors"], 0);
        assert!(Path::new(e["deck"].as_str().unwrap()).exists());
        // Grade 0 stays cold; each further grade narrows more, so it is hotter.
        let t = e["ring_temperature"].as_f64().unwrap();
        assert!(if g == 0 { t == 0.0 } else { t > previous }, "grade {g}: T {t}");
        previous = t;
    }
    assert!(r.text.contains("--no-solve"), "{}", r.text);
}

fn kdfem(args: &[&str], cwd: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_kdfem")).args(args).current_dir(cwd).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn a_short_grade0_flexion_solves_with_the_csf_mass_held() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    kdfem(&["esn", "--from", "0", "--to", "-2", "--step", "2", "-o", "f.txt"], d);
    kdfem(&["translate", "f.txt", "--tissue", "canal", "--grade", "0", "--canal-mesh", "coarse", "-o", "c.inp"], d);
    let out = kdfem(&["check", "c.inp", "--solve", "--vks", "f.txt"], d);
    assert!(out.contains("cavity CSF pressure"), "{out}");
    assert!(!out.contains("nucleus pressure"), "the CSF is not the nucleus: {out}");
    // cavity.csv: step,increment,time,cavity,pressure_mpa,volume_mm3.
    let rows: Vec<(usize, f64, f64)> = std::fs::read_to_string(d.join("c.cavity.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[4].parse().unwrap(), f[5].parse().unwrap())
        })
        .collect();
    let end1 = rows.iter().rposition(|r| r.0 == 1).unwrap();
    assert_eq!(rows[end1].1, 0.00176, "the prescribed CSF pressure at the end of step 1");
    let v1 = rows[end1].2;
    for r in &rows[end1 + 1..] {
        assert!((r.2 - v1).abs() <= 1e-9 * v1, "held mass: {} against {v1} mm³ in step {}", r.2, r.0);
    }
    // canal.csv at the end of step 1 (the CSF alone, §10.5): the dura widens, by at most the free thin tube's
    // hoop strain p·r_i/(t·E) = 0.00176·2.75/(0.5·70) = 1.383e-4 (the fat around it holds it back); the cauda
    // equina (K = 1.0 MPa) narrows under the pressure by about its volumetric strain p/K = 0.176 % over two
    // diameters, a little more as the caps, pushed apart by the CSF, stretch it: less than p/K per diameter.
    let canal = std::fs::read_to_string(d.join("c.canal.csv")).unwrap();
    let last_of_step1: Vec<Vec<&str>> = {
        let rows: Vec<Vec<&str>> = canal.lines().skip(1).map(|l| l.split(',').collect()).collect();
        let n = rows.iter().filter(|r| r[0] == "1").map(|r| r[1]).max_by_key(|i| i.parse::<usize>().unwrap()).unwrap();
        rows.into_iter().filter(|r| r[0] == "1" && r[1] == n).collect()
    };
    assert_eq!(last_of_step1.len(), 4);
    // The section caliper (the deformed surface cut by the level's plane, held with the bones) obeys the same
    // bounds: it measures the same tube between its nodes.
    for r in &last_of_step1 {
        let [ap, lat, cal_ap, cal_lat]: [f64; 4] = [6, 7, 10, 11].map(|k| r[k].parse().unwrap());
        if r[5] == "dura" {
            for x in [ap, lat, cal_ap, cal_lat] {
                assert!((6.5 - 1e-9..=6.5 * (1.0 + 0.00176 * 2.75 / (0.5 * 70.0))).contains(&x), "{r:?}");
            }
        } else {
            for x in [ap, lat, cal_ap, cal_lat] {
                assert!((4.0 * (1.0 - 0.00176)..4.0).contains(&x), "{r:?}");
            }
        }
    }
    // The flexion rows carry the thorax-pelvis angle, reaching −2°.
    let last: Vec<&str> = canal.lines().last().unwrap().split(',').collect();
    assert_eq!(last[0], "3");
    assert!((last[3].parse::<f64>().unwrap() + 2.0).abs() < 1e-6, "{last:?}");
}
