//! The arm architecture: the reactive layer for the manipulator. It reads the arm's sensors
//! and the vehicle's navigation and commands joint and jaw speeds through [`ArmIo`] — the same
//! code would drive the real ARM 5E — and never sees ground truth.
//!
//! - `kinematics.rs`: forward kinematics from the DH table, damped-least-squares inverse
//!   kinematics within the joint limits, reach checks that fail early.
//! - `architecture.rs`: `Manipulator`, `ReshapeHand`, `ReachTarget`, `Grasp`, `TakeObject`,
//!   `LostTargetContact` from the executive's actions, with ok/fail events and reasons.

#![deny(unsafe_code)]

mod architecture;
mod kinematics;
mod task;

pub use architecture::{
    ArmArchitecture, ArmIo, ArmPrimitiveParams, ArmReading, FINGER_MID, PRIMITIVES, Seen,
    VehiclePose, hand_characterization,
};
pub use kinematics::{ArmModel, Dh, IkError};
pub use task::ArmTask;
