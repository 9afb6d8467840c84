//! Campaigns: one mission over many worlds drawn from documented ranges, in parallel, each
//! run deterministic from its world's seed; the success rate, the outcomes by reason and the
//! worst worlds, with what reproduces each.
//!
//! A world is the base scenario with these drawn (each range can be changed or switched off,
//! [`Ranges::vary`]):
//!
//! | name | default | what |
//! |---|---|---|
//! | seed | always | the scenario's seed: every noise stream and per-run bias |
//! | `current` | 0–0.3 m/s, any direction | horizontal current, speed uniform, direction uniform |
//! | `offset` | 0–3 m | the object's distance from where the base scenario (the mission) has it, uniform over the disc |
//! | `yaw` | any | the object's heading, uniform over ±180° |
//! | `depth` | off | the seabed's depth (m), uniform |
//! | `noise` | 1–1 × | every sensor σ scaled by one factor, uniform |
//! | `faults` | 0 | probability of one fault (leak, battery drain, USBL outage, DVL loss, object slip) at 60–400 s |
//!
//! World `k` of campaign seed `s` is drawn from its own stream (`s` and `k`), so a world does
//! not change when the campaign grows.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use mcl::Catalog;
use mission::TaskOutcome;
use petri::CertifiedNet;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sim::{FaultKind, FaultSpec, Scenario, VehicleDescription};

use crate::{Report, RunConfig, RunError, RunOutcome, SpanEnd};

/// A closed interval to draw from.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Low end.
    pub min: f64,
    /// High end.
    pub max: f64,
}

impl Interval {
    const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }

    /// The point `u` (0..1) of the way from `min` to `max`.
    fn at(&self, u: f64) -> f64 {
        self.min + u * (self.max - self.min)
    }
}

/// What varies between worlds, and over which ranges (module docs).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ranges {
    /// Current speed (m/s); its direction is uniform. `None`: the base scenario's current.
    pub current: Option<Interval>,
    /// The object's distance from its base position (m), uniform over the disc's area.
    pub offset: Option<Interval>,
    /// The object's heading uniform over ±180°.
    pub yaw: bool,
    /// Seabed depth (m).
    pub depth: Option<Interval>,
    /// Factor on every sensor σ.
    pub noise: Option<Interval>,
    /// Probability of one fault per world.
    pub faults: f64,
}

impl Default for Ranges {
    fn default() -> Self {
        Self {
            current: Some(Interval::new(0.0, 0.3)),
            offset: Some(Interval::new(0.0, 3.0)),
            yaw: true,
            depth: None,
            noise: None,
            faults: 0.0,
        }
    }
}

/// The names [`Ranges::vary`] takes.
pub const VARY_NAMES: &[&str] = &["current", "offset", "yaw", "depth", "noise", "faults"];

impl Ranges {
    /// Changes one range: `NAME=MIN:MAX`, `NAME=MAX` (from 0; for `faults` the
    /// probability), `NAME=off`, or `yaw=on|off`. The error says what was wrong.
    pub fn vary(&mut self, spec: &str) -> Result<(), String> {
        let (name, value) = spec
            .split_once('=')
            .ok_or_else(|| format!("`{spec}`: expected NAME=MIN:MAX, NAME=MAX or NAME=off"))?;
        let name = name.trim();
        let value = value.trim();
        let interval = |lo_min: f64| -> Result<Option<Interval>, String> {
            if value == "off" {
                return Ok(None);
            }
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v >= lo_min)
                    .ok_or_else(|| format!("`{spec}`: `{s}` is not a finite number ≥ {lo_min}"))
            };
            let (min, max) = match value.split_once(':') {
                Some((a, b)) => (num(a)?, num(b)?),
                None => (0.0f64.max(lo_min), num(value)?),
            };
            if min > max {
                return Err(format!("`{spec}`: the low end is above the high end"));
            }
            Ok(Some(Interval::new(min, max)))
        };
        match name {
            "current" => self.current = interval(0.0)?,
            "offset" => self.offset = interval(0.0)?,
            "depth" => {
                self.depth = interval(0.0)?;
                if self.depth.is_some_and(|d| d.min <= 2.0) {
                    return Err(format!("`{spec}`: the seabed must be deeper than 2 m"));
                }
            }
            "noise" => self.noise = interval(0.0)?,
            "yaw" => {
                self.yaw = match value {
                    "on" => true,
                    "off" => false,
                    _ => return Err(format!("`{spec}`: yaw is on or off")),
                }
            }
            "faults" => {
                self.faults = match value {
                    "off" => 0.0,
                    v => v
                        .parse::<f64>()
                        .ok()
                        .filter(|p| (0.0..=1.0).contains(p))
                        .ok_or_else(|| format!("`{spec}`: a probability in [0, 1]"))?,
                }
            }
            other => {
                return Err(format!(
                    "`{other}` is not something a campaign varies (one of {})",
                    VARY_NAMES.join(", ")
                ));
            }
        }
        Ok(())
    }
}

