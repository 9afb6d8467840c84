//! `Camera(ON|OFF)`: the mission's recording with the downward camera (the camera is also on
//! while the vision looks for a target, whatever this says).

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, ParamType, PrimitiveSpec, Subsystem};

use super::no_command;
use crate::context::Cx;

/// The command.
pub(crate) struct Camera;

impl Primitive<Cx<'_>> for Camera {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Camera",
        kind: "command",
        subsystem: Subsystem::Vehicle,
        doc: "Start or stop recording images with the downward camera (at the rate of the vehicle description; the log keeps each image with the navigation estimate at its time).",
        params: &[ParamSpec::of("state", ParamType::ON_OFF)],
    };

    fn start(a: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        match a.text_arg(0).as_deref() {
            Some(s @ ("ON" | "OFF")) => {
                cx.v.recording = s == "ON";
                cx.v.switch_camera(cx.io);
                Ok(Self)
            }
            arg => Err(no_command(Self::SPEC.name, arg)),
        }
    }

    fn step(&mut self, _: &Tick, _: &mut Cx<'_>) -> Option<Outcome> {
        None
    }
}
