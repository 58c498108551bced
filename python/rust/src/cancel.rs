//! Ctrl-C during a long call, by one of two mechanisms, and why there are two.
//!
//! Python runs signal handlers on the main thread only, between bytecodes: a call that holds
//! the CPU in Rust must check for signals itself (`Python::check_signals`, on the main
//! thread) and stop its work when one came.
//!
//! - **[`interruptible`]** (compare, sweep, replay, identify): the work runs on rayon's
//!   threads, where no signal can be checked. It runs on a scoped helper thread with the GIL
//!   released, while the calling (main) thread parks and checks for signals every 50 ms; on
//!   a signal it raises a cancel flag, which the work's progress callbacks turn into an
//!   unwind ([`Cancelled`]) at the next run, and the signal's exception (KeyboardInterrupt)
//!   is raised.
//! - **[`Watch`]** (run): one run is one loop on the calling thread, often a millisecond
//!   long; a helper thread and its 50 ms wake-ups would cost more than the run (the Python
//!   speed test holds a call within 10 % of the engine's own time). Its observer checks for
//!   signals itself every [`WATCH_EVERY`] samples (about 6 ms of compute for the built-in
//!   laws), and the same check stops the run when a Python controller has failed.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use pyo3::prelude::*;

/// The payload of an unwind that aborts a long call (Ctrl-C, or a failed Python controller).
pub(crate) struct Cancelled;

/// Checks for Ctrl-C (and other signals) now: an error is the handler's exception.
pub(crate) fn check_signals() -> PyResult<()> {
    Python::with_gil(|py| py.check_signals())
}

/// Runs `work` on a helper thread with the GIL released, while this (the calling, usually
/// the main) thread watches for signals every 50 ms; on Ctrl-C `cancel` is raised, which
/// `work`'s progress callbacks turn into an unwind ([`Cancelled`]), and the signal's
/// exception (KeyboardInterrupt) is raised here.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<std::result::Result<T, ()>> {
    let (joined, signal) = py.allow_threads(|| {
        let main = std::thread::current();
        std::thread::scope(|scope| {
            let handle = scope.spawn(move || {
                let r = catch_unwind(AssertUnwindSafe(work));
                main.unpark();
                r
            });
            let mut signal = None;
            while !handle.is_finished() {
                std::thread::park_timeout(Duration::from_millis(50));
                if signal.is_none() && !handle.is_finished() {
                    if let Err(e) = check_signals() {
                        signal = Some(e);
                        cancel.store(true, Ordering::SeqCst);
                    }
                }
            }
            (handle.join(), signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    match joined {
        Ok(Ok(v)) => Ok(Ok(v)),
        Ok(Err(payload)) | Err(payload) => {
            if payload.is::<Cancelled>() {
                Ok(Err(()))
            } else {
                resume_unwind(payload)
            }
        }
    }
}

/// Samples between two checks for Ctrl-C in `run` (about 6 ms of compute for the built-in laws).
pub(crate) const WATCH_EVERY: u64 = 1 << 16;

/// The signal watch inside `run`'s own loop (see the module docs).
#[derive(Default)]
pub(crate) struct Watch {
    /// Set when a Python controller failed: the run stops at the next check.
    pub(crate) failed: Option<Arc<AtomicBool>>,
    /// The exception of a signal caught during the run (KeyboardInterrupt on Ctrl-C): the
    /// check runs the handler once, so its exception is kept here to be raised by `run`.
    pub(crate) signal: Option<PyErr>,
}

impl Watch {
    /// At sample `k`: every [`WATCH_EVERY`] samples, stops the run (an unwind with
    /// [`Cancelled`]) when a controller failed or a signal came.
    #[inline(always)]
    pub(crate) fn at(&mut self, k: u64) {
        if k % WATCH_EVERY != WATCH_EVERY - 1 {
            return;
        }
        if self
            .failed
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            resume_unwind(Box::new(Cancelled));
        }
        if let Err(e) = check_signals() {
            self.signal = Some(e);
            resume_unwind(Box::new(Cancelled));
        }
    }
}
