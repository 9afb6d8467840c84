//! The simulator: a Girona 500-class vehicle as a Rapier rigid body (double precision,
//! `rapier3d-f64`) with Fossen's 6-DOF hydrodynamics applied as external forces every step.
//!
//! - `params.rs`: the vehicle description (defaults: Girona 500), TOML.
//! - [`hydro`]: damping, weight, buoyancy (scaled by the submerged fraction at the surface),
//!   the added-mass method, thrusters with thrust curves, saturation and first-order dynamics.
//! - [`Sim`]: the world; deterministic (same description, same steps → the same state, bit
//!   for bit; Rapier's `enhanced-determinism`).
//!
//! See `docs/sim.md` for the model, its frames and the validation figures.

#![deny(unsafe_code)]

mod arm;
mod grasp;
pub mod hydro;
mod params;
mod render;
mod scenario;
pub mod seabed;
mod sensors;
mod world;

/// Collision groups: the hull and the arm's links do not collide with each other (the arm is
/// mounted against the hull); both collide with the world (seabed, obstacles, the object).
pub(crate) mod groups {
    use rapier3d_f64::prelude::{Group, InteractionGroups, InteractionTestMode};

    const HULL: Group = Group::GROUP_1;
    const ARM: Group = Group::GROUP_2;
    /// The world's group (ray casts of the echo sounder look for it).
    pub const WORLD: Group = Group::GROUP_3;

    /// The vehicle's hull.
    pub fn hull() -> InteractionGroups {
        InteractionGroups::new(HULL, WORLD, InteractionTestMode::And)
    }
    /// The arm's links.
    pub fn arm() -> InteractionGroups {
        InteractionGroups::new(ARM, WORLD, InteractionTestMode::And)
    }
    /// Everything else.
    pub fn world() -> InteractionGroups {
        InteractionGroups::new(WORLD, Group::ALL, InteractionTestMode::And)
    }
}

pub use arm::{Arm, ArmParams, JointParams, joint_transform, link_transform};
pub use grasp::{ATTACH_STEPS, CONTACT_DISTANCE, Gripper, JawParams, Object, ObjectParams};
pub use params::{
    Buoyancy, CameraParams, GIRONA500_TOML, ThrusterParams, VehicleDescription, VehicleParams,
    WaterParams,
};
pub use render::{
    AUTO_EXPOSURE_CLIP, AUTO_EXPOSURE_MEAN, Body, Frame, Optics, Renderer, camera_of,
};
pub use scenario::{BatteryParams, DEFAULT_SCENARIO, FaultKind, FaultSpec, Scenario, Simulation};
pub use sensors::{ArmTruth, Environment, Reading, SensorParams, Sensors};
pub use world::{Obstacle, Sim, VehicleTruth, WorldConfig};

/// Errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter that cannot be simulated.
    #[error("`{field}` {why}")]
    Params {
        /// Which.
        field: String,
        /// Why.
        why: String,
    },
    /// A file that is not valid TOML, lacks fields or has unknown ones.
    #[error("{what}: {detail}")]
    Toml {
        /// Which kind of file.
        what: &'static str,
        /// What the parser said (line, column, field).
        detail: String,
    },
}
