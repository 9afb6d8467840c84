//! `SurfaceOnLostLink(timeout)`: the vehicle's own safety on a lost link. While it runs and
//! the executive is not heard for longer than the timeout (wall clock), every running
//! primitive ends and the vehicle surfaces by itself (`VehicleArchitecture`'s `lost_link`
//! acts on it before the primitives step).

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// A running watch: how long a silence it takes (s).
pub(crate) struct SurfaceOnLostLink {
    pub(crate) timeout: f64,
}

impl Primitive<Cx<'_>> for SurfaceOnLostLink {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "SurfaceOnLostLink",
        kind: "condition",
        subsystem: Subsystem::Vehicle,
        doc: "The vehicle's own safety on a lost link: while it runs, when the executive is not heard for `timeout` s (wall clock), every running vehicle primitive fails, the vehicle surfaces by itself, and this ends ok.",
        params: &[ParamSpec::number("timeout").unit("s").min(0.0)],
    };

    fn start(a: &ActionMsg, _: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        match a.number_arg(0) {
            Some(t) if t > 0.0 => Ok(Self { timeout: t }),
            _ => Err("bad arguments: SurfaceOnLostLink(timeout > 0)".into()),
        }
    }

    fn step(&mut self, _: &Tick, _: &mut Cx<'_>) -> Option<Outcome> {
        None
    }
}
