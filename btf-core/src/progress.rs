//! Progress and cancellation, reported by long-running library code to its caller.
//!
//! Libraries never draw progress bars; they call a [`Progress`] the caller passes in
//! (the CLI implements it with indicatif bars on stderr). `advance` returning
//! [`Flow::Stop`] asks the work to stop at the next safe point (after a checkpoint).

/// Whether long-running work should go on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use]
pub enum Flow {
    /// Keep going.
    Continue,
    /// Stop at the next safe point.
    Stop,
}

/// Receives progress events. Implementations must be cheap and thread-safe: `advance` may
/// be called from rayon workers.
pub trait Progress: Send + Sync {
    /// A task with `total` units of work starts (`total` 0 when unknown).
    fn begin(&self, task: &str, total: u64);
    /// `units` more are done; the answer says whether to go on.
    fn advance(&self, units: u64) -> Flow;
    /// The current task is finished.
    fn finish(&self);
}

/// A [`Progress`] that reports nothing and never stops.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn begin(&self, _task: &str, _total: u64) {}
    fn advance(&self, _units: u64) -> Flow {
        Flow::Continue
    }
    fn finish(&self) {}
}
