//! Scenarios (seabed, current, start, battery, faults, seed) and the simulation that runs
//! one: physics, safety models, sensors and faults together.

use serde::{Deserialize, Serialize};

use crate::Error;
use rapier3d_f64::math::Vector;

use crate::arm::ArmParams;
use crate::grasp::{JawParams, ObjectParams};
use crate::params::{VehicleParams, WaterParams};
use crate::render::{Body, Frame, Optics, Renderer};
use crate::seabed::Seabed;
use crate::sensors::{ArmTruth, Environment, Reading, SensorParams, Sensors};
use crate::world::{Sim, WorldConfig};

/// The battery and the power it feeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatteryParams {
    /// Capacity (Wh).
    pub capacity_wh: f64,
    /// State of charge at the start (0..1).
    pub initial: f64,
    /// Electronics, sensors, lights (W).
    pub hotel_w: f64,
    /// Electrical power of one thruster at full thrust (W); it scales as thrust^1.5.
    pub thruster_max_w: f64,
}

impl Default for BatteryParams {
    fn default() -> Self {
        Self {
            capacity_wh: 2200.0,
            initial: 1.0,
            hotel_w: 150.0,
            thruster_max_w: 300.0,
        }
    }
}

/// A fault, injected at `at` seconds of simulated time. (Unknown fields are refused by the
/// kind's own table: serde cannot deny them on a struct with a flattened field.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultSpec {
    /// When (s).
    pub at: f64,
    /// What.
    #[serde(flatten)]
    pub kind: FaultKind,
}

/// Kinds of faults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// Water gets into a housing (the leak detectors trip).
    Leak,
    /// The battery drains `factor` times faster than nominal from now on.
    BatteryDrain {
        /// Multiplier (> 1).
        factor: f64,
    },
    /// No USBL fixes for `duration` seconds.
    UsblOutage {
        /// Seconds.
        duration: f64,
    },
    /// The DVL loses bottom lock for `duration` seconds.
    DvlLoss {
        /// Seconds.
        duration: f64,
    },
    /// A thruster stops producing thrust.
    ThrusterFailure {
        /// Its name in the vehicle description.
        thruster: String,
    },
    /// The current changes.
    Current {
        /// New current (world, m/s).
        velocity: [f64; 3],
    },
    /// The object slips out of the jaws (once): from `at` on, as soon as it is held and
    /// lifted at least `lifted` m off the seabed (0: as soon as it is held).
    ObjectSlip {
        /// Height above its resting place (m).
        #[serde(default)]
        lifted: f64,
    },
}

impl std::fmt::Display for FaultKind {
    /// `leak`, `usbl_outage 40 s`, `object_slip (lifted 0.05 m)`: how a fault reads in a
    /// record or a log.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FaultKind::Leak => write!(f, "leak"),
            FaultKind::BatteryDrain { factor } => write!(f, "battery_drain ×{factor}"),
            FaultKind::UsblOutage { duration } => write!(f, "usbl_outage {duration} s"),
            FaultKind::DvlLoss { duration } => write!(f, "dvl_loss {duration} s"),
            FaultKind::ThrusterFailure { thruster } => write!(f, "thruster_failure {thruster}"),
            FaultKind::Current { velocity } => write!(f, "current {velocity:?} m/s"),
            FaultKind::ObjectSlip { lifted } => write!(f, "object_slip (lifted {lifted} m)"),
        }
    }
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Seed of every random stream.
    pub seed: u64,
    /// Physics rate (Hz).
    #[serde(default = "default_rate")]
    pub physics_rate: f64,
    /// Depth of the flat seabed (m).
    pub seabed_depth: f64,
    /// Water current (world, m/s).
    #[serde(default)]
    pub current: [f64; 3],
    /// Where the vehicle starts (NED, m) — usually at the surface.
    pub start: [f64; 3],
    /// Its heading at the start (rad).
    #[serde(default)]
    pub start_yaw: f64,
    /// Where the mission should bring the object back (north, east; m).
    pub recovery: [f64; 2],
    /// The battery.
    #[serde(default)]
    pub battery: BatteryParams,
    /// Sensor rates and noise.
    #[serde(default)]
    pub sensors: SensorParams,
    /// The object on the seabed, if any.
    #[serde(default)]
    pub object: Option<ObjectParams>,
    /// Fixed obstacles.
    #[serde(default)]
    pub obstacles: Vec<crate::world::Obstacle>,
    /// Faults, in any order.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// The water's optics (what the camera sees).
    #[serde(default)]
    pub optics: Optics,
}

