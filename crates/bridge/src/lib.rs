//! The simulated drivers: what a vehicle's and an arm's hardware drivers would do, done over
//! the simulator. The architectures see only these interfaces (`vehicle::VehicleIo`,
//! `arm::ArmIo`), never the simulator's ground truth.

#![deny(unsafe_code)]

pub mod ipc;

use sim::{Reading, Simulation, VehicleParams};
use vehicle::{Allocator, Measurement, ThrusterModel};

/// A reading as the vehicle driver's measurement (`None` for what the vehicle does not read:
/// the arm's sensors, a DVL without bottom lock).
pub fn measurement(r: &Reading) -> Option<Measurement> {
    Some(match *r {
        Reading::Dvl {
            stamp,
            velocity,
            valid: true,
        } => Measurement::Dvl { stamp, velocity },
        Reading::Depth { stamp, depth } => Measurement::Depth { stamp, depth },
        Reading::Ahrs { stamp, rpy, rates } => Measurement::Ahrs { stamp, rpy, rates },
        Reading::Usbl {
            stamp, position, ..
        } => Measurement::Usbl { stamp, position },
        Reading::Gps { stamp, position } => Measurement::Gps { stamp, position },
        Reading::Altimeter { stamp, altitude } => Measurement::Altitude { stamp, altitude },
        Reading::Safety {
            stamp,
            battery,
            leak,
            temperature,
        } => Measurement::Safety {
            stamp,
            battery,
            leak,
            temperature,
        },
        _ => return None,
    })
}

/// A reading as the arm driver's (`None` for the vehicle's sensors).
pub fn arm_reading(r: &Reading) -> Option<arm::ArmReading> {
    match *r {
        Reading::Arm {
            stamp,
            joints,
            opening,
            contact,
            force,
            ..
        } => Some(arm::ArmReading {
            stamp,
            joints,
            opening,
            contact,
            force,
        }),
        _ => None,
    }
}

/// The allocator for the simulated vehicle's thrusters.
pub fn allocator(p: &VehicleParams) -> Allocator {
    Allocator::new(
        p.thrusters
            .iter()
            .map(|t| ThrusterModel {
                position: t.position,
                direction: t.direction,
                max_thrust: t.max_thrust(),
            })
            .collect(),
    )
}

/// The vehicle architecture's model of the simulated camera: its mount, image size, field
/// of view and distortion, from the same description the simulator renders with.
pub fn camera_model(c: &sim::CameraParams) -> vehicle::CameraModel {
    vehicle::CameraModel {
        position: c.position,
        resolution: c.resolution,
        hfov: c.hfov,
        distortion: c.distortion,
    }
}

/// A rendered frame as the camera driver's image.
pub fn image(f: &sim::Frame) -> vehicle::Image {
    vehicle::Image {
        stamp: f.stamp,
        width: f.width,
        height: f.height,
        pixels: f.pixels.clone(),
    }
}

/// The arm architecture's kinematic model of the simulated arm: its DH table and mount, from
/// the same description the simulator builds the arm from. `None` when the mount is rotated
/// (the model's base frame is the body frame, translated).
pub fn arm_model(p: &sim::ArmParams) -> Option<arm::ArmModel> {
    if p.mount_rpy.iter().any(|a| a.abs() > 1e-12) {
        return None;
    }
    Some(arm::ArmModel {
        mount: p.mount_position,
        joints: p
            .joints
            .iter()
            .map(|j| arm::Dh {
                a: j.a,
                alpha: j.alpha,
                d: j.d,
                theta_offset: j.theta_offset,
                limits: j.limits,
            })
            .collect(),
    })
}

/// The most physics steps one release runs to catch up with the wall clock (50 ms at
/// 500 Hz); beyond it simulated time falls behind.
pub const MAX_CATCH_UP: usize = 25;

/// The simulation with both drivers: step the physics, then let each architecture read its
/// sensors and command its actuators.
pub struct SimDrivers {
    /// The simulation.
    pub sim: Simulation,
    vehicle_inbox: Vec<Measurement>,
    vehicle_images: Vec<vehicle::Image>,
    arm_inbox: Vec<arm::ArmReading>,
    /// Every reading, kept for an observer (a log) when tapped.
    tapped: Option<Vec<Reading>>,
    /// The camera's images, kept when tapped.
    frames: Vec<sim::Frame>,
}

impl SimDrivers {
    /// The simulator's physics step in nanoseconds: the period of the task that steps it.
    pub fn period_ns(&self) -> u64 {
        (self.sim.sim().dt() * 1e9).round() as u64
    }
    /// Drivers over `sim`.
    pub fn new(sim: Simulation) -> Self {
        Self {
            sim,
            vehicle_inbox: Vec::new(),
            vehicle_images: Vec::new(),
            arm_inbox: Vec::new(),
            tapped: None,
            frames: Vec::new(),
        }
    }

    /// The camera's images since the last call (none unless tapped).
    pub fn take_frames(&mut self) -> Vec<sim::Frame> {
        std::mem::take(&mut self.frames)
    }

    /// From now on, keeps a copy of every reading for [`SimDrivers::take_tapped`].
    pub fn tap(&mut self) {
        self.tapped.get_or_insert_with(Vec::new);
    }

    /// Steps the physics until simulated time is past `at` (at least one step, at most
    /// [`MAX_CATCH_UP`]): in lockstep one step per release; on wall-clock deadlines, after
    /// an overrun skipped releases, the steps they missed, so that simulated time stays the
    /// run's time (the sensors' stamps and the architectures' clocks agree). Returns the
    /// steps run.
    pub fn catch_up(&mut self, at: u64) -> usize {
        let mut n = 0;
        while n == 0 || (self.sim.time_ns() <= at && n < MAX_CATCH_UP) {
            self.physics(1);
            n += 1;
        }
        n
    }

