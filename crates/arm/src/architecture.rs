//! The arm architecture: the catalog's `arm` primitives run from the executive's actions.

use aal::{ActionMsg, EventMsg};
use mission::{Nanos, TaskId, TaskOutcome, Verb};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::kinematics::ArmModel;

/// What the arm's driver reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmReading {
    /// When.
    pub stamp: Nanos,
    /// Joint angles (rad).
    pub joints: [f64; 4],
    /// Opening between the fingers (m).
    pub opening: f64,
    /// Each finger touches something.
    pub contact: [bool; 2],
    /// Wrist force in the tool frame (N).
    pub force: [f64; 3],
}

/// Where the vehicle is, as its navigator says (the arm needs it to find a target given in
/// the mission frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehiclePose {
    /// NED position (m).
    pub position: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
    /// Altitude above the seabed (m).
    pub altitude: Option<f64>,
    /// The vehicle camera's latest detection on the seabed, if fresh.
    pub target: Option<Seen>,
}

/// A camera detection placed on the seabed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    /// North, east (m, mission frame).
    pub position: [f64; 2],
    /// The long axis' heading in the mission frame (rad).
    pub orientation: f64,
}

/// What an arm driver provides.
pub trait ArmIo {
    /// Readings since the last call (the newest last).
    fn readings(&mut self, out: &mut Vec<ArmReading>);
    /// Joint velocity commands (rad/s).
    fn set_joint_velocities(&mut self, v: &[f64]);
    /// Jaw opening speed (m/s, negative closes).
    fn set_jaw_velocity(&mut self, v: f64);
}

/// The fingers' mid-length beyond the tool point (m): where a grasp holds the object.
pub const FINGER_MID: f64 = 0.06;

/// The primitives this architecture provides.
pub const PRIMITIVES: &[&str] = &[
    "Manipulator",
    "ReshapeHand",
    "ReachTarget",
    "Grasp",
    "TakeObject",
    "LostTargetContact",
    "ForceAbove",
];

/// Tolerances and figures of the primitives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmPrimitiveParams {
    /// Joint position gain (1/s).
    pub joint_gain: f64,
    /// Joint speed limit (rad/s).
    pub max_speed: f64,
    /// Reached when within this (m).
    pub position_tolerance: f64,
    /// Pre-grasp height above the grasp point (m).
    pub pregrasp_height: f64,
    /// Height of the grasp point above the seabed (m): the object's half height.
    pub grasp_height: f64,
    /// Opening margin over the characterised length (fraction).
    pub opening_margin: f64,
    /// Jaw limits (m) and speed (m/s).
    pub jaw: [f64; 3],
    /// The stowed pose `TakeObject` lifts to, the object under the bow (rad).
    pub stow: [f64; 4],
    /// The folded pose `Manipulator(ON)` parks the arm in until a primitive moves it (rad;
    /// the wrist is left as it is): the tool well above the seabed while the vehicle
    /// searches at grasp altitude.
    pub park: [f64; 3],
    /// Time limit of each action (s).
    pub timeout: f64,
    /// `ReachTarget` fails when the target stays out of reach this long (s).
    pub reach_patience: f64,
    /// `ReachTarget` aims at the camera's detection instead of its (x, y) when the
    /// detection is within this distance of them (m): the object moved (it slipped), or
    /// the mission's coordinates are off (a mosaic's position, searched around by
    /// `SearchObject`: this covers the shipped mission's search radius). The jaws then
    /// turn to the heading the camera saw, not the characterisation's.
    pub refine_radius: f64,
}

