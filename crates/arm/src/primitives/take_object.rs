//! `TakeObject`: lift the held object to the stowed pose, under the bow; fails when it is
//! lost on the way.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, PrimitiveSpec, Subsystem};

use crate::context::Cx;

/// A running instance.
pub(crate) struct TakeObject;

impl Primitive<Cx<'_>> for TakeObject {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "TakeObject",
        kind: "action",
        subsystem: Subsystem::Arm,
        doc: "Lift and stow the object, checking it is still held.",
        params: &[],
    };

    fn start(_: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        cx.a.require_on()?;
        Ok(Self)
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let a = &mut *cx.a;
        let (r, p) = (a.cycle.reading, &a.params);
        let q = r.joints;
        a.cycle.jaw_speed = Some(-p.jaw[2]);
        let mut t = p.stow;
        t[3] = q[3];
        a.cycle.joint_target = Some(t);
        let reached = q.iter().zip(&t).take(3).all(|(a, b)| (a - b).abs() < 0.03);
        if r.contact != [true, true] {
            Some(Outcome::fail("object lost"))
        } else if reached {
            Some(Outcome::ok())
        } else if a.timed_out(tick) {
            Some(Outcome::fail("timeout"))
        } else {
            None
        }
    }
}
