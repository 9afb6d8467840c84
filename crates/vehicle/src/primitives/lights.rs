//! `Lights(ON|OFF)`: the lights for the downward camera.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, ParamType, PrimitiveSpec, Subsystem};

use super::no_command;
use crate::context::Cx;

/// The command.
pub(crate) struct Lights;

impl Primitive<Cx<'_>> for Lights {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Lights",
        kind: "command",
        subsystem: Subsystem::Vehicle,
        doc: "Switch the lights for the downward camera.",
        params: &[ParamSpec::of("state", ParamType::ON_OFF)],
    };

    fn start(a: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        match a.text_arg(0).as_deref() {
            Some(s @ ("ON" | "OFF")) => {
                cx.v.lights = s == "ON";
                cx.io.set_lights(cx.v.lights);
                Ok(Self)
            }
            arg => Err(no_command(Self::SPEC.name, arg)),
        }
    }

    fn step(&mut self, _: &Tick, _: &mut Cx<'_>) -> Option<Outcome> {
        None
    }
}
