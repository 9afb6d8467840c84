//! Runs started from the page and watched live (issue #16, part 3): one mission at a time
//! against the built-in simulator (`runner::run`, lockstep, paced to `speed` × wall-clock
//! time so a person can follow it), its MCAP log written as `rauvi-cli run` writes it, and
//! what happens streamed to every connected page as server-sent events. Pause, resume and
//! abort go to the executive through the run's own operator link (`aal::OperatorLink`), as
//! from any other process of its domain.
//!
//! A page that connects late gets the whole story first (every message so far but the
//! samples, thinned to one per simulated second, and the latest sample); messages are
//! numbered, so a page drops what it has seen. A page that goes away changes nothing: the run
//! and its log go on.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde::Deserialize;
use serde_json::{Value, json};

/// At most this many sample messages per wall-clock second go to the pages.
pub const SAMPLE_RATE_HZ: f64 = 20.0;

/// `POST /api/run`'s body.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRequest {
    /// The mission's MCL source.
    pub source: String,
    /// Its parameters (`.params.toml` text); they override the scenario's.
    #[serde(default)]
    pub params: Option<String>,
    /// A shipped scenario (`missions/scenarios/….toml`); the built-in nominal one if absent.
    #[serde(default)]
    pub scenario: Option<String>,
    /// The sensors' seed (overrides the scenario's).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Simulated seconds per wall-clock second (1 to 1000; 10 if absent).
    #[serde(default)]
    pub speed: Option<f64>,
    /// Simulated seconds at most (1 to 7200; 1800 if absent).
    #[serde(default)]
    pub limit: Option<f64>,
    /// The name the mission is shown and logged under.
    #[serde(default)]
    pub name: Option<String>,
}

/// An operator's command to the running mission.
#[derive(Clone, Copy, Debug)]
pub enum Command {
    /// Stop firing transitions.
    Pause,
    /// Go on.
    Resume,
    /// Abort through the mission's own structure.
    Abort,
}

/// Why a run was refused (the API's 400 or 409).
#[derive(Debug)]
pub enum Refusal {
    /// Bad input: what and why.
    Bad(String),
    /// Another run is going, or the server is attached to a mission elsewhere.
    Busy(String),
    /// Attached without the operator's access token: commands are refused (403).
    ReadOnly(String),
}

/// The runs of one server: the one going, the messages so far, the pages listening.
pub struct Runs {
    next: AtomicU64,
    current: Mutex<Option<Current>>,
    story: Arc<Mutex<Story>>,
    live: tokio::sync::broadcast::Sender<Arc<Message>>,
}

struct Current {
    id: u64,
    commands: mpsc::Sender<Command>,
    stop: Arc<AtomicBool>,
    done: Arc<AtomicBool>,
    /// Attached to the mission of this domain (`crate::attach`), and whether commands go.
    attached: Option<(String, bool)>,
}

/// One message to the pages: its number, its SSE event name and its JSON.
#[derive(Debug)]
pub struct Message {
    /// Numbered from 1, across runs.
    pub n: u64,
    /// `start`, `sample`, `record`, `end`, `error`.
    pub event: &'static str,
    /// The data (with `n` and `sent_ms`, the server's wall-clock time, in it).
    pub data: String,
}

#[derive(Default)]
struct Story {
    n: u64,
    /// What a late page is told: the last run's messages but its samples, and its track.
    kept: Vec<Arc<Message>>,
    last_sample: Option<Arc<Message>>,
    last_kept_sample_t: Option<u64>,
    status: Value,
}

impl Default for Runs {
    fn default() -> Self {
        Self::new()
    }
}

fn wall_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

impl Runs {
    /// No run yet.
    pub fn new() -> Self {
        Self {
            next: AtomicU64::new(1),
            current: Mutex::new(None),
            story: Arc::new(Mutex::new(Story {
                status: json!({ "state": "idle" }),
                ..Story::default()
            })),
            live: tokio::sync::broadcast::channel(1024).0,
        }
    }

