//! `HeartBeat(timeout)`: ok when a USBL fix arrives within the timeout.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::{Cx, secs};

/// A running watch: its deadline.
pub(crate) struct HeartBeat {
    deadline: Nanos,
}

impl Primitive<Cx<'_>> for HeartBeat {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "HeartBeat",
        kind: "condition",
        subsystem: Subsystem::Vehicle,
        doc: "Ends ok when a USBL fix arrives within the timeout, fails when none does.",
        params: &[ParamSpec::number("timeout").unit("s").min(0.0)],
    };

    fn start(a: &ActionMsg, now: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        match a.number_arg(0) {
            Some(t) if t >= 0.0 => Ok(Self {
                deadline: now + secs(t),
            }),
            _ => Err("bad arguments: HeartBeat(timeout ≥ 0)".into()),
        }
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        if cx
            .v
            .senses
            .last_usbl_arrival
            .is_some_and(|t| t >= tick.started)
        {
            Some(Outcome::ok())
        } else if tick.now >= self.deadline {
            Some(Outcome::fail("no USBL fix"))
        } else {
            None
        }
    }
}
