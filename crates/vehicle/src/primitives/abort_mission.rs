//! `AbortMission`: the safety action — surface as `Surface` does (the arm drops nothing).

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, PrimitiveSpec, Subsystem};

use super::surface::Surface;
use crate::context::Cx;

/// A running instance: a surfacing.
pub(crate) struct AbortMission(Surface);

impl Primitive<Cx<'_>> for AbortMission {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "AbortMission",
        kind: "action",
        subsystem: Subsystem::Vehicle,
        doc: "Safety action: stop the arm, drop nothing, surface; ok at the surface.",
        params: &[],
    };

    fn start(a: &ActionMsg, now: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        Surface::start(a, now, cx).map(Self)
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        self.0.step(tick, cx)
    }
}
