//! Petri-net core of rauvi: the IR that missions compile into, certified task-net templates,
//! the compounding operators that keep missions correct by construction, the exhaustive
//! verifier that proves templates and operators, and exports (JSON, PNML, DOT, Promela).
//!
//! Architecture invariant: this crate knows nothing about MCL, vehicles or transports.

mod builder;
mod certificate;
pub mod classic;
pub mod explore;
pub mod export;
pub mod final_action;
mod marking;
mod net;
pub mod operators;
pub mod player;
#[cfg(feature = "test-support")]
pub mod raw;
pub mod reduce;
pub mod shapes;
mod template;
mod verify;

// The core's types at the root, each by this one path (their modules are private); the
// modules that stay public (`player`, `explore`, `export`, ...) are not re-exported here.
pub use builder::{BROADCAST_MAX_BRANCHES, BuildError, NetBuilder, Source, TaskNet};
pub use certificate::{Certificate, CertifiedNet, Finding, ImportError, Method};
pub use marking::{FireError, Marking};
pub use net::{
    Interface, LocalName, Net, NetError, Origin, OriginId, OriginKind, Place, PlaceId, Span, Task,
    Transition, TransitionId, Trigger,
};
pub use template::{
    CertifiedTemplate, CertifyError, Facts, PrimitiveKind, Template, TemplateBuilder,
    abstract_child,
};
pub use verify::{
    InputMarking, Property, Report, RunStats, VerifyOptions, Violation, instant_facts, replay,
    verify,
};
