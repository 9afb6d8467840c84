//! One mission run: the executive (the Petri-net player behind the AAL), the vehicle and arm
//! architectures as periodic tasks, the vehicle's navigation on the iceoryx2 blackboard, and
//! the simulator, together in lockstep simulated time.
//!
//! [`run`] builds everything from a verified net and a scenario, runs the mission to its end
//! (or to a simulated time limit), tells an [`Observer`] what happens (samples of the world
//! and the estimate, mission records), and returns a [`Report`]. The observer is where the
//! command line's progress bar and the MCAP logger plug in; the run itself never blocks on
//! them beyond the call.

#![deny(unsafe_code)]

pub mod campaign;
mod distributed;
pub mod log;
pub mod own;
mod report;

pub use distributed::{ArchitecturesReport, Part, TruthTask, run_executive, run_part};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use aal::{ArchitectureLink, ExecError, Executive, ExecutiveLink, FaultPolicy, Notice};
use arm::{ArmArchitecture, ArmPrimitiveParams, ArmTask};
use blackboard::{BoardReader, Domain, ProducerBuilder};
use bridge::{SharedArmIo, SharedSim, SharedVehicleIo, SimDrivers, SimTask};
use mcl::Catalog;
use petri::CertifiedNet;
use petri::net::{Net, TaskId, Verb};
use petri::player::{Input, Outcome, TraceEntry};
use runtime::{Lockstep, Nanos, Periodic, RealTime, RealTimeOptions, RealTimeReport};
use sim::{Scenario, Simulation, VehicleDescription};
use vehicle::{
    ControlParams, Controller, Mode, NAV, NavRecord, Navigator, NavigatorParams, PrimitiveParams,
    TARGET, VehicleArchitecture, VehicleTask,
};

pub use report::{Report, RunOutcome, Span, SpanEnd, World, WorldText};

/// How a run is set up.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// The world, its sensors and its faults.
    pub scenario: Scenario,
    /// The vehicle (and arm) description.
    pub vehicle: VehicleDescription,
    /// Simulated-time limit (s): a mission still running then is reported as such.
    pub limit: f64,
    /// How often the observer gets a [`Sample`] (ns of simulated time).
    pub sample_period: Nanos,
    /// The executive's period in lockstep (ns): events are handled and timers expire at
    /// this resolution.
    pub executive_period: Nanos,
    /// The vehicle architecture's control period (ns).
    pub vehicle_period: Nanos,
    /// The arm architecture's control period (ns).
    pub arm_period: Nanos,
    /// The vehicle's primitive parameters.
    pub vehicle_primitives: PrimitiveParams,
    /// The arm's primitive parameters.
    pub arm_primitives: ArmPrimitiveParams,
    /// Lockstep simulated time (the default) or wall-clock deadlines.
    pub timing: Timing,
    /// How long the executive waits for the architectures' hellos (wall clock).
    pub hello_timeout: Duration,
    /// Set from elsewhere (a Ctrl-C handler) to stop the run: it ends as
    /// [`RunOutcome::Interrupted`], with its report.
    pub stop: Option<Arc<AtomicBool>>,
}

impl RunConfig {
    /// The defaults around `scenario` and `vehicle`: 10 Hz vehicle control, 20 Hz arm
    /// control, a 10 ms executive, samples at 10 Hz, one simulated hour at most.
    pub fn new(scenario: Scenario, vehicle: VehicleDescription) -> Self {
        Self {
            scenario,
            vehicle,
            limit: 3600.0,
            sample_period: 100_000_000,
            executive_period: 10_000_000,
            vehicle_period: 100_000_000,
            arm_period: 50_000_000,
            vehicle_primitives: PrimitiveParams::default(),
            arm_primitives: ArmPrimitiveParams::default(),
            stop: None,
            timing: Timing::Lockstep,
            hello_timeout: Duration::from_secs(5),
        }
    }
}

