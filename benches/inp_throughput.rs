//! Deck parse / write throughput on a generated 1,000,000-node, 1,000,000-C3D8 deck.
//!
//! The parse runs in a child process (this binary re-run with `KDFEM_BENCH_CHILD=<file>`) so
//! that its peak resident memory (VmHWM) is not inflated by the deck generation.
//! `KDFEM_BENCH_N` overrides the grid edge (default 100 → 100³ nodes and elements);
//! `KDFEM_BENCH_KEEP=<path>` keeps the generated deck there (bench/meshio_compare.py uses it).

#[path = "common/grid.rs"]
mod grid;

use kdfem::inp::{self, Dialect};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn generate(path: &Path, n: usize) -> std::io::Result<()> {
    let f = std::fs::File::create(path)?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
    writeln!(w, "*HEADING\ngenerated {n}^3 C3D8 benchmark deck")?;
    grid::write_c3d8_grid(&mut w, n, true)?;
    w.flush()
}

fn vm_hwm_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn child(path: &Path) -> std::process::ExitCode {
    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0) as f64;
    let before = vm_hwm_kb().unwrap_or(0);
    let t = Instant::now();
    let deck = match inp::parse_file(path) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("parse failed: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    let parse_s = t.elapsed().as_secs_f64();
    let hwm = vm_hwm_kb().unwrap_or(0);
    println!("file size        {:.1} MB", bytes / 1e6);
    println!("parse            {parse_s:.3} s  {:.1} MB/s", bytes / 1e6 / parse_s);
    println!(
        "peak RSS (parse) {:.1} MB = {:.2} x file size (process baseline {:.1} MB)",
        hwm as f64 / 1024.0,
        hwm as f64 * 1024.0 / bytes,
        before as f64 / 1024.0
    );
    for dialect in [Dialect::Abaqus, Dialect::Calculix] {
        let t = Instant::now();
        match inp::write(&deck, dialect) {
            Ok(s) => {
                let w = t.elapsed().as_secs_f64();
                println!(
                    "write {dialect:<8?}   {w:.3} s  {:.1} MB/s ({:.1} MB)",
                    s.len() as f64 / 1e6 / w,
                    s.len() as f64 / 1e6
                );
            }
            Err(e) => {
                eprintln!("write failed: {e}");
                return std::process::ExitCode::FAILURE;
            }
        }
    }
    let t = Instant::now();
    let mut sink = std::io::sink();
    if let Err(e) = inp::write_to(&mut sink, &deck, Dialect::Abaqus) {
        eprintln!("write_to failed: {e}");
        return std::process::ExitCode::FAILURE;
    }
    let w = t.elapsed().as_secs_f64();
    println!("write_to (sink)  {w:.3} s  {:.1} MB/s", bytes / 1e6 / w);
    std::process::ExitCode::SUCCESS
}

fn main() -> std::process::ExitCode {
    if let Some(p) = std::env::var_os("KDFEM_BENCH_CHILD") {
        return child(Path::new(&p));
    }
    // `cargo bench` passes `--bench`; other arguments (filters) are ignored.
    let n: usize = std::env::var("KDFEM_BENCH_N").ok().and_then(|s| s.parse().ok()).unwrap_or(100);
    let dir = match tempfile::tempdir() {
        Ok(d) => d,
        Err(e) => {
            eprintln!("tempdir: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    let path: PathBuf =
        std::env::var_os("KDFEM_BENCH_KEEP").map(PathBuf::from).unwrap_or_else(|| dir.path().join("bench.inp"));
    let t = Instant::now();
    if let Err(e) = generate(&path, n) {
        eprintln!("generate {}: {e}", path.display());
        return std::process::ExitCode::FAILURE;
    }
    println!(
        "generated {} nodes, {} C3D8 in {:.2} s: {}",
        n * n * n,
        n * n * n,
        t.elapsed().as_secs_f64(),
        path.display()
    );
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("current_exe: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    match std::process::Command::new(exe).env("KDFEM_BENCH_CHILD", &path).status() {
        Ok(s) if s.success() => std::process::ExitCode::SUCCESS,
        Ok(_) => std::process::ExitCode::FAILURE,
        Err(e) => {
            eprintln!("spawn: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
