//! The arm architecture: the reactive layer for the manipulator. It reads the arm's sensors
//! and the vehicle's navigation and commands joint and jaw speeds through [`ArmIo`] — the same
//! code would drive the real ARM 5E — and never sees ground truth.
//!
//! - `io.rs`: the arm's interface ([`ArmIo`], [`ArmReading`], [`VehiclePose`], [`Seen`]).
//! - `kinematics.rs`: forward kinematics from the DH table, damped-least-squares inverse
//!   kinematics within the joint limits, reach checks that fail early.
//! - `params.rs`: the primitives' tolerances and figures ([`ArmPrimitiveParams`]).
//! - `context.rs`: what a primitive sees — the arm's state, this control cycle, the I/O.
//! - `primitives/`: one unit per primitive (`Manipulator`, `ReshapeHand`, `ReachTarget`,
//!   `Grasp`, `TakeObject`, `LostTargetContact`, `ForceAbove`), each with its catalog
//!   entry, and their list.
//! - `architecture.rs`: [`ArmArchitecture`], the primitives run from the executive's actions
//!   by the AAL's skeleton, with ok/fail events and reasons; the joint and jaw loops.
//! - `task.rs`: [`ArmTask`], the architecture as a periodic task on the AAL's link.

#![deny(unsafe_code)]

mod architecture;
mod context;
mod io;
mod kinematics;
mod params;
mod primitives;
mod task;

use mission::PrimitiveSpec;

pub use architecture::{ArmArchitecture, FINGER_MID};
pub use io::{ArmIo, ArmReading, Seen, VehiclePose};
pub use kinematics::{ArmModel, Dh, IkError};
pub use params::ArmPrimitiveParams;
pub use primitives::hand_characterization;
pub use task::ArmTask;

/// The catalog entries of the primitives this architecture provides, in its list's order.
pub const PRIMITIVES: &[PrimitiveSpec] =
    <primitives::ArmPrimitive as aal::Dispatch<context::Cx<'static>>>::SPECS;
