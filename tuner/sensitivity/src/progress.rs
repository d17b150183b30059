//! Watching long evaluations: the library says how far it is, a front end draws it.

/// Receives the progress of an evaluation (a progress bar, a log). Calls come from any
/// thread; rows complete in any order.
pub trait Progress: Sync {
    /// Evaluation starts: `rows` rows in all, `done` of them already evaluated (a resumed
    /// shard).
    fn start(&self, rows: usize, done: usize) {
        let _ = (rows, done);
    }

    /// One more row is evaluated.
    fn row_done(&self) {}

    /// Evaluation ended, completed or not.
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}
