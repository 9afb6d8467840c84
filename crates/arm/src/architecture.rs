//! The arm architecture: the primitives of the catalog's `arm` subsystem (`primitives/`,
//! one file each), run from the executive's actions by the AAL's shared skeleton
//! ([`aal::Tasks`]), reporting their events; the joint and jaw loops around them.
//!
//! In a control cycle the running instances step in the order they were enabled; each may
//! set the joints' target and the jaws' speed, the last one to set it wins. With no target
//! the arm holds its park pose after `Manipulator(ON)` until a primitive moves it, else it
//! stops; once the jaws closed on something they keep squeezing until told otherwise.

use aal::{ActionMsg, EventMsg, Handled, Tasks};
use mission::Nanos;

use crate::context::{Arm, Cx, Cycle};
use crate::io::{ArmIo, VehiclePose};
use crate::kinematics::ArmModel;
use crate::params::ArmPrimitiveParams;
use crate::primitives::ArmPrimitive;

/// The fingers' mid-length beyond the tool point (m): where a grasp holds the object.
pub const FINGER_MID: f64 = 0.06;

/// The arm architecture.
pub struct ArmArchitecture {
    tasks: Tasks<ArmPrimitive>,
    a: Arm,
}

impl ArmArchitecture {
    /// The architecture for `model`; it starts off (`Manipulator(ON)` switches it on).
    pub fn new(model: ArmModel, params: ArmPrimitiveParams) -> Self {
        Self {
            tasks: Tasks::new("arm"),
            a: Arm {
                model,
                params,
                on: false,
                last: None,
                inbox: Vec::new(),
                hold_jaws: false,
                parked: false,
                hand_opening: None,
                object_heading: None,
                cycle: Cycle::default(),
            },
        }
    }

    /// Tasks running now.
    pub fn active_tasks(&self) -> Vec<u32> {
        self.tasks.ids()
    }

    /// Applies an action; returns the events it causes at once (a primitive that cannot
    /// start fails with the reason).
    pub fn handle(&mut self, now: Nanos, a: &ActionMsg, io: &mut dyn ArmIo) -> Vec<EventMsg> {
        match self.tasks.handle(now, a, &mut Cx { a: &mut self.a, io }) {
            Handled::Refused(e) => vec![*e],
            Handled::Enabled | Handled::Disabled | Handled::Executed => Vec::new(),
        }
    }

    /// One control step: readings in, joint and jaw commands out, events of primitives that
    /// ended. `vehicle` is the navigator's latest estimate.
    pub fn step(
        &mut self,
        now: Nanos,
        io: &mut dyn ArmIo,
        vehicle: Option<&VehiclePose>,
    ) -> Vec<EventMsg> {
        let a = &mut self.a;
        io.readings(&mut a.inbox);
        if let Some(r) = a.inbox.drain(..).next_back() {
            a.last = Some(r);
        }
        let Some(r) = a.last else {
            return Vec::new();
        };
        a.cycle = Cycle {
            reading: r,
            vehicle: vehicle.copied(),
            joint_target: None,
            jaw_speed: None,
        };
        let mut events = Vec::new();
        self.tasks.step(now, &mut Cx { a, io }, &mut events);
        let a = &mut self.a;
        let (p, q) = (&a.params, r.joints);
        let Cycle {
            mut joint_target,
            jaw_speed,
            ..
        } = a.cycle;
        if let Some(j) = jaw_speed {
            a.hold_jaws = j < 0.0;
        }
        if !a.on {
            io.set_joint_velocities(&[0.0; 4]);
            io.set_jaw_velocity(0.0);
            return events;
        }
        if joint_target.is_some() {
            a.parked = false;
        } else if a.parked {
            joint_target = Some([p.park[0], p.park[1], p.park[2], q[3]]);
        }
        let v: Vec<f64> = match joint_target {
            Some(t) => q
                .iter()
                .zip(&t)
                .map(|(a, b)| {
                    let e = wrap(b - a);
                    if e.abs() < 0.003 {
                        0.0
                    } else {
                        (p.joint_gain * e).clamp(-p.max_speed, p.max_speed)
                    }
                })
                .collect(),
            None => vec![0.0; 4],
        };
        io.set_joint_velocities(&v);
        io.set_jaw_velocity(jaw_speed.unwrap_or(if a.hold_jaws { -p.jaw[2] } else { 0.0 }));
        events
    }
}

/// `a` wrapped to [-π, π).
fn wrap(a: f64) -> f64 {
    let t = (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
    t - std::f64::consts::PI
}
