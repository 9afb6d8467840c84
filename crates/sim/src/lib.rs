//! The simulator: a Girona 500-class vehicle as a Rapier rigid body (double precision,
//! `rapier3d-f64`) with Fossen's 6-DOF hydrodynamics applied as external forces every step.
//!
//! - [`params`]: the vehicle description (defaults: Girona 500), TOML.
//! - [`hydro`]: damping, weight, buoyancy (scaled by the submerged fraction at the surface),
//!   the added-mass method, thrusters with thrust curves, saturation and first-order dynamics.
//! - [`Sim`]: the world; deterministic (same description, same steps → the same state, bit
//!   for bit; Rapier's `enhanced-determinism`).
//!
//! See `docs/sim.md` for the model, its frames and the validation figures.

#![deny(unsafe_code)]

pub mod hydro;
pub mod params;
mod world;

pub use params::{Buoyancy, ThrusterParams, VehicleParams, WaterParams};
pub use world::{Sim, VehicleTruth, WorldConfig};

/// Errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter that cannot be simulated.
    #[error("vehicle description: `{field}` {why}")]
    Params {
        /// Which.
        field: String,
        /// Why.
        why: String,
    },
    /// A description file that is not valid TOML or lacks fields.
    #[error("vehicle description: {0}")]
    Toml(String),
}
