//! Replay of a finished run (issue #16, part 4): an MCAP log as `rauvi-cli run` (or a run
//! started from the page) writes it, read into one timeline the page scrubs — the track
//! (truth and estimate), battery and lights, the running primitives, the mission's log lines,
//! the marking and the net it marks, the safety monitors, the camera's images — and the end report. A log cut short (a crash) is read
//! up to where it ends, and said so.

use std::path::Path;
use std::sync::Arc;

use base64::Engine as _;
use serde::Serialize;
use serde_json::Value;

/// At most this many track points go to the page (the log's are thinned evenly).
pub const MAX_TRACK: usize = 20_000;

/// One point of the track.
#[derive(Clone, Debug, Serialize)]
pub struct Point {
    /// Simulated time (s).
    pub t: f64,
    /// North, east, down (m).
    pub position: [f64; 3],
    /// Heading (rad).
    pub yaw: f64,
    /// State of charge (0..1).
    pub battery: f64,
    /// Lights on.
    pub lights: bool,
}

/// What happened at a time.
#[derive(Clone, Debug, Serialize)]
pub struct At<T> {
    /// Simulated time (s).
    pub t: f64,
    /// What.
    pub value: T,
}

/// The marking after an executive round.
#[derive(Clone, Debug, Serialize)]
pub struct Marked {
    /// Simulated time (s).
    pub t: f64,
    /// The marked places' names.
    pub places: Vec<String>,
    /// Their indices in the net (`p{index}` in its DOT).
    pub ids: Vec<u64>,
}

/// A log read for the page.
#[derive(Debug, Serialize)]
pub struct Timeline {
    /// The last message's time (s): times are the run's clock, from its start.
    pub duration: f64,
    /// The vehicle's true track.
    pub track: Vec<Point>,
    /// The navigation's estimate (north, east, down).
    pub estimate: Vec<At<[f64; 3]>>,
    /// The mission's log lines, as `rauvi-cli run` prints them.
    pub lines: Vec<At<String>>,
    /// The marked places after each executive round that changed them.
    pub marking: Vec<Marked>,
    /// The mission's net as Graphviz DOT (places `p{index}`, as [`Marked::ids`] names them),
    /// if the log has it (logs written before it was logged do not).
    pub net: Option<String>,
    /// The safety monitors, whenever they changed (`crate::monitors`).
    pub monitors: Vec<At<crate::monitors::Readout>>,
    /// The running primitives, whenever they changed.
    pub primitives: Vec<At<Vec<String>>>,
    /// When each camera image was taken (s); `GET /api/replay/image?…&i=K` is image K.
    pub images: Vec<f64>,
    /// The end report (`rauvi-cli run --json`'s), if the log has it.
    pub report: Option<Value>,
    /// Why the log ends early, if it does.
    pub cut: Option<String>,
    /// Messages read.
    pub messages: u64,
}

/// A log read: its timeline and its images (JPEG).
pub struct Replay {
    /// For the page.
    pub timeline: Timeline,
    /// The images' bytes, in [`Timeline::images`] order.
    pub images: Vec<Arc<Vec<u8>>>,
}

/// Why a log cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// Not readable.
    #[error("cannot read {0}: {1}")]
    Io(String, std::io::Error),
    /// Not MCAP.
    #[error("{0} is not an MCAP file: {1}")]
    NotMcap(String, String),
    /// MCAP, but not a run's.
    #[error("{0} is an MCAP file, but not a rauvi run's log (no /vehicle/state messages)")]
    NotARun(String),
}

/// Reads the log at `path` (`name` in errors).
pub fn read(path: &Path, name: &str) -> Result<Replay, ReplayError> {
    let bytes = std::fs::read(path).map_err(|e| ReplayError::Io(name.into(), e))?;
    read_bytes(&bytes, name)
}

fn f64s<const N: usize>(v: &Value) -> Option<[f64; N]> {
    let a = v.as_array()?;
    if a.len() != N {
        return None;
    }
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64()?;
    }
    Some(out)
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default()
}

