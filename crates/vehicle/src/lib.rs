//! The vehicle architecture: the reactive layer that turns the executive's actions into
//! closed-loop behaviour. It reads sensors and commands thrusters through [`VehicleIo`] — the
//! same code runs on the simulator and on a vehicle — and never sees ground truth.
//!
//! - `navigator.rs`: EKF on position and body velocity (DVL, depth, AHRS, late USBL fixes with
//!   replay, outlier gating), dead-reckoning and USBL-aided modes.
//! - `control.rs`: cascaded position → velocity → force loops for surge, sway, heave and yaw,
//!   and thruster allocation with saturation.
//! - `architecture.rs`: the architecture around its primitives — navigation in, the visual
//!   search on the camera's frames (the `vision` crate's detector), the axes' claims to
//!   thrusters out, the vehicle's own surfacing on a lost link.
//! - `primitives/`: one file per primitive of the catalog's `vehicle` subsystem (its catalog
//!   entry, start, step and outcome), and the list the dispatch and [`PRIMITIVES`] come from.
//! - `context.rs`: what a primitive sees — the vehicle's state, this cycle, the axes' claims.
//! - `params.rs`, `camera_model.rs`, `characterization.rs`, `track.rs`, `path.rs`: the
//!   primitives' parameters, the camera's geometry, the target as characterised, the fused
//!   detections, the search and survey paths.
//! - `task.rs`: the architecture as a periodic task on the blackboard.

#![deny(unsafe_code)]

mod architecture;
mod camera_model;
mod characterization;
mod context;
mod control;
mod io;
mod navigator;
mod params;
mod path;
mod primitives;
mod task;
mod track;

use aal::Dispatch;
use mission::PrimitiveSpec;

pub use architecture::VehicleArchitecture;
pub use camera_model::{CameraModel, CameraTarget};
pub use characterization::{Characterization, MAX_TARGET_SIZE};
pub use control::{Allocator, ControlParams, Controller, Goal, Setpoint, ThrusterModel};
pub use io::{Image, Measurement, VehicleIo};
pub use navigator::{Mode, NavState, NavStats, Navigator, NavigatorParams};
pub use params::PrimitiveParams;
pub use path::Path;
pub use task::{NAV, NavRecord, TARGET, TargetRecord, VehicleTask};
pub use track::Detection;

/// The primitives this architecture provides, as the catalog's entries (the catalog file's
/// `vehicle` entries are generated from them; the AAL checks missions against their names).
pub const PRIMITIVES: &[PrimitiveSpec] =
    <primitives::VehiclePrimitive as Dispatch<context::Cx<'static>>>::SPECS;
