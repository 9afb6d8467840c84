//! What a run reports at its end, and the bookkeeping that builds it from the executive's
//! trace and the samples.

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::time::Duration;

use mcs::Notice;
use mission::{Nanos, TaskId};
use petri::Net;
use petri::player::{PlayerStats, TraceEntry};
use runtime::TaskStats;
use serde::Serialize;

use crate::{Record, RecordKind, Sample, call, event_of, notice_text, verb_name};

/// What the simulated world says at a run's end: the built-in simulator's part of the
/// [`Report`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct World {
    /// Distance travelled by the vehicle (m, 3-D, from 10 Hz samples).
    pub distance: f64,
    /// The navigation estimate's distance from the truth (m, 3-D).
    pub navigation_error: ErrorStats,
    /// Where things ended up.
    pub final_state: FinalState,
    /// Faults injected: (s, which).
    pub faults: Vec<(f64, String)>,
}

/// A report's world part, as a person reads it.
pub trait WorldText {
    /// Appends its lines to `s`.
    fn text(&self, s: &mut String);
}

/// No world: an own set of architectures says nothing of it.
impl WorldText for () {
    fn text(&self, _s: &mut String) {}
}

impl WorldText for World {
    fn text(&self, s: &mut String) {
        let n = &self.navigation_error;
        let _ = writeln!(s, "\ndistance travelled {:.1} m", self.distance);
        let _ = writeln!(
            s,
            "navigation error   mean {:.3} m, max {:.3} m, at the end {:.3} m",
            n.mean, n.max, n.last
        );
        let f = &self.final_state;
        let _ = writeln!(
            s,
            "vehicle at the end ({:.2}, {:.2}, {:.2}) m, {:.2} m from the recovery point, battery {:.0} %",
            f.vehicle[0],
            f.vehicle[1],
            f.vehicle[2],
            f.from_recovery,
            f.battery * 100.0
        );
        if let Some(o) = f.object {
            let _ = writeln!(
                s,
                "object at the end ({:.2}, {:.2}, {:.2}) m, {}",
                o[0],
                o[1],
                o[2],
                if f.object_held {
                    "held by the jaws"
                } else {
                    "not held"
                }
            );
        }
        for (t, fault) in &self.faults {
            let _ = writeln!(s, "fault at {t:.1} s: {fault}");
        }
    }
}

/// How a run ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    /// The mission's root block ended ok.
    Ok,
    /// It ended with a failure (a catch block that ran ends the mission so).
    Fail,
    /// The operator aborted it.
    Aborted,
    /// It was still running at the simulated-time limit.
    TimeLimit,
    /// The run was stopped (Ctrl-C) before the mission ended.
    Interrupted,
}

impl fmt::Display for RunOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RunOutcome::Ok => "ok",
            RunOutcome::Fail => "failed",
            RunOutcome::Aborted => "aborted",
            RunOutcome::TimeLimit => "still running at the time limit",
            RunOutcome::Interrupted => "interrupted",
        })
    }
}

/// How a primitive's run ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "by", rename_all = "snake_case")]
pub enum SpanEnd {
    /// It reported an event (`ok`, `fail`, ...), with a reason if it gave one.
    Event {
        /// The event.
        event: String,
        /// Why.
        reason: String,
    },
    /// The executive's timer expired.
    Expired,
    /// The executive disabled it (a parallel-or's other branch ended, an abort).
    Disabled,
    /// An instantaneous command.
    Executed,
    /// Still running when the run ended.
    Running,
}

/// One primitive's run: the primitive timeline is a list of these.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Span {
    /// The task instance.
    pub task: u32,
    /// `Goto(12, -4)`.
    pub call: String,
    /// The task's template (`action`, `behaviour`, `monitor`, `command`, `timer`, ...).
    pub template: String,
    /// Start (s of simulated time: the clock of the records, the command line's lines and
    /// the log).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// How it ended.
    pub ended: SpanEnd,
}

/// Statistics of a distance (m).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Mean.
    pub mean: f64,
    /// Maximum.
    pub max: f64,
    /// At the end.
    pub last: f64,
    /// Samples.
    pub samples: u64,
}

impl ErrorStats {
    fn add(&mut self, e: f64) {
        self.mean += (e - self.mean) / (self.samples + 1) as f64;
        self.max = self.max.max(e);
        self.last = e;
        self.samples += 1;
    }
}

/// Where things ended up.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct FinalState {
    /// The vehicle's position (NED, m).
    pub vehicle: [f64; 3],
    /// Its horizontal distance from the recovery point (m).
    pub from_recovery: f64,
    /// The object's position (NED, m), if there is one.
    pub object: Option<[f64; 3]>,
    /// The jaws hold it.
    pub object_held: bool,
    /// State of charge (0..1).
    pub battery: f64,
    /// The vehicle's lights are on.
    pub lights: bool,
}

