//! The arm's interface: what its architecture reads ([`ArmReading`], the vehicle's
//! [`VehiclePose`] with the camera's target) and commands ([`ArmIo`]).

use mission::Nanos;

/// What the arm's driver reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArmReading {
    /// When.
    pub stamp: Nanos,
    /// Joint angles (rad).
    pub joints: [f64; 4],
    /// Opening between the fingers (m).
    pub opening: f64,
    /// Each finger touches something.
    pub contact: [bool; 2],
    /// Wrist force in the tool frame (N).
    pub force: [f64; 3],
}

/// Where the vehicle is, as its navigator says (the arm needs it to find a target given in
/// the mission frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehiclePose {
    /// NED position (m).
    pub position: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
    /// Altitude above the seabed (m).
    pub altitude: Option<f64>,
    /// The vehicle camera's latest detection on the seabed, if fresh.
    pub target: Option<Seen>,
}

/// A camera detection placed on the seabed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    /// North, east (m, mission frame).
    pub position: [f64; 2],
    /// The long axis' heading in the mission frame (rad).
    pub orientation: f64,
}

/// What an arm driver provides.
pub trait ArmIo {
    /// Readings since the last call (the newest last).
    fn readings(&mut self, out: &mut Vec<ArmReading>);
    /// Joint velocity commands (rad/s).
    fn set_joint_velocities(&mut self, v: &[f64]);
    /// Jaw opening speed (m/s, negative closes).
    fn set_jaw_velocity(&mut self, v: f64);
}
