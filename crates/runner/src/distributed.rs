//! One mission over two processes: the architectures' computer (the simulator, the vehicle
//! and the arm architectures as periodic tasks on wall-clock deadlines) and the Mission
//! Control System (the executive, the observer, the report), joined only by iceoryx2 — the
//! AAL's links, the vehicle's blackboard, and the simulator's ground truth on its own
//! blackboard (`blackboard::schema::TRUTH`, read by observers only).
//!
//! Both processes count time from the simulation's zero: the architectures' process
//! publishes its `CLOCK_MONOTONIC` epoch in every truth record, and the executive's process
//! takes its clock from it, so stamps and freshness agree across the processes.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use blackboard::schema::{SIM, TRUTH, TruthRecord};
use blackboard::{BoardReader, BoardWriter, Domain, Freshness, ProducerBuilder};
use bridge::SharedSim;
use mcl::Catalog;
use mission::Nanos;
use petri::CertifiedNet;
use runtime::{Periodic, Release, Step, TaskStats};

use crate::{
    Driver, NavRecord, ObjectState, Observer, Report, RunConfig, RunError, Sample, Scheduled,
    WorldView, drive, executive_side, fresh_nav, lock, report,
};

/// Publishes the simulation's ground truth on the `sim` blackboard (10 Hz).
pub struct TruthTask {
    shared: SharedSim,
    writer: BoardWriter<TruthRecord>,
    epoch: Nanos,
    period: Nanos,
}

impl TruthTask {
    /// The task for `shared`, writing with `writer`; `epoch` is the `CLOCK_MONOTONIC` time of
    /// the run's zero.
    pub fn new(shared: SharedSim, writer: BoardWriter<TruthRecord>, epoch: Nanos) -> Self {
        Self {
            shared,
            writer,
            epoch,
            period: 100_000_000,
        }
    }
}

fn record(shared: &SharedSim, epoch: Nanos) -> TruthRecord {
    let d = lock(shared);
    let s = d.sim.sim();
    let v = s.vehicle();
    let nan7 = [f64::NAN; 7];
    let pose7 = |p: Option<[f64; 7]>| p.unwrap_or(nan7);
    let mut joints = [0.0; 4];
    for (j, q) in joints.iter_mut().zip(s.arm_angles()) {
        *j = q;
    }
    let mut thrusters = [0.0; 8];
    let mut count = 0;
    for (t, th) in thrusters.iter_mut().zip(s.thrusters()) {
        *t = th.command;
        count += 1;
    }
    let faults = d.sim.applied_faults();
    let mut last_fault = [0u8; 32];
    if let Some((_, k)) = faults.last() {
        let name = k.to_string();
        let mut n = name.len().min(32);
        while !name.is_char_boundary(n) {
            n -= 1;
        }
        last_fault[..n].copy_from_slice(&name.as_bytes()[..n]);
    }
    TruthRecord {
        epoch,
        position: v.position,
        quaternion: v.quaternion,
        rpy: v.rpy,
        body_velocity: v.body_velocity,
        world_velocity: v.world_velocity,
        body_rates: v.body_rates,
        submerged: v.submerged,
        battery: d.sim.battery(),
        joints,
        opening: s.jaw_opening().unwrap_or(f64::NAN),
        tool: pose7(s.tool_pose().map(|p| {
            let (t, q) = (p.translation, p.rotation);
            [t.x, t.y, t.z, q.w, q.x, q.y, q.z]
        })),
        object: pose7(s.object_pose().map(|p| {
            let (t, q) = (p.translation, p.rotation);
            [t.x, t.y, t.z, q.w, q.x, q.y, q.z]
        })),
        thrusters,
        thruster_count: count,
        lights: u32::from(d.sim.lights()),
        held: u32::from(s.holds_object()),
        faults: faults.len() as u32,
        last_fault,
    }
}

impl Periodic for TruthTask {
    fn name(&self) -> &str {
        "truth"
    }
    fn period(&self) -> Nanos {
        self.period
    }
    fn step(&mut self, release: &Release) -> Step {
        let r = record(&self.shared, self.epoch);
        self.writer.publish(release.at, r);
        Step::Continue
    }
}

/// What the architectures' process did.
#[derive(Clone, Debug)]
pub struct ArchitecturesReport {
    /// Per task: steps, step time, lateness, overruns, skips.
    pub tasks: Vec<TaskStats>,
    /// What the scheduler could not get.
    pub notes: Vec<String>,
}

/// The ground truth's task for `shared`, writing on the `sim` blackboard of `domain`, stamped
/// with `clock`'s epoch (the producer must live as long as the task writes).
fn truth_task(
    domain: &Domain,
    shared: SharedSim,
    clock: &runtime::Elapsed,
) -> Result<(TruthTask, blackboard::Producer), RunError> {
    let mut producer = ProducerBuilder::new(domain.node("truth")?, SIM)
        .entry(TRUTH)
        .create()?;
    let writer = producer.writer(TRUTH)?;
    Ok((TruthTask::new(shared, writer, clock.origin()), producer))
}