/// A catch block that ended first: the mission's safety measures ran.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SafetyMeasures {
    /// When (s of simulated time, the clock of the records and the log).
    pub at: f64,
    /// The event that ended the catch block (`WaterLeakage()`, `Timeout(1800)`).
    pub trigger: String,
    /// The `try-catch-do` structure, with where it is in the source (byte offsets).
    pub structure: String,
}

/// The end report of a run: the mission's part (what any set of architectures gives) and
/// `world`, what the simulated world says ([`World`] for the built-in simulator's runs, `()`
/// for [`crate::own::run_architectures`]'s own set), flattened into the same JSON object.
#[derive(Clone, Debug, Serialize)]
pub struct Report<W = World> {
    /// How the mission ended.
    pub outcome: RunOutcome,
    /// Set when a catch block ended first and its do block ran (the outcome is then the do
    /// block's).
    pub safety_measures: Option<SafetyMeasures>,
    /// Simulated duration of the mission (s).
    pub duration: f64,
    /// Simulated time at the end (ns from the simulation's start; the mission starts
    /// after the architectures' hellos).
    pub end_ns: Nanos,
    /// Wall time of the whole run, set-up included (s).
    pub wall: f64,
    /// Simulated over wall time.
    pub realtime_factor: f64,
    /// The primitive timeline, by start.
    pub timeline: Vec<Span>,
    /// What the world says.
    #[serde(flatten)]
    pub world: W,
    /// The player's counters.
    pub player: PlayerStats,
    /// Per periodic task: steps, CPU time per step; in real time also lateness, overruns
    /// and skipped releases.
    pub tasks: Vec<TaskStats>,
    /// Ran on wall-clock deadlines.
    pub realtime: bool,
    /// What the scheduler could not get (real-time priorities, locked memory) and what to do.
    pub notes: Vec<String>,
}

fn secs(t: Nanos) -> f64 {
    t as f64 * 1e-9
}

impl<W: WorldText> Report<W> {
    /// The report for a person.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let how = self.safety_measures.as_ref().map_or_else(String::new, |m| {
            format!(
                " through its safety measures ({} at {:.1} s)",
                m.trigger, m.at
            )
        });
        if self.realtime {
            let _ = writeln!(
                s,
                "mission {}{how} after {:.1} s on wall-clock deadlines ({:.2} s with set-up)",
                self.outcome, self.duration, self.wall
            );
        } else {
            let _ = writeln!(
                s,
                "mission {}{how} after {:.1} s simulated ({:.2} s wall, {:.0}x real time)",
                self.outcome, self.duration, self.wall, self.realtime_factor
            );
        }
        let _ = writeln!(s, "\nphases (actions, in order):");
        for span in self.timeline.iter().filter(|s| s.template == "action") {
            let how = match &span.ended {
                SpanEnd::Event { event, reason } if reason.is_empty() => event.clone(),
                SpanEnd::Event { event, reason } => format!("{event}: {reason}"),
                SpanEnd::Expired => "expired".into(),
                SpanEnd::Disabled => "stopped".into(),
                SpanEnd::Executed => "done".into(),
                SpanEnd::Running => "running".into(),
            };
            let _ = writeln!(
                s,
                "  {:>7.1} s  {:>6.1} s  {:<40} {how}",
                span.start,
                span.end - span.start,
                span.call
            );
        }
        self.world.text(&mut s);
        let _ = writeln!(
            s,
            "\nexecutive: {} firings, {} actions, {} dropped inputs, {} unexpected events",
            self.player.firings, self.player.actions, self.player.dropped, self.player.unexpected
        );
        let us = |ns: u64| ns as f64 * 1e-3;
        for t in &self.tasks {
            let _ = write!(
                s,
                "task {:<8} {:>4} ms period {:>8} steps, {} per step p50 {:.1} µs p99 {:.1} µs max {:.1} µs",
                t.name,
                t.period / 1_000_000,
                t.steps,
                if self.realtime { "time" } else { "CPU" },
                us(t.step_time.p50),
                us(t.step_time.p99),
                us(t.step_time.max)
            );
            if self.realtime {
                let _ = write!(
                    s,
                    "; lateness p50 {:.1} µs p99 {:.1} µs max {:.1} µs; {} overruns, {} skipped",
                    us(t.lateness.p50),
                    us(t.lateness.p99),
                    us(t.lateness.max),
                    t.overruns,
                    t.skipped
                );
            }
            s.push('\n');
        }
        for n in &self.notes {
            let _ = writeln!(s, "note: {n}");
        }
        s
    }

    /// The spans of a primitive, in order.
    pub fn spans_of<'a>(&'a self, primitive: &'a str) -> impl Iterator<Item = &'a Span> + 'a {
        self.timeline.iter().filter(move |s| {
            s.call
                .strip_prefix(primitive)
                .is_some_and(|r| r.starts_with('('))
        })
    }
}

