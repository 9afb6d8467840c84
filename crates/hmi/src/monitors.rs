//! The safety monitors as the operator watches them (issue #16, part 3): every condition
//! primitive of the mission (`HeartBeat`, `LowBattery`, `WaterLeakage`, or any other of kind
//! `condition` in the catalog) from the moment the executive starts it: watching, then true
//! (it ended ok: what it watches happened, and the mission's structure reacts) or failed
//! (with the architecture's reason), or stopped with it unchanged. The same tracker reads a
//! live run's records and a replayed log's, so the two panels say the same thing.
//!
//! What each watches comes with it, for the page to show beside the live value: the battery
//! level a `LowBattery` trips below, the time a leak was injected, a `HeartBeat`'s timeout.

use std::collections::BTreeSet;

use serde::Serialize;

/// One monitor's state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Watch {
    /// The task instance.
    pub task: u32,
    /// `LowBattery(20)`.
    pub call: String,
    /// When the executive started it (s).
    pub since: f64,
    /// `watching`, `true` (ended ok), `failed` or `stopped` (disabled unchanged).
    pub state: &'static str,
    /// When it left `watching` (s).
    pub at: Option<f64>,
    /// The architecture's reason, if it gave one.
    pub reason: String,
    /// What it watches: `battery`, `leak`, `usbl`, or `condition` for any other.
    pub watches: &'static str,
    /// Its first numeric argument: the level (%) for `battery`, the timeout (s) for `usbl`.
    pub level: Option<f64>,
}

/// Follows the records of one run.
#[derive(Clone, Debug, Default)]
pub struct Monitors {
    conditions: BTreeSet<String>,
    watches: Vec<Watch>,
    /// When a leak was injected (s), if one was.
    leak_at: Option<f64>,
}

/// What a monitor's state tells the page.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Readout {
    /// The monitors started so far, in start order (a restarted one appears again).
    pub watches: Vec<Watch>,
    /// When a leak was injected into the simulation (s), if one was.
    pub leak_at: Option<f64>,
}

fn primitive(call: &str) -> &str {
    call.split('(').next().unwrap_or(call).trim()
}

fn first_number(call: &str) -> Option<f64> {
    let inner = call.split_once('(')?.1.rsplit_once(')')?.0;
    inner.split(',').next()?.trim().parse().ok()
}

impl Monitors {
    /// Watches the catalog's condition primitives.
    pub fn new(catalog: &mcl::Catalog) -> Self {
        Self {
            conditions: catalog
                .primitives()
                .iter()
                .filter(|p| matches!(p.kind, mcl::Kind::Builtin(petri::PrimitiveKind::Condition)))
                .map(|p| p.name.to_string())
                .collect(),
            ..Self::default()
        }
    }

    /// Watches the built-in catalog's condition primitives (none if it did not load: it is
    /// compiled in and tested, so that would be a bug, and the panel would only be empty).
    pub fn builtin() -> Self {
        mcl::Catalog::builtin()
            .map(|c| Self::new(&c))
            .unwrap_or_default()
    }

    /// The executive dispatched `verb` (`enable`, `disable`, `execute`) for `task`; true when
    /// the monitors changed.
    pub fn action(&mut self, t: f64, task: u32, verb: &str, call: &str) -> bool {
        let name = primitive(call);
        if !self.conditions.contains(name) {
            return false;
        }
        match verb {
            "enable" | "execute" => {
                self.watches.push(Watch {
                    task,
                    call: call.to_owned(),
                    since: t,
                    state: "watching",
                    at: None,
                    reason: String::new(),
                    watches: match name {
                        "LowBattery" => "battery",
                        "WaterLeakage" => "leak",
                        "HeartBeat" => "usbl",
                        _ => "condition",
                    },
                    level: first_number(call),
                });
                true
            }
            "disable" => self.end(task, t, "stopped", ""),
            _ => false,
        }
    }

    /// `task` reported `event` (`ok`, `fail`, ...); true when the monitors changed.
    pub fn event(&mut self, t: f64, task: u32, event: &str, reason: &str) -> bool {
        match event {
            "ok" => self.end(task, t, "true", reason),
            "fail" => self.end(task, t, "failed", reason),
            _ => false,
        }
    }

    /// A scenario fault was injected; true when the monitors changed.
    pub fn fault(&mut self, t: f64, fault: &str) -> bool {
        if fault.contains("leak") && self.leak_at.is_none() {
            self.leak_at = Some(t);
            return true;
        }
        false
    }

    fn end(&mut self, task: u32, t: f64, state: &'static str, reason: &str) -> bool {
        let Some(w) = self
            .watches
            .iter_mut()
            .rev()
            .find(|w| w.task == task && w.state == "watching")
        else {
            return false;
        };
        w.state = state;
        w.at = Some(t);
        w.reason = reason.to_owned();
        true
    }

