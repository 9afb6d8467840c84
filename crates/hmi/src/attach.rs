//! Attached to a mission that runs elsewhere (issue #19, `rauvi-cli hmi --attach`): the
//! executive of a domain — this host's, or another host's through a Zenoh gateway — publishes
//! its live view (`runner::view`), and the HMI shows it as it shows its own runs: the same
//! server-sent events, the same page. It starts nothing. It is **read-only** unless started
//! with the operator's access token; then pause, resume and abort go through the domain's
//! operator service, and the gateway carries them to the executive's host with the token,
//! where they are refused without it.
//!
//! A late HMI asks for the story (the run's start, its records so far, the last marking and
//! sample) and drops what it has seen by the messages' numbers; a message that does not read
//! is counted and said, never a panic.

use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use runner::view::ViewMessage;
use serde_json::json;

use crate::live::{Command, Publisher, tell_record};

/// How often the view is read.
const POLL: Duration = Duration::from_millis(20);
/// How often a story is asked for while none has come.
const ASK_EVERY: Duration = Duration::from_secs(1);
/// A running mission whose view says nothing for this long is said to be silent.
const SILENT: Duration = Duration::from_secs(3);

/// The run being followed.
struct Followed {
    from: u64,
    seen: HashSet<u64>,
    last_sample: u64,
    monitors: crate::monitors::Monitors,
    paused: bool,
    heard: Instant,
    silent: bool,
    ended: bool,
    /// The run's last time heard (s), for the HMI's own lines.
    t: f64,
    /// Every message of the run up to this number has been told (or was left out of a
    /// story as superseded).
    contiguous: u64,
}

/// Follows the view of `domain` until `stop`, telling the pages through `publisher`;
/// `commands` are sent when `operator` is given. Returns why it could not go on.
pub(crate) fn follow(
    domain: &blackboard::Domain,
    publisher: &Publisher,
    commands: &mpsc::Receiver<Command>,
    may_command: bool,
    stop: &AtomicBool,
) -> Result<(), String> {
    let node = domain.node("hmi-attach").map_err(|e| e.to_string())?;
    let mut view = aal::ViewReceiver::open(node.clone()).map_err(|e| e.to_string())?;
    let operator = if may_command {
        Some(aal::OperatorLink::connect(node, "hmi").map_err(|e| e.to_string())?)
    } else {
        None
    };
    let catalog = mcl::Catalog::builtin().map_err(|e| e.to_string())?;
    let mut run: Option<Followed> = None;
    let mut asked: Option<Instant> = None;
    let mut malformed = 0u64;
    // A story is wanted until one comes: no run known yet, a run whose start was missed, a
    // gap in a run's numbers.
    let mut want_story = true;
    while !stop.load(Ordering::Relaxed) {
        for bytes in view.receive().map_err(|e| e.to_string())? {
            let parsed = ViewMessage::parse(&bytes).and_then(|m| {
                let story = (m.event == "story").then_some((m.from, m.seq));
                m.unfold().map(|ms| (story, ms))
            });
            let (story, messages) = match parsed {
                Ok(m) => m,
                Err(why) => {
                    malformed += 1;
                    publisher.update_status(|s| {
                        s["malformed"] = json!(malformed);
                        s["last_malformed"] = json!(why);
                    });
                    continue;
                }
            };
            for m in messages {
                let (from, seq) = (m.from, m.seq);
                // A run followed from its first message misses nothing.
                if m.event == "start" && seq == 1 && story.is_none() {
                    want_story = false;
                }
                want_story |= !handle(m, &mut run, publisher, &catalog, domain.prefix());
                // A gap in the numbers (a message dropped on a congested link): the story
                // has what is missing.
                if let Some(r) = run.as_mut().filter(|r| r.from == from && story.is_none()) {
                    if seq > r.contiguous + 1 {
                        want_story = true;
                    } else {
                        r.contiguous = r.contiguous.max(seq);
                    }
                }
            }
            // A story holds all that matters up to its number.
            if let (Some((from, seq)), Some(r)) = (story, run.as_mut())
                && r.from == from
            {
                r.contiguous = r.contiguous.max(seq);
                want_story = false;
            }
        }
        if want_story && asked.is_none_or(|a| a.elapsed() >= ASK_EVERY) {
            view.ask().map_err(|e| e.to_string())?;
            asked = Some(Instant::now());
        }
        if let Some(r) = run.as_mut()
            && !r.ended
            && !r.silent
            && r.heard.elapsed() >= SILENT
        {
            r.silent = true;
            publisher.send(
                "record",
                json!({ "t": r.t, "line": format!("the executive's view has been silent for {} s", SILENT.as_secs()) }),
            );
            publisher.update_status(|s| s["silent"] = json!(true));
        }
        while let Ok(c) = commands.try_recv() {
            let Some(op) = &operator else { continue };
            let sent = op.send(match c {
                Command::Pause => mission::Command::Pause,
                Command::Resume => mission::Command::Resume,
                Command::Abort => mission::Command::Abort,
            });
            match (sent, run.as_mut()) {
                (Ok(()), Some(r)) => match c {
                    Command::Pause => r.paused = true,
                    Command::Resume => r.paused = false,
                    Command::Abort => {}
                },
                (Ok(()), None) => {}
                (Err(e), r) => publisher.send(
                    "record",
                    json!({ "t": r.map_or(0.0, |r| r.t), "line": format!("the operator's {c:?} was not sent: {e}") }),
                ),
            }
        }
        std::thread::sleep(POLL);
    }
    Ok(())
}

