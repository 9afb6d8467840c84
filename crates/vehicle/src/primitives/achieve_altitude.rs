//! `AchieveAltitude(altitude)`: dive or climb to an altitude above the seabed; ok once within
//! tolerance for the tolerance's time.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::{Cx, secs};
use crate::control::Setpoint;

/// A running instance: the altitude, and since when it has been within tolerance.
pub(crate) struct AchieveAltitude {
    target: f64,
    since: Option<Nanos>,
}

impl Primitive<Cx<'_>> for AchieveAltitude {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "AchieveAltitude",
        kind: "action",
        subsystem: Subsystem::Vehicle,
        doc: "Dive or climb to an altitude above the seabed; ok when within tolerance.",
        params: &[ParamSpec::number("altitude").unit("m").min(0.0)],
    };

    fn start(a: &ActionMsg, _: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        match a.number_arg(0) {
            Some(t) if t > 0.0 => Ok(Self {
                target: t,
                since: None,
            }),
            _ => Err("bad arguments: AchieveAltitude(altitude > 0)".into()),
        }
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let (p, c) = (&cx.v.params, &mut cx.v.cycle);
        match c.depth_for(self.target) {
            Some(d) => c.claim_vertical(tick.order, Setpoint::Position(d)),
            // No bottom in sight yet: descend slowly.
            None => c.claim_vertical(tick.order, Setpoint::Velocity(0.2)),
        }
        let within = c
            .nav
            .altitude
            .is_some_and(|a| (a - self.target).abs() < p.altitude_tolerance[0]);
        match (within, self.since) {
            (true, None) => self.since = Some(tick.now),
            (false, _) => self.since = None,
            _ => {}
        }
        let timeout = tick.elapsed() > secs(p.slack * 3.0);
        if self
            .since
            .is_some_and(|s| tick.now - s >= secs(p.altitude_tolerance[1]))
        {
            Some(Outcome::ok())
        } else if timeout {
            Some(Outcome::fail("timeout"))
        } else {
            None
        }
    }
}
