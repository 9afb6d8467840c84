//! The lockstep scheduler: simulated time, deterministic release order.

use std::time::Instant;

use serde::Serialize;

use crate::stats::Recorder;
use crate::{Error, Periodic, Release, Step, TaskStats};
use mission::Nanos;

struct Slot {
    task: Box<dyn Periodic>,
    period: Nanos,
    offset: Nanos,
    tick: u64,
    next: Nanos,
    done: bool,
    recorder: Recorder,
}

/// Runs periodic tasks on simulated time, one release instant after the other, as fast as
/// the CPU allows. Deterministic: the same tasks give the same releases in the same order.
///
/// ```
/// use runtime::{Lockstep, Periodic, Release, Step};
///
/// /// Counts its releases.
/// struct Counter(u64);
///
/// impl Periodic for Counter {
///     fn name(&self) -> &str {
///         "counter"
///     }
///     fn period(&self) -> u64 {
///         10_000_000 // 10 ms
///     }
///     fn step(&mut self, _release: &Release) -> Step {
///         self.0 += 1;
///         Step::Continue
///     }
/// }
///
/// let mut lockstep = Lockstep::new(0);
/// lockstep.add(Counter(0))?;
/// lockstep.run_until(1_000_000_000); // one simulated second, at once
/// let report = lockstep.finish();
/// assert_eq!(report.tasks[0].steps, 101); // releases at 0, 10, ..., 1000 ms
/// # Ok::<(), runtime::Error>(())
/// ```
pub struct Lockstep {
    slots: Vec<Slot>,
    /// Indices into `slots` in release order: period ascending, then insertion.
    order: Vec<usize>,
    start: Nanos,
    now: Nanos,
    instants: u64,
}

/// What a lockstep run did.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct LockstepReport {
    /// Simulated time at the end.
    pub now: Nanos,
    /// Release instants run.
    pub instants: u64,
    /// Per task, in the order they were added.
    pub tasks: Vec<TaskStats>,
}

impl Lockstep {
    /// A scheduler whose time starts at `start`.
    pub fn new(start: Nanos) -> Self {
        Self {
            slots: Vec::new(),
            order: Vec::new(),
            start,
            now: start,
            instants: 0,
        }
    }

    /// Adds a task; its first release is at `start + offset`.
    pub fn add(&mut self, task: impl Periodic + 'static) -> Result<(), Error> {
        self.add_boxed(Box::new(task))
    }

    /// Adds a boxed task (the form [`crate::RealTime::run`] takes too).
    pub fn add_boxed(&mut self, task: Box<dyn Periodic>) -> Result<(), Error> {
        let period = task.period();
        if period == 0 {
            return Err(Error::ZeroPeriod(task.name().to_owned()));
        }
        let offset = task.offset();
        let recorder = Recorder::new(task.name(), period);
        self.slots.push(Slot {
            task,
            period,
            offset,
            tick: 0,
            next: self.start + offset,
            done: false,
            recorder,
        });
        let slots = &self.slots;
        self.order = (0..slots.len()).collect();
        self.order.sort_by_key(|&i| (slots[i].period, i));
        Ok(())
    }

    /// Simulated time: the last release instant run (or the start).
    pub fn now(&self) -> Nanos {
        self.now
    }

    /// The next release instant, if any task is still running.
    pub fn next_release(&self) -> Option<Nanos> {
        self.slots.iter().filter(|s| !s.done).map(|s| s.next).min()
    }

    /// Runs every task due at the next release instant, in release order. Returns the
    /// instant, or `None` when every task has finished.
    pub fn step(&mut self) -> Option<Nanos> {
        let at = self.next_release()?;
        self.now = at;
        self.instants += 1;
        for &i in &self.order {
            let slot = &mut self.slots[i];
            if slot.done || slot.next != at {
                continue;
            }
            let release = Release {
                at,
                tick: slot.tick,
                period: slot.period,
            };
            let t0 = Instant::now();
            let outcome = slot.task.step(&release);
            slot.recorder.step(0, t0.elapsed().as_nanos() as u64);
            slot.tick += 1;
            slot.next = self.start + slot.offset + slot.tick * slot.period;
            if outcome == Step::Finish {
                slot.done = true;
            }
        }
        Some(at)
    }

    /// Runs release instants up to and including `end`, while `go_on(now)` says so after
    /// each instant.
    pub fn run_while(&mut self, end: Nanos, mut go_on: impl FnMut(Nanos) -> bool) -> Nanos {
        while self.next_release().is_some_and(|t| t <= end) {
            if let Some(now) = self.step()
                && !go_on(now)
            {
                break;
            }
        }
        self.now
    }

    /// Runs release instants up to and including `end`.
    pub fn run_until(&mut self, end: Nanos) -> Nanos {
        self.run_while(end, |_| true)
    }

    /// Ends the run: per-task statistics (step times on this machine's clock).
    pub fn finish(self) -> LockstepReport {
        LockstepReport {
            now: self.now,
            instants: self.instants,
            tasks: self
                .slots
                .into_iter()
                .map(|s| s.recorder.finish())
                .collect(),
        }
    }
}
