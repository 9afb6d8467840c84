//! The mission's live view as JSON (`aal::view` carries it): what a page draws of a run —
//! its start (the mission, the net's drawing, the scenario's marks), samples (truth and
//! estimate, battery, lights, running primitives) at most [`SAMPLE_HZ`] per wall-clock second,
//! the records with their lines, the marking, the end — published by [`ViewPublisher`], an
//! observer that `rauvi-cli node mcs` adds to its run, so that an HMI on another host can
//! attach (issue #19).
//!
//! Every message is a [`ViewMessage`]: the run it belongs to (`from`, drawn when the run
//! starts), its number in that run, its kind and its data. An observer that comes late asks
//! (`aal::ViewReceiver::ask`) and gets the **story**: one message holding the start, every
//! record so far but the transitions fired, the last marking and the last sample, with their
//! own numbers, so an observer drops what it has already seen.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use petri::CertifiedNet;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use mission::Nanos;

use crate::{Observer, Record, RecordKind, Sample};

/// At most this many samples per wall-clock second go on the view.
pub const SAMPLE_HZ: f64 = 10.0;

/// The JSON of a sample, as the HMI's pages draw it.
pub fn sample_json(s: &Sample) -> Value {
    json!({
        "t": s.t as f64 / 1e9,
        "t_ns": s.t,
        "truth": [s.truth.position[0], s.truth.position[1], s.truth.position[2], s.truth.rpy[2]],
        "nav": s.nav.as_ref().map(|n| [n.position[0], n.position[1], n.position[2], n.rpy[2]]),
        "battery": s.battery,
        "lights": s.lights,
        "active": s.active,
        "object": s.object.as_ref().map(|o| o.position),
    })
}

/// The JSON of a record: its time (s), the record as the log keeps it
/// (`/mission/records`), and its line as `rauvi-cli run` prints it, if it has one.
pub fn record_json(r: &Record) -> Value {
    json!({
        "t": r.t as f64 / 1e9,
        "record": serde_json::to_value(r).unwrap_or(Value::Null),
        "line": r.line(),
    })
}

/// One message of the view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewMessage {
    /// The run it belongs to.
    pub from: u64,
    /// Its number in that run, from 1 (the story carries the number of the last message it
    /// holds).
    pub seq: u64,
    /// `start`, `sample`, `record`, `end`, or `story` (whose data is the list of messages).
    pub event: String,
    /// What: [`sample_json`], [`record_json`], the start's and the end's facts.
    pub data: Value,
}

impl ViewMessage {
    /// Reads one message as it came off the view: bad bytes are an error, never a panic.
    pub fn parse(bytes: &[u8]) -> Result<Self, String> {
        serde_json::from_slice(bytes).map_err(|e| format!("not a mission view message: {e}"))
    }

    /// The messages it holds: a story's list, or itself.
    pub fn unfold(self) -> Result<Vec<ViewMessage>, String> {
        if self.event != "story" {
            return Ok(vec![self]);
        }
        serde_json::from_value(self.data).map_err(|e| format!("a story that does not read: {e}"))
    }
}

/// The executive's view on its domain: an [`Observer`] (pair it with the run's others).
pub struct ViewPublisher {
    sender: aal::ViewSender,
    from: u64,
    seq: u64,
    start: Value,
    /// The start and the records (not the transitions fired), for the story.
    kept: Vec<ViewMessage>,
    last_sample: Option<ViewMessage>,
    last_marking: Option<ViewMessage>,
    next_sample: Instant,
    distance: f64,
    last_position: Option<[f64; 2]>,
    errors: Vec<String>,
}

impl ViewPublisher {
    /// Opens the view of `domain`; `start` is what the start message says besides the net's
    /// drawing (the mission's name, the scenario's start, recovery point and object, the
    /// time limit).
    pub fn open(domain: &blackboard::Domain, start: Value) -> Result<Self, crate::RunError> {
        let node = domain.node("view")?;
        let sender = aal::ViewSender::open(node)?;
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        Ok(Self {
            sender,
            // Unique enough across runs of one domain: the wall clock, and the process.
            from: now ^ (u64::from(std::process::id()) << 40),
            seq: 0,
            start,
            kept: Vec::new(),
            last_sample: None,
            last_marking: None,
            next_sample: Instant::now(),
            distance: 0.0,
            last_position: None,
            errors: Vec::new(),
        })
    }

    /// What went wrong publishing (the run goes on without its view): for the report's notes.
    pub fn errors(&self) -> &[String] {
        &self.errors
    }

    fn message(&mut self, event: &str, data: Value) -> ViewMessage {
        self.seq += 1;
        ViewMessage {
            from: self.from,
            seq: self.seq,
            event: event.to_owned(),
            data,
        }
    }

    fn send(&mut self, m: &ViewMessage) {
        let sent = serde_json::to_vec(m)
            .map_err(|e| e.to_string())
            .and_then(|bytes| self.sender.send(&bytes).map_err(|e| e.to_string()));
        if let Err(e) = sent
            && self.errors.len() < 8
        {
            self.errors.push(format!("the mission view: {e}"));
        }
    }

    /// Answers the observers that asked since the last call with the story.
    fn answer(&mut self) {
        match self.sender.asked() {
            Ok(false) => {}
            Ok(true) => {
                let mut story: Vec<&ViewMessage> = self.kept.iter().collect();
                story.extend(self.last_marking.iter());
                story.extend(self.last_sample.iter());
                story.sort_by_key(|m| m.seq);
                let m = ViewMessage {
                    from: self.from,
                    seq: self.seq,
                    event: "story".into(),
                    data: serde_json::to_value(story).unwrap_or(Value::Null),
                };
                self.send(&m);
            }
            Err(e) => {
                if self.errors.len() < 8 {
                    self.errors.push(format!("the mission view: {e}"));
                }
            }
        }
    }
}

impl Observer for ViewPublisher {
    fn mission(&mut self, net: &CertifiedNet, _t: Nanos) {
        let mut data = self.start.clone();
        data["dot"] = json!(petri::export::to_dot(net.net()));
        let m = self.message("start", data);
        self.send(&m);
        self.kept.push(m);
    }

    fn sample(&mut self, s: &Sample) {
        let here = [s.truth.position[0], s.truth.position[1]];
        if let Some(p) = self.last_position {
            self.distance += (here[0] - p[0]).hypot(here[1] - p[1]);
        }
        self.last_position = Some(here);
        self.answer();
        let now = Instant::now();
        if now < self.next_sample {
            return;
        }
        self.next_sample = now + Duration::from_secs_f64(1.0 / SAMPLE_HZ);
        let m = self.message("sample", sample_json(s));
        self.send(&m);
        self.last_sample = Some(m);
    }

    fn record(&mut self, r: &Record) {
        match &r.kind {
            RecordKind::Fired { .. } => return,
            RecordKind::Marking { .. } => {
                let m = self.message("record", record_json(r));
                self.send(&m);
                self.last_marking = Some(m);
                return;
            }
            _ => {}
        }
        let m = self.message("record", record_json(r));
        self.send(&m);
        self.kept.push(m);
        if let RecordKind::End { outcome } = &r.kind {
            let end = json!({
                "outcome": outcome.to_string(),
                "duration": r.t as f64 / 1e9,
                "distance": self.distance,
            });
            let m = self.message("end", end);
            self.send(&m);
            self.kept.push(m);
        }
        self.answer();
    }
}