/// Tells one message; false when it belongs to a run whose start this HMI has not seen (the
/// story is asked for).
fn handle(
    m: ViewMessage,
    run: &mut Option<Followed>,
    publisher: &Publisher,
    catalog: &mcl::Catalog,
    domain: &str,
) -> bool {
    if m.event == "start" && run.as_ref().is_none_or(|r| r.from != m.from) {
        *run = Some(Followed {
            from: m.from,
            seen: HashSet::from([m.seq]),
            last_sample: 0,
            monitors: crate::monitors::Monitors::new(catalog),
            paused: false,
            heard: Instant::now(),
            silent: false,
            ended: false,
            t: 0.0,
            contiguous: m.seq,
        });
        publisher.restart();
        let mut data = m.data;
        data["scenario"] = json!(format!("attached to domain {domain}"));
        data["speed"] = json!(1);
        data["attached"] = json!(domain);
        let mission = data["mission"].clone();
        publisher.send("start", data);
        publisher.update_status(|s| {
            s["state"] = json!("running");
            s["mission"] = mission;
            s["paused"] = json!(false);
            s["t"] = json!(0.0);
            s["silent"] = json!(false);
        });
        return true;
    }
    let Some(r) = run.as_mut().filter(|r| r.from == m.from) else {
        return false;
    };
    r.heard = Instant::now();
    if r.silent {
        r.silent = false;
        publisher.update_status(|s| s["silent"] = json!(false));
    }
    match m.event.as_str() {
        "sample" => {
            if m.seq <= r.last_sample {
                return true;
            }
            r.last_sample = m.seq;
            r.t = m.data["t"].as_f64().unwrap_or(r.t);
            let mut data = m.data;
            data["paused"] = json!(r.paused);
            let (t, paused) = (data["t"].clone(), r.paused);
            publisher.send("sample", data);
            publisher.update_status(|s| {
                s["t"] = t;
                s["paused"] = json!(paused);
            });
        }
        _ if !r.seen.insert(m.seq) => {}
        "record" => {
            let t = m.data["t"].as_f64().unwrap_or(r.t);
            r.t = r.t.max(t);
            tell_record(
                publisher,
                &mut r.monitors,
                t,
                &m.data["record"],
                m.data["line"].as_str(),
            );
        }
        "end" => {
            r.ended = true;
            let mut data = m.data;
            data["log"] = json!("kept by the executive's host");
            let (outcome, t) = (data["outcome"].clone(), data["duration"].clone());
            publisher.send("end", data);
            publisher.update_status(|s| {
                s["state"] = json!("ended");
                s["outcome"] = outcome;
                s["t"] = t;
            });
        }
        _ => {}
    }
    true
}
