//! The robot interface: what the vehicle architecture reads and commands. The simulator and a
//! hardware driver both implement [`VehicleIo`]; the architecture never sees more.

use mission::Nanos;

/// One sensor measurement, stamped with the time it is true.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measurement {
    /// Body velocity over the seabed (m/s); only sent with bottom lock.
    Dvl {
        /// When.
        stamp: Nanos,
        /// u, v, w.
        velocity: [f64; 3],
    },
    /// Depth from pressure (m).
    Depth {
        /// When.
        stamp: Nanos,
        /// Depth.
        depth: f64,
    },
    /// Attitude (rad) and body rates (rad/s).
    Ahrs {
        /// When.
        stamp: Nanos,
        /// Roll, pitch, yaw.
        rpy: [f64; 3],
        /// p, q, r.
        rates: [f64; 3],
    },
    /// A USBL fix: where the vehicle was at `stamp` (NED, m). It arrives late.
    Usbl {
        /// When the vehicle was there.
        stamp: Nanos,
        /// NED position.
        position: [f64; 3],
    },
    /// A GPS fix at the surface: north, east (m, the mission frame).
    Gps {
        /// When.
        stamp: Nanos,
        /// North, east.
        position: [f64; 2],
    },
    /// Altitude above the seabed (m); `None` out of range.
    Altitude {
        /// When.
        stamp: Nanos,
        /// Altitude.
        altitude: Option<f64>,
    },
    /// Battery, leak detectors, internal temperature.
    Safety {
        /// When.
        stamp: Nanos,
        /// State of charge (0..1).
        battery: f64,
        /// Water inside.
        leak: bool,
        /// °C.
        temperature: f64,
    },
}

/// A frame of the downward camera: 8-bit grey levels, row-major, row 0 forward, column 0 to
/// port (the image's u starboard, v aft).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// When it was exposed.
    pub stamp: Nanos,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// `width × height` grey levels.
    pub pixels: Vec<u8>,
}

impl Measurement {
    /// When it is true.
    pub fn stamp(&self) -> Nanos {
        match *self {
            Measurement::Dvl { stamp, .. }
            | Measurement::Depth { stamp, .. }
            | Measurement::Ahrs { stamp, .. }
            | Measurement::Usbl { stamp, .. }
            | Measurement::Gps { stamp, .. }
            | Measurement::Altitude { stamp, .. }
            | Measurement::Safety { stamp, .. } => stamp,
        }
    }
}

/// What a vehicle's driver provides.
pub trait VehicleIo {
    /// The current time.
    fn now(&self) -> Nanos;
    /// Measurements that arrived since the last call, in arrival order.
    fn measurements(&mut self, out: &mut Vec<Measurement>);
    /// Thruster commands in [−1, 1], in the order of the vehicle's thruster list.
    fn set_thrusters(&mut self, commands: &[f64]);
    /// Switches the camera lights.
    fn set_lights(&mut self, on: bool);
    /// Starts or stops the downward camera's frames (at its rate).
    fn set_camera(&mut self, on: bool);
    /// The camera's frames that arrived since the last call, in order.
    fn images(&mut self, out: &mut Vec<Image>);
}
