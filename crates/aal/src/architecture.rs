//! The architecture's side of the AAL as a trait: typed requests in, typed outcomes out.
//!
//! An integrator implements [`Architecture`] for their vehicle or arm; [`Driver`] does the
//! rest — the hello, the heartbeats, waking on actions, decoding them, refusing what the
//! architecture does not speak with a `fail` that says why, and sending the outcomes.
//! [`spawn`] runs a driver on a thread of its own (an architecture in the executive's
//! process); in a process of its own, call [`Driver::run`] from `main`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use blackboard::Ipc;
use iceoryx2::prelude::Node;
use mission::{Arg, Nanos, TaskId, Verb};
use runtime::Clock;

use crate::Error;
use crate::link::ArchitectureLink;
use crate::messages::ActionMsg;
use crate::primitive::Outcome;

/// What the executive asks an architecture to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Request {
    /// Start primitive instance `task`; the architecture answers with its [`Ended`] later.
    Enable {
        /// The instance: its outcome names it.
        task: TaskId,
        /// The primitive (`Goto`).
        primitive: String,
        /// Its arguments, resolved.
        args: Vec<Arg>,
    },
    /// Stop instance `task` (it ended, or the mission moved on: an abort, a parallel's other
    /// branch). No answer.
    Disable {
        /// The instance.
        task: TaskId,
        /// Its primitive.
        primitive: String,
    },
    /// Run a command (`Lights(ON)`): nothing waits for it, so only a failure is answered.
    Command {
        /// The instance.
        task: TaskId,
        /// The command.
        primitive: String,
        /// Its arguments.
        args: Vec<Arg>,
    },
}

impl Request {
    /// The instance it is about.
    pub fn task(&self) -> TaskId {
        match self {
            Request::Enable { task, .. }
            | Request::Disable { task, .. }
            | Request::Command { task, .. } => *task,
        }
    }
}

/// How a primitive instance ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ended {
    /// It did what it was asked.
    Ok,
    /// It could not; why (`timeout`, `unreachable`), for the operator and the log.
    Fail(String),
}

/// A vehicle or arm architecture, as the executive sees it.
pub trait Architecture {
    /// Its name: the executive links to it by this name (`vehicle`, `arm`).
    fn name(&self) -> &str;

    /// The primitives it executes (the catalog's names), read once when it connects; a
    /// mission that uses one nobody provides never starts.
    fn primitives(&self) -> Vec<String>;

    /// Handles `request` at `now`. `Err(reason)`: an enable or a command fails at once with
    /// that reason (a disable's error is only counted).
    fn request(&mut self, now: Nanos, request: Request) -> Result<(), String>;

    /// Advances to `now` and pushes the instances that ended since the last step.
    fn step(&mut self, now: Nanos, ended: &mut Vec<(TaskId, Ended)>);
}

/// A boxed architecture is one (a set of different architectures in one `Vec`).
impl<A: Architecture + ?Sized> Architecture for Box<A> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn primitives(&self) -> Vec<String> {
        (**self).primitives()
    }
    fn request(&mut self, now: Nanos, request: Request) -> Result<(), String> {
        (**self).request(now, request)
    }
    fn step(&mut self, now: Nanos, ended: &mut Vec<(TaskId, Ended)>) {
        (**self).step(now, ended);
    }
}

/// Runs an [`Architecture`] behind its link: one [`cycle`](Self::cycle) takes every queued
/// action, hands each to the architecture as a [`Request`], steps it, sends what ended and a
/// heartbeat.
pub struct Driver<A> {
    link: ArchitectureLink,
    architecture: A,
    /// What it announced (read once, at connect).
    primitives: Vec<String>,
    ended: Vec<(TaskId, Ended)>,
    errors: u64,
}

