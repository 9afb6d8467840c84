//! `WaterLeakage`: ok when a leak detector sees water.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// A running watch.
pub(crate) struct WaterLeakage;

impl Primitive<Cx<'_>> for WaterLeakage {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "WaterLeakage",
        kind: "condition",
        subsystem: Subsystem::Vehicle,
        doc: "Ends ok when a leak sensor detects water.",
        params: &[],
    };

    fn start(_: &ActionMsg, _: Nanos, _: &mut Cx<'_>) -> Result<Self, String> {
        Ok(Self)
    }

    fn step(&mut self, _: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        cx.v.senses.leak.then(Outcome::ok)
    }
}
