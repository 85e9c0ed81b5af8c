//! A terminal progress bar for solves (indicatif), drawn only when stderr is a terminal.

use crate::fe::error::FeError;
use crate::fe::model::FeModel;
use crate::fe::results::Solution;
use crate::fe::solver::{solve_partial, Progress, SolverOptions};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once a caller draws its own bar over many solves (`kdfem sweep`): concurrent solve bars would tear it.
static SILENT: AtomicBool = AtomicBool::new(false);

/// Keep every later [`SolveBar`] silent in this process.
pub fn silence_solve_bars() {
    SILENT.store(true, Ordering::Relaxed);
}

/// Progress over the total analysis time; every method is a no-op when stderr is not a terminal.
pub struct SolveBar {
    bar: Option<indicatif::ProgressBar>,
}

/// Bar resolution (ticks over the whole analysis).
const TICKS: u64 = 1000;

impl SolveBar {
    /// A bar on stderr if it is a terminal, else a silent one.
    pub fn new() -> Self {
        if SILENT.load(Ordering::Relaxed) || !std::io::stderr().is_terminal() {
            return SolveBar { bar: None };
        }
        let bar = indicatif::ProgressBar::new(TICKS);
        let style = indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {percent:>3}% {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        SolveBar { bar: Some(bar) }
    }

    /// Show one solver report.
    pub fn update(&self, p: &Progress) {
        if let Some(bar) = &self.bar {
            let frac = if p.total_duration > 0.0 { (p.total_time / p.total_duration).clamp(0.0, 1.0) } else { 1.0 };
            bar.set_position((frac * TICKS as f64).round() as u64);
            let what = if p.cutback { "cutback" } else { "it" };
            bar.set_message(format!(
                "step {}/{} {} · increment {} · t = {:.4}/{} · {} {what}",
                p.step, p.steps, p.step_name, p.increment, p.time, p.duration, p.iterations
            ));
        }
    }

    /// Remove the bar from the terminal.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Default for SolveBar {
    fn default() -> Self {
        Self::new()
    }
}

/// [`crate::fe::solve`] with a [`SolveBar`] on terminals.
pub fn solve_with_bar(model: &FeModel, opts: &SolverOptions) -> Result<Solution, FeError> {
    match solve_partial_with_bar(model, opts) {
        (sol, None) => Ok(sol),
        (_, Some(e)) => Err(e),
    }
}

/// [`solve_with_bar`] that keeps the increments that converged before a failure (`fe::solve_partial`).
pub fn solve_partial_with_bar(model: &FeModel, opts: &SolverOptions) -> (Solution, Option<FeError>) {
    let bar = SolveBar::new();
    let out = solve_partial(model, opts, &mut |p| bar.update(p));
    bar.finish();
    out
}