/// Builds the report while the run goes on.
pub(crate) struct Builder {
    start: Nanos,
    open: BTreeMap<u32, usize>,
    timeline: Vec<Span>,
    reasons: BTreeMap<u32, String>,
    last_position: Option<[f64; 3]>,
    distance: f64,
    nav: ErrorStats,
    last_event: String,
    safety: Option<SafetyMeasures>,
}

pub(crate) struct Finish {
    pub outcome: RunOutcome,
    pub end: Nanos,
    pub wall: Duration,
    pub player: PlayerStats,
    pub tasks: Vec<TaskStats>,
    pub notes: Vec<String>,
    pub realtime: bool,
}

impl Builder {
    pub(crate) fn new(start: Nanos) -> Self {
        Self {
            start,
            open: BTreeMap::new(),
            timeline: Vec::new(),
            reasons: BTreeMap::new(),
            last_position: None,
            distance: 0.0,
            nav: ErrorStats::default(),
            last_event: String::new(),
            safety: None,
        }
    }

    /// A time for the report: seconds of simulated time, the clock of the records, the
    /// command line's lines and the log (the mission starts after the architectures'
    /// hellos, 0.2 s in lockstep).
    fn rel(&self, t: Nanos) -> f64 {
        secs(t)
    }

    fn close(&mut self, task: TaskId, at: Nanos, ended: SpanEnd) {
        if let Some(i) = self.open.remove(&task.0) {
            self.timeline[i].end = self.rel(at);
            self.timeline[i].ended = ended;
        }
    }

    /// The records of one trace entry; keeps the timeline.
    pub(crate) fn trace(&mut self, net: &Net, entry: &TraceEntry) -> Vec<Record> {
        match entry {
            TraceEntry::Input { at, input } => match event_of(input) {
                Some((task, event)) => {
                    let reason = self.reasons.remove(&task.0).unwrap_or_default();
                    self.last_event = call(net, task);
                    self.close(
                        task,
                        *at,
                        SpanEnd::Event {
                            event: event.to_string(),
                            reason: reason.clone(),
                        },
                    );
                    vec![Record {
                        t: *at,
                        kind: RecordKind::Event {
                            task: task.0,
                            call: call(net, task),
                            event: event.to_string(),
                            reason,
                        },
                    }]
                }
                None => Vec::new(),
            },
            TraceEntry::TimerExpired { at, task } => {
                self.close(*task, *at, SpanEnd::Expired);
                self.last_event = call(net, *task);
                vec![Record {
                    t: *at,
                    kind: RecordKind::Event {
                        task: task.0,
                        call: call(net, *task),
                        event: "expired".into(),
                        reason: String::new(),
                    },
                }]
            }
            TraceEntry::Fired { at, transition } => {
                let mut out = vec![Record {
                    t: *at,
                    kind: RecordKind::Fired {
                        transition: net.transition_name(*transition),
                    },
                }];
                let tr = net.transition(*transition);
                let origin = net.origin(tr.origin);
                let role = tr.name.role.as_ref();
                if origin.label == "try-catch-do" && (role == "catch_ok" || role == "catch_fail") {
                    let structure = match &origin.span {
                        Some(sp) => format!("try-catch-do at bytes {}..{}", sp.start, sp.end),
                        None => "try-catch-do".to_string(),
                    };
                    out.push(Record {
                        t: *at,
                        kind: RecordKind::Notice {
                            text: format!(
                                "safety measures: {} ended the catch block of the {structure}; its try block is aborted and its do block runs",
                                self.last_event
                            ),
                        },
                    });
                    if self.safety.is_none() {
                        self.safety = Some(SafetyMeasures {
                            at: self.rel(*at),
                            trigger: self.last_event.clone(),
                            structure,
                        });
                    }
                }
                out
            }
            TraceEntry::Action { at, action } => {
                let task = action.task;
                let verb = verb_name(action.verb);
                match verb {
                    "enable" | "execute" => {
                        self.close(task, *at, SpanEnd::Disabled);
                        let t = self.rel(*at);
                        self.timeline.push(Span {
                            task: task.0,
                            call: call(net, task),
                            template: net.task(task).template.to_string(),
                            start: t,
                            end: t,
                            ended: if verb == "execute" {
                                SpanEnd::Executed
                            } else {
                                SpanEnd::Running
                            },
                        });
                        if verb == "enable" {
                            self.open.insert(task.0, self.timeline.len() - 1);
                        }
                    }
                    _ => self.close(task, *at, SpanEnd::Disabled),
                }
                vec![Record {
                    t: *at,
                    kind: RecordKind::Action {
                        task: task.0,
                        verb,
                        call: call(net, task),
                    },
                }]
            }
            TraceEntry::Aborted { at } => vec![Record {
                t: *at,
                kind: RecordKind::Notice {
                    text: "the operator aborted the mission".into(),
                },
            }],
            TraceEntry::Unexpected { at, input } => match event_of(input) {
                Some((task, event)) => vec![Record {
                    t: *at,
                    kind: RecordKind::Notice {
                        text: format!(
                            "unexpected event `{event}` of {}: no transition of the mission takes it (a misspelt event, or an architecture that does not match the catalog)",
                            call(net, task)
                        ),
                    },
                }],
                None => Vec::new(),
            },
            TraceEntry::Dropped { at, input } => match event_of(input) {
                Some((task, event)) => vec![Record {
                    t: *at,
                    kind: RecordKind::Notice {
                        text: format!(
                            "dropped {event} of {} (nothing waited for it)",
                            call(net, task)
                        ),
                    },
                }],
                None => Vec::new(),
            },
        }
    }

