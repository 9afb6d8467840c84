//! The vehicle architecture: the reactive layer that turns the executive's actions into
//! closed-loop behaviour. It reads sensors and commands thrusters through [`VehicleIo`] — the
//! same code runs on the simulator and on a vehicle — and never sees ground truth.
//!
//! - `navigator.rs`: EKF on position and body velocity (DVL, depth, AHRS, late USBL fixes with
//!   replay, outlier gating), dead-reckoning and USBL-aided modes.
//! - `control.rs`: cascaded position → velocity → force loops for surge, sway, heave and yaw,
//!   and thruster allocation with saturation.
//!
//! - `architecture.rs`: the vehicle primitives and monitors of the catalog, enabled and
//!   disabled by the executive's actions, reporting ok/fail events with reasons; the visual
//!   search on the camera's frames (the `vision` crate's detector).
//! - `task.rs`: the architecture as a periodic task on the blackboard.

#![deny(unsafe_code)]

mod architecture;
mod control;
mod io;
mod navigator;
mod task;

pub use architecture::{
    CameraModel, CameraTarget, Characterization, Detection, MAX_TARGET_SIZE, PRIMITIVES, Path,
    PrimitiveParams, VehicleArchitecture,
};
pub use control::{Allocator, ControlParams, Controller, Goal, Setpoint, ThrusterModel};
pub use io::{Image, Measurement, Nanos, VehicleIo};
pub use navigator::{Mode, NavState, NavStats, Navigator, NavigatorParams};
pub use task::{NAV, NavRecord, TARGET, TargetRecord, VehicleTask};
