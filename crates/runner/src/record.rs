//! What a run tells: the samples of the world and the estimate, the mission's records, the
//! camera's images with their navigation, and the [`Observer`] that is told them.

use mission::{Nanos, TaskId};
use petri::CertifiedNet;
use petri::Net;
use vehicle::NavRecord;

use crate::RunOutcome;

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
    /// A sample, every [`crate::RunConfig::sample_period`].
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

/// An observer that may be absent (`None` ignores everything).
impl<T: Observer> Observer for Option<T> {
    fn mission(&mut self, net: &CertifiedNet, t: Nanos) {
        if let Some(o) = self {
            o.mission(net, t);
        }
    }
    fn sample(&mut self, s: &Sample) {
        if let Some(o) = self {
            o.sample(s);
        }
    }
    fn record(&mut self, r: &Record) {
        if let Some(o) = self {
            o.record(r);
        }
    }
    fn wants_readings(&self) -> bool {
        self.as_ref().is_some_and(Observer::wants_readings)
    }
    fn reading(&mut self, r: &sim::Reading) {
        if let Some(o) = self {
            o.reading(r);
        }
    }
    fn image(&mut self, i: &ImageSample) {
        if let Some(o) = self {
            o.image(i);
        }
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