impl Default for ArmPrimitiveParams {
    fn default() -> Self {
        Self {
            joint_gain: 1.5,
            max_speed: 0.25,
            position_tolerance: 0.01,
            pregrasp_height: 0.15,
            grasp_height: 0.09,
            opening_margin: 0.5,
            jaw: [0.01, 0.3, 0.05],
            stow: [0.0, 0.9, 1.6, 0.0],
            park: [0.0, 1.5, 2.0],
            timeout: 60.0,
            reach_patience: 3.0,
            refine_radius: 5.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Reshape {
        opening: f64,
        rotation: f64,
    },
    Reach {
        target: [f64; 2],
        /// The camera's refinement of `target`, once seen.
        aim: Option<Seen>,
        pregrasp: bool,
        /// Since when the target has been out of reach.
        unreachable: Option<Nanos>,
    },
    Grasp {
        firm_since: Option<Nanos>,
    },
    Take,
    ForceAbove {
        limit: f64,
        /// Readings in a row above the limit.
        above: u32,
    },
    LostContact {
        had: bool,
    },
}

#[derive(Clone, Debug)]
struct Instance {
    task: u32,
    kind: Kind,
    started: Nanos,
}

/// The arm architecture.
pub struct ArmArchitecture {
    model: ArmModel,
    params: ArmPrimitiveParams,
    active: Vec<Instance>,
    on: bool,
    last: Option<ArmReading>,
    inbox: Vec<ArmReading>,
    hold_jaws: bool,
    /// Parked: hold the park pose until a primitive moves the arm.
    parked: bool,
    /// The jaw opening from `ReshapeHand`, which `ReachTarget` restores.
    hand_opening: Option<f64>,
    /// The object's long-axis heading (mission frame) from `ReshapeHand`: the jaws keep the
    /// fingers across it while reaching.
    object_heading: Option<f64>,
}

/// Parses `length=0.19;orientation=-15.2551` (metres, degrees in the mission frame: what
/// `rauvi-cli instantiate` makes of the HMI's pixels); other keys (`p1=(n,e)`, `p2=...`) are
/// ignored.
pub fn hand_characterization(s: &str) -> Option<(f64, f64)> {
    let mut length = None;
    let mut orientation = 0.0;
    let number = |v: &str| v.trim().replace(',', ".").parse::<f64>().ok();
    for part in s.split(';') {
        let (k, v) = part.split_once('=')?;
        match k.trim() {
            "length" => length = Some(number(v)?),
            "orientation" => orientation = number(v)?.to_radians(),
            _ => {}
        }
    }
    length.filter(|l| *l > 0.0).map(|l| (l, orientation))
}

/// Body to NED rotation for roll, pitch, yaw (ZYX: `Rz(ψ)·Ry(θ)·Rx(φ)`).
fn rotation(rpy: [f64; 3]) -> Matrix3<f64> {
    nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

impl ArmArchitecture {
    /// The architecture for `model`; it starts off (`Manipulator(ON)` switches it on).
    pub fn new(model: ArmModel, params: ArmPrimitiveParams) -> Self {
        Self {
            model,
            params,
            active: Vec::new(),
            on: false,
            last: None,
            inbox: Vec::new(),
            hold_jaws: false,
            parked: false,
            hand_opening: None,
            object_heading: None,
        }
    }

    /// Tasks running now.
    pub fn active_tasks(&self) -> Vec<u32> {
        self.active.iter().map(|i| i.task).collect()
    }

    /// Applies an action; returns the events it causes at once.
    pub fn handle(&mut self, now: Nanos, a: &ActionMsg, io: &mut dyn ArmIo) -> Vec<EventMsg> {
        let fail = |why: &str| {
            vec![EventMsg::outcome(
                TaskId(a.task),
                TaskOutcome::Fail,
                why,
                now,
            )]
        };
        let name = a.primitive.as_str();
        match a.kind() {
            Ok(Verb::Disable) => {
                self.active.retain(|i| i.task != a.task);
                Vec::new()
            }
            Ok(Verb::Execute) => {
                if name != "Manipulator" {
                    return fail(&format!("the arm has no command {name}"));
                }
                {
                    match a.text_arg(0).as_deref() {
                        // On (again): the arm folds to its park pose until a primitive
                        // moves it (the vehicle may move, the tool must be clear of the
                        // seabed).
                        Some("ON") => {
                            self.parked = true;
                            self.on = true;
                        }
                        Some("OFF") => {
                            self.on = false;
                            io.set_joint_velocities(&[0.0; 4]);
                            io.set_jaw_velocity(0.0);
                        }
                        other => {
                            return fail(&format!(
                                "Manipulator takes ON or OFF, not {}",
                                other.unwrap_or("nothing")
                            ));
                        }
                    }
                }
                Vec::new()
            }
            Ok(Verb::Enable) => {
                if !self.on && name != "LostTargetContact" && name != "ForceAbove" {
                    return fail("the manipulator is off");
                }
                let p = &self.params;
                let kind = match name {
                    "ReshapeHand" => match a.text_arg(0).as_deref().and_then(hand_characterization)
                    {
                        Some((length, orientation)) => {
                            let opening = length * (1.0 + p.opening_margin);
                            if opening > p.jaw[1] {
                                return fail(&format!(
                                    "object too large: needs {opening:.2} m, the jaws open {:.2} m",
                                    p.jaw[1]
                                ));
                            }
                            Kind::Reshape {
                                opening: opening.max(p.jaw[0]),
                                rotation: orientation,
                            }
                        }
                        None => {
                            return fail("bad arguments: ReshapeHand(\"length=…;orientation=…\")");
                        }
                    },
                    "ReachTarget" => match (a.number_arg(0), a.number_arg(1)) {
                        (Some(x), Some(y)) => Kind::Reach {
                            target: [x, y],
                            aim: None,
                            pregrasp: true,
                            unreachable: None,
                        },
                        _ => return fail("bad arguments: ReachTarget(x, y)"),
                    },
                    "Grasp" => Kind::Grasp { firm_since: None },
                    "TakeObject" => Kind::Take,
                    "ForceAbove" => match a.number_arg(0) {
                        Some(limit) if limit >= 0.0 => Kind::ForceAbove { limit, above: 0 },
                        _ => return fail("bad arguments: ForceAbove(limit in N, ≥ 0)"),
                    },
                    "LostTargetContact" => Kind::LostContact {
                        had: self.last.is_some_and(|r| r.contact == [true, true]),
                    },
                    other => return fail(&format!("primitive {other} is not provided by the arm")),
                };
                self.active.retain(|i| i.task != a.task);
                self.active.push(Instance {
                    task: a.task,
                    kind,
                    started: now,
                });
                Vec::new()
            }
            // A code this architecture does not speak (a newer or broken executive): reported
            // as a failure of the task with the reason, never ignored.
            Err(code) => fail(&format!(
                "unknown verb code {code} for {name}: the arm architecture speaks enable, disable and execute"
            )),
        }
    }

    /// One control step: readings in, joint and jaw commands out, events of primitives that
    /// ended. `vehicle` is the navigator's latest estimate.
    pub fn step(
        &mut self,
        now: Nanos,
        io: &mut dyn ArmIo,
        vehicle: Option<&VehiclePose>,
    ) -> Vec<EventMsg> {
        io.readings(&mut self.inbox);
        if let Some(r) = self.inbox.drain(..).next_back() {
            self.last = Some(r);
        }
        let Some(r) = self.last else {
            return Vec::new();
        };
        let p = self.params.clone();
        let q = r.joints;
        let mut joint_target: Option<[f64; 4]> = None;
        let mut jaw_speed: Option<f64> = None;
        let mut events = Vec::new();
        let mut ended = Vec::new();
        let timed_out =
            |inst: &Instance| now.saturating_sub(inst.started) > (p.timeout * 1e9) as u64;
        for inst in &mut self.active {
            let outcome: Option<(TaskOutcome, String)> = match &mut inst.kind {
                Kind::Reshape { opening, rotation } => {
                    let yaw = vehicle.map_or(0.0, |v| v.rpy[2]);
                    let mut t = q;
                    t[3] = self.model.wrist_for_heading(&q, across(*rotation, yaw));
                    joint_target = Some(t);
                    self.object_heading = Some(*rotation);
                    self.hand_opening = Some(*opening);
                    let e = *opening - r.opening;
                    jaw_speed = Some((2.0 * e).clamp(-p.jaw[2], p.jaw[2]));
                    if e.abs() < 0.005 && (q[3] - t[3]).abs() < 0.02 {
                        Some((TaskOutcome::Ok, String::new()))
                    } else if timed_out(inst) {
                        Some((TaskOutcome::Fail, "timeout".into()))
                    } else {
                        None
                    }
                }
                Kind::Reach {
                    target,
                    aim,
                    pregrasp,
                    unreachable,
                } => {
                    // The jaws open to the hand's shape again (after a lost grasp they are
                    // closed).
                    if let Some(o) = self.hand_opening {
                        jaw_speed = Some((2.0 * (o - r.opening)).clamp(-p.jaw[2], p.jaw[2]));
                    }
                    match vehicle.and_then(|v| v.altitude.map(|a| (v, a))) {
                        None => Some((
                            TaskOutcome::Fail,
                            "no navigation or altitude for the target".into(),
                        )),
                        Some((v, altitude)) => {
                            // The target in the body frame, from the navigation (recomputed every
                            // step: this compensates the vehicle's station-keeping motion).
                            let seabed = v.position[2] + altitude;
                            let height =
                                p.grasp_height + if *pregrasp { p.pregrasp_height } else { 0.0 };
                            // The camera's detection, when it is near the given target.
                            if let Some(seen) = v.target {
                                let d = (seen.position[0] - target[0])
                                    .hypot(seen.position[1] - target[1]);
                                if d < p.refine_radius {
                                    *aim = Some(seen);
                                }
                            }
                            let [ax, ay] = aim.map_or(*target, |s| s.position);
                            let heading = aim.map(|s| s.orientation).or(self.object_heading);
                            let world = Vector3::new(ax, ay, seabed - height);
                            let r_wb = rotation(v.rpy);
                            let body = r_wb.transpose() * (world - Vector3::from(v.position));
                            // The fingers' mid-length is the grasp point: aim the tool 6 cm above.
                            let tool = body - Vector3::new(0.0, 0.0, 0.06);
                            match self.model.inverse(tool, &q) {
                                // Out of reach: the arm holds still; the vehicle may bring
                                // the target back (it moves under the arm while holding
                                // station), else the primitive fails with the reason.
                                Err(e) => {
                                    let since = *unreachable.get_or_insert(now);
                                    (now.saturating_sub(since) >= (p.reach_patience * 1e9) as u64)
                                        .then(|| (TaskOutcome::Fail, e.to_string()))
                                }
                                Ok(sol) => {
                                    *unreachable = None;
                                    let pose = [sol[0], sol[1], sol[2], q[3]];
                                    let jaw = heading.map_or(q[3], |h| {
                                        self.model.wrist_for_heading(&pose, across(h, v.rpy[2]))
                                    });
                                    joint_target = Some([sol[0], sol[1], sol[2], jaw]);
                                    let (now_p, _) = self.model.forward(&q);
                                    if (now_p - tool).norm() < p.position_tolerance {
                                        if *pregrasp {
                                            *pregrasp = false;
                                            None
                                        } else {
                                            Some((TaskOutcome::Ok, String::new()))
                                        }
                                    } else if timed_out(inst) {
                                        Some((TaskOutcome::Fail, "timeout".into()))
                                    } else {
                                        None
                                    }
                                }
                            }
                        }
                    }
                }
                Kind::Grasp { firm_since } => {
                    jaw_speed = Some(-p.jaw[2]);
                    if r.contact == [true, true] {
                        let since = *firm_since.get_or_insert(now);
                        (now - since > 500_000_000).then(|| (TaskOutcome::Ok, String::new()))
                    } else {
                        *firm_since = None;
                        if r.opening <= p.jaw[0] + 0.005 {
                            Some((TaskOutcome::Fail, "nothing between the jaws".into()))
                        } else if timed_out(inst) {
                            Some((TaskOutcome::Fail, "timeout".into()))
                        } else {
                            None
                        }
                    }
                }
                Kind::Take => {
                    jaw_speed = Some(-p.jaw[2]);
                    let mut t = p.stow;
                    t[3] = q[3];
                    joint_target = Some(t);
                    let reached = q.iter().zip(&t).take(3).all(|(a, b)| (a - b).abs() < 0.03);
                    if r.contact != [true, true] {
                        Some((TaskOutcome::Fail, "object lost".into()))
                    } else if reached {
                        Some((TaskOutcome::Ok, String::new()))
                    } else if timed_out(inst) {
                        Some((TaskOutcome::Fail, "timeout".into()))
                    } else {
                        None
                    }
                }
                Kind::ForceAbove { limit, above } => {
                    let f = r.force.iter().map(|x| x * x).sum::<f64>().sqrt();
                    *above = if f > *limit { *above + 1 } else { 0 };
                    (*above >= 3).then(|| (TaskOutcome::Ok, format!("wrist force {f:.1} N")))
                }
                Kind::LostContact { had } => {
                    let both = r.contact == [true, true];
                    if both {
                        *had = true;
                        None
                    } else if *had {
                        Some((TaskOutcome::Ok, String::new()))
                    } else {
                        None
                    }
                }
            };
            if let Some((e, why)) = outcome {
                events.push(EventMsg::outcome(TaskId(inst.task), e, &why, now));
                // Conditions end too; actions end and stop driving.
                ended.push(inst.task);
            }
        }
        self.active.retain(|i| !ended.contains(&i.task));
        if let Some(j) = jaw_speed {
            self.hold_jaws = j < 0.0;
        }
        if !self.on {
            io.set_joint_velocities(&[0.0; 4]);
            io.set_jaw_velocity(0.0);
            return events;
        }
        if joint_target.is_some() {
            self.parked = false;
        } else if self.parked {
            joint_target = Some([p.park[0], p.park[1], p.park[2], q[3]]);
        }
        let v: Vec<f64> = match joint_target {
            Some(t) => q
                .iter()
                .zip(&t)
                .map(|(a, b)| {
                    let e = wrap(b - a);
                    if e.abs() < 0.003 {
                        0.0
                    } else {
                        (p.joint_gain * e).clamp(-p.max_speed, p.max_speed)
                    }
                })
                .collect(),
            None => vec![0.0; 4],
        };
        io.set_joint_velocities(&v);
        // Once closed on something, the jaws keep squeezing until told otherwise.
        io.set_jaw_velocity(jaw_speed.unwrap_or(if self.hold_jaws { -p.jaw[2] } else { 0.0 }));
        events
    }
}

/// The heading (rad, body frame) the fingers' axis must take to close across an object
/// whose long axis heads `object` (mission frame), seen from a vehicle heading
/// `vehicle_yaw`.
fn across(object: f64, vehicle_yaw: f64) -> f64 {
    object + std::f64::consts::FRAC_PI_2 - vehicle_yaw
}

fn wrap(a: f64) -> f64 {
    let t = (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
    t - std::f64::consts::PI
}
