//! The simulated drivers over iceoryx2, for a simulator in its own process: the simulator
//! publishes every sensor reading on `rauvi/sim/readings`, the camera's frames on
//! `rauvi/sim/images` (zero-copy: a slice of grey levels in shared memory with an
//! [`ImageHeader`]) and takes the actuator commands from `rauvi/sim/commands`; the vehicle's
//! and the arm's drivers subscribe to the readings (the vehicle's to the frames too) and
//! publish the commands — what the drivers of a real vehicle would do over its bus.

use std::sync::Arc;

use blackboard::Ipc;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubService;
use sim::{Reading, Simulation};
use vehicle::Measurement;

use crate::{SharedSim, arm_reading, lock, measurement};

/// Why the transport failed.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2: {what}: {source}")]
pub struct IpcError {
    what: &'static str,
    #[source]
    source: blackboard::IoxError,
}

fn err<E: std::error::Error + Send + Sync + 'static>(what: &'static str) -> impl Fn(E) -> IpcError {
    move |e| IpcError {
        what,
        source: blackboard::IoxError::new(e),
    }
}

/// A reading on the wire.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct ReadingMsg {
    /// 1 DVL, 2 depth, 3 AHRS, 4 USBL, 5 altimeter, 7 arm, 8 safety, 9 GPS (6 was the
    /// camera's detections from ground truth; frames have their own service).
    pub kind: u32,
    /// Flags: bit 0 DVL valid / altitude present / detection present / leak; bits 1–2 the
    /// jaws' contacts.
    pub flags: u32,
    /// When it is true (ns).
    pub stamp: u64,
    /// When a USBL fix becomes available (ns).
    pub arrival: u64,
    /// The values, by kind.
    pub values: [f64; 13],
}

impl From<&Reading> for ReadingMsg {
    fn from(r: &Reading) -> Self {
        let mut m = Self::default();
        let mut put = |vals: &[f64]| m.values[..vals.len()].copy_from_slice(vals);
        let (kind, flags, stamp, arrival) = match *r {
            Reading::Dvl {
                stamp,
                velocity,
                valid,
            } => {
                put(&velocity);
                (1, u32::from(valid), stamp, 0)
            }
            Reading::Depth { stamp, depth } => {
                put(&[depth]);
                (2, 0, stamp, 0)
            }
            Reading::Ahrs { stamp, rpy, rates } => {
                put(&[rpy[0], rpy[1], rpy[2], rates[0], rates[1], rates[2]]);
                (3, 0, stamp, 0)
            }
            Reading::Usbl {
                stamp,
                arrival,
                position,
            } => {
                put(&position);
                (4, 0, stamp, arrival)
            }
            Reading::Altimeter { stamp, altitude } => {
                put(&[altitude.unwrap_or(0.0)]);
                (5, u32::from(altitude.is_some()), stamp, 0)
            }
            Reading::Arm {
                stamp,
                joints,
                opening,
                contact,
                force,
                torque,
            } => {
                put(&[
                    joints[0], joints[1], joints[2], joints[3], opening, force[0], force[1],
                    force[2], torque[0], torque[1], torque[2],
                ]);
                let c = u32::from(contact[0]) << 1 | u32::from(contact[1]) << 2;
                (7, c, stamp, 0)
            }
            Reading::Safety {
                stamp,
                battery,
                leak,
                temperature,
            } => {
                put(&[battery, temperature]);
                (8, u32::from(leak), stamp, 0)
            }
            Reading::Gps { stamp, position } => {
                put(&position);
                (9, 0, stamp, 0)
            }
        };
        m.kind = kind;
        m.flags = flags;
        m.stamp = stamp;
        m.arrival = arrival;
        m
    }
}

