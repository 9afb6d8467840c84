//! `ForceAbove(limit)`: ok when the wrist force exceeds the limit three control cycles in a
//! row (a collision, or an object heavier than planned); the reason says the force.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// A running watch: the limit (N) and the readings in a row above it.
pub(crate) struct ForceAbove {
    limit: f64,
    above: u32,
}

impl Primitive<Cx<'_>> for ForceAbove {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "ForceAbove",
        kind: "condition",
        subsystem: Subsystem::Arm,
        doc: "Ends ok when the wrist force exceeds a limit for three control cycles in a row: a collision, or an object heavier than planned.",
        params: &[ParamSpec::number("limit").unit("N").min(0.0)],
    };

    fn start(a: &ActionMsg, _: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        match a.number_arg(0) {
            Some(limit) if limit >= 0.0 => Ok(Self { limit, above: 0 }),
            _ => Err("bad arguments: ForceAbove(limit in N, ≥ 0)".into()),
        }
    }

    fn step(&mut self, _: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let f =
            cx.a.cycle
                .reading
                .force
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
        self.above = if f > self.limit { self.above + 1 } else { 0 };
        (self.above >= 3).then(|| Outcome::ok_because(format!("wrist force {f:.1} N")))
    }
}
