//! `Manipulator(ON|OFF)`: switches the arm on (it folds to its park pose until a primitive
//! moves it: the vehicle may move, the tool must be clear of the seabed) or off (joints and
//! jaws stop).

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, ParamType, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// The command.
pub(crate) struct Manipulator;

impl Primitive<Cx<'_>> for Manipulator {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Manipulator",
        kind: "command",
        subsystem: Subsystem::Arm,
        doc: "Switch the arm architecture on or off.",
        params: &[ParamSpec::of("state", ParamType::ON_OFF)],
    };

    fn start(a: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        match a.text_arg(0).as_deref() {
            Some("ON") => {
                cx.a.parked = true;
                cx.a.on = true;
            }
            Some("OFF") => {
                cx.a.on = false;
                cx.io.set_joint_velocities(&[0.0; 4]);
                cx.io.set_jaw_velocity(0.0);
            }
            other => {
                return Err(format!(
                    "Manipulator takes ON or OFF, not {}",
                    other.unwrap_or("nothing")
                ));
            }
        }
        Ok(Self)
    }

    fn step(&mut self, _: &Tick, _: &mut Cx<'_>) -> Option<Outcome> {
        None
    }
}