impl ReadingMsg {
    /// The reading it carries (`None` for an unknown kind).
    pub fn reading(&self) -> Option<Reading> {
        let v = &self.values;
        let bit = |b: u32| self.flags & (1 << b) != 0;
        let stamp = self.stamp;
        Some(match self.kind {
            1 => Reading::Dvl {
                stamp,
                velocity: [v[0], v[1], v[2]],
                valid: bit(0),
            },
            2 => Reading::Depth { stamp, depth: v[0] },
            3 => Reading::Ahrs {
                stamp,
                rpy: [v[0], v[1], v[2]],
                rates: [v[3], v[4], v[5]],
            },
            4 => Reading::Usbl {
                stamp,
                arrival: self.arrival,
                position: [v[0], v[1], v[2]],
            },
            5 => Reading::Altimeter {
                stamp,
                altitude: bit(0).then_some(v[0]),
            },
            7 => Reading::Arm {
                stamp,
                joints: [v[0], v[1], v[2], v[3]],
                opening: v[4],
                contact: [bit(1), bit(2)],
                force: [v[5], v[6], v[7]],
                torque: [v[8], v[9], v[10]],
            },
            8 => Reading::Safety {
                stamp,
                battery: v[0],
                leak: bit(0),
                temperature: v[1],
            },
            9 => Reading::Gps {
                stamp,
                position: [v[0], v[1]],
            },
            _ => return None,
        })
    }
}

/// An actuator command on the wire.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct CommandMsg {
    /// 1 thrusters, 2 arm joint velocities, 3 jaw velocity, 4 lights, 5 camera recording.
    pub kind: u32,
    /// How many values.
    pub count: u32,
    /// The values.
    pub values: [f64; 8],
}

impl CommandMsg {
    fn new(kind: u32, vals: &[f64]) -> Self {
        let mut values = [0.0; 8];
        let n = vals.len().min(8);
        values[..n].copy_from_slice(&vals[..n]);
        Self {
            kind,
            count: n as u32,
            values,
        }
    }
}

/// A camera frame's header on the wire; the payload is its `width × height` grey levels.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct ImageHeader {
    /// When it was exposed (ns).
    pub stamp: u64,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
}

/// The simulator's services (public for a gateway that carries them to another host, which
/// must open them exactly as the drivers do).
pub struct SimServices {
    /// `rauvi/sim/readings`.
    pub readings: PubSubService<Ipc, ReadingMsg, ()>,
    /// `rauvi/sim/images`.
    pub images: PubSubService<Ipc, [u8], ImageHeader>,
    /// `rauvi/sim/commands`.
    pub commands: PubSubService<Ipc, CommandMsg, ()>,
}

/// Frames a subscriber holds before the oldest is dropped (the vision reads the latest).
const IMAGE_BUFFER: usize = 4;

/// Opens (or creates) the simulator's services of `node`'s domain.
pub fn sim_services(node: &Node<Ipc>) -> Result<SimServices, IpcError> {
    let name = |n: &str| ServiceName::new(n).map_err(err("service name"));
    Ok(SimServices {
        readings: node
            .service_builder(&name("rauvi/sim/readings")?)
            .publish_subscribe::<ReadingMsg>()
            .subscriber_max_buffer_size(512)
            .history_size(0)
            .max_subscribers(8)
            .max_publishers(2)
            .open_or_create()
            .map_err(err("opening rauvi/sim/readings"))?,
        images: node
            .service_builder(&name("rauvi/sim/images")?)
            .publish_subscribe::<[u8]>()
            .user_header::<ImageHeader>()
            .subscriber_max_buffer_size(IMAGE_BUFFER)
            .history_size(0)
            .max_subscribers(8)
            .max_publishers(2)
            .open_or_create()
            .map_err(err("opening rauvi/sim/images"))?,
        commands: node
            .service_builder(&name("rauvi/sim/commands")?)
            .publish_subscribe::<CommandMsg>()
            .subscriber_max_buffer_size(64)
            .history_size(0)
            .max_subscribers(2)
            .max_publishers(8)
            .open_or_create()
            .map_err(err("opening rauvi/sim/commands"))?,
    })
}

/// The simulator in its own process: one physics step per release, the commands that
/// arrived applied first, every reading published after.
pub struct SimNodeTask {
    sim: SharedSim,
    period: u64,
    readings: Publisher<Ipc, ReadingMsg, ()>,
    images: Publisher<Ipc, [u8], ImageHeader>,
    commands: Subscriber<Ipc, CommandMsg, ()>,
    steps: u64,
    /// Transport errors (the simulator goes on).
    pub errors: u64,
    _services: SimServices,
    _node: Arc<Node<Ipc>>,
}

