//! A local study end to end: workers, a failing case that stops nothing, resuming, and collect against `kdfem esn`.

use super::{cell, kdfem, read_csv, results_equal_single_esn_runs, STUDY};
use std::collections::BTreeMap;
use std::path::Path;

/// case → (status, runs) from the manifest.
fn manifest(dir: &Path) -> BTreeMap<String, (String, u32)> {
    let (head, rows) = read_csv(&dir.join("manifest.csv"));
    assert_eq!(&head[..4], ["case", "status", "seconds", "error"]);
    assert_eq!(&head[4..11], ["subject", "activity", "model", "criterion", "tissue", "grade", "refine"]);
    rows.iter()
        .map(|r| {
            (
                cell(&head, r, "case").to_string(),
                (cell(&head, r, "status").to_string(), cell(&head, r, "runs").parse().unwrap()),
            )
        })
        .collect()
}

#[test]
fn a_local_study_runs_resumes_and_collects_what_single_esn_runs_give() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // The injected failure: a case whose subject file is not JSON.
    std::fs::write(d.join("bad_subject.json"), "{ not json").unwrap();
    let study = format!("{STUDY}\n[[case]]\nsubject = \"bad_subject.json\"\nactivity = \"flexion\"\n");
    std::fs::write(d.join("study.toml"), study).unwrap();
    let t = std::time::Instant::now();
    let (code, out, err) = kdfem(&["sweep", "study.toml", "-o", "out", "--jobs", "2"], d);
    eprintln!("first run: {:.2} s", t.elapsed().as_secs_f64());
    assert_eq!(code, 3, "a failed case is exit 3:\n{out}\n{err}");
    let m = manifest(&d.join("out"));
    assert_eq!(m.len(), 5);
    let failed: Vec<&String> = m.iter().filter(|(_, s)| s.0 == "failed").map(|(id, _)| id).collect();
    assert_eq!(failed.len(), 1, "{m:?}");
    assert_eq!(m.values().filter(|s| s.0 == "done").count(), 4, "the failure stopped nothing: {m:?}");
    assert!(out.contains(failed[0].as_str()) && out.contains("bad_subject.json"), "the failed case is listed:\n{out}");
    let (head, rows) = read_csv(&d.join("out/manifest.csv"));
    let bad = rows.iter().find(|r| cell(&head, r, "case") == failed[0]).unwrap();
    assert!(cell(&head, bad, "error").contains("bad_subject.json:1:"), "{}", cell(&head, bad, "error"));
    results_equal_single_esn_runs(&d.join("out"), d);
    assert!(d.join("out/l4l5_pressure.svg").is_file());

    // Delete one case's output: the second run re-runs only it (and the failed one).
    let again = m.iter().find(|(_, s)| s.0 == "done").map(|(id, _)| id.clone()).unwrap();
    std::fs::remove_file(d.join("out/cases").join(&again).join("msd.txt")).unwrap();
    let (code, out, _) = kdfem(&["sweep", "study.toml", "-o", "out", "--jobs", "2"], d);
    assert_eq!(code, 3);
    assert!(out.contains("3 case(s) already done with the same inputs, skipped"), "{out}");
    let m2 = manifest(&d.join("out"));
    for (id, (status, runs)) in &m2 {
        let want = if *id == again || *id == *failed[0] { 2 } else { 1 };
        assert_eq!(*runs, want, "case {id} ({status}) ran {runs} times");
    }
    assert_eq!(m2[&again].0, "done");

    // Mend the subject: its fingerprint changes, so the failed case runs again and the study is done.
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/subject/default_subject.json"),
        d.join("bad_subject.json"),
    )
    .unwrap();
    let (code, out, err) = kdfem(&["sweep", "study.toml", "-o", "out", "--jobs", "1"], d);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(manifest(&d.join("out")).values().all(|s| s.0 == "done"));
    // A third run has nothing to do.
    let (code, out, _) = kdfem(&["sweep", "study.toml", "-o", "out"], d);
    assert_eq!(code, 0);
    assert!(out.contains("5 case(s) already done"), "{out}");
}

/// FNV-1a 64 as its specification gives it (offset basis 14695981039346656037, prime 1099511628211).
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(14_695_981_039_346_656_037u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(1_099_511_628_211))
}

#[test]
fn a_case_id_is_fnv1a_of_the_documented_canonical_text() {
    // Published FNV-1a 64 test vectors.
    assert_eq!(kdfem::sweep::study::fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(kdfem::sweep::study::fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    let text = "kdfem-sweep-case-v1\nsubject=\nactivity=chest\nmodel=esn\ncriterion=quadratic\ntissue=none\ngrade=\nrefine=2\n";
    let study = kdfem::sweep::study::parse(STUDY, Path::new("s.toml")).unwrap();
    let c = study.cases.iter().find(|c| c.activity == "chest" && c.criterion == "quadratic").unwrap();
    assert_eq!(c.canonical(), text);
    assert_eq!(c.id(), format!("{:016x}", fnv(text.as_bytes())));
    // The id does not depend on the order of the axes in the file, nor on the run options.
    let reordered = "[axes]\ncriterion = [\"quadratic\"]\nactivity = [\"chest\"]\n[run]\nsolve = \"kdfem\"\n";
    let s2 = kdfem::sweep::study::parse(reordered, Path::new("t.toml")).unwrap();
    assert_eq!(s2.cases[0].id(), c.id());
}
