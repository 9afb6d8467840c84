//! `KeepAltitude(altitude)`: hold an altitude above the seabed until disabled; fails when the
//! altitude has not been measured for `altitude_lost` seconds.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::{Cx, secs};
use crate::control::Setpoint;

/// A running instance: the altitude.
pub(crate) struct KeepAltitude {
    target: f64,
}

impl Primitive<Cx<'_>> for KeepAltitude {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "KeepAltitude",
        kind: "behaviour",
        subsystem: Subsystem::Vehicle,
        doc: "Hold an altitude above the seabed until disabled; fails if the altitude cannot be measured.",
        params: &[ParamSpec::number("altitude").unit("m").min(0.0)],
    };

    fn start(a: &ActionMsg, _: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        match a.number_arg(0) {
            Some(t) if t > 0.0 => Ok(Self { target: t }),
            _ => Err("bad arguments: KeepAltitude(altitude > 0)".into()),
        }
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let c = &mut cx.v.cycle;
        match c.depth_for(self.target) {
            Some(d) => c.claim_vertical(tick.order, Setpoint::Position(d)),
            None => c.claim_vertical(tick.order, Setpoint::Velocity(0.0)),
        }
        let seen = cx.v.senses.altitude_seen.unwrap_or(tick.started);
        (tick.now.saturating_sub(seen) > secs(cx.v.params.altitude_lost))
            .then(|| Outcome::fail("altitude lost"))
    }
}
