//! The 56-frame flexion sweep +25° → −30° (1° steps), 210 fascicles, one core: time per frame and iterations.
use kdfem::anatomy::subject::Subject;
use kdfem::msd::{solve, Activity, Criterion, Model, SolveOptions};
use std::time::Instant;

fn main() {
    kdfem::init_logging();
    let s = Subject::default_subject();
    // The full sweep with both models; the ESN also over 0° → −30° (the pipeline's range).
    let full = Activity::flexion(25.0, -30.0, 1.0);
    let part = Activity::flexion(0.0, -30.0, 1.0);
    for (model, act) in [(Model::Djr, &full), (Model::Esn, &full), (Model::Esn, &part)] {
        let t = Instant::now();
        match solve(&s, act, model, Criterion::Cubic, &SolveOptions::default()) {
            Ok(r) => {
                let dt = t.elapsed().as_secs_f64();
                let n = r.report.frames.len();
                let it: usize = r.report.frames.iter().map(|f| f.iterations).sum();
                let ip: u32 = r.report.frames.iter().map(|f| f.ip_iterations).sum();
                let worst = r.report.frames.iter().map(|f| f.residual).fold(0.0, f64::max);
                let max_it = r.report.frames.iter().map(|f| f.iterations).max().unwrap_or(0);
                let kinked = r.report.frames.iter().filter(|f| !f.at_kink.is_empty()).count();
                println!(
                    "{model:?} {}: {n} frames in {dt:.3} s ({:.1} ms/frame), {it} Newton iterations ({:.1}/frame, \
                     at most {max_it}), {ip} recruitment iterations (dual Newton; interior point only on fallback), \
                     largest residual {worst:.1e}, {kinked} frames with a disc held at the kink",
                    act.name,
                    dt / n as f64 * 1e3,
                    it as f64 / n as f64
                );
            }
            Err(e) => println!("{model:?}: failed after {:.3} s: {e}", t.elapsed().as_secs_f64()),
        }
    }
}
