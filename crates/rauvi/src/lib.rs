//! rauvi as one dependency.
//!
//! The crates of the workspace, re-exported under their own names (`rauvi::mission`,
//! `rauvi::mcl`, `rauvi::petri`, `rauvi::aal`, `rauvi::mcs`, ...), and a [`prelude`] with
//! what the examples use:
//!
//! - `examples/verify_and_export.rs`: compile a mission from a string, read its proof,
//!   export the net (DOT, PNML).
//! - `examples/observe_a_run.rs`: run it against the built-in simulator with an own
//!   observer.
//! - `examples/own_vehicle.rs`: drive a verified mission with an own vehicle (an
//!   [`aal::Architecture`]) in the executive's process, through
//!   [`runner::own::run_architectures`] (records, report, log as for the simulator).
//! - `examples/own_vehicle_process.rs`: the same vehicle in a process of its own.
//! - `examples/mission_macro.rs`: [`mission!`] with an own catalog and parameters, proved at
//!   build time, played against a vehicle that provides the own primitive.
//!
//! Each runs with `cargo run -p rauvi --example NAME`; `cargo test -p rauvi` runs them all.

pub use ::mission;
pub use {aal, blackboard, mcl, mcs, petri, runner, runtime, sim};

/// `mission!`: an MCL mission compiled and proved while Rust compiles (`mcl_macros`), with
/// an own catalog and parameters if given; it names `rauvi::mcl` in its expansion when the
/// invoking crate depends on `rauvi` only.
pub use mcl_macros::mission;

/// What a program that embeds rauvi usually needs.
pub mod prelude {
    pub use aal::{Architecture, Driver, Ended, ExecutiveLink, Request, Running, spawn};
    pub use blackboard::Domain;
    pub use mcl::{Catalog, compile_source};
    pub use mcs::{ExecError, Executive, FaultPolicy};
    pub use mission::Arg;
    pub use mission::Nanos;
    pub use mission::TaskId;
    pub use petri::CertifiedNet;
    pub use petri::player::Outcome;
    pub use runner::own::{MissionConfig, run_architectures};
    pub use runner::{Observer, Record, RecordKind, Report, RunConfig, RunOutcome, Sample};
    pub use runtime::{Clock, Monotonic, SECOND};
    pub use sim::{Scenario, VehicleDescription};
}
