//! Time and peak memory of each stage of a run.

use std::time::Instant;

use serde::{Deserialize, Serialize};

/// What one stage cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageStat {
    /// Stage name (`synth`, `fit-abrdf`, `sample-alg1`, …) with its class.
    pub stage: String,
    /// Wall time in seconds.
    pub seconds: f64,
    /// Peak resident memory of the process during the stage, MiB (Linux; `None` elsewhere).
    pub peak_mib: Option<f64>,
}

/// Measures stages: wall time, and peak RSS through Linux's resettable high-water mark
/// (`/proc/self/clear_refs` ← 5 resets `VmHWM`).
#[derive(Debug, Default)]
pub struct Stopwatch {
    stats: Vec<StageStat>,
}

fn reset_peak() {
    // Not fatal where unsupported: the peak then covers the process so far.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn read_peak_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

impl Stopwatch {
    /// A stopwatch with no stages.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs `f` as stage `name`, recording its time and peak memory.
    pub fn stage<T>(&mut self, name: impl Into<String>, f: impl FnOnce() -> T) -> T {
        reset_peak();
        let start = Instant::now();
        let out = f();
        let stat = StageStat {
            stage: name.into(),
            seconds: start.elapsed().as_secs_f64(),
            peak_mib: read_peak_mib(),
        };
        let peak = stat.peak_mib.map_or_else(String::new, |m| format!(", peak {m:.0} MiB"));
        log::info!("{}: {:.1} s{peak}", stat.stage, stat.seconds);
        self.stats.push(stat);
        out
    }

    /// The stages so far.
    pub fn stats(&self) -> &[StageStat] {
        &self.stats
    }

    /// Takes the stages out.
    pub fn into_stats(self) -> Vec<StageStat> {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stopwatch_keeps_each_stage_in_order_and_passes_its_value_on() {
        let mut clock = Stopwatch::new();
        assert_eq!(clock.stage("a", || 1 + 1), 2);
        let text = clock.stage("b", || "done".to_string());
        assert_eq!(text, "done");
        let names: Vec<&str> = clock.stats().iter().map(|s| s.stage.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        let stats = clock.into_stats();
        assert!(stats.iter().all(|s| s.seconds >= 0.0 && s.peak_mib.is_none_or(|m| m > 0.0)));
    }
}
