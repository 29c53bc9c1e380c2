//! Interrupts (SIGINT = Ctrl-C, SIGTERM, SIGHUP): what the command line does with them.
//!
//! ```text
//! first signal, while a run can stop    -> the stop flag is raised; the run ends between
//!                                          exchange intervals, its results are finished and
//!                                          marked partial; no new run of a sweep starts
//! first signal, nothing that can stop   -> exit at once (nothing is being written)
//! second signal                         -> exit at once; a results folder being written keeps
//!                                          status.json = running (as after SIGKILL)
//! exit status after a signal            -> 128 + its number: 130 (SIGINT), 143 (SIGTERM),
//!                                          129 (SIGHUP)
//! ```
//!
//! On Unix the signals are blocked in every thread (this is installed first, before any thread
//! exists, and threads inherit the mask) and one thread takes them with `sigwait`: safe code that
//! knows which signal came. Elsewhere `ctrlc` raises the flag and the status is 130.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::OnceLock;

use tophammer::record::StopFlag;

/// The number of the first signal received, 0 before.
static SIGNAL: AtomicI32 = AtomicI32::new(0);
/// True while something polls the stop flag (a run, a sweep).
static STOPPABLE: AtomicBool = AtomicBool::new(false);
/// The stop flag every run of this process polls.
static FLAG: OnceLock<StopFlag> = OnceLock::new();

/// The stop flag raised by the first signal.
pub fn stop_flag() -> &'static StopFlag {
    FLAG.get_or_init(StopFlag::new)
}

/// Marks the rest of the process as able to stop on the flag: from here on the first signal
/// raises it instead of exiting.
pub fn stoppable() {
    STOPPABLE.store(true, Ordering::SeqCst);
}

/// The first signal received, if any: its number and name.
pub fn received() -> Option<(i32, &'static str)> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        n => Some((n, name(n))),
    }
}

/// The conventional exit status after signal `n`.
pub fn exit_status(n: i32) -> i32 {
    128 + n
}

fn name(n: i32) -> &'static str {
    match n {
        2 => "SIGINT",
        15 => "SIGTERM",
        1 => "SIGHUP",
        _ => "a signal",
    }
}

/// What a signal does (see the module doc).
fn on_signal(n: i32) {
    let first = SIGNAL
        .compare_exchange(0, n, Ordering::SeqCst, Ordering::SeqCst)
        .is_ok();
    if first && STOPPABLE.load(Ordering::SeqCst) {
        eprintln!(
            "tophammer: {}: stopping; the results so far are kept and marked partial (send it again to exit at once)",
            name(n)
        );
        stop_flag().request_stop();
    } else {
        eprintln!("tophammer: {}: exiting at once", name(n));
        std::process::exit(exit_status(n));
    }
}

/// Installs the handling of SIGINT, SIGTERM and SIGHUP. Call it first in `main`, before any
/// thread is started.
#[cfg(unix)]
pub fn install() {
    use nix::sys::signal::{SigSet, Signal};
    let mut set = SigSet::empty();
    for s in [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP] {
        set.add(s);
    }
    // Without the mask the default action (terminate) stays, which is still honest: the
    // folder says running.
    if set.thread_block().is_err() {
        return;
    }
    std::thread::spawn(move || {
        while let Ok(s) = set.wait() {
            on_signal(s as i32);
        }
    });
}

/// Installs the handling of Ctrl-C (and termination requests) through `ctrlc`.
#[cfg(not(unix))]
pub fn install() {
    let _ = ctrlc::set_handler(|| on_signal(2));
}