    /// Subscribes a page: what it must be told first, then the live channel.
    pub fn subscribe(
        &self,
    ) -> (
        Vec<Arc<Message>>,
        tokio::sync::broadcast::Receiver<Arc<Message>>,
    ) {
        // Subscribe first: a message sent in between is both in the story and live, and
        // the page drops the second by its number.
        let rx = self.live.subscribe();
        let story = lock(&self.story);
        let mut first = story.kept.clone();
        first.extend(story.last_sample.clone());
        first.sort_by_key(|m| m.n);
        first.dedup_by_key(|m| m.n);
        (first, rx)
    }

    /// What `GET /api/run` says: idle, running (paused or not) or ended, with the last run's
    /// id, mission, time and outcome.
    pub fn status(&self) -> Value {
        lock(&self.story).status.clone()
    }

    /// Sends `command` to the running mission.
    pub fn command(&self, command: Command) -> Result<u64, Refusal> {
        let current = lock(&self.current);
        if let Some(Current {
            attached: Some((domain, false)),
            ..
        }) = current.as_ref()
        {
            return Err(Refusal::ReadOnly(format!(
                "attached to the mission of domain {domain} read-only: commands need the operator's access token (rauvi-cli hmi --attach --operator-token-file FILE)"
            )));
        }
        match current.as_ref() {
            Some(c) if !c.done.load(Ordering::Relaxed) => {
                c.commands
                    .send(command)
                    .map_err(|_| Refusal::Busy("the run has just ended".into()))?;
                Ok(c.id)
            }
            _ => Err(Refusal::Busy("no mission is running".into())),
        }
    }

    /// Stops the running mission, if any (the server shuts down): its log ends properly.
    pub fn stop(&self) {
        if let Some(c) = lock(&self.current).as_ref() {
            c.stop.store(true, Ordering::Relaxed);
        }
    }

    /// Starts a run of `request` (missions and scenarios under `root`, the log in `logs`);
    /// its id.
    pub fn start(&self, root: &Path, logs: &Path, request: RunRequest) -> Result<u64, Refusal> {
        let mut current = lock(&self.current);
        if let Some(Current {
            attached: Some((domain, _)),
            ..
        }) = current.as_ref()
        {
            return Err(Refusal::Busy(format!(
                "this HMI is attached to the mission of domain {domain}: it starts no run"
            )));
        }
        if let Some(c) = current.as_ref()
            && !c.done.load(Ordering::Relaxed)
        {
            return Err(Refusal::Busy(format!(
                "run {} is going: abort it or wait for its end (one run at a time)",
                c.id
            )));
        }
        let prepared = prepare(root, logs, &request, self.next.load(Ordering::Relaxed))?;
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let (tx, rx) = mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicBool::new(false));
        let mut config = prepared.config;
        config.stop = Some(stop.clone());
        let publisher = Publisher {
            story: self.story.clone(),
            live: self.live.clone(),
        };
        publisher.restart();
        publisher.send(
            "start",
            json!({
                "id": id,
                "mission": prepared.name,
                "scenario": request.scenario.clone().unwrap_or_else(|| "built-in nominal".into()),
                "speed": prepared.speed,
                "limit": config.limit,
                "start": config.scenario.start,
                "recovery": config.scenario.recovery,
                "object": config.scenario.object.as_ref().map(|o| json!({"position": o.position, "yaw": o.yaw, "size": o.size})),
                "log": prepared.log.display().to_string(),
                "dot": petri::export::to_dot(prepared.net.net()),
            }),
        );
        publisher.status(json!({ "state": "running", "id": id, "mission": prepared.name, "paused": false, "t": 0.0 }));
        let done_flag = done.clone();
        let name = prepared.name.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("hmi-run-{id}"))
            .spawn(move || {
                let outcome = execute(
                    id,
                    &name,
                    &prepared.net,
                    &config,
                    &prepared.log,
                    prepared.speed,
                    rx,
                    &publisher,
                );
                let (end, status) = match outcome {
                    Ok(end) => {
                        let status = json!({ "state": "ended", "id": id, "mission": name, "outcome": end["outcome"], "t": end["duration"], "log": end["log"] });
                        (("end", end), status)
                    }
                    Err(why) => (
                        ("error", json!({ "id": id, "error": why })),
                        json!({ "state": "failed", "id": id, "mission": name, "error": why }),
                    ),
                };
                publisher.send(end.0, end.1);
                publisher.status(status);
                done_flag.store(true, Ordering::Relaxed);
            });
        if let Err(e) = spawned {
            return Err(Refusal::Bad(format!("cannot start the run: {e}")));
        }
        *current = Some(Current {
            id,
            commands: tx,
            stop,
            done,
            attached: None,
        });
        Ok(id)
    }

    /// Follows the mission of `domain` from now on (`crate::attach`): its live view is told
    /// to the pages as a run of this server's would be; commands go only if `may_command`.
    /// No run may be going.
    pub fn attach(&self, domain: blackboard::Domain, may_command: bool) -> Result<(), Refusal> {
        let mut current = lock(&self.current);
        if current.is_some() {
            return Err(Refusal::Busy("a run has already been started here".into()));
        }
        let (tx, rx) = mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicBool::new(false));
        let publisher = Publisher {
            story: self.story.clone(),
            live: self.live.clone(),
        };
        let prefix = domain.prefix().to_owned();
        publisher.status(json!({
            "state": "idle",
            "attached": { "domain": prefix, "commands": may_command },
        }));
        let (s, d) = (stop.clone(), done.clone());
        std::thread::Builder::new()
            .name("hmi-attach".into())
            .spawn(move || {
                if let Err(why) = crate::attach::follow(&domain, &publisher, &rx, may_command, &s) {
                    publisher.send("error", json!({ "error": why }));
                    publisher.update_status(|st| {
                        st["state"] = json!("failed");
                        st["error"] = json!(why);
                    });
                }
                d.store(true, Ordering::Relaxed);
            })
            .map_err(|e| Refusal::Bad(format!("cannot attach: {e}")))?;
        *current = Some(Current {
            id: 0,
            commands: tx,
            stop,
            done,
            attached: Some((prefix, may_command)),
        });
        Ok(())
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// What a run needs, checked before its thread starts.
struct Prepared {
    name: String,
    net: petri::CertifiedNet,
    config: runner::RunConfig,
    speed: f64,
    log: PathBuf,
}

