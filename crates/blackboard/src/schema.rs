//! The layouts of rauvi's producers: which entries each blackboard holds. One place, so that
//! every reader and writer agrees (a disagreement is refused at `open` with `NoEntry`).

use crate::{Key, ZeroCopySend};

/// Producer `vehicle`: the vehicle architecture.
pub const VEHICLE: &str = "vehicle";

/// The navigation estimate as the blackboard holds it.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct NavRecord {
    /// Position (NED, m).
    pub position: [f64; 3],
    /// Body velocity (m/s).
    pub velocity: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
    /// Position σ (m).
    pub position_sigma: [f64; 3],
    /// Altitude (m); NaN when unknown.
    pub altitude: f64,
    /// 1 = USBL-aided, 0 = dead reckoning.
    pub usbl: u32,
    /// 1 once the filter has its first attitude.
    pub valid: u32,
}

/// The vehicle's navigation estimate (producer [`VEHICLE`]).
pub const NAV: Key<NavRecord> = Key::new(1, "nav");

/// The latest camera detection, placed on the seabed.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct TargetRecord {
    /// Where it is (north, east in the mission frame, m): the image centroid projected on
    /// the seabed with the navigation estimate and the altitude.
    pub position: [f64; 2],
    /// Its long axis' heading in the mission frame (rad).
    pub orientation: f64,
    /// Its length and width in the image (px).
    pub size: [f64; 2],
}

/// The vehicle camera's latest detection (producer [`VEHICLE`]); its stamp is the frame's.
pub const TARGET: Key<TargetRecord> = Key::new(2, "target");

/// Producer `sim`: the simulator, for observers (logs, reports) only — the architectures
/// never read it.
pub const SIM: &str = "sim";

/// The simulated world's ground truth as the blackboard holds it.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct TruthRecord {
    /// `CLOCK_MONOTONIC` at the simulation's time zero (ns): the time base every process of
    /// a distributed run shares.
    pub epoch: u64,
    /// Vehicle position (NED, m).
    pub position: [f64; 3],
    /// Vehicle orientation (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
    /// Body velocity (m/s).
    pub body_velocity: [f64; 3],
    /// World velocity (m/s).
    pub world_velocity: [f64; 3],
    /// Body rates (rad/s).
    pub body_rates: [f64; 3],
    /// Submerged fraction.
    pub submerged: f64,
    /// State of charge (0..1).
    pub battery: f64,
    /// Arm joint angles (rad).
    pub joints: [f64; 4],
    /// Jaw opening (m); NaN without jaws.
    pub opening: f64,
    /// Tool position (NED, m) and orientation (w, x, y, z); NaN without an arm.
    pub tool: [f64; 7],
    /// Object position (NED, m) and orientation (w, x, y, z); NaN without an object.
    pub object: [f64; 7],
    /// Thruster commands (the first `thruster_count`).
    pub thrusters: [f64; 8],
    /// How many thrusters.
    pub thruster_count: u32,
    /// 1 when the lights are on.
    pub lights: u32,
    /// 1 when the jaws hold the object.
    pub held: u32,
    /// Faults injected so far.
    pub faults: u32,
    /// The last one's name (UTF-8, zero-padded, cut to 32 bytes).
    pub last_fault: [u8; 32],
}

/// The simulator's ground truth (producer [`SIM`]).
pub const TRUTH: Key<TruthRecord> = Key::new(1, "truth");