/// Why a run could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario or the vehicle description is invalid.
    #[error("the simulation cannot be built: {0}")]
    Sim(#[from] sim::Error),
    /// The mission needs what the architectures do not provide, has unbound parameters, or
    /// the executive failed.
    #[error(transparent)]
    Executive(#[from] ExecError),
    /// The AAL could not be set up.
    #[error(transparent)]
    Aal(#[from] aal::Error),
    /// The blackboard could not be set up.
    #[error(transparent)]
    Blackboard(#[from] blackboard::Error),
    /// A task could not be scheduled.
    #[error(transparent)]
    Runtime(#[from] runtime::Error),
    /// The vehicle has no arm but the run needs one.
    #[error("the vehicle description has no arm")]
    NoArm,
    /// The arm's mount is rotated, which the arm architecture's model does not represent.
    #[error(
        "the vehicle description's arm mount is rotated (mount_rpy); the arm architecture models a translated mount only"
    )]
    ArmMount,
    /// The simulator's wire (sensor readings, actuator commands) failed.
    #[error("the simulator's wire: {0}")]
    Transport(String),
    /// No ground truth from the simulator (a distributed run whose simulator node is not
    /// there).
    #[error("no ground truth from the simulator: {0}")]
    NoTruth(String),
}

/// How a run schedules its tasks.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum Timing {
    /// Simulated time, as fast as the CPU allows, deterministic.
    #[default]
    Lockstep,
    /// Wall-clock deadlines (`runtime::RealTime`: a thread per task, SCHED_FIFO and
    /// mlockall when granted); the executive waits for events on the AAL. The report has
    /// each task's lateness.
    RealTime,
}

/// A scenario file: the simulator's [`Scenario`] and, in an optional `[mission.params]`
/// table, mission parameters the scenario needs (a shorter `MISSION_TIMEOUT`, the object
/// where the scenario puts it). They bind over a parameters file, under `--param`.
#[derive(Clone, Debug)]
pub struct ScenarioFile {
    /// The world.
    pub scenario: Scenario,
    /// Parameters it binds.
    pub params: std::collections::BTreeMap<String, String>,
}

/// Why a scenario file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Not TOML, or a bad `[mission]` table.
    #[error("scenario {origin}: {why}")]
    File {
        /// The file.
        origin: String,
        /// Why.
        why: String,
    },
    /// The simulator refused it.
    #[error("scenario {origin}{}: {source}", if *.rewritten { " (without its [mission] table)" } else { "" })]
    Sim {
        /// The file.
        origin: String,
        /// The positions in the error refer to the file without `[mission]`.
        rewritten: bool,
        /// Why.
        source: sim::Error,
    },
}

impl ScenarioFile {
    /// Reads a scenario file; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let file = |why: String| ScenarioError::File {
            origin: origin.to_owned(),
            why,
        };
        let mut table: toml::Table = text.parse().map_err(|e| file(format!("{e}")))?;
        let Some(mission) = table.remove("mission") else {
            let scenario = Scenario::from_toml(text).map_err(|source| ScenarioError::Sim {
                origin: origin.to_owned(),
                rewritten: false,
                source,
            })?;
            return Ok(Self {
                scenario,
                params: Default::default(),
            });
        };
        let toml::Value::Table(mut mission) = mission else {
            return Err(file("`mission` must be a table".into()));
        };
        let params = match mission.remove("params") {
            None => toml::Table::new(),
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(file("`mission.params` must be a table".into())),
        };
        if let Some(k) = mission.keys().next() {
            return Err(file(format!(
                "unknown key `mission.{k}` (the [mission] table holds `params`)"
            )));
        }
        let params = mcl::compile::params_from_table(params, &format!("{origin} [mission.params]"))
            .map_err(file)?;
        let rest = toml::to_string(&table).map_err(|e| file(e.to_string()))?;
        let scenario = Scenario::from_toml(&rest).map_err(|source| ScenarioError::Sim {
            origin: origin.to_owned(),
            rewritten: true,
            source,
        })?;
        Ok(Self { scenario, params })
    }
}

/// The object's state.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ObjectState {
    /// Its centre (NED, m).
    pub position: [f64; 3],
    /// Its orientation (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Held by the jaws.
    pub held: bool,
}

/// What the world and the estimate look like at one instant.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Simulated time (ns).
    pub t: Nanos,
    /// The vehicle's true state.
    pub truth: sim::VehicleTruth,
    /// The vehicle's estimate as published on the blackboard (`None` before the first
    /// record, or stale).
    pub nav: Option<NavRecord>,
    /// Arm joint angles (rad).
    pub joints: Vec<f64>,
    /// Jaw opening (m).
    pub opening: Option<f64>,
    /// The tool frame in the world: position (NED, m) and orientation (w, x, y, z).
    pub tool: Option<([f64; 3], [f64; 4])>,
    /// The object.
    pub object: Option<ObjectState>,
    /// State of charge (0..1).
    pub battery: f64,
    /// Lights on.
    pub lights: bool,
    /// Thruster commands (−1..1).
    pub thrusters: Vec<f64>,
    /// The running primitives (`Goto(12, -4)`).
    pub active: Vec<String>,
}

