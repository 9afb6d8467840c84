//! The primitives the executive runs itself, as catalog entries: its own command (`Logs`),
//! the constants (`True`, `False`) and the timer (`Timeout`). The executive routes a task
//! to itself by its template (`timer`, `constant_ok`, `constant_fail`, or a `command` of the
//! `executive` subsystem), so a catalog of one's own may add more of these kinds.

use mission::{ParamSpec, ParamType, PrimitiveSpec, Subsystem};

/// The catalog entries of the executive's own primitives.
pub const PRIMITIVES: &[PrimitiveSpec] = &[
    PrimitiveSpec {
        name: "Logs",
        kind: "command",
        subsystem: Subsystem::Executive,
        doc: "Start or stop the mission loggers.",
        params: &[ParamSpec::of("state", ParamType::ON_OFF)],
    },
    PrimitiveSpec {
        name: "True",
        kind: "constant_ok",
        subsystem: Subsystem::Executive,
        doc: "Ends ok at once.",
        params: &[],
    },
    PrimitiveSpec {
        name: "False",
        kind: "constant_fail",
        subsystem: Subsystem::Executive,
        doc: "Ends with a failure at once.",
        params: &[],
    },
    PrimitiveSpec {
        name: "Timeout",
        kind: "timer",
        subsystem: Subsystem::Executive,
        doc: "Ends ok when the time has elapsed since it began.",
        params: &[ParamSpec::number("duration").unit("s").min(0.0)],
    },
];
