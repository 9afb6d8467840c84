//! The real-time scheduler: one thread per task, absolute deadlines.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;
use thread_priority::{
    RealtimeThreadSchedulePolicy, ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
};

use crate::stats::Recorder;
use crate::{Clock, Error, Periodic, Release, Step, TaskStats};
use mission::Nanos;

/// How to run.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct RealTimeOptions {
    /// Ask for `SCHED_FIFO`, priorities rate-monotonic (shortest period highest).
    pub fifo: bool,
    /// Ask for `mlockall(MCL_CURRENT | MCL_FUTURE)` so that no page fault stalls a step.
    pub lock_memory: bool,
    /// Time from `run` to the first release, so that every thread is waiting when it comes.
    pub lead: Nanos,
}

impl Default for RealTimeOptions {
    fn default() -> Self {
        Self {
            fifo: true,
            lock_memory: true,
            lead: 5 * crate::MILLISECOND,
        }
    }
}

/// What the system granted. `None`: not asked; `Some(Err)`: refused, with why and what to do.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Privileges {
    /// `SCHED_FIFO`, per task (the first refusal is kept).
    pub fifo: Option<Result<(), String>>,
    /// `mlockall`.
    pub lock_memory: Option<Result<(), String>>,
}

impl Privileges {
    /// One line per refused privilege, for the operator.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if let Some(Err(why)) = &self.fifo {
            notes.push(format!(
                "SCHED_FIFO refused ({why}): tasks ran at normal priority; run as root, or grant \
                 CAP_SYS_NICE or an rtprio limit (ulimit -r), for real-time priorities"
            ));
        }
        if let Some(Err(why)) = &self.lock_memory {
            notes.push(format!(
                "mlockall refused ({why}): memory is not locked and page faults can delay steps; \
                 raise the memlock limit (ulimit -l) or grant CAP_IPC_LOCK"
            ));
        }
        notes
    }
}

/// What a real-time run measured.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct RealTimeReport {
    /// What the system granted.
    pub privileges: Privileges,
    /// Per task, in the order given.
    pub tasks: Vec<TaskStats>,
    /// From the first release to the end of the last step.
    pub duration: Nanos,
}

/// Stops a running [`RealTime`] (each task ends after its current step, at the latest one
/// period later).
#[derive(Clone, Debug)]
pub struct StopHandle(Arc<AtomicBool>);

impl StopHandle {
    /// Asks the scheduler to stop.
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
}

/// Runs periodic tasks on their own threads against a clock.
pub struct RealTime {
    clock: Arc<dyn Clock>,
    options: RealTimeOptions,
    stop: Arc<AtomicBool>,
}

impl RealTime {
    /// A scheduler on `clock` (usually [`crate::Monotonic`]).
    pub fn new(clock: Arc<dyn Clock>, options: RealTimeOptions) -> Self {
        Self {
            clock,
            options,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }

    /// A handle that stops the run.
    pub fn stop_handle(&self) -> StopHandle {
        StopHandle(Arc::clone(&self.stop))
    }

    /// Runs `tasks` until they all finish, `duration` has passed since the first release,
    /// or the stop handle is used. Returns the report and the tasks.
    pub fn run(
        &self,
        tasks: Vec<Box<dyn Periodic>>,
        duration: Option<Nanos>,
    ) -> Result<(RealTimeReport, Vec<Box<dyn Periodic>>), Error> {
        for t in &tasks {
            if t.period() == 0 {
                return Err(Error::ZeroPeriod(t.name().to_owned()));
            }
        }
        let mut privileges = Privileges::default();
        if self.options.lock_memory {
            privileges.lock_memory = Some(
                rustix::mm::mlockall(
                    rustix::mm::MlockAllFlags::CURRENT | rustix::mm::MlockAllFlags::FUTURE,
                )
                .map_err(|e| e.to_string()),
            );
        }
        // Rate-monotonic priorities: rank by period, shortest highest (FIFO 1..=98).
        let mut periods: Vec<Nanos> = tasks.iter().map(|t| t.period()).collect();
        periods.sort_unstable();
        periods.dedup();
        let priority_of = |period: Nanos| -> u8 {
            let rank = periods.iter().position(|&p| p == period).unwrap_or(0);
            (90usize.saturating_sub(rank)).max(1) as u8
        };
        let start = self.clock.now() + self.options.lead;
        let end = duration.map(|d| start + d);
        let results = std::thread::scope(|scope| {
            let mut handles = Vec::new();
            for task in tasks {
                let name = task.name().to_owned();
                let clock = Arc::clone(&self.clock);
                let stop = Arc::clone(&self.stop);
                let fifo = self.options.fifo.then(|| priority_of(task.period()));
                let handle = std::thread::Builder::new()
                    .name(name.chars().take(15).collect())
                    .spawn_scoped(scope, move || {
                        let granted = fifo.map(set_fifo);
                        let (stats, task) = run_task(task, &*clock, &stop, start, end);
                        (stats, task, granted)
                    })
                    .map_err(|e| Error::Thread {
                        task: name.clone(),
                        why: e.to_string(),
                    });
                handles.push((name, handle));
            }
            handles
                .into_iter()
                .map(|(name, h)| h.and_then(|h| h.join().map_err(|_| Error::Panicked(name))))
                .collect::<Vec<_>>()
        });
        let mut stats = Vec::new();
        let mut tasks = Vec::new();
        for r in results {
            let (s, t, granted) = r?;
            if let Some(g) = granted
                && !matches!(privileges.fifo, Some(Err(_)))
            {
                privileges.fifo = Some(g);
            }
            stats.push(s);
            tasks.push(t);
        }
        let duration = self.clock.now().saturating_sub(start);
        Ok((
            RealTimeReport {
                privileges,
                tasks: stats,
                duration,
            },
            tasks,
        ))
    }
}

fn set_fifo(priority: u8) -> Result<(), String> {
    let value = ThreadPriorityValue::try_from(priority).map_err(|e| e.to_string())?;
    thread_priority::set_thread_priority_and_policy(
        thread_priority::thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| format!("{e:?}"))
}

/// The loop of one task's thread.
fn run_task(
    mut task: Box<dyn Periodic>,
    clock: &dyn Clock,
    stop: &AtomicBool,
    start: Nanos,
    end: Option<Nanos>,
) -> (TaskStats, Box<dyn Periodic>) {
    let period = task.period();
    let base = start + task.offset();
    let mut recorder = Recorder::new(task.name(), period);
    let mut tick: u64 = 0;
    loop {
        let at = base + tick * period;
        if end.is_some_and(|e| at >= e) || stop.load(Ordering::SeqCst) {
            break;
        }
        clock.sleep_until(at);
        let t0 = clock.now();
        let outcome = task.step(&Release { at, tick, period });
        let t1 = clock.now();
        recorder.step(t0.saturating_sub(at), t1.saturating_sub(t0));
        let next = tick + 1;
        if t1 > base + next * period {
            // Overrun: the next release is the first one still ahead.
            let ahead = (t1 - base) / period + 1;
            // Only releases before the end count as skipped.
            let last = end.map_or(u64::MAX, |e| e.saturating_sub(base).div_ceil(period));
            recorder.stats.overruns += 1;
            recorder.stats.skipped += ahead.min(last).saturating_sub(next);
            tick = ahead;
        } else {
            tick = next;
        }
        if outcome == Step::Finish {
            break;
        }
    }
    (recorder.finish(), task)
}
