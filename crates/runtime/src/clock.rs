//! Clocks: the monotonic clock of the machine, and a simulated one for tests.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use rustix::thread::{ClockId, Timespec};

use mission::Nanos;

/// Where a scheduler gets its time and how it waits.
pub trait Clock: Send + Sync {
    /// The current time.
    fn now(&self) -> Nanos;
    /// Blocks until `deadline` (absolute); returns at once if it has passed.
    fn sleep_until(&self, deadline: Nanos);
}

/// `CLOCK_MONOTONIC`, waits with `clock_nanosleep(TIMER_ABSTIME)`.
#[derive(Copy, Clone, Debug, Default)]
pub struct Monotonic;

impl Clock for Monotonic {
    fn now(&self) -> Nanos {
        let t = rustix::time::clock_gettime(ClockId::Monotonic);
        (t.tv_sec as u64) * crate::SECOND + t.tv_nsec as u64
    }

    fn sleep_until(&self, deadline: Nanos) {
        let request = Timespec {
            tv_sec: (deadline / crate::SECOND) as _,
            tv_nsec: (deadline % crate::SECOND) as _,
        };
        // EINTR: a signal woke us early; the deadline is absolute, so just wait again.
        while let Err(rustix::io::Errno::INTR) =
            rustix::thread::clock_nanosleep_absolute(ClockId::Monotonic, &request)
        {}
    }
}

/// The monotonic clock counted from when it was made: a run's time starts near zero, like
/// a simulation's.
#[derive(Copy, Clone, Debug)]
pub struct Elapsed {
    origin: Nanos,
}

impl Elapsed {
    /// A clock whose zero is now.
    pub fn new() -> Self {
        Self {
            origin: Monotonic.now(),
        }
    }

    /// A clock whose zero is `origin` on [`Monotonic`] (another process's `Elapsed`).
    pub fn from_origin(origin: Nanos) -> Self {
        Self { origin }
    }

    /// Its zero on [`Monotonic`].
    pub fn origin(&self) -> Nanos {
        self.origin
    }
}

impl Default for Elapsed {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for Elapsed {
    fn now(&self) -> Nanos {
        Monotonic.now().saturating_sub(self.origin)
    }

    fn sleep_until(&self, deadline: Nanos) {
        Monotonic.sleep_until(deadline + self.origin);
    }
}

/// How late a wake-up from `sleep_until(deadline)` comes.
type WakeDelay = Box<dyn FnMut(Nanos) -> Nanos + Send>;

/// A clock that only moves when told: `sleep_until` jumps to the deadline (plus an optional
/// wake-up delay that a test sets), and a task's step can [`advance`](Self::advance) it to
/// model its own execution time.
#[derive(Default)]
pub struct Simulated {
    now: AtomicU64,
    wake_delay: Mutex<Option<WakeDelay>>,
}

impl std::fmt::Debug for Simulated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulated")
            .field("now", &self.now)
            .finish_non_exhaustive()
    }
}

impl Simulated {
    /// A clock at `start`.
    pub fn new(start: Nanos) -> Self {
        Self {
            now: AtomicU64::new(start),
            wake_delay: Mutex::new(None),
        }
    }

    /// Every wake-up from `sleep_until(d)` comes `delay(d)` late (jitter of a real system).
    pub fn with_wake_delay(self, delay: impl FnMut(Nanos) -> Nanos + Send + 'static) -> Self {
        *self.wake_delay.lock().unwrap_or_else(|e| e.into_inner()) = Some(Box::new(delay));
        self
    }

    /// Moves the clock forward by `by`.
    pub fn advance(&self, by: Nanos) {
        self.now.fetch_add(by, Ordering::SeqCst);
    }
}

impl Clock for Simulated {
    fn now(&self) -> Nanos {
        self.now.load(Ordering::SeqCst)
    }

    fn sleep_until(&self, deadline: Nanos) {
        let delay = self
            .wake_delay
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_mut()
            .map_or(0, |f| f(deadline));
        self.now.fetch_max(deadline + delay, Ordering::SeqCst);
    }
}