    /// A notice as a record (event reasons are kept for the event's record instead).
    pub(crate) fn notice(&mut self, now: Nanos, notice: Notice) -> Option<Record> {
        if let Notice::Event { task, reason, .. } = &notice {
            self.reasons.insert(task.0, reason.clone());
            return None;
        }
        notice_text(&notice).map(|text| Record {
            t: now,
            kind: RecordKind::Notice { text },
        })
    }

    pub(crate) fn sample(&mut self, s: &Sample) {
        let p = s.truth.position;
        if let Some(q) = self.last_position {
            self.distance += dist(&p, &q);
        }
        self.last_position = Some(p);
        if let Some(n) = &s.nav
            && n.valid == 1
        {
            self.nav.add(dist(&n.position, &p));
        }
    }

    /// The simulated world's part of the report: the samples' distance and navigation
    /// error, the final sample, the faults.
    pub(crate) fn world(
        &self,
        final_sample: &Sample,
        recovery: [f64; 2],
        faults: Vec<(Nanos, String)>,
    ) -> World {
        let v = final_sample.truth.position;
        World {
            distance: self.distance,
            navigation_error: self.nav,
            final_state: FinalState {
                vehicle: v,
                from_recovery: ((v[0] - recovery[0]).powi(2) + (v[1] - recovery[1]).powi(2)).sqrt(),
                object: final_sample.object.map(|o| o.position),
                object_held: final_sample.object.is_some_and(|o| o.held),
                battery: final_sample.battery,
                lights: final_sample.lights,
            },
            faults: faults.into_iter().map(|(t, k)| (secs(t), k)).collect(),
        }
    }

    pub(crate) fn finish<W>(mut self, f: Finish, world: W) -> Report<W> {
        let end = self.rel(f.end);
        for i in std::mem::take(&mut self.open).into_values() {
            self.timeline[i].end = end;
        }
        let duration = secs(f.end.saturating_sub(self.start));
        let wall = f.wall.as_secs_f64();
        Report {
            outcome: f.outcome,
            safety_measures: self.safety,
            duration,
            end_ns: f.end,
            wall,
            realtime_factor: if wall > 0.0 { duration / wall } else { 0.0 },
            timeline: self.timeline,
            world,
            player: f.player,
            tasks: f.tasks,
            realtime: f.realtime,
            notes: f.notes,
        }
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mission::Input;

    #[test]
    fn unexpected_events_become_notices_even_for_tasks_not_in_the_mission() {
        let net = petri::shapes::generated_mission(13).expect("builds");
        let mut b = Builder::new(0);
        for (task, event) in [(TaskId(4), "okk"), (TaskId(9_999), "ok")] {
            let entry = TraceEntry::Unexpected {
                at: 5,
                input: Input::Event {
                    task,
                    event: event.to_string().into(),
                },
            };
            // The arrival is recorded too, without a panic for a task the net lacks.
            let arrived = b.trace(
                net.net(),
                &TraceEntry::Input {
                    at: 5,
                    input: Input::Event {
                        task,
                        event: event.to_string().into(),
                    },
                },
            );
            assert_eq!(arrived.len(), 1);
            let records = b.trace(net.net(), &entry);
            let [
                Record {
                    kind: RecordKind::Notice { text },
                    ..
                },
            ] = records.as_slice()
            else {
                panic!("{records:?}")
            };
            assert!(
                text.contains(&format!("unexpected event `{event}`")),
                "{text}"
            );
            if task.0 == 9_999 {
                assert!(text.contains("task 9999 (not in the mission)"), "{text}");
            } else {
                assert!(text.contains("SearchObject()"), "{text}");
            }
        }
    }
}
