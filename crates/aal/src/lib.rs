//! The Architecture Abstraction Layer: the seam between the mission executive and any
//! vehicle or arm architecture.
//!
//! It links neither the MCL compiler nor the Petri-net core: its mission types (task ids,
//! verbs, arguments, the player's inputs) come from the small `mission` crate, and the
//! executive that binds and plays a mission over these links is the `mcs` crate above it.
//!
//! - **Actions out** ([`ActionMsg`]): enable or disable a primitive instance with its resolved
//!   arguments, or run a command. **Events in** ([`EventMsg`]): a primitive instance ended
//!   ok, failed (with a reason), or reported a template's own event.
//! - **Hellos** ([`Hello`], read as [`Provider`]s): every architecture announces the
//!   primitives it executes; the executive (the `mcs` crate) binds a mission to them.
//! - **Transport** ([`ArchitectureLink`], [`ExecutiveLink`]): iceoryx2 publish-subscribe for
//!   actions and events and the Event service to wake the receiver, across processes or within
//!   one (the same services either way).
//! - **Dead peers**: a crashed architecture process is reported as [`Fault::Dead`] (iceoryx2's
//!   notifier-dead event, delivered when the executive cleans up dead nodes), a silent one as
//!   [`Fault::Silent`]; the executive turns a fault into the `fail` events of the
//!   primitives that peer was running, so the mission's own structure reacts (its catch
//!   blocks, an abort and surface).
//! - **Operators** ([`OperatorLink`]): pause, resume and abort, from any process of the domain;
//!   from another host only with the operator's [`AccessToken`], which the gateway checks.
//! - **The mission's view** (`view.rs`): what the executive's run publishes for observers of
//!   its domain (an HMI attached from another host), and their requests for the story so far.
//! - **Architectures** ([`Architecture`], [`Driver`], [`spawn`]): an own vehicle or arm as a
//!   trait — typed requests in, outcomes with reasons out — with the link handled for it.
//! - **Primitives as units** ([`Primitive`], [`primitives!`], [`Tasks`]): one type per
//!   primitive (its catalog entry, start, step, outcome with a reason), the dispatch written
//!   from the list of them, and the skeleton the built-in vehicle and arm architectures share.

#![deny(unsafe_code)]

// The `primitives!` macro names the mission types through this path.
#[doc(hidden)]
pub use mission as __mission;

mod architecture;
mod link;
mod messages;
mod primitive;
mod token;
mod view;

pub use architecture::{Architecture, Driver, Ended, Request, Running, spawn};
pub use link::{
    ArchitectureLink, ArchitectureServices, DATA, DEAD, ExecutiveLink, Fault, HEARTBEAT, HELLO,
    Incoming, MAX_NOTIFIERS, OperatorLink, OperatorServices, Provider, QUEUE, SUPERVISION_PERIOD,
    architecture_services, operator_services,
};
pub use messages::{
    ActionMsg, ArgMsg, EventMsg, FixedStr, Hello, MAX_ARGS, MAX_PRIMITIVES, NAME_LEN, Name,
    OperatorMsg, TEXT_LEN, Text, arg_kind, operator, verb,
};
pub use primitive::{Dispatch, Handled, Instance, Outcome, Primitive, Tasks, Tick, runs_as};
pub use token::{AccessToken, same as same_secret};
pub use view::{ViewAsk, ViewReceiver, ViewSender, ViewServices, view_services};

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