fn prepare(root: &Path, logs: &Path, r: &RunRequest, id: u64) -> Result<Prepared, Refusal> {
    let bad = Refusal::Bad;
    let speed = r.speed.unwrap_or(10.0);
    if !(1.0..=1000.0).contains(&speed) {
        return Err(bad(format!(
            "speed {speed}: from 1 to 1000 simulated seconds per second"
        )));
    }
    let limit = r.limit.unwrap_or(1800.0);
    if !(1.0..=7200.0).contains(&limit) {
        return Err(bad(format!(
            "limit {limit}: from 1 to 7200 simulated seconds"
        )));
    }
    let mut file = crate::scenario_file(root, r.scenario.as_deref()).map_err(bad)?;
    if let Some(seed) = r.seed {
        file.scenario.seed = seed;
    }
    let mut bindings = file.params.clone();
    if let Some(text) = &r.params {
        bindings.extend(mcl::params_from_toml(text, "params").map_err(bad)?);
    }
    let name = r.name.clone().unwrap_or_else(|| "mission".into());
    let catalog = mcl::Catalog::builtin().map_err(|e| bad(format!("the catalog: {e}")))?;
    let compiled = mcl::compile_source(&r.source, &catalog, &bindings)
        .map_err(|d| bad(mcl::render(&d, &name, &r.source, false)))?;
    let unbound = compiled.unbound();
    if !unbound.is_empty() {
        return Err(bad(format!(
            "{name} cannot run: unbound parameters {}",
            unbound.join(", ")
        )));
    }
    if !compiled.net.certificate().is_proved() {
        return Err(bad(format!("{name} is not proved correct by construction")));
    }
    let stem: String = Path::new(&name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-')
        .collect();
    std::fs::create_dir_all(logs)
        .map_err(|e| bad(format!("the log directory {}: {e}", logs.display())))?;
    let log = logs.join(format!(
        "run-{id}-{}.mcap",
        if stem.is_empty() { "mission" } else { &stem }
    ));
    let mut config =
        runner::RunConfig::new(file.scenario, sim::VehicleDescription::girona500_arm5e());
    config.limit = limit;
    Ok(Prepared {
        name,
        net: compiled.net,
        config,
        speed,
        log,
    })
}

/// Tells the pages, and keeps the story for late ones.
pub(crate) struct Publisher {
    story: Arc<Mutex<Story>>,
    live: tokio::sync::broadcast::Sender<Arc<Message>>,
}

impl Publisher {
    /// A new run: a late page is told its story only.
    pub(crate) fn restart(&self) {
        let mut story = lock(&self.story);
        story.kept.clear();
        story.last_sample = None;
        story.last_kept_sample_t = None;
    }

    pub(crate) fn send(&self, event: &'static str, mut data: Value) {
        let mut story = lock(&self.story);
        story.n += 1;
        let n = story.n;
        data["n"] = json!(n);
        data["sent_ms"] = json!(wall_ms());
        let m = Arc::new(Message {
            n,
            event,
            data: data.to_string(),
        });
        if event == "sample" {
            // One sample per simulated second is kept for the track a late page draws.
            let t = data["t_ns"].as_u64().unwrap_or(0);
            if story
                .last_kept_sample_t
                .is_none_or(|k| t >= k + 1_000_000_000)
            {
                story.last_kept_sample_t = Some(t);
                story.kept.push(m.clone());
            }
            story.last_sample = Some(m.clone());
        } else {
            story.kept.push(m.clone());
        }
        // Nobody listening is fine.
        let _ = self.live.send(m);
    }

    fn status(&self, status: Value) {
        let mut story = lock(&self.story);
        // Attached stays said whatever the run's state.
        let attached = story.status.get_mut("attached").map(Value::take);
        story.status = status;
        if let (Some(a), Some(st)) = (attached, story.status.as_object_mut()) {
            st.insert("attached".into(), a);
        }
    }

    pub(crate) fn update_status(&self, f: impl FnOnce(&mut Value)) {
        f(&mut lock(&self.story).status);
    }
}

/// The run's observer: paces the lockstep run, passes the operator's commands on, tells the
/// pages, and writes the log.
struct Live<'a> {
    publisher: &'a Publisher,
    log: Option<runner::log::McapLog>,
    commands: mpsc::Receiver<Command>,
    operator: aal::OperatorLink,
    speed: f64,
    started: Instant,
    /// When the next sample goes to the pages (at most [`SAMPLE_RATE_HZ`]).
    next_sample: Instant,
    paused: bool,
    errors: Vec<String>,
    /// The safety monitors, told to the pages whenever they change.
    monitors: crate::monitors::Monitors,
}