/// What kind of mission record.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RecordKind {
    /// The executive dispatched an action.
    Action {
        /// The task instance.
        task: u32,
        /// `enable`, `disable` or `execute`.
        verb: &'static str,
        /// `Goto(12, -4)`.
        call: String,
    },
    /// An architecture reported an event (or an executive timer expired: `expired`).
    Event {
        /// The task instance.
        task: u32,
        /// `Goto(12, -4)`.
        call: String,
        /// `ok`, `fail`, ...
        event: String,
        /// Why, if the architecture said.
        reason: String,
    },
    /// A transition fired.
    Fired {
        /// Its name (`seq#3/t_ok`).
        transition: String,
    },
    /// The executive's notice (faults, operator commands, its own commands).
    Notice {
        /// What.
        text: String,
    },
    /// A scenario fault was injected into the simulation.
    Fault {
        /// Which (`leak`, ...).
        fault: String,
    },
    /// The marked places after the firings of one executive round.
    Marking {
        /// Their names.
        places: Vec<String>,
        /// Their indices in the net (`p{id}` in its DOT export).
        ids: Vec<u32>,
    },
    /// The mission ended.
    End {
        /// How.
        outcome: RunOutcome,
    },
}

/// One mission record, at simulated time `t`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Record {
    /// Simulated time (ns).
    pub t: Nanos,
    /// What.
    #[serde(flatten)]
    pub kind: RecordKind,
}

impl Record {
    /// One line for a person: `Goto(12, -4) ok`.
    pub fn line(&self) -> Option<String> {
        match &self.kind {
            RecordKind::Action { verb, call, .. } => Some(match *verb {
                "enable" => format!("start {call}"),
                "disable" => format!("stop  {call}"),
                _ => format!("run   {call}"),
            }),
            RecordKind::Event {
                call,
                event,
                reason,
                ..
            } => Some(if reason.is_empty() {
                format!("{event:5} {call}")
            } else {
                format!("{event:5} {call}: {reason}")
            }),
            RecordKind::Fired { .. } | RecordKind::Marking { .. } => None,
            RecordKind::Notice { text } => Some(format!("note  {text}")),
            RecordKind::Fault { fault } => Some(format!("FAULT {fault} injected")),
            RecordKind::End { outcome } => Some(format!("mission {outcome}")),
        }
    }
}

/// Told what happens during a run.
pub trait Observer {
    /// The mission's net, once, before its first record (at simulated time `t`).
    fn mission(&mut self, _net: &CertifiedNet, _t: Nanos) {}
    /// A sample, every [`RunConfig::sample_period`].
    fn sample(&mut self, _sample: &Sample) {}
    /// A mission record, in order.
    fn record(&mut self, _record: &Record) {}
    /// Whether it wants every sensor reading (in-process runs only).
    fn wants_readings(&self) -> bool {
        false
    }
    /// A sensor reading, as the simulator produced it (only if it wants them).
    fn reading(&mut self, _reading: &sim::Reading) {}
    /// A camera image with the navigation at its time (only if it wants readings).
    fn image(&mut self, _image: &ImageSample) {}
}

/// A camera image as the log keeps it: the image, the vehicle's navigation estimate at its
/// stamp (interpolated between the blackboard's records around it) and the camera's
/// geometry.
#[derive(Clone, Debug)]
pub struct ImageSample {
    /// The image (with the true pose, for observers).
    pub frame: sim::Frame,
    /// The estimate at the image's stamp; `None` when the navigation had no fresh record
    /// then.
    pub nav: Option<NavRecord>,
    /// The camera (intrinsics, mount).
    pub camera: camera::Camera,
}

/// An observer that ignores everything.
impl Observer for () {}

/// An observer lent (`(&mut mine, &mut log)` tells both).
impl<T: Observer + ?Sized> Observer for &mut T {
    fn mission(&mut self, net: &CertifiedNet, t: Nanos) {
        (**self).mission(net, t);
    }
    fn sample(&mut self, s: &Sample) {
        (**self).sample(s);
    }
    fn record(&mut self, r: &Record) {
        (**self).record(r);
    }
    fn wants_readings(&self) -> bool {
        (**self).wants_readings()
    }
    fn reading(&mut self, r: &sim::Reading) {
        (**self).reading(r);
    }
    fn image(&mut self, i: &ImageSample) {
        (**self).image(i);
    }
}

/// Two observers, told in order.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn mission(&mut self, net: &CertifiedNet, t: Nanos) {
        self.0.mission(net, t);
        self.1.mission(net, t);
    }
    fn sample(&mut self, s: &Sample) {
        self.0.sample(s);
        self.1.sample(s);
    }
    fn record(&mut self, r: &Record) {
        self.0.record(r);
        self.1.record(r);
    }
    fn wants_readings(&self) -> bool {
        self.0.wants_readings() || self.1.wants_readings()
    }
    fn reading(&mut self, r: &sim::Reading) {
        if self.0.wants_readings() {
            self.0.reading(r);
        }
        if self.1.wants_readings() {
            self.1.reading(r);
        }
    }
    fn image(&mut self, i: &ImageSample) {
        if self.0.wants_readings() {
            self.0.image(i);
        }
        if self.1.wants_readings() {
            self.1.image(i);
        }
    }
}