impl<A: Architecture> Driver<A> {
    /// Connects `architecture` on `node`, announcing its primitives.
    pub fn connect(node: Arc<Node<Ipc>>, architecture: A) -> Result<Self, Error> {
        let primitives = architecture.primitives();
        let names: Vec<&str> = primitives.iter().map(String::as_str).collect();
        let link = ArchitectureLink::connect(node, architecture.name(), &names)?;
        Ok(Self {
            link,
            architecture,
            primitives,
            ended: Vec::new(),
            errors: 0,
        })
    }

    /// One cycle at `now`; returns how many actions it took.
    pub fn cycle(&mut self, now: Nanos) -> Result<usize, Error> {
        let (actions, errors) = self.link.drain();
        self.errors += errors;
        let taken = actions.len();
        let mut events = Vec::new();
        for action in &actions {
            if let Some(reason) = self.take(now, action) {
                events.push(Outcome::fail(reason).event(TaskId(action.task), now));
            }
        }
        self.architecture.step(now, &mut self.ended);
        for (task, ended) in self.ended.drain(..) {
            events.push(Outcome::from(ended).event(task, now));
        }
        self.errors += self.link.finish_cycle(events);
        Ok(taken)
    }

    /// Hands `action` over; the reason it fails at once, if it does.
    fn take(&mut self, now: Nanos, action: &ActionMsg) -> Option<String> {
        let task = TaskId(action.task);
        let primitive = action.primitive.as_str().to_owned();
        let verb = match action.kind() {
            Ok(v) => v,
            Err(code) => return Some(format!("unknown verb code {code}")),
        };
        if verb != Verb::Disable && !self.primitives.contains(&primitive) {
            return Some(format!(
                "`{primitive}` is not a primitive of the {} architecture",
                self.architecture.name()
            ));
        }
        let args = action.args().collect();
        let request = match verb {
            Verb::Enable => Request::Enable {
                task,
                primitive,
                args,
            },
            Verb::Disable => Request::Disable { task, primitive },
            Verb::Execute => Request::Command {
                task,
                primitive,
                args,
            },
        };
        match self.architecture.request(now, request) {
            Ok(()) => None,
            Err(_) if verb == Verb::Disable => {
                self.errors += 1;
                None
            }
            Err(reason) => Some(reason),
        }
    }

    /// Event-driven: blocks until actions arrive or `period` passes, then cycles, until
    /// `stop` says so.
    pub fn run(
        &mut self,
        clock: &dyn Clock,
        period: Duration,
        stop: &dyn Fn() -> bool,
    ) -> Result<(), Error> {
        while !stop() {
            self.link.wait(period)?;
            self.cycle(clock.now())?;
        }
        // What was sent before the stop is taken: the actions of the round that ended the
        // mission reach the architecture even if the stop came right after its last cycle.
        self.cycle(clock.now()).map(|_| ())
    }

    /// Receive and send errors met so far.
    pub fn errors(&self) -> u64 {
        self.errors
    }

    /// The architecture.
    pub fn architecture(&self) -> &A {
        &self.architecture
    }

    /// The architecture, once the driver is done.
    pub fn into_inner(self) -> A {
        self.architecture
    }
}

/// A [`Driver`] on a thread of its own, started by [`spawn`].
pub struct Running<A> {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Result<A, Error>>,
}

impl<A> Running<A> {
    /// Stops the driver and returns the architecture.
    pub fn stop(self) -> Result<A, Error> {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.join().map_err(|_| Error::Panicked)?
    }
}

/// Connects `architecture` on `node` and runs it on a thread of its own, woken by the
/// executive's actions and at least every `period` (its step and heartbeat), on `clock`.
pub fn spawn<A, C>(
    node: Arc<Node<Ipc>>,
    architecture: A,
    clock: C,
    period: Duration,
) -> Result<Running<A>, Error>
where
    A: Architecture + Send + 'static,
    C: Clock + Send + 'static,
{
    let mut driver = Driver::connect(node, architecture)?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let thread = std::thread::spawn(move || {
        driver.run(&clock, period, &|| flag.load(Ordering::SeqCst))?;
        Ok(driver.into_inner())
    });
    Ok(Running { stop, thread })
}
