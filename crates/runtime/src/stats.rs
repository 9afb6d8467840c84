//! Per-task statistics.

use hdrhistogram::Histogram;
use serde::Serialize;

use mission::Nanos;

/// p50/p99/max of a distribution (ns).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Percentiles {
    /// Median.
    pub p50: Nanos,
    /// 99th percentile.
    pub p99: Nanos,
    /// Maximum.
    pub max: Nanos,
}

/// What a scheduler measured for one task.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct TaskStats {
    /// The task.
    pub name: String,
    /// Its period.
    pub period: Nanos,
    /// Steps run.
    pub steps: u64,
    /// Steps that ended after the task's next release.
    pub overruns: u64,
    /// Releases not run because an overrunning step covered them.
    pub skipped: u64,
    /// Start of a step minus its release time (real time; 0 in lockstep).
    pub lateness: Percentiles,
    /// Duration of a step on the scheduler's clock (real time) or on the CPU clock of the
    /// machine (lockstep: how much of the real-time budget a step would use).
    pub step_time: Percentiles,
}

/// Records into histograms (3 significant digits, values up to an hour).
#[derive(Debug)]
pub(crate) struct Recorder {
    pub(crate) stats: TaskStats,
    lateness: Histogram<u64>,
    step_time: Histogram<u64>,
}

const MAX_TRACKED: u64 = 3_600_000_000_000;

impl Recorder {
    pub(crate) fn new(name: &str, period: Nanos) -> Self {
        let histogram = || {
            Histogram::new_with_bounds(1, MAX_TRACKED, 3).expect("the bounds are valid constants")
        };
        Self {
            stats: TaskStats {
                name: name.to_owned(),
                period,
                ..TaskStats::default()
            },
            lateness: histogram(),
            step_time: histogram(),
        }
    }

    pub(crate) fn step(&mut self, lateness: Nanos, step_time: Nanos) {
        self.stats.steps += 1;
        self.lateness.saturating_record(lateness.min(MAX_TRACKED));
        self.step_time.saturating_record(step_time.min(MAX_TRACKED));
    }

    pub(crate) fn finish(mut self) -> TaskStats {
        let p = |h: &Histogram<u64>| {
            if h.is_empty() {
                Percentiles::default()
            } else {
                Percentiles {
                    p50: h.value_at_quantile(0.5),
                    p99: h.value_at_quantile(0.99),
                    max: h.max(),
                }
            }
        };
        self.stats.lateness = p(&self.lateness);
        self.stats.step_time = p(&self.step_time);
        self.stats
    }
}
