//! Long calls: the work runs on its own thread with the GIL released, while the calling
//! thread waits, reports progress to the caller's callback and watches for Ctrl-C.
//!
//! Python runs signal handlers only on the main thread, and only when that thread asks
//! (`PyErr_CheckSignals`); the library's progress events come from any rayon worker.
//! So the work gets a [`Sink`] (the library's `btf_io::Progress`) that only records, and
//! the calling thread wakes every [`POLL`] to check signals and to call the callback with
//! what the sink recorded. A `KeyboardInterrupt`, or any exception the callback raises,
//! makes the sink answer `Flow::Stop`: the library stops at its next safe point, and the
//! exception is raised once the work has returned.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Duration;

use btf_io::{Flow, Progress};
use pyo3::panic::PanicException;
use pyo3::prelude::*;

/// How often the waiting thread checks for Ctrl-C and reports progress.
const POLL: Duration = Duration::from_millis(100);

/// Task starts and ends kept for the callback; beyond this, older ones are dropped (a
/// library that starts thousands of tiny tasks between two polls).
const MAX_QUEUED: usize = 256;

/// One report for the callback: `(task, done, total)`, `total` 0 when unknown.
type Report = (String, u64, u64);

#[derive(Default)]
struct Tasks {
    /// Starts and ends not yet reported, in order.
    queued: VecDeque<Report>,
    /// The running task: name, total, done, and the count last reported.
    current: Option<(String, u64, u64, u64)>,
}

/// The library's progress sink for one call: records events, answers stop when asked.
#[derive(Default)]
pub struct Sink {
    tasks: Mutex<Tasks>,
    stop: AtomicBool,
}

impl Sink {
    fn tasks(&self) -> std::sync::MutexGuard<'_, Tasks> {
        self.tasks.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn push(tasks: &mut Tasks, report: Report) {
        if tasks.queued.len() == MAX_QUEUED {
            tasks.queued.pop_front();
        }
        tasks.queued.push_back(report);
    }

    /// What happened since the last call, for the callback.
    fn reports(&self) -> Vec<Report> {
        let mut tasks = self.tasks();
        let mut out: Vec<Report> = tasks.queued.drain(..).collect();
        if let Some((name, total, done, reported)) = &mut tasks.current
            && *done != *reported
        {
            *reported = *done;
            out.push((name.clone(), *done, *total));
        }
        out
    }
}

impl Progress for Sink {
    fn begin(&self, task: &str, total: u64) {
        let mut tasks = self.tasks();
        Self::push(&mut tasks, (task.to_string(), 0, total));
        tasks.current = Some((task.to_string(), total, 0, 0));
    }

    fn advance(&self, units: u64) -> Flow {
        if let Some((_, _, done, _)) = &mut self.tasks().current {
            *done += units;
        }
        if self.stop.load(Ordering::Relaxed) { Flow::Stop } else { Flow::Continue }
    }

    fn finish(&self) {
        let mut tasks = self.tasks();
        if let Some((name, total, done, _)) = tasks.current.take() {
            Self::push(&mut tasks, (name, done, total));
        }
    }
}

/// Whether the work has returned, for the waiting thread.
#[derive(Default)]
struct Done {
    flag: Mutex<bool>,
    signal: Condvar,
}

impl Done {
    fn set(&self) {
        *self.flag.lock().unwrap_or_else(PoisonError::into_inner) = true;
        self.signal.notify_all();
    }

    /// Waits up to `timeout`; true once the work has returned.
    fn wait(&self, timeout: Duration) -> bool {
        let flag = self.flag.lock().unwrap_or_else(PoisonError::into_inner);
        let (flag, _) = self
            .signal
            .wait_timeout_while(flag, timeout, |done| !*done)
            .unwrap_or_else(PoisonError::into_inner);
        *flag
    }
}

/// Sets [`Done`] when dropped, so a panicking work function still wakes the waiter.
struct SetOnDrop<'a>(&'a Done);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.set();
    }
}

/// Runs `work` with the GIL released, reporting to `callback` (called as
/// `callback(task, done, total)` on this thread) and stopping it on Ctrl-C or when the
/// callback raises; that exception is then raised instead of the work's result.
pub fn run<T: Send>(
    py: Python<'_>,
    callback: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Sink) -> T + Send,
) -> PyResult<T> {
    let sink = Sink::default();
    let done = Done::default();
    let mut raised: Option<PyErr> = None;
    let outcome = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let _done = SetOnDrop(&done);
            work(&sink)
        });
        loop {
            let finished = py.detach(|| done.wait(POLL));
            if raised.is_none() {
                let checked = py.check_signals().and_then(|()| match callback {
                    Some(callback) => report(callback, &sink),
                    None => Ok(()),
                });
                if let Err(e) = checked {
                    sink.stop.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
            if finished {
                break;
            }
        }
        py.detach(|| worker.join())
    });
    if let Some(e) = raised {
        return Err(e);
    }
    match outcome {
        Ok(value) => Ok(value),
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".to_string());
            Err(PanicException::new_err(message))
        }
    }
}

fn report(callback: &Bound<'_, PyAny>, sink: &Sink) -> PyResult<()> {
    for (task, done, total) in sink.reports() {
        callback.call1((task, done, total))?;
    }
    Ok(())
}