/// `Goto(12, -4)`.
pub fn call(net: &Net, task: TaskId) -> String {
    let Some(t) = net.tasks().get(task.index()) else {
        return format!("task {} (not in the mission)", task.0);
    };
    let args: Vec<String> = t.args.iter().map(ToString::to_string).collect();
    format!("{}({})", t.primitive, args.join(", "))
}

use bridge::lock;

/// The architectures' side of a run before it is scheduled: the simulation and the tasks.
pub(crate) struct Parts {
    pub(crate) shared: SharedSim,
    pub(crate) tasks: Vec<Box<dyn Periodic>>,
    /// Owns the blackboard the vehicle writes; it lives as long as the run.
    _producer: blackboard::Producer,
}

/// The executive's side: its link to the architectures and its view of the navigation.
pub(crate) fn executive_side(
    domain: &Domain,
) -> Result<(BoardReader<NavRecord>, ExecutiveLink), RunError> {
    let enode = domain.node("mcs")?;
    let nav_reader = BoardReader::open(enode.clone(), "vehicle", NAV, 300_000_000)?;
    let elink = ExecutiveLink::new(enode, &["vehicle", "arm"], None)?;
    Ok((nav_reader, elink))
}

/// The simulation of `config`.
pub(crate) fn simulation(config: &RunConfig) -> Result<SharedSim, RunError> {
    if config.vehicle.arm.is_none() {
        return Err(RunError::NoArm);
    }
    // The vehicle, its camera, arm and jaws as described (the architectures' models come
    // from the same description).
    let simulation = Simulation::of(config.scenario.clone(), &config.vehicle)?;
    Ok(Arc::new(Mutex::new(SimDrivers::new(simulation))))
}

/// The vehicle architecture over `io`: its AAL link, its navigation and detections on the
/// blackboard (the producer must live as long as the task writes).
pub(crate) fn vehicle_task<Io: vehicle::VehicleIo + Send + 'static>(
    domain: &Domain,
    config: &RunConfig,
    io: Io,
) -> Result<(VehicleTask<Io>, blackboard::Producer), RunError> {
    let vnode = domain.node("vehicle")?;
    let vlink =
        ArchitectureLink::connect(vnode.clone(), "vehicle", VehicleTask::<Io>::primitives())?;
    let mut producer = ProducerBuilder::new(vnode, "vehicle")
        .entry(NAV)
        .entry(TARGET)
        .create()?;
    let nav_writer = producer.writer(NAV)?;
    let target_writer = producer.writer(TARGET)?;
    let varch = VehicleArchitecture::new(
        // The navigator learns where it is from its own GPS fix at the surface (a sensor
        // reading with its noise), never from the scenario's true start.
        Navigator::awaiting_fix(NavigatorParams::default(), Mode::Usbl),
        Controller::new(ControlParams::default()),
        bridge::allocator(&config.vehicle.vehicle),
        PrimitiveParams {
            // The camera the simulator renders with, from the one vehicle description.
            camera: bridge::camera_model(&config.vehicle.vehicle.camera),
            ..config.vehicle_primitives.clone()
        },
    );
    let task = VehicleTask::new(varch, vlink, io, config.vehicle_period, Some(nav_writer))
        .with_target(target_writer);
    Ok((task, producer))
}

/// The arm architecture over `io`, aiming with the vehicle's navigation and detections from
/// the blackboard.
pub(crate) fn arm_task<Io: arm::ArmIo + Send + 'static>(
    domain: &Domain,
    config: &RunConfig,
    io: Io,
) -> Result<ArmTask<Io>, RunError> {
    // The arm the simulator builds, as the arm architecture models it (the description's
    // DH table, not the built-in ARM 5E).
    let params = config.vehicle.arm.as_ref().ok_or(RunError::NoArm)?;
    let model = bridge::arm_model(params).ok_or(RunError::ArmMount)?;
    let anode = domain.node("arm")?;
    let alink = ArchitectureLink::connect(anode.clone(), "arm", ArmTask::<Io>::primitives())?;
    let nav = BoardReader::open(anode.clone(), "vehicle", NAV, 300_000_000)?;
    // The last detection, for 20 s: at the work point the object is out of the camera's
    // view (it sees 0.64 m ahead at 1.25 m altitude), so the arm aims with what the camera
    // saw while the vehicle placed it there; a slipped object that falls back into view
    // is seen again.
    let seen = BoardReader::open(anode, "vehicle", TARGET, 20_000_000_000)?;
    Ok(ArmTask::new(
        ArmArchitecture::new(model, config.arm_primitives.clone()),
        alink,
        io,
        nav,
        config.arm_period,
    )
    .with_target(seen))
}

