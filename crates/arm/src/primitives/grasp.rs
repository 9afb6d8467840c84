//! `Grasp`: close the jaws until both fingers touch and hold for half a second; fails when
//! they close on nothing.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// A running instance: since when both fingers have touched.
pub(crate) struct Grasp {
    firm_since: Option<Nanos>,
}

impl Primitive<Cx<'_>> for Grasp {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Grasp",
        kind: "action",
        subsystem: Subsystem::Arm,
        doc: "Close the jaws until contact and grip force.",
        params: &[],
    };

    fn start(_: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        cx.a.require_on()?;
        Ok(Self { firm_since: None })
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let a = &mut *cx.a;
        let r = a.cycle.reading;
        a.cycle.jaw_speed = Some(-a.params.jaw[2]);
        if r.contact == [true, true] {
            let since = *self.firm_since.get_or_insert(tick.now);
            (tick.now - since > 500_000_000).then(Outcome::ok)
        } else {
            self.firm_since = None;
            if r.opening <= a.params.jaw[0] + 0.005 {
                Some(Outcome::fail("nothing between the jaws"))
            } else if a.timed_out(tick) {
                Some(Outcome::fail("timeout"))
            } else {
                None
            }
        }
    }
}
