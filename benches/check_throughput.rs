//! `kdfem check` throughput on a generated 1,000,000-element C3D8 deck (100³ hexahedra on a
//! 101³ node grid, one material, one section, a clamped bottom): parse + every rule.
//! `KDFEM_BENCH_N` overrides the grid edge (default 100). Target: ≤ 3 s for the check.

#[path = "common/grid.rs"]
mod grid;

use kdfem::check::{check_deck, Options};
use kdfem::inp;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

fn generate(path: &Path, n: usize) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(path)?);
    writeln!(w, "*HEADING\ngenerated {n}^3 C3D8 check benchmark")?;
    grid::write_c3d8_grid(&mut w, n, false)?;
    writeln!(w, "*MATERIAL, NAME=BONE\n*ELASTIC\n350., 0.25\n*SOLID SECTION, ELSET=EALL, MATERIAL=BONE")?;
    writeln!(w, "*STEP\n*STATIC\n1., 1.\n*BOUNDARY\nBOTTOM, 1, 3\n*NODE PRINT, NSET=BOTTOM\nU\n*END STEP")?;
    w.flush()
}

fn main() {
    let n: usize = std::env::var("KDFEM_BENCH_N").ok().and_then(|v| v.parse().ok()).unwrap_or(100);
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("check_bench.inp");
    generate(&path, n).expect("generate");
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let t0 = Instant::now();
    let deck = inp::parse_file(&path).expect("parse");
    let t1 = Instant::now();
    // inp::resolve alone, to show how much of the rules' time is the model build.
    let model = inp::resolve(&deck).expect("resolve");
    let tr = t1.elapsed().as_secs_f64();
    drop(model);
    let t1 = Instant::now();
    let r = check_deck(&deck, &Options::default());
    let t2 = Instant::now();
    let s = r.summary.as_ref().expect("summary");
    println!(
        "check_throughput: {} elements, {} nodes, {:.1} MB: parse {:.3} s, check {:.3} s (of which inp::resolve alone takes {tr:.3} s), total {:.3} s ({} findings: {:?})",
        s.element_total(),
        s.nodes,
        bytes as f64 / 1e6,
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        (t2 - t0).as_secs_f64(),
        r.diagnostics.len(),
        r.codes()
    );
}