impl runner::Observer for Live<'_> {
    fn mission(&mut self, net: &petri::CertifiedNet, t: u64) {
        if let Some(log) = &mut self.log {
            log.mission(net, t);
        }
    }

    // The log keeps what `rauvi-cli run`'s keeps: every sensor reading and camera image.
    fn wants_readings(&self) -> bool {
        self.log.as_ref().is_some_and(|l| l.wants_readings())
    }

    fn reading(&mut self, r: &sim::Reading) {
        if let Some(log) = &mut self.log {
            log.reading(r);
        }
    }

    fn image(&mut self, i: &runner::ImageSample) {
        if let Some(log) = &mut self.log {
            log.image(i);
        }
    }

    fn sample(&mut self, s: &runner::Sample) {
        if let Some(log) = &mut self.log {
            log.sample(s);
        }
        self.take_commands();
        // The pace: simulated time at most `speed` times the wall clock.
        let due = self.started + Duration::from_secs_f64(s.t as f64 / 1e9 / self.speed);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        let now = Instant::now();
        if now >= self.next_sample {
            self.next_sample = now + Duration::from_secs_f64(1.0 / SAMPLE_RATE_HZ);
            let t = s.t as f64 / 1e9;
            let mut sample = runner::view::sample_json(s);
            sample["paused"] = json!(self.paused);
            self.publisher.send("sample", sample);
            let paused = self.paused;
            self.publisher.update_status(|st| {
                st["t"] = json!(t);
                st["paused"] = json!(paused);
            });
        }
    }

    fn record(&mut self, r: &runner::Record) {
        if let Some(log) = &mut self.log {
            log.record(r);
        }
        let record = serde_json::to_value(r).unwrap_or(Value::Null);
        let line = r.line();
        tell_record(
            self.publisher,
            &mut self.monitors,
            r.t as f64 / 1e9,
            &record,
            line.as_deref(),
        );
    }
}

