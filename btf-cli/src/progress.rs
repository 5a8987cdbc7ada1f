//! Progress on stderr: the CLI's implementation of [`btf_io::Progress`]. A terminal gets
//! bars; a redirected stderr (a background run's log) gets plain lines instead, for tasks
//! that last: where the task stands every [`LOG_EVERY`], and its time when it ends.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use btf_io::{Flow, Progress};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How often a redirected stderr hears of a running task; tasks shorter than this print
/// nothing there, so short commands keep a clean stderr.
const LOG_EVERY: Duration = Duration::from_secs(60);

/// One indicatif bar per task on a terminal, or lines on a redirected stderr.
#[derive(Debug)]
pub struct Bars {
    current: Mutex<Option<ProgressBar>>,
    /// `None` on a terminal.
    lines: Option<Mutex<Option<LoggedTask>>>,
}

#[derive(Debug)]
struct LoggedTask {
    name: String,
    total: u64,
    done: u64,
    started: Instant,
    last: Instant,
}

impl Default for Bars {
    fn default() -> Self {
        let lines = (!std::io::stderr().is_terminal()).then(|| Mutex::new(None));
        Bars { current: Mutex::new(None), lines }
    }
}

impl Bars {
    /// Progress on stderr.
    pub fn new() -> Self {
        Bars::default()
    }

    fn log_finished(&self) {
        if let Some(lines) = &self.lines
            && let Ok(mut task) = lines.lock()
            && let Some(t) = task.take()
            && t.started.elapsed() >= LOG_EVERY
        {
            eprintln!("{}: done in {}", t.name, minutes(t.started.elapsed()));
        }
    }
}

fn minutes(d: Duration) -> String {
    duration_text(d.as_secs_f64())
}

/// Seconds as people read a duration: `1 h 05 min`, `4 min 07 s`.
pub fn duration_text(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{} h {:02} min", s / 3600, s % 3600 / 60)
    } else {
        format!("{} min {:02} s", s / 60, s % 60)
    }
}

impl Progress for Bars {
    fn begin(&self, task: &str, total: u64) {
        self.log_finished();
        if let Some(lines) = &self.lines
            && let Ok(mut current) = lines.lock()
        {
            let now = Instant::now();
            *current = Some(LoggedTask {
                name: task.to_string(),
                total,
                done: 0,
                started: now,
                last: now,
            });
        }
        let bar = if total > 0 {
            ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
        };
        let style = if total > 0 {
            ProgressStyle::with_template(
                "{msg:>24} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})",
            )
        } else {
            ProgressStyle::with_template("{msg:>24} {spinner} {pos} {elapsed_precise}")
        };
        if let Ok(style) = style {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(task.to_string());
        if let Ok(mut current) = self.current.lock() {
            if let Some(old) = current.replace(bar) {
                old.finish_and_clear();
            }
        }
    }

    fn advance(&self, units: u64) -> Flow {
        if let Some(lines) = &self.lines
            && let Ok(mut current) = lines.lock()
            && let Some(t) = current.as_mut()
        {
            t.done += units;
            if t.last.elapsed() >= LOG_EVERY {
                t.last = Instant::now();
                let of = if t.total > 0 { format!("/{}", t.total) } else { String::new() };
                eprintln!("{}: {}{of} after {}", t.name, t.done, minutes(t.started.elapsed()));
            }
        }
        if let Ok(current) = self.current.lock() {
            if let Some(bar) = current.as_ref() {
                bar.inc(units);
            }
        }
        Flow::Continue
    }

    fn finish(&self) {
        self.log_finished();
        if let Ok(mut current) = self.current.lock() {
            if let Some(bar) = current.take() {
                bar.finish_and_clear();
            }
        }
    }
}