/// One drawn world.
#[derive(Clone, Debug, Serialize)]
pub struct World {
    /// Its number in the campaign (from 0).
    pub index: usize,
    /// Its scenario's seed.
    pub seed: u64,
    /// Current speed (m/s) and the direction it comes from (degrees clockwise from north).
    pub current: Option<(f64, f64)>,
    /// The object's offset from its base position (north, east; m).
    pub offset: [f64; 2],
    /// The object's heading (degrees).
    pub yaw_deg: Option<f64>,
    /// The seabed's depth (m).
    pub depth: f64,
    /// The factor on the sensors' σ.
    pub noise: f64,
    /// The fault injected, if any.
    pub fault: Option<String>,
    /// The whole scenario.
    #[serde(skip)]
    pub scenario: Scenario,
}

impl World {
    /// What was drawn, in one line.
    pub fn summary(&self) -> String {
        let mut s = format!("seed {}", self.seed);
        if let Some((v, from)) = self.current {
            s += &format!(", current {v:.2} m/s from {from:.0}°");
        }
        let d = self.offset[0].hypot(self.offset[1]);
        s += &format!(
            ", object {d:.2} m off ({:+.2}, {:+.2})",
            self.offset[0], self.offset[1]
        );
        if let Some(y) = self.yaw_deg {
            s += &format!(" heading {y:.0}°");
        }
        s += &format!(", seabed {:.1} m", self.depth);
        if self.noise != 1.0 {
            s += &format!(", noise ×{:.2}", self.noise);
        }
        if let Some(f) = &self.fault {
            s += &format!(", {f}");
        }
        s
    }
}

