//! `Mode(DEAD_RECKONING|USBL)`: which fixes the navigator uses.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, ParamType, PrimitiveSpec, Subsystem};

use super::no_command;
use crate::context::Cx;
use crate::navigator::Mode as NavMode;

/// The command.
pub(crate) struct Mode;

impl Primitive<Cx<'_>> for Mode {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Mode",
        kind: "command",
        subsystem: Subsystem::Vehicle,
        doc: "Navigation mode: dead reckoning (DVL, AHRS, depth) or USBL-aided. The paper's spelling DEAD_REACKONING is accepted.",
        params: &[ParamSpec::of(
            "mode",
            ParamType::Enum {
                values: &["DEAD_RECKONING", "USBL"],
                aliases: &[("DEAD_REACKONING", "DEAD_RECKONING")],
            },
        )],
    };

    fn start(a: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        match a.text_arg(0) {
            Some(m) => match NavMode::from_symbol(&m) {
                Some(mode) => cx.v.nav.set_mode(mode),
                None => return Err(format!("unknown navigation mode {m}")),
            },
            None => return Err(no_command(Self::SPEC.name, None)),
        }
        Ok(Self)
    }

    fn step(&mut self, _: &Tick, _: &mut Cx<'_>) -> Option<Outcome> {
        None
    }
}