/// The ground truth from the simulator's blackboard.
struct TruthView {
    reader: BoardReader<TruthRecord>,
    faults: Mutex<Vec<(Nanos, String)>>,
}

fn pose(p: [f64; 7]) -> Option<([f64; 3], [f64; 4])> {
    p[0].is_finite()
        .then_some(([p[0], p[1], p[2]], [p[3], p[4], p[5], p[6]]))
}

/// A sample from truth record `r` at `t`.
fn to_sample(t: Nanos, r: &TruthRecord, nav: Option<NavRecord>, active: Vec<String>) -> Sample {
    Sample {
        t,
        truth: sim::VehicleTruth {
            position: r.position,
            quaternion: r.quaternion,
            rpy: r.rpy,
            body_velocity: r.body_velocity,
            body_rates: r.body_rates,
            world_velocity: r.world_velocity,
            submerged: r.submerged,
        },
        nav,
        joints: r.joints.to_vec(),
        opening: r.opening.is_finite().then_some(r.opening),
        tool: pose(r.tool),
        object: pose(r.object).map(|(position, quaternion)| ObjectState {
            position,
            quaternion,
            held: r.held == 1,
        }),
        battery: r.battery,
        lights: r.lights == 1,
        thrusters: r.thrusters[..(r.thruster_count as usize).min(8)].to_vec(),
        active,
    }
}

impl TruthView {
    /// The sample of the last truth record, however old (`None` if none came).
    fn last(&self, t: Nanos, nav: Option<NavRecord>) -> Option<(Sample, Nanos)> {
        let read = self.reader.read(t);
        if read.freshness() == Freshness::NeverWritten {
            return None;
        }
        Some((
            to_sample(t, read.value(), nav, Vec::new()),
            read.header().stamp,
        ))
    }
}

impl WorldView for TruthView {
    fn sample(&self, t: Nanos, nav: Option<NavRecord>, active: Vec<String>) -> Option<Sample> {
        let r = *self.reader.read(t).fresh()?;
        Some(to_sample(t, &r, nav, active))
    }

    fn faults(&self) -> Vec<(Nanos, String)> {
        let mut known = self.faults.lock().unwrap_or_else(|e| e.into_inner());
        let r = self.reader.read(0);
        if r.freshness() != Freshness::NeverWritten {
            let v = r.value();
            let n = v.faults as usize;
            while known.len() < n {
                let name = if known.len() + 1 == n {
                    let end = v.last_fault.iter().position(|&b| b == 0).unwrap_or(32);
                    String::from_utf8_lossy(&v.last_fault[..end]).into_owned()
                } else {
                    "a fault (its name came between two truth records)".into()
                };
                known.push((r.header().stamp, name));
            }
        }
        known.clone()
    }
}

/// Runs `net` from the Mission Control System's side: the architectures run in another
/// process on the services of `domain` ([`run_part`]). Waits up to
/// `config.hello_timeout` for the simulator's first truth and the architectures' hellos; the
/// mission then runs on wall-clock time shared with them.
pub fn run_executive(
    net: &CertifiedNet,
    catalog: &Catalog,
    domain: &Domain,
    config: &RunConfig,
    observer: &mut dyn Observer,
) -> Result<Report, RunError> {
    let wall = Instant::now();
    // The simulator's epoch (its blackboard exists from then on).
    let epoch = simulator_epoch(domain, config.hello_timeout)?;
    let reader = BoardReader::open(domain.node("observer")?, SIM, TRUTH, 1_000_000_000)?;
    // On another host the vehicle's blackboard is mirrored here once its first record came.
    vehicle_board(domain, config.hello_timeout)?;
    let (nav_reader, elink) = executive_side(domain, config.silence)?;
    let view = TruthView {
        reader,
        faults: Mutex::new(Vec::new()),
    };
    let clock = std::sync::Arc::new(runtime::Elapsed::from_origin(epoch));
    let mut driver = Driver::Wall(clock);
    let (outcome, end, state, stats) = drive(
        net,
        catalog,
        &config.drive(),
        &view,
        Some(&nav_reader),
        elink,
        &mut driver,
        observer,
    )?;
    let mut notes = vec![
        "the architectures ran in another process: their tasks' statistics are in its output"
            .to_owned(),
    ];
    // A truth gone stale (the simulator's host unreachable at the end) still makes a report:
    // the final state is its last record, and the report says how old.
    let final_sample = match view.sample(end, fresh_nav(&nav_reader, end), Vec::new()) {
        Some(s) => s,
        None => {
            let (s, stamp) = view
                .last(end, fresh_nav(&nav_reader, end))
                .ok_or_else(|| RunError::NoTruth("no truth record came".into()))?;
            notes.push(format!(
                "the simulator's truth was stale at the end: the final state is its last record, from {:.2} s ({:.2} s before the end)",
                stamp as f64 * 1e-9,
                end.saturating_sub(stamp) as f64 * 1e-9
            ));
            s
        }
    };
    let world = state.world(&final_sample, config.scenario.recovery, view.faults());
    Ok(state.finish(
        report::Finish {
            outcome,
            end,
            wall: wall.elapsed(),
            player: stats,
            tasks: Vec::new(),
            notes,
            realtime: true,
        },
        world,
    ))
}