/// Tells the pages one mission record (`runner::Record` as JSON, as the log and the mission's
/// view carry it): the safety monitors when they change, the marking, or its line.
pub(crate) fn tell_record(
    publisher: &Publisher,
    monitors: &mut crate::monitors::Monitors,
    t: f64,
    record: &Value,
    line: Option<&str>,
) {
    if monitors.record_json(t, record) {
        let mut readout = json!(monitors.readout());
        readout["t"] = json!(t);
        publisher.send("monitors", readout);
    }
    match record["kind"].as_str() {
        Some("marking") => publisher.send(
            "marking",
            json!({ "t": t, "places": record["places"], "ids": record["ids"] }),
        ),
        Some("fired") => {}
        _ => {
            if let Some(line) = line {
                publisher.send("record", json!({ "t": t, "line": line }));
            }
        }
    }
}

impl Live<'_> {
    fn take_commands(&mut self) {
        while let Ok(c) = self.commands.try_recv() {
            let command = match c {
                Command::Pause => mission::Command::Pause,
                Command::Resume => mission::Command::Resume,
                Command::Abort => mission::Command::Abort,
            };
            match self.operator.send(command) {
                Ok(()) => match c {
                    Command::Pause => self.paused = true,
                    Command::Resume => self.paused = false,
                    Command::Abort => {}
                },
                Err(e) => self.errors.push(format!("the operator's {c:?}: {e}")),
            }
        }
    }
}

/// The run itself, on its own thread: the end message's data, or why it could not run.
#[allow(clippy::too_many_arguments)]
fn execute(
    id: u64,
    name: &str,
    net: &petri::CertifiedNet,
    config: &runner::RunConfig,
    log_path: &Path,
    speed: f64,
    commands: mpsc::Receiver<Command>,
    publisher: &Publisher,
) -> Result<Value, String> {
    let catalog = mcl::Catalog::builtin().map_err(|e| e.to_string())?;
    let domain = blackboard::Domain::isolated(&format!("hmi{id}"));
    let node = domain.node("hmi").map_err(|e| e.to_string())?;
    let operator = aal::OperatorLink::connect(node, "hmi").map_err(|e| e.to_string())?;
    let s = &config.scenario;
    let log = runner::log::McapLog::create(
        log_path,
        config.vehicle.vehicle.hull_half_extents,
        s.object.as_ref().map(|o| o.size),
        s.recovery,
        s.seabed_depth,
    )
    .map_err(|e| e.to_string())?;
    let mut live = Live {
        publisher,
        log: Some(log),
        commands,
        operator,
        speed,
        started: Instant::now(),
        next_sample: Instant::now(),
        paused: false,
        errors: Vec::new(),
        monitors: crate::monitors::Monitors::new(&catalog),
    };
    let report =
        runner::run(net, &catalog, &domain, config, &mut live).map_err(|e| e.to_string())?;
    let stats = live
        .log
        .take()
        .map(|l| l.finish(&report))
        .transpose()
        .map_err(|e| e.to_string())?;
    Ok(json!({
        "id": id,
        "mission": name,
        "outcome": report.outcome.to_string(),
        "duration": report.duration,
        "distance": report.world.distance,
        "final": report.world.final_state,
        "log": log_path.display().to_string(),
        "log_messages": stats.map(|s| s.message_count),
        "errors": live.errors,
    }))
}
