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
