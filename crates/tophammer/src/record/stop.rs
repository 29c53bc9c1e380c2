//! A flag that asks a run loop to stop between steps.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A shared stop request, polled by a run loop between steps.
///
/// Clones share one flag, so a signal handler can hold one clone and the run loop another. The
/// CLI installs a Ctrl-C handler with the `ctrlc` crate:
///
/// ```text
/// let stop = StopFlag::new();
/// let handler = stop.clone();
/// ctrlc::set_handler(move || handler.request_stop())?;
/// // run loop: if stop.is_stop_requested() { finish(RunStatus::Partial { reason }) }
/// ```
///
/// The run then ends as `RunStatus::Partial` with everything recorded so far written.
#[derive(Debug, Clone, Default)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    /// A flag not yet raised.
    pub fn new() -> Self {
        Self::default()
    }

    /// Raises the flag (safe from a signal-handling thread).
    pub fn request_stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// True once any clone has called [`StopFlag::request_stop`].
    #[inline]
    pub fn is_stop_requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Lowers the flag (to reuse it for another run).
    pub fn reset(&self) {
        self.0.store(false, Ordering::SeqCst);
    }
}