    /// Drops what the drivers of this process would have received (a simulator whose
    /// drivers are in other processes).
    pub fn clear_inboxes(&mut self) {
        self.vehicle_inbox.clear();
        self.vehicle_images.clear();
        self.arm_inbox.clear();
    }

    /// The readings kept since the last call (none unless tapped).
    pub fn take_tapped(&mut self) -> Vec<Reading> {
        self.tapped.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// Runs `steps` physics steps, collecting what each driver would receive.
    pub fn physics(&mut self, steps: usize) {
        for _ in 0..steps {
            let readings = self.sim.step();
            self.vehicle_inbox
                .extend(readings.iter().filter_map(measurement));
            self.arm_inbox
                .extend(readings.iter().filter_map(arm_reading));
            if let Some(t) = &mut self.tapped {
                t.extend_from_slice(readings);
            }
            for f in self.sim.take_frames() {
                if self.tapped.is_some() {
                    self.vehicle_images.push(image(&f));
                    self.frames.push(f);
                } else {
                    self.vehicle_images.push(vehicle::Image {
                        stamp: f.stamp,
                        width: f.width,
                        height: f.height,
                        pixels: f.pixels,
                    });
                }
            }
        }
    }

    /// The vehicle's driver.
    pub fn vehicle(&mut self) -> VehicleDriver<'_> {
        VehicleDriver(self)
    }

    /// The arm's driver.
    pub fn arm(&mut self) -> ArmDriver<'_> {
        ArmDriver(self)
    }
}

/// The vehicle's view of the simulation.
pub struct VehicleDriver<'a>(&'a mut SimDrivers);

impl vehicle::VehicleIo for VehicleDriver<'_> {
    fn now(&self) -> u64 {
        self.0.sim.time_ns()
    }
    fn measurements(&mut self, out: &mut Vec<Measurement>) {
        out.append(&mut self.0.vehicle_inbox);
    }
    fn set_thrusters(&mut self, commands: &[f64]) {
        // The architecture builds its allocator from the same thruster list.
        let _ = self.0.sim.sim_mut().set_thrusters(commands);
    }
    fn set_lights(&mut self, on: bool) {
        self.0.sim.set_lights(on);
    }
    fn set_camera(&mut self, on: bool) {
        self.0.sim.set_recording(on);
    }
    fn images(&mut self, out: &mut Vec<vehicle::Image>) {
        out.append(&mut self.0.vehicle_images);
    }
}

/// The arm's view of the simulation.
pub struct ArmDriver<'a>(&'a mut SimDrivers);

impl arm::ArmIo for ArmDriver<'_> {
    fn readings(&mut self, out: &mut Vec<arm::ArmReading>) {
        out.append(&mut self.0.arm_inbox);
    }
    fn set_joint_velocities(&mut self, v: &[f64]) {
        let _ = self.0.sim.sim_mut().set_arm_velocities(v);
    }
    fn set_jaw_velocity(&mut self, v: f64) {
        let _ = self.0.sim.sim_mut().set_jaw_velocity(v);
    }
}

/// The simulation shared by the tasks of one lockstep run (the simulator's task steps it;
/// the architectures' drivers read and command it).
pub type SharedSim = std::sync::Arc<std::sync::Mutex<SimDrivers>>;

/// The shared simulation, locked (a panicked task leaves a consistent simulation).
pub fn lock(sim: &SharedSim) -> std::sync::MutexGuard<'_, SimDrivers> {
    // A panicking task poisons the lock; the simulation itself is still consistent.
    sim.lock().unwrap_or_else(|e| e.into_inner())
}

/// The simulator as a periodic task: one physics step per release.
pub struct SimTask {
    sim: SharedSim,
    period: u64,
}

impl SimTask {
    /// The task for `sim`, at its physics rate.
    pub fn new(sim: SharedSim) -> Self {
        let period = lock(&sim).period_ns();
        Self { sim, period }
    }
}

impl runtime::Periodic for SimTask {
    fn name(&self) -> &str {
        "sim"
    }
    fn period(&self) -> u64 {
        self.period
    }
    fn step(&mut self, release: &runtime::Release) -> runtime::Step {
        lock(&self.sim).catch_up(release.at);
        runtime::Step::Continue
    }
}

/// The vehicle's driver over a shared simulation.
pub struct SharedVehicleIo(pub SharedSim);

impl vehicle::VehicleIo for SharedVehicleIo {
    fn now(&self) -> u64 {
        lock(&self.0).sim.time_ns()
    }
    fn measurements(&mut self, out: &mut Vec<Measurement>) {
        lock(&self.0).vehicle().measurements(out);
    }
    fn set_thrusters(&mut self, commands: &[f64]) {
        lock(&self.0).vehicle().set_thrusters(commands);
    }
    fn set_lights(&mut self, on: bool) {
        lock(&self.0).vehicle().set_lights(on);
    }
    fn set_camera(&mut self, on: bool) {
        lock(&self.0).vehicle().set_camera(on);
    }
    fn images(&mut self, out: &mut Vec<vehicle::Image>) {
        lock(&self.0).vehicle().images(out);
    }
}

/// The arm's driver over a shared simulation.
pub struct SharedArmIo(pub SharedSim);

impl arm::ArmIo for SharedArmIo {
    fn readings(&mut self, out: &mut Vec<arm::ArmReading>) {
        lock(&self.0).arm().readings(out);
    }
    fn set_joint_velocities(&mut self, v: &[f64]) {
        lock(&self.0).arm().set_joint_velocities(v);
    }
    fn set_jaw_velocity(&mut self, v: f64) {
        lock(&self.0).arm().set_jaw_velocity(v);
    }
}