impl SimNodeTask {
    /// The task for `sim` (its readings tapped here) on `node`.
    pub fn new(sim: SharedSim, node: Arc<Node<Ipc>>) -> Result<Self, IpcError> {
        let s = sim_services(&node)?;
        let period = {
            let mut d = lock(&sim);
            d.tap();
            d.period_ns()
        };
        Ok(Self {
            readings: s
                .readings
                .publisher_builder()
                .create()
                .map_err(err("a readings publisher"))?,
            images: s
                .images
                .publisher_builder()
                // 640 × 480 to begin with; a larger camera's frames grow the segment.
                .initial_max_slice_len(640 * 480)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(err("an images publisher"))?,
            commands: s
                .commands
                .subscriber_builder()
                .create()
                .map_err(err("a commands subscriber"))?,
            sim,
            period,
            steps: 0,
            errors: 0,
            _services: s,
            _node: node,
        })
    }
}

impl SimNodeTask {
    fn send_image(&self, f: &sim::Frame) -> Result<(), ()> {
        let mut sample = self
            .images
            .loan_slice_uninit(f.pixels.len())
            .map_err(|_| ())?;
        *sample.user_header_mut() = ImageHeader {
            stamp: f.stamp,
            width: f.width,
            height: f.height,
        };
        sample.write_from_slice(&f.pixels).send().map_err(|_| ())?;
        Ok(())
    }
}

fn apply(sim: &mut Simulation, c: &CommandMsg) {
    let v = &c.values[..(c.count as usize).min(8)];
    // Commands of the wrong size are the sender's bug: the simulator ignores them.
    let _ = match c.kind {
        1 => sim.sim_mut().set_thrusters(v).map(|_| ()),
        2 => sim.sim_mut().set_arm_velocities(v).map(|_| ()),
        3 => sim
            .sim_mut()
            .set_jaw_velocity(v.first().copied().unwrap_or(0.0))
            .map(|_| ()),
        4 => {
            sim.set_lights(v.first().is_some_and(|x| *x > 0.5));
            Ok(())
        }
        5 => {
            sim.set_recording(v.first().is_some_and(|x| *x > 0.5));
            Ok(())
        }
        _ => Ok(()),
    };
}

impl runtime::Periodic for SimNodeTask {
    fn name(&self) -> &str {
        "sim"
    }
    fn period(&self) -> u64 {
        self.period
    }
    fn step(&mut self, release: &runtime::Release) -> runtime::Step {
        let mut d = lock(&self.sim);
        loop {
            match self.commands.receive() {
                Ok(Some(c)) => apply(&mut d.sim, &c),
                Ok(None) => break,
                Err(_) => {
                    self.errors += 1;
                    break;
                }
            }
        }
        d.catch_up(release.at);
        // The drivers in this process get nothing: everything goes on the wire.
        d.clear_inboxes();
        for r in d.take_tapped() {
            if self.readings.send_copy(ReadingMsg::from(&r)).is_err() {
                self.errors += 1;
            }
        }
        let frames = d.take_frames();
        drop(d);
        for f in frames {
            if self.send_image(&f).is_err() {
                self.errors += 1;
            }
        }
        self.steps += 1;
        if self.steps.is_multiple_of(100) {
            let _ = self.readings.update_connections();
        }
        runtime::Step::Continue
    }
}

/// A driver's end of the wire: readings (and frames, for the vehicle's) in, commands out.
struct Wire {
    readings: Subscriber<Ipc, ReadingMsg, ()>,
    images: Option<Subscriber<Ipc, [u8], ImageHeader>>,
    commands: Publisher<Ipc, CommandMsg, ()>,
    clock: Arc<dyn runtime::Clock>,
    _services: SimServices,
    _node: Arc<Node<Ipc>>,
}

impl Wire {
    fn new(
        node: Arc<Node<Ipc>>,
        clock: Arc<dyn runtime::Clock>,
        images: bool,
    ) -> Result<Self, IpcError> {
        let s = sim_services(&node)?;
        Ok(Self {
            readings: s
                .readings
                .subscriber_builder()
                .create()
                .map_err(err("a readings subscriber"))?,
            images: if images {
                Some(
                    s.images
                        .subscriber_builder()
                        .create()
                        .map_err(err("an images subscriber"))?,
                )
            } else {
                None
            },
            commands: s
                .commands
                .publisher_builder()
                .create()
                .map_err(err("a commands publisher"))?,
            clock,
            _services: s,
            _node: node,
        })
    }

    fn drain(&self, mut each: impl FnMut(&Reading)) {
        while let Ok(Some(m)) = self.readings.receive() {
            if let Some(r) = m.reading() {
                each(&r);
            }
        }
    }