pub(crate) fn build(domain: &Domain, config: &RunConfig) -> Result<Parts, RunError> {
    let shared = simulation(config)?;
    let (vtask, producer) = vehicle_task(domain, config, SharedVehicleIo(shared.clone()))?;
    let atask = arm_task(domain, config, SharedArmIo(shared.clone()))?;
    Ok(Parts {
        tasks: vec![
            Box::new(SimTask::new(shared.clone())),
            Box::new(vtask),
            Box::new(atask),
        ],
        shared,
        _producer: producer,
    })
}

/// What the run loop tells the observer each round.
struct Rounds<'a> {
    net: &'a Net,
    state: report::Builder,
    seen: usize,
    faults_seen: usize,
    next_sample: Nanos,
    sample_period: Nanos,
    /// The camera, for the images' samples.
    camera: Option<camera::Camera>,
    /// Images waiting for the navigation record after their stamp.
    frames: Vec<sim::Frame>,
    /// The last two navigation records (stamp, record), older first.
    navs: Vec<(Nanos, NavRecord)>,
}

/// The record between `a` and `b` at `t` (positions and velocities linear, angles along
/// the shorter way).
fn interpolate(a: &(Nanos, NavRecord), b: &(Nanos, NavRecord), t: Nanos) -> NavRecord {
    let span = b.0.saturating_sub(a.0);
    if span == 0 {
        return b.1;
    }
    let f = (t.saturating_sub(a.0) as f64 / span as f64).clamp(0.0, 1.0);
    let lerp = |x: f64, y: f64| x + f * (y - x);
    let angle = |x: f64, y: f64| {
        let d =
            (y - x + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        x + f * d
    };
    let mut r = b.1;
    for k in 0..3 {
        r.position[k] = lerp(a.1.position[k], b.1.position[k]);
        r.velocity[k] = lerp(a.1.velocity[k], b.1.velocity[k]);
        r.rpy[k] = angle(a.1.rpy[k], b.1.rpy[k]);
        r.position_sigma[k] = lerp(a.1.position_sigma[k], b.1.position_sigma[k]);
    }
    r.altitude = lerp(a.1.altitude, b.1.altitude);
    r
}

impl Rounds<'_> {
    /// The images whose navigation is known (a record at or after their stamp), or all of
    /// them at the end, to the observer.
    fn images(
        &mut self,
        view: &dyn WorldView,
        nav_reader: &BoardReader<NavRecord>,
        camera: camera::Camera,
        now: Nanos,
        finished: bool,
        observer: &mut dyn Observer,
    ) {
        self.frames.extend(view.take_frames());
        let read = nav_reader.read(now);
        if let Some(n) = read.fresh() {
            let stamp = read.header().stamp;
            if self.navs.last().is_none_or(|(t, _)| *t < stamp) {
                self.navs.push((stamp, *n));
                if self.navs.len() > 2 {
                    self.navs.remove(0);
                }
            }
        }
        let newest = self.navs.last().map(|(t, _)| *t);
        let mut kept = Vec::new();
        for frame in std::mem::take(&mut self.frames) {
            let known = newest.is_some_and(|t| t >= frame.stamp);
            if !known && !finished {
                kept.push(frame);
                continue;
            }
            let nav = match self.navs.as_slice() {
                [a, b] if a.0 <= frame.stamp => Some(interpolate(a, b, frame.stamp)),
                [.., b] if finished || b.0 == frame.stamp => Some(b.1),
                // The record before the image is older than the last two.
                [a, ..] => Some(a.1),
                [] => None,
            };
            observer.image(&ImageSample { frame, nav, camera });
        }
        self.frames = kept;
    }

    fn observe(
        &mut self,
        exec: &mut Executive<'_>,
        view: &dyn WorldView,
        nav_reader: Option<&BoardReader<NavRecord>>,
        now: Nanos,
        finished: bool,
        observer: &mut dyn Observer,
    ) {
        let net = self.net;
        // The executive's notices and trace since the last round, as records (the notices
        // first: they carry the reasons of the events in the trace).
        for notice in exec.take_notices() {
            if let Some(r) = self.state.notice(now, notice) {
                observer.record(&r);
            }
        }
        let trace = exec.player().trace();
        let mut fired = false;
        for entry in &trace[self.seen..] {
            fired |= matches!(entry, TraceEntry::Fired { .. });
            for r in self.state.trace(net, entry) {
                observer.record(&r);
            }
        }
        self.seen = trace.len();
        if fired {
            let marked: Vec<petri::PlaceId> = exec.player().marking().iter().collect();
            let places = marked.iter().map(|&p| net.place_name(p)).collect();
            let ids = marked.iter().map(|p| p.index() as u32).collect();
            observer.record(&Record {
                t: now,
                kind: RecordKind::Marking { places, ids },
            });
        }
        for r in view.take_readings() {
            observer.reading(&r);
        }
        if let (Some(reader), Some(camera)) = (nav_reader, self.camera) {
            self.images(view, reader, camera, now, finished, observer);
        }
        let faults = view.faults();
        for (at, fault) in faults.iter().skip(self.faults_seen) {
            observer.record(&Record {
                t: *at,
                kind: RecordKind::Fault {
                    fault: fault.clone(),
                },
            });
        }
        self.faults_seen = self.faults_seen.max(faults.len());
        if now >= self.next_sample || finished {
            let active = exec
                .player()
                .active_tasks()
                .into_iter()
                .map(|t| call(net, t))
                .collect();
            let nav = nav_reader.and_then(|r| fresh_nav(r, now));
            if let Some(s) = view.sample(now, nav, active) {
                self.state.sample(&s);
                observer.sample(&s);
            }
            self.next_sample = now + self.sample_period;
        }
    }
}

