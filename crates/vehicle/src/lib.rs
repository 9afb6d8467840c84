//! The vehicle architecture: the reactive layer that turns the executive's actions into
//! closed-loop behaviour. It reads sensors and commands thrusters through [`VehicleIo`] — the
//! same code runs on the simulator and on a vehicle — and never sees ground truth.
//!
//! - [`navigator`]: EKF on position and body velocity (DVL, depth, AHRS, late USBL fixes with
//!   replay, outlier gating), dead-reckoning and USBL-aided modes.
//! - [`control`]: cascaded position → velocity → force loops for surge, sway, heave and yaw,
//!   and thruster allocation with saturation.
//!
//! Status (issue #6): navigator and controllers; the primitives and monitors come next.

#![deny(unsafe_code)]

pub mod control;
pub mod io;
pub mod navigator;

pub use control::{Allocator, ControlParams, Controller, Goal, Setpoint, ThrusterModel};
pub use io::{Measurement, Nanos, VehicleIo};
pub use navigator::{Mode, NavState, Navigator, NavigatorParams};