fn stream(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// Scales every σ of the sensors by `k`.
fn scale_noise(s: &mut sim::SensorParams, k: f64) {
    for v in s
        .dvl_sigma
        .iter_mut()
        .chain(s.ahrs_sigma.iter_mut())
        .chain(s.usbl_sigma.iter_mut())
    {
        *v *= k;
    }
    for v in [
        &mut s.dvl_scale_sigma,
        &mut s.heading_bias_sigma,
        &mut s.depth_sigma,
        &mut s.gyro_sigma,
        &mut s.altimeter_sigma,
        &mut s.encoder_sigma,
        &mut s.force_sigma,
        &mut s.torque_sigma,
    ] {
        *v *= k;
    }
}

/// Draws world `index` of a campaign with `seed` over `base`.
pub fn draw(base: &Scenario, ranges: &Ranges, seed: u64, index: usize) -> World {
    let mut rng = stream(seed, index);
    let mut scenario = base.clone();
    // Every draw is made whether or not its range is on, so switching one range off leaves
    // the others' values as they were.
    // A scenario file keeps its seed as a TOML integer (i64).
    let world_seed: u64 = rng.random::<u64>() & i64::MAX as u64;
    let mut unit = || rng.random_range(0.0..=1.0f64);
    let speed = unit();
    let from_deg = unit() * 360.0 % 360.0;
    let offset_u = unit();
    let offset_dir = unit() * std::f64::consts::TAU;
    let yaw = unit() * 360.0 - 180.0;
    let depth_u = unit();
    let noise_u = unit();
    let speed = ranges.current.map(|c| c.at(speed));
    // Uniform over the annulus' area.
    let offset_r = ranges
        .offset
        .map(|o| (o.min * o.min + offset_u * (o.max * o.max - o.min * o.min)).sqrt());
    let depth = ranges.depth.map(|d| d.at(depth_u));
    let noise = ranges.noise.map_or(1.0, |n| n.at(noise_u));
    let fault_draw = rng.random_range(0.0..1.0f64);
    let fault_kind = rng.random_range(0..5u32);
    let fault_at = rng.random_range(60.0..400.0f64);

    scenario.seed = world_seed;
    let current = speed.map(|v| {
        // A current *from* a direction flows the other way.
        let to = (from_deg + 180.0).to_radians();
        scenario.current = [v * to.cos(), v * to.sin(), 0.0];
        (v, from_deg)
    });
    let offset = offset_r.map_or([0.0; 2], |r| [r * offset_dir.cos(), r * offset_dir.sin()]);
    let mut yaw_deg = None;
    if let Some(o) = scenario.object.as_mut() {
        o.position = [o.position[0] + offset[0], o.position[1] + offset[1]];
        if ranges.yaw {
            o.yaw = yaw.to_radians();
            yaw_deg = Some(yaw);
        }
    }
    if let Some(d) = depth {
        scenario.seabed_depth = d;
    }
    if noise != 1.0 {
        scale_noise(&mut scenario.sensors, noise);
    }
    let fault = (fault_draw < ranges.faults).then(|| {
        let kind = match fault_kind {
            0 => FaultKind::Leak,
            1 => FaultKind::BatteryDrain { factor: 40.0 },
            2 => FaultKind::UsblOutage { duration: 120.0 },
            3 => FaultKind::DvlLoss { duration: 20.0 },
            _ => FaultKind::ObjectSlip { lifted: 0.05 },
        };
        let spec = FaultSpec { at: fault_at, kind };
        let text = format!("{} at {:.0} s", spec.kind, spec.at);
        scenario.faults.push(spec);
        text
    });
    World {
        index,
        seed: world_seed,
        current,
        offset,
        yaw_deg,
        depth: scenario.seabed_depth,
        noise,
        fault,
        scenario,
    }
}

/// How one world's run ended.
#[derive(Clone, Debug, Serialize)]
pub struct WorldResult {
    /// The world.
    pub world: World,
    /// How the mission ended.
    pub outcome: RunOutcome,
    /// A catch block ran (its trigger).
    pub safety_measures: Option<String>,
    /// Ended ok, not through its safety measures, with the object held (or, by the
    /// campaign's [`Success`] rule, surfaced).
    pub success: bool,
    /// Why it did not succeed: the last primitive that failed and its reason, the safety
    /// measures' trigger, or the time limit. Empty on success.
    pub reason: String,
    /// Simulated duration (s).
    pub duration: f64,
    /// Energy drawn from the battery (Wh).
    pub energy_wh: f64,
    /// The vehicle's depth at the end (m).
    pub final_depth: f64,
    /// It ended at the surface (shallower than 1 m).
    pub surfaced: bool,
    /// Its horizontal distance from the recovery point at the end (m).
    pub from_recovery: f64,
    /// The object is held at the end.
    pub object_held: bool,
    /// Wall time of the run (s).
    pub wall: f64,
    /// Figures of the world's stages, by name (the survey loop's registration and target
    /// error, ...); the summary gives their spread over the worlds.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub figures: BTreeMap<String, f64>,
}

/// The depth above which the vehicle counts as surfaced (m).
pub const SURFACED_DEPTH: f64 = 1.0;

impl WorldResult {
    /// `world`'s run `report` judged by `rule`, the energy from `base`'s battery.
    pub fn judged(world: World, report: &Report, base: &Scenario, rule: Success) -> Self {
        Self::new(
            world,
            report,
            base.battery.capacity_wh,
            base.battery.initial,
            rule,
        )
    }

    /// A world that did not succeed at a stage between its runs (`report` the last run it
    /// made, judged for its figures): its outcome is [`RunOutcome::Fail`], the reason
    /// `reason`.
    pub fn failed_at(
        world: World,
        report: &Report,
        base: &Scenario,
        rule: Success,
        reason: String,
    ) -> Self {
        let mut r = Self::judged(world, report, base, rule);
        r.success = false;
        r.outcome = RunOutcome::Fail;
        r.reason = reason;
        r
    }

    fn new(world: World, report: &Report, capacity_wh: f64, initial: f64, rule: Success) -> Self {
        let f = &report.world.final_state;
        let surfaced = f.vehicle[2] < SURFACED_DEPTH;
        let done = match rule {
            Success::Surfaced => surfaced,
            Success::Held | Success::Auto => f.object_held,
        };
        let success = report.outcome == RunOutcome::Ok && report.safety_measures.is_none() && done;
        let reason = if success {
            String::new()
        } else if let Some(m) = &report.safety_measures {
            format!("safety measures: {}", m.trigger)
        } else {
            match report.outcome {
                RunOutcome::TimeLimit => "time limit".into(),
                RunOutcome::Interrupted => "interrupted".into(),
                RunOutcome::Aborted => "aborted".into(),
                RunOutcome::Ok if rule == Success::Surfaced => "ok, not at the surface".into(),
                RunOutcome::Ok => "ok without the object".into(),
                RunOutcome::Fail => last_failure(report),
            }
        };
        Self {
            outcome: report.outcome,
            safety_measures: report.safety_measures.as_ref().map(|m| m.trigger.clone()),
            success,
            reason,
            duration: report.duration,
            energy_wh: (initial - f.battery).max(0.0) * capacity_wh,
            final_depth: f.vehicle[2],
            surfaced,
            from_recovery: f.from_recovery,
            object_held: f.object_held,
            wall: report.wall,
            figures: BTreeMap::new(),
            world,
        }
    }
}

/// The last primitive that reported a failure, and why (`ReachTarget: unreachable ...`).
fn last_failure(report: &Report) -> String {
    report
        .timeline
        .iter()
        .filter_map(|s| match &s.ended {
            SpanEnd::Event { event, reason } if event == TaskOutcome::Fail.event() => {
                Some((s.end, s, reason))
            }
            _ => None,
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or_else(
            || "failed".into(),
            |(_, s, reason)| {
                let name = s.call.split('(').next().unwrap_or(&s.call);
                if reason.is_empty() {
                    format!("{name} failed")
                } else {
                    format!("{name}: {reason}")
                }
            },
        )
}

/// How a campaign is set up.
#[derive(Clone, Debug)]
pub struct CampaignConfig {
    /// The base world.
    pub base: Scenario,
    /// The vehicle.
    pub vehicle: VehicleDescription,
    /// What varies.
    pub ranges: Ranges,
    /// The campaign's seed.
    pub seed: u64,
    /// How many worlds.
    pub worlds: usize,
    /// Runs at once.
    pub jobs: usize,
    /// Simulated-time limit of each run (s).
    pub limit: f64,
    /// Where the scenario of each world that did not succeed is written
    /// ([`world_files`]), so that `rauvi-cli run --scenario` reproduces it.
    pub out: Option<PathBuf>,
    /// With `out`: an MCAP log of each world that did not succeed there too (the world is
    /// run again with its log: the run is deterministic, and checked to be).
    pub logs: bool,
    /// What counts as a success.
    pub success: Success,
}

/// What counts as a world's success: always the mission ended ok, not through its safety
/// measures; and then, for a mission that takes the object, the object held; for one that
/// does not (a visual inspection), the vehicle back at the surface.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Success {
    /// [`Success::Held`] for a mission that calls `Grasp`, [`Success::Surfaced`] otherwise.
    #[default]
    Auto,
    /// The object held at the end.
    Held,
    /// The vehicle at the surface at the end.
    Surfaced,
}

impl Success {
    /// The rule for `net`: `Auto` decided from the primitives it calls.
    pub fn for_net(self, net: &petri::Net) -> Self {
        match self {
            Self::Auto if net.tasks().iter().any(|t| &*t.primitive == "Grasp") => Self::Held,
            Self::Auto => Self::Surfaced,
            rule => rule,
        }
    }
}

/// Why a campaign stopped.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A run could not be set up.
    #[error("world {world}: {source}")]
    Run {
        /// Which.
        world: usize,
        /// Why.
        source: RunError,
    },
    /// A log could not be written.
    #[error("world {world}'s log: {source}")]
    Log {
        /// Which.
        world: usize,
        /// Why.
        source: crate::log::LogError,
    },
    /// A world's scenario could not be written.
    #[error("cannot write {}: {why}", path.display())]
    Write {
        /// Where.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// The run of a failed world, made again for its log, ended differently.
    #[error("world {world} is not deterministic: it ended {first} and, run again, {second}")]
    NotDeterministic {
        /// Which.
        world: usize,
        /// The first run.
        first: String,
        /// The second.
        second: String,
    },
}

/// A campaign's results, in world order.
#[derive(Clone, Debug, Serialize)]
pub struct CampaignReport {
    /// The campaign's seed.
    pub seed: u64,
    /// What varied.
    pub ranges: Ranges,
    /// Runs at once.
    pub jobs: usize,
    /// Wall time (s).
    pub wall: f64,
    /// The success rule the worlds were judged by (`held` or `surfaced`).
    pub success: Success,
    /// Every world.
    pub results: Vec<WorldResult>,
}

/// Runs `net` in `world` with the campaign's vehicle and time limit, with an MCAP log at
/// `log` if given.
pub fn run_world(
    net: &CertifiedNet,
    catalog: &Catalog,
    config: &CampaignConfig,
    world: &World,
    log: Option<&Path>,
) -> Result<Report, CampaignError> {
    let mut rc = RunConfig::new(world.scenario.clone(), config.vehicle.clone());
    rc.limit = config.limit;
    let domain = blackboard::Domain::isolated("camp");
    let err = |source| CampaignError::Run {
        world: world.index,
        source,
    };
    match log {
        None => crate::run(net, catalog, &domain, &rc, &mut ()).map_err(err),
        Some(path) => {
            let s = &world.scenario;
            let mut log = crate::log::McapLog::create(
                path,
                config.vehicle.vehicle.hull_half_extents,
                s.object.as_ref().map(|o| o.size),
                s.recovery,
                s.seabed_depth,
            )
            .map_err(|source| CampaignError::Log {
                world: world.index,
                source,
            })?;
            let report = crate::run(net, catalog, &domain, &rc, &mut log).map_err(err)?;
            log.finish(&report).map_err(|source| CampaignError::Log {
                world: world.index,
                source,
            })?;
            Ok(report)
        }
    }
}

/// A lock that survives a panicked holder (the data is only ever pushed to).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The file names of world `index`'s scenario and log in a campaign's directory.
pub fn world_files(dir: &Path, index: usize) -> (PathBuf, PathBuf) {
    (
        dir.join(format!("world-{index:04}.toml")),
        dir.join(format!("world-{index:04}.mcap")),
    )
}

/// Writes `world`'s scenario to its file in `dir` ([`world_files`]): a plain scenario file,
/// so that `rauvi-cli run --scenario` runs the world again.
pub fn write_world(dir: &Path, world: &World) -> Result<PathBuf, CampaignError> {
    let (path, _) = world_files(dir, world.index);
    let write = |why: String| CampaignError::Write {
        path: path.clone(),
        why,
    };
    let text = toml::to_string(&world.scenario).map_err(|e| write(e.to_string()))?;
    std::fs::write(&path, text).map_err(|e| write(e.to_string()))?;
    Ok(path)
}

/// Runs `net` over the campaign's worlds, `config.jobs` at a time; `done` is told of each
/// world as it ends (from the worker threads, in any order).
pub fn run_campaign(
    net: &CertifiedNet,
    catalog: &Catalog,
    config: &CampaignConfig,
    done: &(dyn Fn(&WorldResult) + Sync),
) -> Result<CampaignReport, CampaignError> {
    let rule = config.success.for_net(net.net());
    let job = |world: World| -> Result<WorldResult, CampaignError> {
        let k = world.index;
        let report = run_world(net, catalog, config, &world, None)?;
        let r = WorldResult::judged(world.clone(), &report, &config.base, rule);
        if r.success {
            return Ok(r);
        }
        let Some(dir) = &config.out else {
            return Ok(r);
        };
        write_world(dir, &world)?;
        let (_, log_file) = world_files(dir, k);
        if !config.logs {
            return Ok(r);
        }
        let again = run_world(net, catalog, config, &world, Some(&log_file))?;
        let again = WorldResult::judged(world, &again, &config.base, rule);
        if (again.outcome, &again.reason) != (r.outcome, &r.reason) {
            return Err(CampaignError::NotDeterministic {
                world: k,
                first: format!("{} ({})", r.outcome, r.reason),
                second: format!("{} ({})", again.outcome, again.reason),
            });
        }
        Ok(r)
    };
    run_worlds(config, rule, &job, done)
}

/// Runs `job` on each of the campaign's drawn worlds, `config.jobs` at a time, and gathers
/// the results in world order; `done` is told of each world as it ends (from the worker
/// threads, in any order). The first error stops the campaign. What [`run_campaign`] does
/// with one mission, and what a caller does with its own stages per world (the survey
/// loop of `rauvi-cli campaign --intervention`).
pub fn run_worlds(
    config: &CampaignConfig,
    rule: Success,
    job: &(dyn Fn(World) -> Result<WorldResult, CampaignError> + Sync),
    done: &(dyn Fn(&WorldResult) + Sync),
) -> Result<CampaignReport, CampaignError> {
    let wall = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<WorldResult>> = Mutex::new(Vec::with_capacity(config.worlds));
    let first_error: Mutex<Option<CampaignError>> = Mutex::new(None);
    let jobs = config.jobs.clamp(1, config.worlds.max(1));
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= config.worlds || lock(&first_error).is_some() {
                        break;
                    }
                    let world = draw(&config.base, &config.ranges, config.seed, k);
                    match job(world) {
                        Ok(r) => {
                            done(&r);
                            lock(&results).push(r);
                        }
                        Err(e) => {
                            lock(&first_error).get_or_insert(e);
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    results.sort_by_key(|r| r.world.index);
    Ok(CampaignReport {
        seed: config.seed,
        ranges: config.ranges.clone(),
        jobs,
        wall: wall.elapsed().as_secs_f64(),
        success: rule,
        results,
    })
}

/// A reason with its numbers written `N`, so that the same failure in two worlds counts once
/// (`within 3.5 m of (11.6, -3.9)` → `within N m of (N, N)`).
fn numbers_as_n(reason: &str) -> String {
    let mut out = String::with_capacity(reason.len());
    let mut chars = reason.chars().peekable();
    let mut prev_alnum = false;
    while let Some(c) = chars.next() {
        let starts_number = c.is_ascii_digit()
            || (c == '-' && chars.peek().is_some_and(char::is_ascii_digit) && !prev_alnum);
        if starts_number && !prev_alnum {
            while chars
                .peek()
                .is_some_and(|d| d.is_ascii_digit() || *d == '.')
            {
                chars.next();
            }
            out.push('N');
            prev_alnum = true;
            continue;
        }
        prev_alnum = c.is_alphanumeric() || c == '_';
        out.push(c);
    }
    out
}

/// Order statistics of one measure over the worlds.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl Spread {
    fn of(mut v: Vec<f64>) -> Self {
        if v.is_empty() {
            return Self::default();
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Self {
            p50: at(0.5),
            p90: at(0.9),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
        }
    }
}

/// A campaign's figures.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Worlds run.
    pub worlds: usize,
    /// Worlds that succeeded.
    pub successes: usize,
    /// successes / worlds.
    pub success_rate: f64,
    /// Outcome and reason → count, most frequent first.
    pub outcomes: Vec<(String, usize)>,
    /// Of the worlds that did not succeed, how many ended surfaced.
    pub failures_surfaced: usize,
    /// Simulated duration (s).
    pub duration: Spread,
    /// Energy (Wh).
    pub energy_wh: Spread,
    /// Distance from the recovery point at the end (m).
    pub from_recovery: Spread,
    /// Worlds per minute of wall time.
    pub worlds_per_minute: f64,
    /// The worst worlds: the failures (deepest ending first), then the slowest successes.
    pub worst: Vec<usize>,
    /// Each of the worlds' [`WorldResult::figures`], over the worlds that have it.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub figures: BTreeMap<String, Spread>,
}

impl CampaignReport {
    /// Its figures; `worst` worlds at most in the list of the worst.
    pub fn summary(&self, worst: usize) -> Summary {
        let n = self.results.len();
        let successes = self.results.iter().filter(|r| r.success).count();
        let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
        for r in &self.results {
            let key = if r.success {
                "ok".to_owned()
            } else {
                format!("{}: {}", r.outcome, numbers_as_n(&r.reason))
            };
            *counts.entry(key).or_default() += 1;
        }
        let mut outcomes: Vec<(String, usize)> = counts.into_iter().collect();
        outcomes.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut order: Vec<&WorldResult> = self.results.iter().collect();
        order.sort_by(|a, b| {
            a.success
                .cmp(&b.success)
                .then(a.surfaced.cmp(&b.surfaced))
                .then(b.duration.total_cmp(&a.duration))
        });
        let values = |f: fn(&WorldResult) -> f64| Spread::of(self.results.iter().map(f).collect());
        Summary {
            worlds: n,
            successes,
            success_rate: if n == 0 {
                0.0
            } else {
                successes as f64 / n as f64
            },
            outcomes,
            failures_surfaced: self
                .results
                .iter()
                .filter(|r| !r.success && r.surfaced)
                .count(),
            duration: values(|r| r.duration),
            energy_wh: values(|r| r.energy_wh),
            from_recovery: values(|r| r.from_recovery),
            worlds_per_minute: if self.wall > 0.0 {
                n as f64 * 60.0 / self.wall
            } else {
                0.0
            },
            worst: order.iter().take(worst).map(|r| r.world.index).collect(),
            figures: {
                let mut by_name: BTreeMap<String, Vec<f64>> = BTreeMap::new();
                for r in &self.results {
                    for (k, v) in &r.figures {
                        by_name.entry(k.clone()).or_default().push(*v);
                    }
                }
                by_name
                    .into_iter()
                    .map(|(k, v)| (k, Spread::of(v)))
                    .collect()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worlds_are_drawn_within_their_ranges_and_from_their_own_stream() {
        let base = Scenario::default_scenario().expect("the default scenario");
        let ranges = Ranges::default();
        let home = base.object.as_ref().expect("an object").position;
        for k in 0..200 {
            let w = draw(&base, &ranges, 7, k);
            let (v, from) = w.current.expect("a current");
            assert!((0.0..=0.3).contains(&v) && (0.0..360.0).contains(&from));
            let c = w.scenario.current;
            assert!((c[0].hypot(c[1]) - v).abs() < 1e-9);
            let o = w.scenario.object.as_ref().expect("an object").position;
            let d = (o[0] - home[0]).hypot(o[1] - home[1]);
            assert!(d <= 3.0 + 1e-9, "world {k}: object {d} m off");
            assert!((w.offset[0].hypot(w.offset[1]) - d).abs() < 1e-9);
            // The same world again, alone.
            let again = draw(&base, &ranges, 7, k);
            assert_eq!(again.scenario, w.scenario);
        }
        assert_ne!(
            draw(&base, &ranges, 7, 0).seed,
            draw(&base, &ranges, 8, 0).seed
        );
        assert_ne!(
            draw(&base, &ranges, 7, 0).seed,
            draw(&base, &ranges, 7, 1).seed
        );
    }

    #[test]
    fn switching_a_range_off_keeps_the_others() {
        let base = Scenario::default_scenario().expect("the default scenario");
        let mut off = Ranges::default();
        off.vary("current=off").expect("valid");
        for k in 0..20 {
            let a = draw(&base, &Ranges::default(), 3, k);
            let b = draw(&base, &off, 3, k);
            assert_eq!(a.offset, b.offset);
            assert_eq!(a.seed, b.seed);
            assert_eq!(b.scenario.current, base.current);
        }
    }

    #[test]
    fn vary_takes_ranges_and_refuses_nonsense() {
        let mut r = Ranges::default();
        r.vary("current=0.1:0.5").expect("valid");
        assert_eq!(r.current, Some(Interval::new(0.1, 0.5)));
        r.vary("offset=1").expect("valid");
        assert_eq!(r.offset, Some(Interval::new(0.0, 1.0)));
        r.vary("noise=0.5:2").expect("valid");
        r.vary("faults=0.25").expect("valid");
        assert_eq!(r.faults, 0.25);
        r.vary("yaw=off").expect("valid");
        assert!(!r.yaw);
        for bad in [
            "current",
            "current=-1",
            "current=NaN",
            "current=inf",
            "offset=3:1",
            "depth=1",
            "faults=2",
            "yaw=maybe",
            "gravity=2",
        ] {
            let e = Ranges::default().vary(bad).expect_err(bad);
            assert!(!e.is_empty());
        }
    }

    #[test]
    fn reasons_count_once_whatever_their_numbers() {
        assert_eq!(
            numbers_as_n("SearchObject: no matching target within 3.5 m of (11.6, -3.9): done"),
            "SearchObject: no matching target within N m of (N, N): done"
        );
        assert_eq!(numbers_as_n("Timeout(600)"), "Timeout(N)");
        assert_eq!(numbers_as_n("thruster t2 failed"), "thruster t2 failed");
    }

    #[test]
    fn noise_scales_every_sigma() {
        let base = sim::SensorParams::default();
        let mut s = base.clone();
        scale_noise(&mut s, 2.0);
        assert_eq!(s.depth_sigma, 2.0 * base.depth_sigma);
        assert_eq!(s.ahrs_sigma[1], 2.0 * base.ahrs_sigma[1]);
        assert_eq!(s.usbl_sigma[0], 2.0 * base.usbl_sigma[0]);
        assert_eq!(s.dvl_rate, base.dvl_rate);
    }
}
