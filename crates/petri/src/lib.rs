//! Petri-net core of rauvi: the IR that missions compile into, certified task-net templates,
//! the compounding operators that keep missions correct by construction, the exhaustive
//! verifier that proves templates and operators, and exports (JSON, PNML, DOT, Promela).
//!
//! Architecture invariant: this crate knows nothing about MCL, vehicles or transports.

pub mod builder;
pub mod certificate;
pub mod classic;
pub mod explore;
pub mod export;
pub mod final_action;
pub mod marking;
pub mod net;
pub mod operators;
pub mod player;
#[cfg(feature = "test-support")]
pub mod raw;
pub mod reduce;
pub mod shapes;
pub mod template;
pub mod verify;

pub use builder::{BuildError, NetBuilder, Source, TaskNet};
pub use certificate::{Certificate, CertifiedNet, Finding, ImportError, Method};
pub use marking::Marking;
pub use net::{Interface, Net, PlaceId, Span, Task, TransitionId, Trigger};
pub use template::{CertifiedTemplate, Facts, PrimitiveKind, Template, TemplateBuilder};
pub use verify::{Property, Report, VerifyOptions, verify};
