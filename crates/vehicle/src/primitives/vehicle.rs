//! `Vehicle(ON|OFF)`: switches the thrusters' control on or off.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, ParamType, PrimitiveSpec, Subsystem};

use super::no_command;
use crate::context::Cx;

/// The command.
pub(crate) struct Vehicle;

impl Primitive<Cx<'_>> for Vehicle {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Vehicle",
        kind: "command",
        subsystem: Subsystem::Vehicle,
        doc: "Switch the vehicle architecture on or off.",
        params: &[ParamSpec::of("state", ParamType::ON_OFF)],
    };

    fn start(a: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        match a.text_arg(0).as_deref() {
            Some("ON") => cx.v.on = true,
            Some("OFF") => {
                cx.v.on = false;
                cx.v.looking_for = None;
                cx.io.set_thrusters(&vec![0.0; cx.v.alloc.len()]);
            }
            arg => return Err(no_command(Self::SPEC.name, arg)),
        }
        Ok(Self)
    }

    fn step(&mut self, _: &Tick, _: &mut Cx<'_>) -> Option<Outcome> {
        None
    }
}
