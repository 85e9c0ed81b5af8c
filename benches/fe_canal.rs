//! The canal model's solve per stenosis grade: the whole-lumbar canal deck (abaqus dialect, as `kdfem pipeline
//! --tissue canal` writes it) on the default subject's DJR flexion, each grade's ring temperature found as the
//! pipeline finds it, then the deck's three steps solved by our FE solver. Each grade runs in its own process, so
//! its peak resident memory (VmHWM) is its own; the wall times of the grades add up to the all-grades figure.
//!
//! `cargo bench --bench fe_canal`. Env: FE_CANAL_MESH=coarse|default|fine (coarse), FE_CANAL_GRADES="0,1,2",
//! FE_CANAL_FRAMES=30 (flexion frames of 1°, 0° → −FRAMES°), FE_CANAL_CALIBRATION=ring|model (ring, as the
//! pipeline). Reported per grade: the temperature and the time to find it, the solve's time, increments and
//! Newton iterations, the peak RSS; then the sum over the grades. docs/dev/benchmarking.md "Canal benchmark".

use kdfem::anatomy::sn_djr::djr_flexion_history;
use kdfem::commands::canal::{grade_options, Calibration, CanalMesh, Grades};
use kdfem::fe::{solve, SolverOptions};
use kdfem::fe_adapter::{model_and_resolved, DeckOptions};
use kdfem::kinematics::VksHistory;
use kdfem::translate::canal::CanalOptions;
use kdfem::translate::{translate_with_tissue, Tissue, TranslateOptions};
use std::process::ExitCode;
use std::time::Instant;

fn vm_hwm_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn env_or(name: &str, default: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| default.to_string())
}

fn mesh() -> Result<CanalMesh, String> {
    match env_or("FE_CANAL_MESH", "coarse").as_str() {
        "coarse" => Ok(CanalMesh::Coarse),
        "default" => Ok(CanalMesh::Default),
        "fine" => Ok(CanalMesh::Fine),
        other => Err(format!("FE_CANAL_MESH={other}: expected coarse, default or fine")),
    }
}

fn history() -> Result<VksHistory, String> {
    let frames: f64 = env_or("FE_CANAL_FRAMES", "30").parse().map_err(|e| format!("FE_CANAL_FRAMES: {e}"))?;
    Ok(djr_flexion_history(0.0, -frames.max(1.0), 1.0))
}

/// One grade, in this process: calibrate, build, solve; prints one line.
fn child(grade: u8) -> Result<(), String> {
    let h = history()?;
    let calibration = match env_or("FE_CANAL_CALIBRATION", "ring").as_str() {
        "model" => Calibration::Model,
        _ => Calibration::Ring,
    };
    let opts = TranslateOptions::default();
    let build = |o: &CanalOptions| translate_with_tissue(&h, &opts, &Tissue::Canal(*o)).map(|d| d.0);
    let t = Instant::now();
    let grades =
        grade_options(Grades::One(grade), mesh()?.options(), None, calibration, &build).map_err(|e| e.to_string())?;
    let o = grades[0];
    let calibrate = t.elapsed().as_secs_f64();
    let deck = build(&o).map_err(|e| e.to_string())?;
    let (model, _) = model_and_resolved(&deck, &DeckOptions::default()).map_err(|e| e.to_string())?;
    let t = Instant::now();
    let sol = solve(&model, &SolverOptions::default()).map_err(|e| e.to_string())?;
    let secs = t.elapsed().as_secs_f64();
    let iterations: usize = sol.increments.iter().map(|r| r.iterations).sum();
    println!(
        "grade {grade}: T = {:.5} found in {calibrate:.1} s; solve {secs:.1} s, {} nodes, {} increments, {iterations} \
         iterations; peak RSS {:.0} MB",
        o.temperature,
        model.mesh_nodes(),
        sol.increments.len(),
        vm_hwm_kb().unwrap_or(0) as f64 / 1024.0
    );
    println!("CANAL_BENCH {grade} {} {secs}", calibrate);
    Ok(())
}

fn main() -> ExitCode {
    if let Ok(g) = std::env::var("FE_CANAL_CHILD") {
        let result = g.parse::<u8>().map_err(|e| format!("FE_CANAL_CHILD: {e}")).and_then(child);
        return match result {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("fe_canal: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let Ok(exe) = std::env::current_exe() else {
        eprintln!("fe_canal: cannot find its own executable");
        return ExitCode::FAILURE;
    };
    let grades = env_or("FE_CANAL_GRADES", "0,1,2");
    println!(
        "canal solve per grade: mesh {}, {} flexion frames, calibration {}",
        env_or("FE_CANAL_MESH", "coarse"),
        env_or("FE_CANAL_FRAMES", "30"),
        env_or("FE_CANAL_CALIBRATION", "ring")
    );
    let (mut total, mut failed) = (0.0, false);
    for g in grades.split(',').map(str::trim).filter(|g| !g.is_empty()) {
        let out = std::process::Command::new(&exe).env("FE_CANAL_CHILD", g).output();
        match out {
            Ok(o) => {
                let text = String::from_utf8_lossy(&o.stdout);
                for line in text.lines() {
                    match line.strip_prefix("CANAL_BENCH ") {
                        Some(rest) => {
                            let v: Vec<f64> = rest.split(' ').filter_map(|x| x.parse().ok()).collect();
                            total += v.iter().skip(1).sum::<f64>();
                        }
                        None => println!("  {line}"),
                    }
                }
                if !o.status.success() {
                    failed = true;
                    eprint!("{}", String::from_utf8_lossy(&o.stderr));
                }
            }
            Err(e) => {
                eprintln!("fe_canal: grade {g}: {e}");
                failed = true;
            }
        }
    }
    println!("all grades: {total:.1} s (temperatures and solves)");
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
