//! `Goto(x, y)`: go to a horizontal position (north, east in the mission frame), facing it;
//! ok within `position_tolerance`, fails when navigation is lost or after the time a
//! `min_progress` speed would take plus `slack`.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::{Cx, secs};
use crate::control::Setpoint;

/// A running instance: where to, and until when.
pub(crate) struct Goto {
    target: [f64; 2],
    deadline: Nanos,
}

impl Primitive<Cx<'_>> for Goto {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Goto",
        kind: "action",
        subsystem: Subsystem::Vehicle,
        doc: "Go to a horizontal position (north, east in the mission frame); ok when within tolerance.",
        params: &[
            ParamSpec::number("x").unit("m"),
            ParamSpec::number("y").unit("m"),
        ],
    };

    fn start(a: &ActionMsg, now: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        let (Some(x), Some(y)) = (a.number_arg(0), a.number_arg(1)) else {
            return Err("bad arguments: Goto(x, y)".into());
        };
        let p = &cx.v.params;
        let d = cx.v.last_nav.map_or(0.0, |n| {
            ((x - n.position[0]).powi(2) + (y - n.position[1]).powi(2)).sqrt()
        });
        // Leaving for elsewhere: the vision stops looking for a target here.
        cx.v.looking_for = None;
        Ok(Self {
            target: [x, y],
            deadline: now + secs(d / p.min_progress + p.slack),
        })
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let (p, c) = (&cx.v.params, &mut cx.v.cycle);
        if let Some(wait) = c.waiting_for_fix(tick, p.fix_wait) {
            return wait;
        }
        let (here, target) = (c.here(), self.target);
        let heading = (target[1] - here[1]).atan2(target[0] - here[0]);
        let d = ((target[0] - here[0]).powi(2) + (target[1] - here[1]).powi(2)).sqrt();
        let yaw = if d > 1.0 {
            Setpoint::Position(heading)
        } else {
            Setpoint::Position(c.nav.rpy[2])
        };
        // A point no farther ahead than makes the position loop ask for `goto_speed` (at
        // full speed, a vehicle carrying an object under its bow pitched 26° nose down and
        // sank to 1.7 m on the way back).
        let reach = p.goto_speed / p.goto_gain;
        let point = if d > reach {
            let k = reach / d;
            [
                here[0] + k * (target[0] - here[0]),
                here[1] + k * (target[1] - here[1]),
            ]
        } else {
            target
        };
        c.claim_horizontal(tick.order, point, yaw);
        if c.lost {
            Some(Outcome::fail("lost navigation"))
        } else if d < p.position_tolerance {
            Some(Outcome::ok())
        } else if tick.now > self.deadline {
            Some(Outcome::fail("timeout"))
        } else {
            None
        }
    }
}