/// One part of a distributed run.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Part {
    /// The architectures' computer: the simulator, the vehicle and the arm tasks in this
    /// process (the drivers share the simulator in memory), the ground truth published.
    Architectures,
    /// The simulator: physics, sensors and faults, the readings and commands over iceoryx2
    /// (`bridge::ipc`), the ground truth on the `sim` blackboard.
    Sim,
    /// The vehicle architecture, its drivers over the wire to the simulator.
    Vehicle,
    /// The arm architecture, its drivers over the wire to the simulator.
    Arm,
}

/// Waits for the simulator's first truth record on `domain` and returns its epoch.
fn simulator_epoch(domain: &Domain, wait: Duration) -> Result<Nanos, RunError> {
    let node = domain.node("epoch")?;
    let deadline = Instant::now() + wait;
    loop {
        if let Ok(r) = BoardReader::open(node.clone(), SIM, TRUTH, 1_000_000_000) {
            let read = r.read(0);
            if read.freshness() != Freshness::NeverWritten {
                return Ok(read.value().epoch);
            }
        }
        if Instant::now() >= deadline {
            return Err(RunError::NoTruth(format!(
                "no simulator on domain `{}` within {wait:?}; is `rauvi-cli node sim` (or `node architectures`) running there?",
                domain.prefix()
            )));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits for the vehicle's blackboard on `domain` (the arm reads it).
fn vehicle_board(domain: &Domain, wait: Duration) -> Result<(), RunError> {
    let node = domain.node("probe")?;
    let deadline = Instant::now() + wait;
    loop {
        match BoardReader::open(node.clone(), "vehicle", crate::NAV, 1_000_000_000) {
            Ok(_) => return Ok(()),
            Err(e) if Instant::now() >= deadline => return Err(e.into()),
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

fn bridge_err(e: bridge::ipc::IpcError) -> RunError {
    RunError::Transport(e.to_string())
}

/// Runs one `part` of `config` in this process on the services of `domain`, on wall-clock
/// deadlines, until `stop` is set. The vehicle and the arm wait up to
/// `config.hello_timeout` for the simulator (its epoch is their time base). `up` is called
/// once the part's tasks are scheduled.
pub fn run_part(
    part: Part,
    domain: &Domain,
    config: &RunConfig,
    stop: &AtomicBool,
    up: impl FnOnce(),
) -> Result<ArchitecturesReport, RunError> {
    let mut keep: Vec<Box<dyn std::any::Any>> = Vec::new();
    let (clock, tasks): (_, Vec<Box<dyn Periodic>>) = match part {
        Part::Architectures => {
            let mut parts = crate::build(domain, config)?;
            let clock = std::sync::Arc::new(runtime::Elapsed::new());
            let (truth, producer) = truth_task(domain, parts.shared.clone(), &clock)?;
            let mut tasks = std::mem::take(&mut parts.tasks);
            tasks.push(Box::new(truth));
            keep.push(Box::new(producer));
            keep.push(Box::new(parts));
            (clock, tasks)
        }
        Part::Sim => {
            let shared = crate::simulation(config)?;
            let node = domain.node("sim")?;
            let sim =
                bridge::ipc::SimNodeTask::new(shared.clone(), node.clone()).map_err(bridge_err)?;
            let clock = std::sync::Arc::new(runtime::Elapsed::new());
            let (truth, producer) = truth_task(domain, shared, &clock)?;
            keep.push(Box::new(producer));
            (
                clock,
                vec![Box::new(sim) as Box<dyn Periodic>, Box::new(truth)],
            )
        }
        Part::Vehicle => {
            let epoch = simulator_epoch(domain, config.hello_timeout)?;
            let clock = std::sync::Arc::new(runtime::Elapsed::from_origin(epoch));
            let io = bridge::ipc::WireVehicleIo::new(domain.node("vehicle_io")?, clock.clone())
                .map_err(bridge_err)?;
            let (task, producer) = crate::vehicle_task(domain, config, io)?;
            keep.push(Box::new(producer));
            (clock, vec![Box::new(task) as Box<dyn Periodic>])
        }
        Part::Arm => {
            let epoch = simulator_epoch(domain, config.hello_timeout)?;
            vehicle_board(domain, config.hello_timeout)?;
            let clock = std::sync::Arc::new(runtime::Elapsed::from_origin(epoch));
            let io = bridge::ipc::WireArmIo::new(domain.node("arm_io")?, clock.clone())
                .map_err(bridge_err)?;
            let task = crate::arm_task(domain, config, io)?;
            (clock, vec![Box::new(task) as Box<dyn Periodic>])
        }
    };
    let scheduled = Scheduled::start(clock, tasks)?;
    up();
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let (tasks, notes) = scheduled.stop()?;
    drop(keep);
    Ok(ArchitecturesReport { tasks, notes })
}
