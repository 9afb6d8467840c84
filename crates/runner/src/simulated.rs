//! The built-in set of architectures: the simulator, the vehicle and arm architectures as
//! periodic tasks over the simulated drivers, the executive's side of their links, the tasks
//! on wall-clock deadlines, and the simulation as the drive loop's view of the world.

use std::sync::{Arc, Mutex};

use aal::{ArchitectureLink, ExecutiveLink};
use arm::{ArmArchitecture, ArmTask};
use blackboard::{BoardReader, Domain, ProducerBuilder};
use bridge::{SharedArmIo, SharedSim, SharedVehicleIo, SimDrivers, SimTask};
use mission::Nanos;
use runtime::{Periodic, RealTime, RealTimeOptions, RealTimeReport};
use sim::Simulation;
use vehicle::{
    ControlParams, Controller, Mode, NAV, NavRecord, Navigator, NavigatorParams, PrimitiveParams,
    TARGET, VehicleArchitecture, VehicleTask,
};

use crate::{ObjectState, RunConfig, RunError, Sample, WorldView};

pub(crate) use bridge::lock;

/// The architectures' side of a run before it is scheduled: the simulation and the tasks.
pub(crate) struct Parts {
    pub(crate) shared: SharedSim,
    pub(crate) tasks: Vec<Box<dyn Periodic>>,
    /// Owns the blackboard the vehicle writes; it lives as long as the run.
    _producer: blackboard::Producer,
}

/// The executive's side: its link to the architectures (with the silence limit `silence`)
/// and its view of the navigation.
pub(crate) fn executive_side(
    domain: &Domain,
    silence: Option<std::time::Duration>,
) -> Result<(BoardReader<NavRecord>, ExecutiveLink), RunError> {
    let enode = domain.node("mcs")?;
    let nav_reader = BoardReader::open(enode.clone(), "vehicle", NAV, 300_000_000)?;
    let elink = ExecutiveLink::new(enode, &["vehicle", "arm"], silence)?;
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
        ArchitectureLink::connect(vnode.clone(), "vehicle", &VehicleTask::<Io>::primitives())?;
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
    let alink = ArchitectureLink::connect(anode.clone(), "arm", &ArmTask::<Io>::primitives())?;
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
