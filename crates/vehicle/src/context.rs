//! What a vehicle primitive sees ([`Cx`]): the vehicle's state besides its running instances
//! ([`Vehicle`]: navigation, senses, the camera's target, the switches), this control cycle
//! ([`Cycle`]: the estimate, the axes claimed so far) and the I/O.
//!
//! Each enabled primitive instance claims axes: *vertical* and/or *horizontal* (position and
//! heading). The most recently enabled claimant of an axis drives it
//! (`Cycle::claim_vertical`, `Cycle::claim_horizontal`).

use aal::{Outcome, Tick};
use mission::Nanos;

use crate::camera_model::CameraTarget;
use crate::characterization::Characterization;
use crate::control::{Allocator, Controller, Setpoint};
use crate::io::{Image, Measurement, VehicleIo};
use crate::navigator::{Mode, NavState, Navigator};
use crate::params::PrimitiveParams;
use crate::track::{Detection, Track};

/// Seconds as nanoseconds (negative: zero).
pub(crate) fn secs(s: f64) -> Nanos {
    (s.max(0.0) * 1e9) as Nanos
}

/// What the architecture knows besides navigation.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Senses {
    pub(crate) battery: Option<f64>,
    /// The first battery reading (when, state of charge): the drain rate so far.
    pub(crate) battery_first: Option<(Nanos, f64)>,
    pub(crate) leak: bool,
    pub(crate) last_usbl_arrival: Option<Nanos>,
    pub(crate) target: Option<CameraTarget>,
    /// The vision looked at a frame this cycle (`target` is its finding).
    pub(crate) looked: bool,
    pub(crate) altitude_seen: Option<Nanos>,
}

/// A vertical claim: who (its order) and the setpoint.
pub(crate) type Vertical = Option<(u64, Setpoint)>;
/// A horizontal claim: who, the position (north, east) and the heading's setpoint.
pub(crate) type Horizontal = Option<(u64, [f64; 2], Setpoint)>;

/// This control cycle, as the primitives step in it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cycle {
    /// The navigation estimate.
    pub(crate) nav: NavState,
    /// Lost: it had a fix and its σ has grown past the limit (before the first fix the
    /// position is unknown, not lost).
    pub(crate) lost: bool,
    /// Seconds since the last cycle.
    pub(crate) dt: f64,
    /// The axes claimed so far.
    pub(crate) vertical: Vertical,
    pub(crate) horizontal: Horizontal,
}

impl Default for Cycle {
    fn default() -> Self {
        Self {
            nav: NavState {
                stamp: 0,
                position: [0.0; 3],
                velocity: [0.0; 3],
                rpy: [0.0; 3],
                rates: [0.0; 3],
                position_sigma: [0.0; 3],
                altitude: None,
                mode: Mode::DeadReckoning,
                valid: false,
            },
            lost: false,
            dt: 0.1,
            vertical: None,
            horizontal: None,
        }
    }
}

/// The vehicle architecture's state besides its running instances.
pub(crate) struct Vehicle {
    pub(crate) nav: Navigator,
    pub(crate) ctl: Controller,
    pub(crate) alloc: Allocator,
    pub(crate) params: PrimitiveParams,
    /// `Vehicle(ON)`: the thrusters are driven.
    pub(crate) on: bool,
    pub(crate) lights: bool,
    pub(crate) senses: Senses,
    pub(crate) inbox: Vec<Measurement>,
    pub(crate) last_step: Option<Nanos>,
    pub(crate) last_nav: Option<NavState>,
    /// The depth an unclaimed vertical axis holds while a horizontal primitive runs.
    pub(crate) depth_hold: Option<f64>,
    /// The last cycle's camera detection.
    pub(crate) detection: Option<Detection>,
    /// The target the vision looks for (from a `SearchObject` until the vehicle leaves it).
    pub(crate) looking_for: Option<Characterization>,
    /// The mission's `Camera(ON)`.
    pub(crate) recording: bool,
    /// What the camera was last told.
    pub(crate) camera_on: bool,
    /// Frames received this cycle.
    pub(crate) frames: Vec<Image>,
    /// The detections of one target, fused.
    pub(crate) track: Option<Track>,
    /// How long the executive has not been heard (its link's measure; `None`: unknown).
    pub(crate) executive_silence: Option<std::time::Duration>,
    /// Surfacing on its own after a lost link (`SurfaceOnLostLink`), holding this position
    /// once it has one, until the executive starts something again.
    pub(crate) failsafe: Option<Option<[f64; 2]>>,
    /// The control cycle being stepped.
    pub(crate) cycle: Cycle,
}

impl Vehicle {
    /// The camera on while the mission records or the vision looks for a target.
    pub(crate) fn switch_camera(&mut self, io: &mut dyn VehicleIo) {
        let on = self.recording || self.looking_for.is_some();
        if on != self.camera_on {
            self.camera_on = on;
            io.set_camera(on);
        }
    }
}

impl Cycle {
    /// The horizontal position (north, east).
    pub(crate) fn here(&self) -> [f64; 2] {
        [self.nav.position[0], self.nav.position[1]]
    }

    /// The depth that puts the vehicle at `altitude`, if the seabed is in sight.
    pub(crate) fn depth_for(&self, altitude: f64) -> Option<f64> {
        self.nav
            .altitude
            .map(|a| self.nav.position[2] + a - altitude)
    }

    /// Claims the vertical axis for the instance of `order`.
    pub(crate) fn claim_vertical(&mut self, order: u64, s: Setpoint) {
        self.vertical = claim(self.vertical, order, s);
    }

    /// Claims the horizontal axes for the instance of `order`: position `ne`, heading `yaw`.
    pub(crate) fn claim_horizontal(&mut self, order: u64, ne: [f64; 2], yaw: Setpoint) {
        self.horizontal = claim_h(self.horizontal, order, ne, yaw);
    }

    /// Before the navigator's first fix, a primitive that moves in the plane waits (it
    /// neither drives on a position it does not have nor holds one it would capture
    /// wrong): `Some(None)` while it waits, `Some(Some(fail))` after `fix_wait` (s);
    /// `None` once there is a fix.
    pub(crate) fn waiting_for_fix(&self, tick: &Tick, fix_wait: f64) -> Option<Option<Outcome>> {
        if self.nav.valid {
            return None;
        }
        Some(
            (tick.elapsed() > secs(fix_wait))
                .then(|| Outcome::fail("no position fix (GPS at the surface, or USBL)")),
        )
    }
}

/// What a vehicle primitive starts and steps in: the vehicle's state and its I/O.
pub(crate) struct Cx<'a> {
    pub(crate) v: &'a mut Vehicle,
    pub(crate) io: &'a mut dyn VehicleIo,
}

pub(crate) fn claim(cur: Vertical, order: u64, s: Setpoint) -> Vertical {
    match cur {
        Some((o, _)) if o > order => cur,
        _ => Some((order, s)),
    }
}

pub(crate) fn claim_h(cur: Horizontal, order: u64, ne: [f64; 2], yaw: Setpoint) -> Horizontal {
    match cur {
        Some((o, _, _)) if o > order => cur,
        _ => Some((order, ne, yaw)),
    }
}
