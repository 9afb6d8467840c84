//! Periodic tasks and the two schedulers that run them.
//!
//! A task is a plain struct implementing [`Periodic`]: a name, a period, an optional phase
//! offset, and a `step` that reads the blackboard and writes its outputs. The same tasks run
//! under either scheduler:
//!
//! - [`Lockstep`]: simulated time, one thread, deterministic, as fast as the CPU allows. At each
//!   release instant the due tasks run in rate-monotonic order (shorter period first, then the
//!   order they were added), so the simulator — the fastest task — has produced that instant's
//!   sensor values before any controller reads them.
//! - [`RealTime`]: one thread per task on absolute deadlines (`clock_nanosleep` with
//!   `TIMER_ABSTIME` on `CLOCK_MONOTONIC`), optionally `SCHED_FIFO` with rate-monotonic
//!   priorities and `mlockall`, with lateness statistics (p50/p99/max) and overrun counts per
//!   task. Release `k` of a task is at `start + offset + k·period` whatever happened before, so
//!   there is no drift; a step that runs past its next release is an overrun, and the releases
//!   it covered are skipped (counted), not run late in a burst.
//!
//! Both take their time from a [`Clock`], so tests inject one.

#![deny(unsafe_code)]

mod clock;
mod lockstep;
mod realtime;
mod stats;

use mission::Nanos;

pub use clock::{Clock, Elapsed, Monotonic, Simulated};
pub use lockstep::{Lockstep, LockstepReport};
pub use realtime::{Privileges, RealTime, RealTimeOptions, RealTimeReport, StopHandle};
pub use stats::{Percentiles, TaskStats};

/// One nanosecond per unit: helpers for periods.
pub const MILLISECOND: Nanos = 1_000_000;
/// One second in nanoseconds.
pub const SECOND: Nanos = 1_000_000_000;

/// What a step knows about its release.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Release {
    /// The release time (`start + offset + tick·period`) on the scheduler's clock.
    pub at: Nanos,
    /// Which release of this task (0 for the first; skipped releases count).
    pub tick: u64,
    /// The task's period.
    pub period: Nanos,
}

/// What a task wants after a step.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Step {
    /// Run again at the next release.
    Continue,
    /// This task is done: it is not released again.
    Finish,
}

/// A periodic task.
pub trait Periodic: Send {
    /// Its name, for reports.
    fn name(&self) -> &str;
    /// Its period (ns, > 0).
    fn period(&self) -> Nanos;
    /// Its first release after the scheduler's start (ns).
    fn offset(&self) -> Nanos {
        0
    }
    /// One step, at release `release`.
    fn step(&mut self, release: &Release) -> Step;
}

impl<T: Periodic + ?Sized> Periodic for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn period(&self) -> Nanos {
        (**self).period()
    }
    fn offset(&self) -> Nanos {
        (**self).offset()
    }
    fn step(&mut self, release: &Release) -> Step {
        (**self).step(release)
    }
}

/// Why a task set cannot run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// A task with period 0.
    #[error("task `{0}` has period 0: a periodic task needs a period > 0")]
    ZeroPeriod(String),
    /// A real-time thread could not be started.
    #[error("could not start the thread of task `{task}`: {why}")]
    Thread {
        /// The task.
        task: String,
        /// What the system said.
        why: String,
    },
    /// A task's thread panicked.
    #[error("task `{0}` panicked")]
    Panicked(String),
}

/// A task that runs a closure (tests, small glue tasks).
pub struct FnTask<F> {
    name: String,
    period: Nanos,
    offset: Nanos,
    f: F,
}

impl<F: FnMut(&Release) -> Step + Send> FnTask<F> {
    /// A task called `name` with this period, running `f`.
    pub fn new(name: &str, period: Nanos, f: F) -> Self {
        Self {
            name: name.to_owned(),
            period,
            offset: 0,
            f,
        }
    }

    /// With a phase offset.
    pub fn with_offset(mut self, offset: Nanos) -> Self {
        self.offset = offset;
        self
    }
}

impl<F: FnMut(&Release) -> Step + Send> Periodic for FnTask<F> {
    fn name(&self) -> &str {
        &self.name
    }
    fn period(&self) -> Nanos {
        self.period
    }
    fn offset(&self) -> Nanos {
        self.offset
    }
    fn step(&mut self, release: &Release) -> Step {
        (self.f)(release)
    }
}