    /// What the page shows now.
    pub fn readout(&self) -> Readout {
        Readout {
            watches: self.watches.clone(),
            leak_at: self.leak_at,
        }
    }

    /// Reads one record as `/mission/records` logs it (`runner::Record` as JSON); true when
    /// the monitors changed.
    pub fn record_json(&mut self, t: f64, v: &serde_json::Value) -> bool {
        let s = |k: &str| v[k].as_str().unwrap_or("");
        let task = v["task"].as_u64().and_then(|n| u32::try_from(n).ok());
        match (s("kind"), task) {
            ("action", Some(task)) => self.action(t, task, s("verb"), s("call")),
            ("event", Some(task)) => self.event(t, task, s("event"), s("reason")),
            ("fault", _) => self.fault(t, s("fault")),
            _ => false,
        }
    }

    /// Reads one record of a run going on; true when the monitors changed.
    pub fn record(&mut self, t: f64, kind: &runner::RecordKind) -> bool {
        match kind {
            runner::RecordKind::Action { task, verb, call } => self.action(t, *task, verb, call),
            runner::RecordKind::Event {
                task,
                event,
                reason,
                ..
            } => self.event(t, *task, event, reason),
            runner::RecordKind::Fault { fault } => self.fault(t, fault),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn monitors() -> Monitors {
        Monitors::new(&mcl::Catalog::builtin().expect("the catalog"))
    }

    #[test]
    fn a_monitor_is_watched_from_its_start_to_its_end() {
        let mut m = monitors();
        assert!(
            !m.action(0.0, 3, "enable", "Goto(12, -4)"),
            "not a condition"
        );
        assert!(m.action(1.0, 7, "enable", "LowBattery(20)"));
        assert!(m.action(1.0, 8, "enable", "WaterLeakage()"));
        assert!(m.action(2.0, 9, "enable", "HeartBeat(30)"));
        let r = m.readout();
        assert_eq!(r.watches.len(), 3);
        assert_eq!(r.watches[0].watches, "battery");
        assert_eq!(r.watches[0].level, Some(20.0));
        assert_eq!(r.watches[1].watches, "leak");
        assert_eq!(r.watches[1].level, None);
        assert_eq!(r.watches[2].level, Some(30.0));
        assert!(r.watches.iter().all(|w| w.state == "watching"));

        assert!(m.event(40.0, 9, "fail", "no USBL fix"));
        assert!(m.fault(50.0, "leak"));
        assert!(!m.fault(51.0, "leak"), "the first leak is the one said");
        assert!(m.event(50.5, 8, "ok", ""));
        assert!(m.action(60.0, 7, "disable", "LowBattery(20)"));
        assert!(
            !m.event(61.0, 7, "ok", ""),
            "a stopped monitor stays stopped"
        );
        let r = m.readout();
        let states: Vec<_> = r.watches.iter().map(|w| (w.state, w.at)).collect();
        assert_eq!(
            states,
            [
                ("stopped", Some(60.0)),
                ("true", Some(50.5)),
                ("failed", Some(40.0))
            ]
        );
        assert_eq!(r.watches[2].reason, "no USBL fix");
        assert_eq!(r.leak_at, Some(50.0));

        // Restarted (a loop's body), it is watched again.
        assert!(m.action(70.0, 9, "enable", "HeartBeat(30)"));
        assert_eq!(m.readout().watches.len(), 4);
        assert_eq!(m.readout().watches[3].state, "watching");
    }

    #[test]
    fn logged_records_read_as_live_ones() {
        let mut live = monitors();
        let mut logged = monitors();
        let records = [
            runner::RecordKind::Action {
                task: 2,
                verb: "enable",
                call: "LowBattery(20)".into(),
            },
            runner::RecordKind::Fault {
                fault: "leak".into(),
            },
            runner::RecordKind::Event {
                task: 2,
                call: "LowBattery(20)".into(),
                event: "ok".into(),
                reason: String::new(),
            },
            runner::RecordKind::Notice {
                text: "not a monitor's".into(),
            },
        ];
        for (i, kind) in records.iter().enumerate() {
            let t = i as f64;
            let json = serde_json::to_value(runner::Record {
                t: i as u64 * 1_000_000_000,
                kind: kind.clone(),
            })
            .expect("a record as JSON");
            assert_eq!(live.record(t, kind), logged.record_json(t, &json));
        }
        assert_eq!(live.readout(), logged.readout());
        assert_eq!(live.readout().watches[0].state, "true");
        assert_eq!(live.readout().leak_at, Some(1.0));
    }
}
