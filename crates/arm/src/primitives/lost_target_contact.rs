//! `LostTargetContact`: ok when the jaws, having held the object with both fingers, lose
//! contact with it.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// A running watch: whether both fingers have touched since it started (or just before).
pub(crate) struct LostTargetContact {
    had: bool,
}

impl Primitive<Cx<'_>> for LostTargetContact {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "LostTargetContact",
        kind: "condition",
        subsystem: Subsystem::Arm,
        doc: "Ends ok when the jaws lose contact with the object.",
        params: &[],
    };

    fn start(_: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        Ok(Self {
            had: cx.a.last.is_some_and(|r| r.contact == [true, true]),
        })
    }

    fn step(&mut self, _: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        if cx.a.cycle.reading.contact == [true, true] {
            self.had = true;
            None
        } else if self.had {
            Some(Outcome::ok())
        } else {
            None
        }
    }
}
