//! `StationKeeping`: hold the position and heading the vehicle had when it started, until
//! disabled; fails when navigation is lost.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, PrimitiveSpec, Subsystem};

use crate::context::Cx;
use crate::control::Setpoint;

/// A running instance: what it holds, once it has a fix.
pub(crate) struct StationKeeping {
    hold: Option<([f64; 2], f64)>,
}

impl Primitive<Cx<'_>> for StationKeeping {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "StationKeeping",
        kind: "behaviour",
        subsystem: Subsystem::Vehicle,
        doc: "Hold position and heading until disabled.",
        params: &[],
    };

    fn start(_: &ActionMsg, _: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        Ok(Self { hold: None })
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let c = &mut cx.v.cycle;
        if let Some(wait) = c.waiting_for_fix(tick, cx.v.params.fix_wait) {
            return wait;
        }
        let (pos, yaw) = *self.hold.get_or_insert((c.here(), c.nav.rpy[2]));
        c.claim_horizontal(tick.order, pos, Setpoint::Position(yaw));
        c.lost.then(|| Outcome::fail("lost navigation"))
    }
}
