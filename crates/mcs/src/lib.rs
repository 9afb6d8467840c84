//! The Mission Control System: the executive that plays a certified mission net against
//! the architectures, through the AAL.
//!
//! - **Bindings** ([`bind`]): driven by the same primitive catalog as the compiler. Every
//!   architecture announces the primitives it executes (its [`aal::Hello`], read as
//!   [`aal::Provider`]s); a mission that uses a primitive nobody provides is refused before it
//!   starts, with the complete list.
//! - **The executive** ([`Executive`]): binds the mission, starts the player, and then,
//!   event-driven ([`Executive::run`]) or one round per release of a lockstep scheduler
//!   ([`Executive::step`]), feeds it events, operator commands, faults and timer expiries and
//!   dispatches the actions it fires; it tells the operator what happened ([`Notice`]).
//! - **Faults** ([`fault_events`]): a dead or silent architecture (as the AAL's
//!   [`aal::Fault`] says) becomes the `fail` events of the primitives it was running, so the
//!   mission's own structure reacts (its catch blocks, an abort and surface).
//! - **Its own primitives** ([`PRIMITIVES`]): `Logs`, `True`, `False`, `Timeout`, as catalog
//!   entries (the shipped catalog is generated from these and the architectures' lists).
//!
//! Architecture invariant: this is the one onboard crate that links the compiler's catalog
//! and the Petri-net core (the player and the sealed certified net); the AAL below it and the
//! architectures link neither.

#![deny(unsafe_code)]

mod binding;
mod executive;
mod primitives;

pub use binding::{BindError, Bindings, Missing, Route, bind};
pub use executive::{ExecError, Executive, FaultPolicy, Notice};
pub use primitives::PRIMITIVES;

use aal::ActionMsg;
use mission::{Action, Input, TaskId, TaskOutcome};
use petri::Net;

/// The AAL's message for `action` of `net` (its task's primitive and resolved arguments),
/// stamped `stamp`; an unbound parameter or too many arguments is refused.
pub fn action_message(net: &Net, action: &Action, stamp: u64) -> Result<ActionMsg, aal::Error> {
    let task = net.task(action.task);
    ActionMsg::for_task(action, &task.primitive, &task.args, stamp)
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
