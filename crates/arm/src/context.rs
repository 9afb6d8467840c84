//! What an arm primitive sees ([`Cx`]): the arm's state besides its running instances
//! ([`Arm`]: the model, the switches, the hand's shape), this control cycle ([`Cycle`]: the
//! reading, the vehicle's pose, the joint and jaw targets set so far) and the I/O.

use aal::Tick;
use nalgebra::Matrix3;

use crate::io::{ArmIo, ArmReading, VehiclePose};
use crate::kinematics::ArmModel;
use crate::params::ArmPrimitiveParams;

/// This control cycle, as the primitives step in it.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Cycle {
    /// The arm's latest reading.
    pub(crate) reading: ArmReading,
    /// The vehicle's pose, if its navigation is fresh.
    pub(crate) vehicle: Option<VehiclePose>,
    /// The joints' target, if a primitive set one.
    pub(crate) joint_target: Option<[f64; 4]>,
    /// The jaws' speed, if a primitive set one.
    pub(crate) jaw_speed: Option<f64>,
}

/// The arm architecture's state besides its running instances.
pub(crate) struct Arm {
    pub(crate) model: ArmModel,
    pub(crate) params: ArmPrimitiveParams,
    /// `Manipulator(ON)`.
    pub(crate) on: bool,
    pub(crate) last: Option<ArmReading>,
    pub(crate) inbox: Vec<ArmReading>,
    pub(crate) hold_jaws: bool,
    /// Parked: hold the park pose until a primitive moves the arm.
    pub(crate) parked: bool,
    /// The jaw opening from `ReshapeHand`, which `ReachTarget` restores.
    pub(crate) hand_opening: Option<f64>,
    /// The object's long-axis heading (mission frame) from `ReshapeHand`: the jaws keep the
    /// fingers across it while reaching.
    pub(crate) object_heading: Option<f64>,
    /// The control cycle being stepped.
    pub(crate) cycle: Cycle,
}

impl Arm {
    /// Refuses what moves the arm while it is off.
    pub(crate) fn require_on(&self) -> Result<(), String> {
        if self.on {
            Ok(())
        } else {
            Err("the manipulator is off".into())
        }
    }

    /// Whether the instance has run past the primitives' time limit.
    pub(crate) fn timed_out(&self, tick: &Tick) -> bool {
        tick.elapsed() > (self.params.timeout * 1e9) as u64
    }
}

/// What an arm primitive starts and steps in: the arm's state and its I/O.
pub(crate) struct Cx<'a> {
    pub(crate) a: &'a mut Arm,
    pub(crate) io: &'a mut dyn ArmIo,
}

/// Body to NED rotation for roll, pitch, yaw (ZYX: `Rz(ψ)·Ry(θ)·Rx(φ)`).
pub(crate) fn rotation(rpy: [f64; 3]) -> Matrix3<f64> {
    nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

/// The heading (rad, body frame) the fingers' axis must take to close across an object
/// whose long axis heads `object` (mission frame), seen from a vehicle heading
/// `vehicle_yaw`.
pub(crate) fn across(object: f64, vehicle_yaw: f64) -> f64 {
    object + std::f64::consts::FRAC_PI_2 - vehicle_yaw
}
