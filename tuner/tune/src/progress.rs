//! A progress bar on standard error for a running search: evaluations done of the budget,
//! the best cost so far, elapsed time and an estimate of the rest.

use indicatif::{ProgressBar, ProgressStyle};

use crate::error::TuneError;
use crate::observe::{Observation, Observe};

/// The progress bar.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar for a budget of `total` evaluations, `done` of them already made.
    pub fn new(total: u64, done: u64) -> Progress {
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template(
                "tuning [{elapsed_precise}] {bar:30} {pos}/{len} evaluations, {msg} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_position(done);
        Progress { bar }
    }
}

impl Observe for Progress {
    fn observe(&mut self, batch: &[Observation<'_>], best: f64) -> Result<(), TuneError> {
        if let Some(last) = batch.last() {
            self.bar.set_position(last.index + 1);
        }
        self.bar.set_message(format!("best {best:.6}"));
        Ok(())
    }

    fn finish(&mut self) {
        self.bar.finish_and_clear();
    }
}
