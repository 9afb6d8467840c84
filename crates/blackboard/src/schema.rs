//! The layouts of rauvi's producers: which entries each blackboard holds. One place, so that
//! every reader and writer agrees (a disagreement is refused at `open` with `NoEntry`).

use crate::{Key, ZeroCopySend};

/// Producer `vehicle`: the vehicle architecture.
pub const VEHICLE: &str = "vehicle";

/// The navigation estimate as the blackboard holds it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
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
