//! The Architecture Abstraction Layer: the seam between the mission executive and any
//! vehicle or arm architecture.
//!
//! - **Actions out** ([`ActionMsg`]): enable or disable a primitive instance with its resolved
//!   arguments, or run a command. **Events in** ([`EventMsg`]): a primitive instance ended
//!   ok, failed (with a reason), or reported a template's own event.
//! - **Bindings** ([`bind`]): driven by the same primitive catalog as the compiler. Every
//!   architecture announces the primitives it executes ([`Hello`]); a mission that uses a
//!   primitive nobody provides is refused before it starts, with the complete list.
//! - **Transport** ([`ArchitectureLink`], [`ExecutiveLink`]): iceoryx2 publish-subscribe for
//!   actions and events and the Event service to wake the receiver, across processes or within
//!   one (the same services either way).
//! - **Dead peers**: a crashed architecture process is reported as [`Fault::Dead`] (iceoryx2's
//!   notifier-dead event, delivered when the executive cleans up dead nodes), a silent one as
//!   [`Fault::Silent`]; [`fault_events`] turns a fault into the `fail` events of the
//!   primitives that peer was running, so the mission's own structure reacts (its catch
//!   blocks, an abort and surface).
//! - **Operators** ([`OperatorLink`]): pause, resume and abort, from any process of the domain;
//!   from another host only with the operator's [`AccessToken`], which the gateway checks.
//! - **The mission's view** ([`view`]): what the executive's run publishes for observers of
//!   its domain (an HMI attached from another host), and their requests for the story so far.
//! - **The executive** ([`Executive`]): the Mission Control System's loop — binds the
//!   mission, starts the player, and then, event-driven ([`Executive::run`]) or one round per
//!   release of a lockstep scheduler ([`Executive::step`]), feeds it events, operator commands,
//!   faults and timer expiries and dispatches the actions it fires; it tells the operator what
//!   happened ([`Notice`]).
//! - **Architectures** ([`Architecture`], [`Driver`], [`spawn`]): an own vehicle or arm as a
//!   trait — typed requests in, outcomes with reasons out — with the link handled for it.

#![deny(unsafe_code)]

mod architecture;
mod binding;
mod executive;
mod link;
mod messages;
mod token;
pub mod view;

pub use architecture::{Architecture, Driver, Ended, Request, Running, spawn};
pub use binding::{BindError, Bindings, Missing, Provider, Route, bind};
pub use executive::{ExecError, Executive, FaultPolicy, Notice};
pub use link::{
    ArchitectureLink, ArchitectureServices, DATA, DEAD, ExecutiveLink, Fault, HEARTBEAT, HELLO,
    Incoming, MAX_NOTIFIERS, OperatorLink, OperatorServices, QUEUE, SUPERVISION_PERIOD,
    architecture_services, operator_services,
};
pub use messages::{
    ActionMsg, ArgMsg, EventMsg, FixedStr, Hello, MAX_ARGS, MAX_PRIMITIVES, NAME_LEN, Name,
    OperatorMsg, TEXT_LEN, Text, arg_kind, operator, verb,
};
/// Re-exported so that an architecture needs no dependency on `petri`.
pub use petri::net::{Arg, TaskId, TaskOutcome, Verb};
pub use token::{AccessToken, same as same_secret};
pub use view::{ViewAsk, ViewReceiver, ViewSender, ViewServices, view_services};

use petri::net::Net;
use petri::player::Input;

/// Errors of the AAL.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// A string that does not fit its fixed-size field.
    #[error("{what} `{value}` is longer than {max}")]
    TooLong {
        /// Which field.
        what: &'static str,
        /// The value.
        value: String,
        /// The limit.
        max: usize,
    },
    /// An action with more arguments than a message carries.
    #[error("primitive `{primitive}` has {count} arguments; an action carries at most {MAX_ARGS}")]
    TooManyArgs {
        /// The primitive.
        primitive: String,
        /// How many.
        count: usize,
    },
    /// An action whose argument is an unbound template parameter.
    #[error("primitive `{primitive}` has the unbound parameter `{param}`: bind it before running")]
    Unbound {
        /// The primitive.
        primitive: String,
        /// The parameter.
        param: String,
    },
    /// An access token too short to guard anything.
    #[error(
        "an access token must have at least {} characters",
        token::AccessToken::MIN_LEN
    )]
    WeakToken,
    /// A name that cannot be part of a service name.
    #[error("`{0}` is not an architecture name: use 1 to 32 letters, digits, `_` or `-`")]
    ArchitectureName(String),
    /// Architectures that did not announce themselves in time.
    #[error(
        "no hello from {}: no architecture of that name answered in this domain (its process \
         or thread is not running, it uses another domain prefix, or it never waits on, \
         drains or heartbeats its link)",
        .0.join(", ")
    )]
    NotConnected(Vec<String>),
    /// An architecture's thread panicked.
    #[error("the architecture's thread panicked")]
    Panicked,
    /// No architecture with this index.
    #[error("no architecture number {0}")]
    NoSuchArchitecture(usize),
    /// An action for an architecture known to be dead.
    #[error("the {0} architecture is dead: its actions cannot be delivered")]
    PeerDead(String),
    /// Something iceoryx2 refused.
    #[error("iceoryx2: {what}: {source}")]
    Iox {
        /// What was being done.
        what: &'static str,
        /// iceoryx2's error, kept as the source.
        #[source]
        source: blackboard::IoxError,
    },
}

impl Error {
    pub(crate) fn iox<E: std::error::Error + Send + Sync + 'static>(
        what: &'static str,
        e: E,
    ) -> Self {
        Error::Iox {
            what,
            source: blackboard::IoxError::new(e),
        }
    }
}

/// The inputs a fault of architecture `n` gives the player: a `fail` event for each of the
/// `active` tasks routed to that architecture, so every primitive it was running ends as
/// failed and the mission's structure decides what to do. (Events no transition waits for
/// are dropped by the player, so passing every active task is safe.)
pub fn fault_events(
    net: &Net,
    bindings: &Bindings,
    architecture: usize,
    active: &[TaskId],
) -> Vec<Input> {
    active
        .iter()
        .filter(|&&t| bindings.route(t) == Route::Architecture(architecture))
        .filter(|&&t| t.index() < net.tasks().len())
        .map(|&task| Input::outcome(task, TaskOutcome::Fail))
        .collect()
}