    /// The frames that arrived, in order (a frame whose size disagrees with its header is
    /// dropped: the sender's bug).
    fn images(&self, out: &mut Vec<vehicle::Image>) {
        let Some(sub) = &self.images else { return };
        while let Ok(Some(sample)) = sub.receive() {
            let h = *sample.user_header();
            let pixels = sample.payload();
            if pixels.len() as u64 == u64::from(h.width) * u64::from(h.height) {
                out.push(vehicle::Image {
                    stamp: h.stamp,
                    width: h.width,
                    height: h.height,
                    pixels: pixels.to_vec(),
                });
            }
        }
    }

    fn send(&self, kind: u32, values: &[f64]) {
        // A lost command is superseded by the next cycle's.
        let _ = self.commands.send_copy(CommandMsg::new(kind, values));
    }
}

/// The vehicle's drivers over the wire to a simulator process.
pub struct WireVehicleIo(Wire);

impl WireVehicleIo {
    /// Drivers on `node`; `clock` is the run's time base (the simulator's zero).
    pub fn new(node: Arc<Node<Ipc>>, clock: Arc<dyn runtime::Clock>) -> Result<Self, IpcError> {
        Wire::new(node, clock, true).map(Self)
    }
}

impl vehicle::VehicleIo for WireVehicleIo {
    fn now(&self) -> u64 {
        self.0.clock.now()
    }
    fn measurements(&mut self, out: &mut Vec<Measurement>) {
        self.0.drain(|r| out.extend(measurement(r)));
    }
    fn set_thrusters(&mut self, commands: &[f64]) {
        self.0.send(1, commands);
    }
    fn set_lights(&mut self, on: bool) {
        self.0.send(4, &[if on { 1.0 } else { 0.0 }]);
    }
    fn set_camera(&mut self, on: bool) {
        self.0.send(5, &[if on { 1.0 } else { 0.0 }]);
    }
    fn images(&mut self, out: &mut Vec<vehicle::Image>) {
        self.0.images(out);
    }
}

/// The arm's drivers over the wire to a simulator process.
pub struct WireArmIo(Wire);

impl WireArmIo {
    /// Drivers on `node`; `clock` is the run's time base.
    pub fn new(node: Arc<Node<Ipc>>, clock: Arc<dyn runtime::Clock>) -> Result<Self, IpcError> {
        Wire::new(node, clock, false).map(Self)
    }
}

impl arm::ArmIo for WireArmIo {
    fn readings(&mut self, out: &mut Vec<arm::ArmReading>) {
        self.0.drain(|r| out.extend(arm_reading(r)));
    }
    fn set_joint_velocities(&mut self, v: &[f64]) {
        self.0.send(2, v);
    }
    fn set_jaw_velocity(&mut self, v: f64) {
        self.0.send(3, &[v]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_reading_survives_the_wire() {
        let readings = [
            Reading::Dvl {
                stamp: 1,
                velocity: [0.1, -0.2, 0.3],
                valid: true,
            },
            Reading::Depth {
                stamp: 2,
                depth: 10.5,
            },
            Reading::Ahrs {
                stamp: 3,
                rpy: [0.01, -0.02, 1.5],
                rates: [0.1, 0.2, 0.3],
            },
            Reading::Usbl {
                stamp: 4,
                arrival: 5,
                position: [1.0, 2.0, 3.0],
            },
            Reading::Gps {
                stamp: 5,
                position: [-3.5, 7.25],
            },
            Reading::Altimeter {
                stamp: 6,
                altitude: None,
            },
            Reading::Altimeter {
                stamp: 7,
                altitude: Some(1.25),
            },
            Reading::Arm {
                stamp: 10,
                joints: [0.1, 0.2, 0.3, 0.4],
                opening: 0.2,
                contact: [true, false],
                force: [1.0, 2.0, 3.0],
                torque: [0.1, 0.2, 0.3],
            },
            Reading::Safety {
                stamp: 11,
                battery: 0.9,
                leak: true,
                temperature: 14.0,
            },
        ];
        for r in &readings {
            assert_eq!(ReadingMsg::from(r).reading().as_ref(), Some(r));
        }
        let bad = ReadingMsg {
            kind: 99,
            ..ReadingMsg::default()
        };
        assert_eq!(bad.reading(), None);
    }
}
