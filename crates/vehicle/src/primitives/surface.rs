//! `Surface`: rise to the surface, holding the position where it started once it has a fix;
//! ok shallower than `surface_depth`.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, PrimitiveSpec, Subsystem};

use crate::context::Cx;
use crate::control::Setpoint;

/// A running instance: the position it holds.
pub(crate) struct Surface {
    hold: Option<[f64; 2]>,
}

impl Primitive<Cx<'_>> for Surface {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Surface",
        kind: "action",
        subsystem: Subsystem::Vehicle,
        doc: "Ascend to the surface.",
        params: &[],
    };

    fn start(_: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        cx.v.looking_for = None;
        Ok(Self { hold: None })
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let c = &mut cx.v.cycle;
        // Rising needs no position: without a fix it rises without holding one.
        if c.nav.valid {
            let pos = *self.hold.get_or_insert(c.here());
            c.claim_horizontal(tick.order, pos, Setpoint::Position(c.nav.rpy[2]));
        }
        c.claim_vertical(tick.order, Setpoint::Position(0.0));
        (c.nav.position[2] < cx.v.params.surface_depth).then(Outcome::ok)
    }
}
