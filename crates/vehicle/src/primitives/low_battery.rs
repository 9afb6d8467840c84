//! `LowBattery(level %)`: ok when the battery's charge falls below the level.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// A running watch: the level (0..1).
pub(crate) struct LowBattery {
    level: f64,
}

impl Primitive<Cx<'_>> for LowBattery {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "LowBattery",
        kind: "condition",
        subsystem: Subsystem::Vehicle,
        doc: "Ends ok when the battery charge falls below a level.",
        params: &[ParamSpec::number("level").unit("%").min(0.0).max(100.0)],
    };

    fn start(a: &ActionMsg, _: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        match a.number_arg(0) {
            Some(l) => Ok(Self { level: l / 100.0 }),
            None => Err("bad arguments: LowBattery(level %)".into()),
        }
    }

    fn step(&mut self, _: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        cx.v.senses
            .battery
            .is_some_and(|b| b < self.level)
            .then(Outcome::ok)
    }
}