fn default_rate() -> f64 {
    500.0
}

/// The scenario `rauvi-cli run` uses when given none.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../missions/scenarios/nominal.toml");

impl Scenario {
    /// Reads and checks a scenario (TOML).
    pub fn from_toml(text: &str) -> Result<Self, Error> {
        let s: Self = toml::from_str(text).map_err(|e| Error::Toml {
            what: "scenario",
            detail: e.to_string(),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// The area the scenario takes place in: north `[min, max]`, east `[min, max]` (m), the
    /// start, the recovery point, the object and the obstacles with `margin` m around them.
    pub fn area(&self, margin: f64) -> ([f64; 2], [f64; 2]) {
        let mut pts = vec![
            [self.start[0], self.start[1]],
            [self.recovery[0], self.recovery[1]],
        ];
        pts.extend(self.object.iter().map(|o| o.position));
        pts.extend(
            self.obstacles
                .iter()
                .map(|o| [o.position[0], o.position[1]]),
        );
        let (mut n, mut e) = (
            [f64::INFINITY, f64::NEG_INFINITY],
            [f64::INFINITY, f64::NEG_INFINITY],
        );
        for p in pts {
            n = [n[0].min(p[0]), n[1].max(p[0])];
            e = [e[0].min(p[1]), e[1].max(p[1])];
        }
        (
            [(n[0] - margin).floor(), (n[1] + margin).ceil()],
            [(e[0] - margin).floor(), (e[1] + margin).ceil()],
        )
    }

    /// The object and the obstacles as they lie at the start, seen from above.
    pub fn footprints(
        &self,
    ) -> (
        Option<crate::seabed::Footprint>,
        Vec<crate::seabed::Footprint>,
    ) {
        use crate::seabed::Footprint;
        (
            self.object.as_ref().map(|o| Footprint {
                centre: o.position,
                yaw: o.yaw,
                size: [o.size[0], o.size[1]],
            }),
            self.obstacles
                .iter()
                .map(|o| Footprint {
                    centre: [o.position[0], o.position[1]],
                    yaw: o.yaw,
                    size: [o.size[0], o.size[1]],
                })
                .collect(),
        )
    }

    /// The built-in default.
    pub fn default_scenario() -> Result<Self, Error> {
        Self::from_toml(DEFAULT_SCENARIO)
    }

    /// Checks values; names the bad field.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: String, why: &str| {
            Err(Error::Params {
                field,
                why: why.to_owned(),
            })
        };
        if !(self.seabed_depth.is_finite() && self.seabed_depth > 0.0) {
            return bad("seabed_depth".into(), "must be a positive depth");
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.current) {
            return bad("current".into(), "must be finite (m/s)");
        }
        if !finite(&self.start) {
            return bad("start".into(), "must be finite (m)");
        }
        if !self.start_yaw.is_finite() {
            return bad("start_yaw".into(), "must be finite (rad)");
        }
        if !finite(&self.recovery) {
            return bad("recovery".into(), "must be finite (m)");
        }
        if !(self.physics_rate.is_finite() && self.physics_rate > 0.0) {
            return bad("physics_rate".into(), "must be a positive rate (Hz)");
        }
        if self.start[2] >= self.seabed_depth {
            return bad("start".into(), "is at or below the seabed");
        }
        let b = &self.battery;
        if !(b.capacity_wh > 0.0
            && (0.0..=1.0).contains(&b.initial)
            && b.hotel_w >= 0.0
            && b.thruster_max_w >= 0.0)
        {
            return bad(
                "battery".into(),
                "needs capacity_wh > 0, initial in [0, 1], powers ≥ 0",
            );
        }
        for (i, f) in self.faults.iter().enumerate() {
            let field = format!("faults[{i}]");
            if !(f.at.is_finite() && f.at >= 0.0) {
                return bad(field, "needs `at` ≥ 0 (seconds)");
            }
            match &f.kind {
                FaultKind::BatteryDrain { factor } if !(factor.is_finite() && *factor >= 1.0) => {
                    return bad(field, "battery_drain needs factor ≥ 1");
                }
                FaultKind::UsblOutage { duration } | FaultKind::DvlLoss { duration }
                    if !(duration.is_finite() && *duration > 0.0) =>
                {
                    return bad(field, "needs a duration > 0 (seconds)");
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// A running scenario: the physics, the battery, leak and temperature models, the faults
/// and the sensors.
pub struct Simulation {
    sim: Sim,
    sensors: Sensors,
    scenario: Scenario,
    /// Faults not yet applied, sorted by time.
    pending: Vec<FaultSpec>,
    charge_wh: f64,
    drain: f64,
    leak: bool,
    temperature: f64,
    usbl_until: u64,
    dvl_until: u64,
    /// Faults applied so far (time, fault), for the log.
    applied: Vec<(u64, FaultKind)>,
    readings: Vec<Reading>,
    lights: bool,
    /// A slip waiting for the object to be held and lifted this high (m).
    slip_armed: Option<f64>,
    /// The seabed's appearance and the camera's renderer.
    seabed: Seabed,
    renderer: Renderer,
    /// The camera records images (from `next_frame` on, every `frame_period`).
    recording: bool,
    next_frame: u64,
    frame_period: u64,
    frame_seq: u32,
    frames: Vec<Frame>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("time_ns", &self.sim.time_ns())
            .finish_non_exhaustive()
    }
}

const WATER_TEMPERATURE: f64 = 14.0;

impl Simulation {
    /// Builds the world of `scenario` for `vehicle` (with `arm`, if any, and the default
    /// jaws on it).
    pub fn new(
        scenario: Scenario,
        vehicle: VehicleParams,
        arm: Option<ArmParams>,
    ) -> Result<Self, Error> {
        let jaws = arm.as_ref().map(|_| JawParams::default());
        Self::build(scenario, vehicle, arm, jaws)
    }

    /// Builds the world of `scenario` for the vehicle `description`: its vehicle, camera,
    /// arm and jaws, the one description the architectures' models also come from.
    pub fn of(scenario: Scenario, description: &crate::VehicleDescription) -> Result<Self, Error> {
        let jaws = description
            .arm
            .as_ref()
            .map(|_| description.jaws.clone().unwrap_or_default());
        Self::build(
            scenario,
            description.vehicle.clone(),
            description.arm.clone(),
            jaws,
        )
    }

    fn build(
        scenario: Scenario,
        vehicle: VehicleParams,
        arm: Option<ArmParams>,
        jaws: Option<JawParams>,
    ) -> Result<Self, Error> {
        scenario.validate()?;
        for (i, f) in scenario.faults.iter().enumerate() {
            if let FaultKind::ThrusterFailure { thruster } = &f.kind
                && !vehicle.thrusters.iter().any(|t| &t.name == thruster)
            {
                return Err(Error::Params {
                    field: format!("faults[{i}]"),
                    why: format!("names thruster `{thruster}`, which the vehicle does not have"),
                });
            }
        }
        let camera = vehicle.camera.clone();
        let sim = Sim::new(
            vehicle,
            WaterParams::default(),
            &WorldConfig {
                rate_hz: scenario.physics_rate,
                seabed_depth: Some(scenario.seabed_depth),
                current: scenario.current,
                position: scenario.start,
                rpy: [0.0, 0.0, scenario.start_yaw],
                jaws,
                arm,
                object: scenario.object.clone(),
                obstacles: scenario.obstacles.clone(),
                ..WorldConfig::default()
            },
        )?;
        let mut pending = scenario.faults.clone();
        pending.sort_by(|a, b| a.at.total_cmp(&b.at));
        Ok(Self {
            sensors: Sensors::new(scenario.sensors.clone(), scenario.seed),
            seabed: Seabed::new(scenario.seed),
            renderer: Renderer::new(&camera, scenario.optics.clone(), scenario.seed),
            recording: false,
            next_frame: 0,
            frame_period: (1e9 / camera.rate).round() as u64,
            frame_seq: 0,
            frames: Vec::new(),
            charge_wh: scenario.battery.capacity_wh * scenario.battery.initial,
            drain: 1.0,
            leak: false,
            temperature: WATER_TEMPERATURE + 8.0,
            usbl_until: 0,
            dvl_until: 0,
            applied: Vec::new(),
            readings: Vec::new(),
            lights: false,
            slip_armed: None,
            pending,
            scenario,
            sim,
        })
    }

    /// The physics (ground truth, commands).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The physics, to command thrusters and joints.
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Simulated time (ns).
    pub fn time_ns(&self) -> u64 {
        self.sim.time_ns()
    }

    /// State of charge (0..1).
    pub fn battery(&self) -> f64 {
        (self.charge_wh / self.scenario.battery.capacity_wh).clamp(0.0, 1.0)
    }

    /// Faults applied so far.
    pub fn applied_faults(&self) -> &[(u64, FaultKind)] {
        &self.applied
    }

    /// Switches the lights for the camera.
    pub fn set_lights(&mut self, on: bool) {
        self.lights = on;
    }

    /// Whether the lights are on.
    pub fn lights(&self) -> bool {
        self.lights
    }

    /// Starts or stops recording images (at the camera's rate, the first one at once).
    pub fn set_recording(&mut self, on: bool) {
        if on && !self.recording {
            self.next_frame = self.sim.time_ns();
        }
        self.recording = on;
    }

    /// Whether the camera records images.
    pub fn recording(&self) -> bool {
        self.recording
    }

    /// The images recorded since the last call, in order.
    pub fn take_frames(&mut self) -> Vec<Frame> {
        std::mem::take(&mut self.frames)
    }

    /// The bodies the camera can see: the object where the physics has it, the obstacles.
    pub fn bodies(&self) -> Vec<Body> {
        let mut bodies: Vec<Body> = self
            .scenario
            .obstacles
            .iter()
            .map(|o| {
                let (s, c) = (o.yaw / 2.0).sin_cos();
                Body {
                    centre: o.position,
                    quaternion: [c, 0.0, 0.0, s],
                    size: o.size,
                    object: false,
                }
            })
            .collect();
        if let (Some(p), Some(o)) = (self.sim.object_pose(), self.sim.object_params()) {
            let q = p.rotation;
            bodies.push(Body {
                centre: p.translation.to_array(),
                quaternion: [q.w, q.x, q.y, q.z],
                size: o.size,
                object: true,
            });
        }
        bodies
    }

    /// The image the camera sees now (whether or not it records), numbered `seq`.
    pub fn render(&mut self, seq: u32) -> Frame {
        let t = self.sim.vehicle();
        let pose = camera::Pose {
            position: t.position,
            rpy: t.rpy,
        };
        let bodies = self.bodies();
        self.renderer.render(
            &mut self.seabed,
            self.scenario.seabed_depth,
            &pose,
            &bodies,
            self.lights,
            seq,
            self.sim.time_ns(),
        )
    }

    /// The seabed's appearance.
    pub fn seabed_mut(&mut self) -> &mut Seabed {
        &mut self.seabed
    }

    /// The camera's renderer.
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// One physics step, then faults, safety models and sensors. Returns the readings that
    /// became available at the new time.
    pub fn step(&mut self) -> &[Reading] {
        self.sim.step();
        let now = self.sim.time_ns();
        let dt = self.sim.dt();
        while self
            .pending
            .first()
            .is_some_and(|f| (f.at * 1e9) as u64 <= now)
        {
            let f = self.pending.remove(0);
            self.apply(now, f.kind);
        }
        // Power: hotel load plus thrusters (∝ thrust^1.5).
        let b = &self.scenario.battery;
        let thrust_power: f64 = self
            .sim
            .thrusters()
            .iter()
            .map(|t| {
                let max = t.params.max_thrust();
                if max > 0.0 {
                    b.thruster_max_w * (t.thrust.abs() / max).powf(1.5)
                } else {
                    0.0
                }
            })
            .sum();
        let power = b.hotel_w + thrust_power;
        self.charge_wh = (self.charge_wh - power * self.drain * dt / 3600.0).max(0.0);
        // Internal temperature: first order towards water + 0.02 K/W, 10 min time constant.
        let target = WATER_TEMPERATURE + 0.02 * power + if self.leak { 5.0 } else { 0.0 };
        self.temperature += (target - self.temperature) * (dt / 600.0).min(1.0);
        if let Some(lifted) = self.slip_armed
            && self.sim.grips_object()
            && self.object_lift() >= lifted
        {
            self.slip_armed = None;
            self.sim.slip_object();
            self.applied.push((now, FaultKind::ObjectSlip { lifted }));
        }
        let env = Environment {
            altitude: if self.sensors.altitude_due(now) {
                let p = self.sensors.params();
                self.sim
                    .range_below(p.altimeter_range.max(p.dvl_altitude[1]) + 1.0)
            } else {
                None
            },
            usbl: now >= self.usbl_until,
            dvl: now >= self.dvl_until,
            battery: self.battery(),
            leak: self.leak,
            temperature: self.temperature,
            arm: if self.sensors.arm_due(now) {
                self.arm_truth()
            } else {
                None
            },
        };
        if self.recording && now >= self.next_frame {
            let seq = self.frame_seq;
            let frame = self.render(seq);
            self.frames.push(frame);
            self.frame_seq += 1;
            self.next_frame = now + self.frame_period;
        }
        let truth = self.sim.vehicle();
        self.readings.clear();
        self.sensors.sample(now, &truth, &env, &mut self.readings);
        &self.readings
    }

    fn arm_truth(&self) -> Option<ArmTruth> {
        let q = self.sim.arm_angles();
        let tool = self.sim.tool_pose()?;
        let (f, t) = self.sim.wrist_wrench();
        let inv = tool.rotation.inverse();
        let (f, t) = (inv * Vector::from(f), inv * Vector::from(t));
        let mut joints = [0.0; 4];
        for (j, v) in joints.iter_mut().zip(&q) {
            *j = *v;
        }
        Some(ArmTruth {
            joints,
            opening: self.sim.jaw_opening().unwrap_or(0.0),
            contact: self.sim.jaw_contacts(),
            force: f.to_array(),
            torque: t.to_array(),
        })
    }

    /// How far the object's centre is above where it rests on the seabed (m).
    fn object_lift(&self) -> f64 {
        match (self.sim.object_pose(), self.sim.object_params()) {
            (Some(p), Some(o)) => self.scenario.seabed_depth - o.size[2] / 2.0 - p.translation.z,
            _ => 0.0,
        }
    }

    fn apply(&mut self, now: u64, kind: FaultKind) {
        if let FaultKind::ObjectSlip { lifted } = kind {
            if self.sim.grips_object() && self.object_lift() >= lifted {
                self.sim.slip_object();
                self.applied.push((now, kind));
            } else {
                self.slip_armed = Some(lifted);
            }
            return;
        }
        match &kind {
            FaultKind::Leak => self.leak = true,
            FaultKind::BatteryDrain { factor } => self.drain = *factor,
            FaultKind::UsblOutage { duration } => {
                self.usbl_until = now + (duration * 1e9) as u64;
            }
            FaultKind::DvlLoss { duration } => {
                self.dvl_until = now + (duration * 1e9) as u64;
            }
            FaultKind::ThrusterFailure { thruster } => {
                let i = self
                    .sim
                    .thrusters()
                    .iter()
                    .position(|t| &t.params.name == thruster);
                if let Some(i) = i {
                    self.sim.set_thruster_failed(i, true);
                }
            }
            FaultKind::Current { velocity } => self.sim.set_current(*velocity),
            FaultKind::ObjectSlip { .. } => {}
        }
        self.applied.push((now, kind));
    }
}