/// Reads a log's bytes.
pub fn read_bytes(bytes: &[u8], name: &str) -> Result<Replay, ReplayError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(ReplayError::NotMcap(
            name.into(),
            "no MCAP magic at its start".into(),
        ));
    }
    let stream = mcap::MessageStream::new(bytes)
        .map_err(|e| ReplayError::NotMcap(name.into(), e.to_string()))?;
    let mut last = 0u64;
    let mut track = Vec::new();
    let mut estimate = Vec::new();
    let mut lines = Vec::new();
    let mut marking = Vec::new();
    let mut net = None;
    let mut watched = crate::monitors::Monitors::builtin();
    let mut monitors = Vec::new();
    let mut primitives: Vec<At<Vec<String>>> = Vec::new();
    let mut image_times = Vec::new();
    let mut images = Vec::new();
    let mut report = None;
    let mut cut = None;
    let mut messages = 0u64;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                cut = Some(e.to_string());
                break;
            }
        };
        messages += 1;
        last = last.max(m.log_time);
        // The run's own clock (simulated, or the real-time run's), as its lines say it.
        let t = m.log_time as f64 / 1e9;
        let topic = m.channel.topic.as_str();
        let wanted = matches!(
            topic,
            "/vehicle/state"
                | "/vehicle/navigation"
                | "/mission/log"
                | "/mission/marking"
                | "/mission/records"
                | "/mission/primitives"
                | "/mission/report"
        ) || topic == runner::log::IMAGE_TOPIC
            || topic == runner::log::NET_TOPIC;
        if !wanted {
            continue;
        }
        let Ok(v) = serde_json::from_slice::<Value>(&m.data) else {
            continue;
        };
        match topic {
            "/vehicle/state" => {
                if let Some(p) = f64s::<3>(&v["position"]) {
                    track.push(Point {
                        t,
                        position: p,
                        yaw: f64s::<3>(&v["rpy"]).map_or(0.0, |r| r[2]),
                        battery: v["battery"].as_f64().unwrap_or(f64::NAN),
                        lights: v["lights"].as_bool().unwrap_or(false),
                    });
                }
            }
            "/vehicle/navigation" => {
                if let Some(p) = f64s::<3>(&v["position"]) {
                    estimate.push(At { t, value: p });
                }
            }
            "/mission/log" => {
                if let Some(s) = v["message"].as_str() {
                    lines.push(At {
                        t,
                        value: s.to_owned(),
                    });
                }
            }
            "/mission/marking" => marking.push(Marked {
                t,
                places: strings(&v["places"]),
                ids: v["ids"]
                    .as_array()
                    .map(|a| a.iter().filter_map(Value::as_u64).collect())
                    .unwrap_or_default(),
            }),
            "/mission/records" => {
                if watched.record_json(t, &v) {
                    monitors.push(At {
                        t,
                        value: watched.readout(),
                    });
                }
            }
            runner::log::NET_TOPIC => net = v["dot"].as_str().map(str::to_owned),
            "/mission/primitives" => {
                let active = strings(&v["active"]);
                if primitives.last().is_none_or(|p| p.value != active) {
                    primitives.push(At { t, value: active });
                }
            }
            "/mission/report" => report = Some(v),
            _ => {
                if let Some(data) = v["data"].as_str()
                    && let Ok(jpeg) = base64::engine::general_purpose::STANDARD.decode(data)
                {
                    image_times.push(t);
                    images.push(Arc::new(jpeg));
                }
            }
        }
    }
    if track.is_empty() {
        return Err(ReplayError::NotARun(name.into()));
    }
    let thin = |n: usize| n.div_ceil(MAX_TRACK).max(1);
    let step = thin(track.len());
    let track: Vec<Point> = track.into_iter().step_by(step).collect();
    let step = thin(estimate.len());
    let estimate = estimate.into_iter().step_by(step).collect();
    Ok(Replay {
        timeline: Timeline {
            duration: last as f64 / 1e9,
            track,
            estimate,
            lines,
            marking,
            net,
            monitors,
            primitives,
            images: image_times,
            report,
            cut,
            messages,
        },
        images,
    })
}