/// How the executive's time goes.
enum Driver {
    /// Simulated time: the executive steps the lockstep scheduler.
    Lockstep(Lockstep),
    /// Wall-clock time (the tasks run on their own threads, here or in another process).
    Wall(Arc<runtime::Elapsed>),
}

type RealTimeRun = Result<(RealTimeReport, Vec<Box<dyn Periodic>>), runtime::Error>;

/// The tasks on wall-clock deadlines, on their own threads.
pub(crate) struct Scheduled {
    stop: runtime::StopHandle,
    thread: std::thread::JoinHandle<RealTimeRun>,
}

impl Scheduled {
    pub(crate) fn start(
        clock: Arc<runtime::Elapsed>,
        tasks: Vec<Box<dyn Periodic>>,
    ) -> Result<Self, RunError> {
        let rt = RealTime::new(clock, RealTimeOptions::default());
        let stop = rt.stop_handle();
        let thread = std::thread::Builder::new()
            .name("rauvi-rt".into())
            .spawn(move || rt.run(tasks, None))
            .map_err(|e| runtime::Error::Thread {
                task: "scheduler".into(),
                why: e.to_string(),
            })?;
        Ok(Self { stop, thread })
    }

    /// Stops the tasks; their statistics and the scheduler's notes.
    pub(crate) fn stop(self) -> Result<(Vec<runtime::TaskStats>, Vec<String>), RunError> {
        self.stop.stop();
        match self.thread.join() {
            Ok(Ok((r, _))) => Ok((r.tasks, r.privileges.notes())),
            Ok(Err(e)) => Err(RunError::Runtime(e)),
            Err(_) => Err(RunError::Runtime(runtime::Error::Panicked(
                "scheduler".into(),
            ))),
        }
    }
}

/// Runs `net` against the simulator of `config` on the iceoryx2 services of `domain`, in
/// lockstep simulated time or, with [`Timing::RealTime`], on wall-clock deadlines. The
/// mission must bind: every primitive provided by the vehicle or the arm architecture (or
/// the executive), every parameter bound.
///
/// ```
/// use blackboard::Domain;
/// use runner::{RunConfig, RunOutcome};
/// use sim::{Scenario, VehicleDescription};
///
/// let catalog = mcl::Catalog::builtin()?;
/// let mission = "mission { Vehicle(ON); Lights(ON); Surface(); Vehicle(OFF) }";
/// let net = mcl::compile_source(mission, &catalog, &Default::default())
///     .map_err(|d| mcl::render(&d, "mission", mission, false))?
///     .net;
/// let mut scenario = Scenario::default_scenario()?;
/// scenario.start = [0.0, 0.0, 3.0]; // 3 m deep
/// let config = RunConfig::new(scenario, VehicleDescription::girona500_arm5e());
/// let report = runner::run(&net, &catalog, &Domain::isolated("doc"), &config, &mut ())?;
/// assert_eq!(report.outcome, RunOutcome::Ok);
/// assert!(report.world.final_state.lights && report.world.final_state.vehicle[2] < 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    net: &CertifiedNet,
    catalog: &Catalog,
    domain: &Domain,
    config: &RunConfig,
    observer: &mut dyn Observer,
) -> Result<Report, RunError> {
    let wall = Instant::now();
    let mut parts = build(domain, config)?;
    if observer.wants_readings() {
        lock(&parts.shared).tap();
    }
    let (nav_reader, elink) = executive_side(domain)?;
    let tasks = std::mem::take(&mut parts.tasks);
    let (mut driver, scheduled) = match config.timing {
        Timing::Lockstep => {
            let mut lockstep = Lockstep::new(0);
            for t in tasks {
                lockstep.add_boxed(t)?;
            }
            // The hellos come with the tasks' first heartbeats.
            lockstep.run_until(config.executive_period.max(config.vehicle_period) * 2);
            (Driver::Lockstep(lockstep), None)
        }
        Timing::RealTime => {
            let clock = Arc::new(runtime::Elapsed::new());
            let scheduled = Scheduled::start(clock.clone(), tasks)?;
            (Driver::Wall(clock), Some(scheduled))
        }
    };
    let result = drive(
        net,
        catalog,
        &config.drive(),
        &parts.shared,
        Some(&nav_reader),
        elink,
        &mut driver,
        observer,
    );
    // The tasks stop whatever happened.
    let tasks = match (driver, scheduled) {
        (_, Some(s)) => s.stop(),
        (Driver::Lockstep(l), None) => Ok((l.finish().tasks, Vec::new())),
        (Driver::Wall(_), None) => Ok((Vec::new(), Vec::new())),
    };
    let (outcome, end, state, stats) = result?;
    let (tasks, notes) = tasks?;
    let final_sample = parts
        .shared
        .sample(end, fresh_nav(&nav_reader, end), Vec::new())
        .ok_or_else(|| RunError::NoTruth("the simulation gave none".into()))?;
    let world = state.world(
        &final_sample,
        config.scenario.recovery,
        parts.shared.faults(),
    );
    drop(parts);
    Ok(state.finish(
        report::Finish {
            outcome,
            end,
            wall: wall.elapsed(),
            player: stats,
            tasks,
            notes,
            realtime: config.timing == Timing::RealTime,
        },
        world,
    ))
}

