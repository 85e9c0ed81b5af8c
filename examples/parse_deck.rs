//! Parse a deck and print how long it took (used by bench/meshio_compare.py).
//!
//! Usage: `parse_deck FILE [--lenient] [--resolve] [--write abaqus|calculix OUT]`.

use kdfem::inp::{self, Dialect, ParseOptions};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first().map(PathBuf::from) else {
        eprintln!("usage: parse_deck FILE [--lenient] [--resolve] [--write abaqus|calculix OUT]");
        return std::process::ExitCode::from(2);
    };
    let opts = ParseOptions { missing_includes_ok: args.iter().any(|a| a == "--lenient"), ..ParseOptions::default() };
    let t = Instant::now();
    let deck = match inp::parse_file_with(&file, &opts) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    let secs = t.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    println!("parse_seconds {secs:.6}");
    println!("parse_mb_per_s {:.1}", bytes as f64 / 1e6 / secs);
    println!("cards {}", deck.cards.len());
    println!("files {}", deck.files.len());
    if args.iter().any(|a| a == "--resolve") {
        let t = Instant::now();
        match inp::resolve(&deck) {
            Ok(m) => {
                println!("resolve_seconds {:.6}", t.elapsed().as_secs_f64());
                println!("nodes {}", m.nodes().len());
                println!("elements {}", m.elements().len());
                println!("nsets {}", m.nsets.len());
                println!("elsets {}", m.elsets.len());
                println!("surfaces {}", m.surfaces.len());
                println!("materials {}", m.materials.len());
                println!("sections {}", m.sections.len());
                println!("steps {}", m.steps.len());
            }
            Err(e) => {
                eprintln!("resolve error: {e}");
                return std::process::ExitCode::FAILURE;
            }
        }
    }
    if let Some(i) = args.iter().position(|a| a == "--write") {
        let dialect: Dialect = args.get(i + 1).and_then(|d| d.parse().ok()).unwrap_or_default();
        let t = Instant::now();
        match inp::write(&deck, dialect) {
            Ok(s) => {
                let secs = t.elapsed().as_secs_f64();
                println!("write_seconds {secs:.6}");
                println!("write_mb_per_s {:.1}", s.len() as f64 / 1e6 / secs);
                if let Some(out) = args.get(i + 2) {
                    if let Err(e) = std::fs::write(out, s) {
                        eprintln!("error: {out}: {e}");
                        return std::process::ExitCode::FAILURE;
                    }
                }
            }
            Err(e) => {
                eprintln!("write error: {e}");
                return std::process::ExitCode::FAILURE;
            }
        }
    }
    std::process::ExitCode::SUCCESS
}
