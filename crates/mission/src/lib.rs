//! The mission types every layer of rauvi shares: the compiler and the Petri-net core above,
//! the AAL and the vehicle and arm architectures below. A task instance ([`TaskId`]), what
//! an action does to it ([`Verb`], [`Action`]) with its resolved arguments ([`Arg`]), how it
//! ended ([`TaskOutcome`]), what the executive takes in ([`Input`], operator [`Command`]s),
//! which subsystem runs a primitive ([`Subsystem`]), a primitive's catalog entry as the code
//! that runs it declares it ([`PrimitiveSpec`]) and the one time type ([`Nanos`]).
//!
//! Architecture invariant: this crate depends on nothing of rauvi, so the crates that run on
//! the robot (the AAL, the architectures, the blackboard) share these types without linking
//! the MCL front end or the verifier. It holds data, not behaviour.

#![deny(unsafe_code)]

mod spec;

use std::borrow::Cow;
use std::fmt;

use serde::{Deserialize, Serialize};

pub use spec::{ParamSpec, ParamType, PrimitiveSpec};

/// Nanoseconds on the caller's clock (the simulation's, or `CLOCK_MONOTONIC`).
pub type Nanos = u64;

/// An instance of a primitive task: the unit actions go to and events come from.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct TaskId(pub u32);

impl TaskId {
    /// The id as an index into the net's tables.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What an action does to its primitive.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verb {
    /// Start a primitive (behaviour, monitor, timer) with its arguments.
    Enable,
    /// Stop it.
    Disable,
    /// Run an instantaneous command.
    Execute,
}

/// How a task's primitive ended, as its architecture reports it: the two events every
/// action and condition template waits for. Written once here, so a misspelt outcome does not
/// compile (events of a template's own, like a timer's `expired`, stay names).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskOutcome {
    /// It did what it was asked.
    Ok,
    /// It could not (the architecture gives the reason alongside).
    Fail,
}

impl TaskOutcome {
    /// The event's name in nets and on the wire.
    pub const fn event(self) -> &'static str {
        match self {
            TaskOutcome::Ok => "ok",
            TaskOutcome::Fail => "fail",
        }
    }
    /// The outcome an event name stands for, if it is one.
    pub fn from_event(event: &str) -> Option<Self> {
        match event {
            "ok" => Some(TaskOutcome::Ok),
            "fail" => Some(TaskOutcome::Fail),
            _ => None,
        }
    }
}

impl fmt::Display for TaskOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.event())
    }
}

/// An action dispatched when a transition fires.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Action {
    /// The task instance (primitive and resolved arguments).
    pub task: TaskId,
    /// What to do.
    pub verb: Verb,
}

/// An argument of a primitive, as resolved by the compiler.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "value")]
pub enum Arg {
    /// A number (SI units as the catalog says).
    Number(f64),
    /// A symbolic constant such as `ON` or `USBL`.
    Symbol(String),
    /// A string.
    Text(String),
    /// A template parameter that is still unbound.
    Param(String),
}

impl fmt::Display for Arg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Arg::Number(x) => write!(f, "{x}"),
            Arg::Symbol(s) | Arg::Param(s) => f.write_str(s),
            Arg::Text(s) => write!(f, "{s:?}"),
        }
    }
}

/// An input to the mission's player.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Input {
    /// An event from an architecture: `task` reports `event` (a [`TaskOutcome`]'s, or a
    /// template's own such as a timer's `expired`).
    Event {
        /// The task instance.
        task: TaskId,
        /// The event's name.
        event: Cow<'static, str>,
    },
    /// An operator command.
    Operator {
        /// Which.
        command: Command,
    },
}

impl Input {
    /// `task` ended with `outcome`.
    pub fn outcome(task: TaskId, outcome: TaskOutcome) -> Self {
        Input::Event {
            task,
            event: Cow::Borrowed(outcome.event()),
        }
    }
}

/// Operator commands.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Command {
    /// Stop firing; inputs are queued until `Resume`, in order, a queued `Pause` included.
    Pause,
    /// Process queued inputs in order, up to the next queued `Pause` (the rest waits for the
    /// next `Resume`), and go on.
    Resume,
    /// Abort the mission through its own structure (every running primitive is disabled).
    Abort,
}

/// Which subsystem executes a primitive.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Subsystem {
    /// The vehicle architecture.
    Vehicle,
    /// The arm architecture.
    Arm,
    /// The mission executive itself (timers, constants, loggers).
    Executive,
}
