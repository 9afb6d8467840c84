//! `rauvi-cli inspect`: a run's summary from its MCAP log.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::{Exit, Fail};

/// Options of `inspect`.
#[derive(clap::Args)]
pub struct InspectArgs {
    /// The log.
    pub log: PathBuf,
    /// Also print the mission's log lines (`/mission/log`).
    #[arg(long)]
    pub lines: bool,
}

struct Channel {
    topic: String,
    schema: String,
    count: u64,
    first: u64,
    last: u64,
}

/// Reads the log: channels, message counts, the time span, the outcome. A file cut short (a
/// crash) is read up to where it ends, and said so.
pub fn inspect(a: &InspectArgs) -> Result<Exit, Fail> {
    let bytes = std::fs::read(&a.log).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot read {}: {e}", a.log.display()),
        )
    })?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(Fail(
            Exit::BadInput,
            format!(
                "{} is not an MCAP file (no MCAP magic at its start)",
                a.log.display()
            ),
        ));
    }
    let mut channels: BTreeMap<u16, Channel> = BTreeMap::new();
    let mut report: Option<serde_json::Value> = None;
    let mut lines = Vec::new();
    let mut cut = None;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("{} is not an MCAP file: {e}", a.log.display()),
        )
    })?;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                cut = Some(e.to_string());
                break;
            }
        };
        let c = channels.entry(m.channel.id).or_insert_with(|| Channel {
            topic: m.channel.topic.clone(),
            schema: m
                .channel
                .schema
                .as_ref()
                .map_or_else(String::new, |s| s.name.clone()),
            count: 0,
            first: m.log_time,
            last: m.log_time,
        });
        c.count += 1;
        c.first = c.first.min(m.log_time);
        c.last = c.last.max(m.log_time);
        match m.channel.topic.as_str() {
            "/mission/report" => report = serde_json::from_slice(&m.data).ok(),
            "/mission/log" if a.lines => {
                if let Ok(v) = serde_json::from_slice::<serde_json::Value>(&m.data) {
                    lines.push(format!(
                        "{:8.2} s  {}",
                        m.log_time as f64 * 1e-9,
                        v["message"].as_str().unwrap_or_default()
                    ));
                }
            }
            _ => {}
        }
    }
    let total: u64 = channels.values().map(|c| c.count).sum();
    let first = channels.values().map(|c| c.first).min().unwrap_or(0);
    let last = channels.values().map(|c| c.last).max().unwrap_or(0);
    say!(
        "{}: {} messages on {} channels, {:.1} s to {:.1} s simulated, {:.1} kB",
        a.log.display(),
        total,
        channels.len(),
        first as f64 * 1e-9,
        last as f64 * 1e-9,
        bytes.len() as f64 / 1e3
    );
    for c in channels.values() {
        say!("  {:<26} {:<26} {:>7}", c.topic, c.schema, c.count);
    }
    for l in &lines {
        say!("{l}");
    }
    match &report {
        Some(r) => say!(
            "mission {}{} after {:.1} s simulated; distance {:.1} m; navigation error mean {:.3} m, max {:.3} m",
            r["outcome"].as_str().unwrap_or("?"),
            match r["safety_measures"]["trigger"].as_str() {
                Some(t) => format!(
                    " through its safety measures ({t} at {:.1} s)",
                    r["safety_measures"]["at"].as_f64().unwrap_or(f64::NAN)
                ),
                None => String::new(),
            },
            r["duration"].as_f64().unwrap_or(f64::NAN),
            r["distance"].as_f64().unwrap_or(f64::NAN),
            r["navigation_error"]["mean"].as_f64().unwrap_or(f64::NAN),
            r["navigation_error"]["max"].as_f64().unwrap_or(f64::NAN),
        ),
        None => say!("no end report: the run did not finish"),
    }
    if let Some(why) = cut {
        say!("the file ends early ({why}): read up to its last complete chunk");
        return Ok(Exit::Failed);
    }
    Ok(Exit::Ok)
}