type Driven = (
    RunOutcome,
    Nanos,
    report::Builder,
    petri::player::PlayerStats,
);

/// The executive's loop over the scheduled tasks.
/// What the drive loop needs of a run's configuration.
pub(crate) struct Drive {
    pub(crate) limit: f64,
    pub(crate) sample_period: Nanos,
    pub(crate) executive_period: Nanos,
    /// How long the architectures need to take the last round's actions (their longest
    /// period).
    pub(crate) settle: Nanos,
    pub(crate) hello_timeout: Duration,
    pub(crate) stop: Option<Arc<AtomicBool>>,
    /// The camera, for the images' samples (none without a simulated world).
    pub(crate) camera: Option<camera::Camera>,
}

impl RunConfig {
    pub(crate) fn drive(&self) -> Drive {
        Drive {
            limit: self.limit,
            sample_period: self.sample_period,
            executive_period: self.executive_period,
            settle: self.vehicle_period.max(self.arm_period),
            hello_timeout: self.hello_timeout,
            stop: self.stop.clone(),
            camera: Some(sim::render::camera_of(&self.vehicle.vehicle.camera)),
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn drive(
    net: &CertifiedNet,
    catalog: &Catalog,
    config: &Drive,
    view: &dyn WorldView,
    nav_reader: Option<&BoardReader<NavRecord>>,
    elink: ExecutiveLink,
    driver: &mut Driver,
    observer: &mut dyn Observer,
) -> Result<Driven, RunError> {
    let now_of = |d: &Driver| match d {
        Driver::Lockstep(l) => l.now(),
        Driver::Wall(clock) => runtime::Clock::now(&**clock),
    };
    let mut exec = Executive::new(
        net,
        catalog,
        elink,
        config.hello_timeout,
        FaultPolicy::default(),
    )?;
    let t0 = now_of(driver);
    observer.mission(net, t0);
    let mut rounds = Rounds {
        net: net.net(),
        state: report::Builder::new(t0),
        seen: 0,
        faults_seen: 0,
        next_sample: t0,
        sample_period: config.sample_period,
        camera: config.camera,
        frames: Vec::new(),
        navs: Vec::new(),
    };
    exec.start(t0)?;
    // Saturating: a limit beyond the clock's range is no limit, never an overflow.
    let limit = t0.saturating_add((config.limit.max(0.0) * 1e9) as Nanos);
    let outcome = loop {
        let (now, finished) = match driver {
            Driver::Lockstep(l) => {
                let now = l.now();
                (now, exec.step(now)?)
            }
            Driver::Wall(clock) => {
                // Event-driven for one executive period, then observed.
                let until = runtime::Clock::now(&**clock) + config.executive_period;
                let f = exec.run(&**clock, Some(until))?;
                (runtime::Clock::now(&**clock), f)
            }
        };
        rounds.observe(
            &mut exec,
            view,
            nav_reader,
            now,
            finished.is_some(),
            observer,
        );
        if let Some(o) = finished {
            break match o {
                Outcome::Ok => RunOutcome::Ok,
                Outcome::Fail => RunOutcome::Fail,
                Outcome::Aborted => RunOutcome::Aborted,
            };
        }
        if now >= limit {
            break RunOutcome::TimeLimit;
        }
        if config
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            break RunOutcome::Interrupted;
        }
        if let Driver::Lockstep(l) = driver {
            l.run_until(now + config.executive_period);
        }
    };
    let end = now_of(driver);
    if matches!(
        outcome,
        RunOutcome::Ok | RunOutcome::Fail | RunOutcome::Aborted
    ) {
        // The round that ended the mission dispatched its last actions (`disable Surface`,
        // `Vehicle(OFF)`): published and woken for, they are taken by each architecture at
        // its next release, which must come before the tasks stop.
        let settle = config.settle;
        match driver {
            Driver::Lockstep(l) => {
                l.run_until(end + settle);
            }
            Driver::Wall(_) => std::thread::sleep(std::time::Duration::from_nanos(settle)),
        }
    }
    observer.record(&Record {
        t: end,
        kind: RecordKind::End { outcome },
    });
    let stats = exec.player().stats().clone();
    Ok((outcome, end, rounds.state, stats))
}

/// Where the observer's ground truth comes from: the simulation in this process, or the
/// simulator's `TRUTH` record on the blackboard (a distributed run).
pub(crate) trait WorldView {
    /// The world at `t`, with the estimate and the running primitives; `None` before the
    /// first truth.
    fn sample(&self, t: Nanos, nav: Option<NavRecord>, active: Vec<String>) -> Option<Sample>;
    /// The faults injected so far: (when, which).
    fn faults(&self) -> Vec<(Nanos, String)>;
    /// The sensor readings since the last call, if the world keeps them.
    fn take_readings(&self) -> Vec<sim::Reading> {
        Vec::new()
    }
    /// The camera's images since the last call, if the world keeps them.
    fn take_frames(&self) -> Vec<sim::Frame> {
        Vec::new()
    }
}

impl WorldView for SharedSim {
    fn sample(&self, t: Nanos, nav: Option<NavRecord>, active: Vec<String>) -> Option<Sample> {
        let d = lock(self);
        let s = d.sim.sim();
        Some(Sample {
            t,
            truth: s.vehicle(),
            nav,
            joints: s.arm_angles(),
            opening: s.jaw_opening(),
            tool: s.tool_pose().map(|p| {
                let q = p.rotation;
                (p.translation.to_array(), [q.w, q.x, q.y, q.z])
            }),
            object: s.object_pose().map(|p| ObjectState {
                position: p.translation.to_array(),
                quaternion: [p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z],
                held: s.holds_object(),
            }),
            battery: d.sim.battery(),
            lights: d.sim.lights(),
            thrusters: s.thrusters().iter().map(|t| t.command).collect(),
            active,
        })
    }

    fn faults(&self) -> Vec<(Nanos, String)> {
        lock(self)
            .sim
            .applied_faults()
            .iter()
            .map(|(t, k)| (*t, k.to_string()))
            .collect()
    }

    fn take_readings(&self) -> Vec<sim::Reading> {
        lock(self).take_tapped()
    }

    fn take_frames(&self) -> Vec<sim::Frame> {
        lock(self).take_frames()
    }
}

/// The navigation record on the blackboard, if fresh.
fn fresh_nav(reader: &BoardReader<NavRecord>, t: Nanos) -> Option<NavRecord> {
    reader.read(t).fresh().copied()
}

/// How an input or a verb reads in a record.
fn verb_name(v: Verb) -> &'static str {
    match v {
        Verb::Enable => "enable",
        Verb::Disable => "disable",
        Verb::Execute => "execute",
    }
}

fn event_of(input: &Input) -> Option<(TaskId, &str)> {
    match input {
        Input::Event { task, event } => Some((*task, event)),
        Input::Operator { .. } => None,
    }
}

fn notice_text(notice: &Notice) -> Option<String> {
    match notice {
        Notice::Fault { fault, failed } => Some(format!("{fault} ({failed} primitives failed)")),
        Notice::Operator { command, who } => Some(format!("operator {who}: {command:?}")),
        // The trace has these as actions already.
        Notice::Command { .. } | Notice::Event { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_images_navigation_is_interpolated_between_the_records_around_it() {
        let rec = |n: f64, yaw: f64| NavRecord {
            position: [n, 2.0 * n, 9.0],
            rpy: [0.0, 0.0, yaw],
            altitude: 2.0 + n,
            ..NavRecord::default()
        };
        let pi = std::f64::consts::PI;
        let a = (1_000, rec(0.0, pi - 0.1));
        let b = (1_100, rec(1.0, -pi + 0.1));
        // A quarter of the way: positions a quarter along, the heading across ±π the short
        // way (0.05 rad past π - 0.1, not through zero).
        let r = interpolate(&a, &b, 1_025);
        assert!((r.position[0] - 0.25).abs() < 1e-12 && (r.position[1] - 0.5).abs() < 1e-12);
        assert!((r.altitude - 2.25).abs() < 1e-12);
        assert!((r.rpy[2] - (pi - 0.05)).abs() < 1e-12, "{}", r.rpy[2]);
        // At either end, that record; outside them, clamped.
        assert_eq!(interpolate(&a, &b, 1_000).position, a.1.position);
        assert_eq!(interpolate(&a, &b, 1_200).position, b.1.position);
    }
}
