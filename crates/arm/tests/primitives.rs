//! Every arm primitive through the architecture's own interface (actions in, events out)
//! against a scripted driver: the joints and the jaws move at the speeds commanded (no
//! physics), an object of the test's width stops the jaws and touches both fingers, the
//! wrist force is what the test says. Each primitive must end ok where it should, fail with
//! its reason where it should, refuse bad arguments or an arm that is off with the reason,
//! and stop once disabled.

use aal::{ActionMsg, ArgMsg, EventMsg};
use arm::{ArmArchitecture, ArmIo, ArmModel, ArmPrimitiveParams, ArmReading, VehiclePose};
use mission::{Nanos, Verb};

const CYCLE: Nanos = 50_000_000;

/// The arm as the test scripts it.
struct Script {
    t: Nanos,
    joints: [f64; 4],
    opening: f64,
    /// The width of the object between the fingers, if any.
    object: Option<f64>,
    /// The jaws do not move (a jammed gripper).
    jammed: bool,
    /// The joints do not move (a seized arm).
    seized: bool,
    force: [f64; 3],
    commanded: [f64; 4],
    jaw: f64,
}

impl Script {
    fn contact(&self) -> bool {
        self.object.is_some_and(|w| self.opening <= w + 1e-9)
    }
}

impl ArmIo for Script {
    fn readings(&mut self, out: &mut Vec<ArmReading>) {
        out.push(ArmReading {
            stamp: self.t,
            joints: self.joints,
            opening: self.opening,
            contact: [self.contact(); 2],
            force: self.force,
        });
    }
    fn set_joint_velocities(&mut self, v: &[f64]) {
        for (c, x) in self.commanded.iter_mut().zip(v) {
            *c = *x;
        }
    }
    fn set_jaw_velocity(&mut self, v: f64) {
        self.jaw = v;
    }
}

struct Rig {
    arch: ArmArchitecture,
    io: Script,
    pose: Option<VehiclePose>,
    next_task: u32,
}

type Ended = (String, String);

impl Rig {
    /// The arm on, the vehicle 1.33 m above the seabed, 0.85 m behind the target at
    /// (10, 5) with its heading north.
    fn new() -> Self {
        let mut r = Self::off();
        assert!(r.command("Manipulator", &[sym("ON")]).is_empty());
        r
    }

    fn off() -> Self {
        Self {
            arch: ArmArchitecture::new(ArmModel::arm5e(), ArmPrimitiveParams::default()),
            io: Script {
                t: 1_000_000_000,
                joints: [0.0, 1.5, 2.0, 0.0],
                opening: 0.05,
                object: None,
                jammed: false,
                seized: false,
                force: [0.0; 3],
                commanded: [0.0; 4],
                jaw: 0.0,
            },
            pose: Some(VehiclePose {
                position: [9.15, 5.0, 20.0],
                rpy: [0.0; 3],
                altitude: Some(1.33),
                target: None,
            }),
            next_task: 100,
        }
    }

    fn send(&mut self, task: u32, verb: Verb, name: &str, args: &[ArgMsg]) -> Vec<EventMsg> {
        let a = ActionMsg::new(task, verb, name, args).expect("the action fits");
        self.arch.handle(self.io.t, &a, &mut self.io)
    }

    fn command(&mut self, name: &str, args: &[ArgMsg]) -> Vec<EventMsg> {
        self.next_task += 1;
        self.send(self.next_task, Verb::Execute, name, args)
    }

    fn enable(&mut self, name: &str, args: &[ArgMsg]) -> Result<u32, String> {
        self.next_task += 1;
        let task = self.next_task;
        match self.send(task, Verb::Enable, name, args).as_slice() {
            [] => Ok(task),
            [e] => {
                assert_eq!((e.task, e.event.as_str()), (task, "fail"));
                Err(e.reason.as_str().to_owned())
            }
            more => panic!("{} events for one enable", more.len()),
        }
    }

    /// One control cycle: the script moves as commanded, then the architecture steps.
    fn cycle(&mut self) -> Vec<EventMsg> {
        let dt = CYCLE as f64 * 1e-9;
        self.io.t += CYCLE;
        if !self.io.seized {
            for (q, v) in self.io.joints.iter_mut().zip(self.io.commanded) {
                *q += v * dt;
            }
        }
        if !self.io.jammed {
            let floor = if self.io.jaw < 0.0 {
                self.io.object.unwrap_or(0.01).max(0.01)
            } else {
                0.01
            };
            let o = self.io.opening + self.io.jaw * dt;
            self.io.opening = o.clamp(floor.min(self.io.opening), 0.3);
        }
        self.arch.step(self.io.t, &mut self.io, self.pose.as_ref())
    }

    fn run(&mut self, seconds: f64) -> Vec<EventMsg> {
        let n = (seconds / (CYCLE as f64 * 1e-9)).round() as u64;
        (0..n).flat_map(|_| self.cycle()).collect()
    }

    /// Steps until `task` ends (at most `seconds`): how, and after how many seconds.
    fn until_end(&mut self, task: u32, seconds: f64) -> Option<(Ended, f64)> {
        let n = (seconds / (CYCLE as f64 * 1e-9)).round() as u64;
        for k in 1..=n {
            if let Some(e) = self.cycle().iter().find(|e| e.task == task) {
                let ended = (e.event.as_str().to_owned(), e.reason.as_str().to_owned());
                return Some((ended, k as f64 * CYCLE as f64 * 1e-9));
            }
        }
        None
    }

    fn moving(&self) -> bool {
        self.io.commanded.iter().any(|v| v.abs() > 1e-9)
    }
}

fn sym(s: &str) -> ArgMsg {
    ArgMsg::symbol(s).expect("short symbol")
}

fn num(x: f64) -> ArgMsg {
    ArgMsg::number(x)
}

fn text(s: &str) -> ArgMsg {
    ArgMsg::text(s).expect("short text")
}

fn ok() -> Ended {
    ("ok".into(), String::new())
}

fn fail(reason: &str) -> Ended {
    ("fail".into(), reason.into())
}

fn reason(events: Vec<EventMsg>) -> String {
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0].event.as_str(), "fail");
    events[0].reason.as_str().to_owned()
}

#[test]
fn the_arm_refuses_to_move_while_off() {
    let mut r = Rig::off();
    for name in ["ReshapeHand", "ReachTarget", "Grasp", "TakeObject"] {
        assert_eq!(
            r.enable(name, &[]),
            Err("the manipulator is off".into()),
            "{name}"
        );
    }
    // The conditions watch whether on or off.
    r.enable("ForceAbove", &[num(10.0)]).expect("starts");
    r.enable("LostTargetContact", &[]).expect("starts");
    r.run(1.0);
    assert!(!r.moving());
    assert_eq!(
        reason(r.command("Manipulator", &[sym("HALF")])),
        "Manipulator takes ON or OFF, not HALF"
    );
    assert_eq!(
        reason(r.command("Grasp", &[])),
        "the arm has no command Grasp()"
    );
    assert_eq!(
        r.enable("Manipulator", &[sym("ON")]),
        Err("primitive Manipulator is not provided by the arm".into())
    );
    assert_eq!(
        r.enable("Goto", &[num(1.0), num(2.0)]),
        Err("primitive Goto is not provided by the arm".into())
    );
}

#[test]
fn on_the_arm_parks_and_off_it_stops() {
    let mut r = Rig::off();
    r.io.joints = [0.3, 0.5, 0.5, 0.2];
    assert!(r.command("Manipulator", &[sym("ON")]).is_empty());
    r.run(20.0);
    let park = ArmPrimitiveParams::default().park;
    for (q, want) in r.io.joints.iter().zip(park) {
        assert!((q - want).abs() < 0.01, "{:?}", r.io.joints);
    }
    assert!(
        (r.io.joints[3] - 0.2).abs() < 1e-9,
        "the wrist is left as it is"
    );
    r.io.joints[0] = 0.4;
    r.cycle();
    assert!(r.moving(), "it holds the park pose");
    assert!(r.command("Manipulator", &[sym("OFF")]).is_empty());
    assert!(!r.moving());
    r.run(1.0);
    assert!(!r.moving() && r.io.jaw == 0.0, "off: nothing moves");
}

#[test]
fn reshape_hand_opens_the_jaws_for_the_object() {
    let mut r = Rig::new();
    for (args, why) in [
        (
            vec![],
            "bad arguments: ReshapeHand(\"length=…;orientation=…\")",
        ),
        (
            vec![text("orientation=10")],
            "bad arguments: ReshapeHand(\"length=…;orientation=…\")",
        ),
        (
            vec![text("length=0.25;orientation=0")],
            "object too large: needs 0.38 m, the jaws open 0.30 m",
        ),
    ] {
        assert_eq!(r.enable("ReshapeHand", &args), Err(why.into()));
    }
    let h = r
        .enable("ReshapeHand", &[text("length=0.12;orientation=30")])
        .expect("starts");
    let (ended, _) = r.until_end(h, 30.0).expect("ends");
    assert_eq!(ended, ok());
    assert!(
        (r.io.opening - 0.18).abs() < 0.006,
        "opening {}",
        r.io.opening
    );

    // Jammed jaws: the time limit.
    r.io.jammed = true;
    let h = r
        .enable("ReshapeHand", &[text("length=0.05;orientation=30")])
        .expect("starts");
    let (ended, after) = r.until_end(h, 90.0).expect("times out");
    assert_eq!(ended, fail("timeout"));
    assert!((59.9..=60.2).contains(&after), "after {after} s");
}

#[test]
fn reach_target_reaches_the_grasp_pose_or_says_why_not() {
    let mut r = Rig::new();
    assert_eq!(
        r.enable("ReachTarget", &[num(10.0)]),
        Err("bad arguments: ReachTarget(x, y)".into())
    );
    let t = r
        .enable("ReachTarget", &[num(10.0), num(5.0)])
        .expect("starts");
    let (ended, _) = r.until_end(t, 60.0).expect("reaches");
    assert_eq!(ended, ok());
    // The tool is where the target's grasp point is, in the body frame.
    let p = ArmPrimitiveParams::default();
    let (tool, _) = ArmModel::arm5e().forward(&r.io.joints);
    let want = [0.85, 0.0, 1.33 - p.grasp_height - arm::FINGER_MID];
    for k in 0..3 {
        assert!((tool[k] - want[k]).abs() < 0.02, "tool at {tool:?}");
    }

    // Too far: it holds still, and fails once the patience is out.
    let t = r
        .enable("ReachTarget", &[num(14.0), num(5.0)])
        .expect("starts");
    let (ended, after) = r.until_end(t, 10.0).expect("fails");
    assert_eq!(ended.0, "fail");
    assert!(ended.1.contains("out of reach"), "{}", ended.1);
    assert!((2.9..=3.2).contains(&after), "after {after} s");

    // Without the vehicle's navigation it cannot place the target.
    r.pose = None;
    let t = r
        .enable("ReachTarget", &[num(10.0), num(5.0)])
        .expect("starts");
    assert_eq!(
        r.until_end(t, 1.0).map(|e| e.0),
        Some(fail("no navigation or altitude for the target"))
    );
}

#[test]
fn grasp_and_take_object_need_the_object_between_the_jaws() {
    let mut r = Rig::new();
    r.io.opening = 0.2;
    let g = r.enable("Grasp", &[]).expect("starts");
    assert_eq!(
        r.until_end(g, 30.0).map(|e| e.0),
        Some(fail("nothing between the jaws"))
    );

    r.io.opening = 0.2;
    r.io.object = Some(0.1);
    let g = r.enable("Grasp", &[]).expect("starts");
    let (ended, after) = r.until_end(g, 30.0).expect("grasps");
    assert_eq!(ended, ok());
    // Closing 0.1 m at 0.05 m/s, then firm for 0.5 s: not sooner, and not much later (a
    // few control cycles).
    assert!(
        after > 2.0 + 0.5 && after < 2.0 + 0.5 + 0.3,
        "closing 0.1 m at 0.05 m/s, then firm for 0.5 s: {after} s"
    );

    // It lifts to the stowed pose, squeezing.
    let t = r.enable("TakeObject", &[]).expect("starts");
    let (ended, _) = r.until_end(t, 60.0).expect("stows");
    assert_eq!(ended, ok());
    assert!(r.io.jaw < 0.0, "the jaws keep squeezing");
    let stow = ArmPrimitiveParams::default().stow;
    for (q, want) in r.io.joints.iter().zip(stow).take(3) {
        assert!((q - want).abs() < 0.03, "{:?}", r.io.joints);
    }

    // The object slips out on the way: TakeObject fails, LostTargetContact is ok.
    r.io.joints = [0.0, 1.2, 1.4, 0.0];
    let t = r.enable("TakeObject", &[]).expect("starts");
    let l = r.enable("LostTargetContact", &[]).expect("starts");
    r.run(0.5);
    r.io.object = None;
    r.io.opening = 0.2;
    let events = r.run(0.1);
    let got: Vec<(u32, &str, &str)> = events
        .iter()
        .map(|e| (e.task, e.event.as_str(), e.reason.as_str()))
        .collect();
    assert_eq!(got, vec![(t, "fail", "object lost"), (l, "ok", "")]);
}

#[test]
fn force_above_needs_three_readings_over_the_limit() {
    let mut r = Rig::new();
    assert_eq!(
        r.enable("ForceAbove", &[num(-1.0)]),
        Err("bad arguments: ForceAbove(limit in N, ≥ 0)".into())
    );
    let f = r.enable("ForceAbove", &[num(20.0)]).expect("starts");
    r.io.force = [0.0, 0.0, 25.0];
    r.run(0.1);
    r.io.force = [0.0, 0.0, 5.0];
    assert_eq!(
        r.run(1.0),
        Vec::new(),
        "two readings over, then under: no event"
    );
    r.io.force = [0.0, 15.0, 20.0];
    let (ended, after) = r.until_end(f, 1.0).expect("ends");
    assert_eq!(ended, ("ok".into(), "wrist force 25.0 N".into()));
    assert!(
        (after - 0.15).abs() < 1e-6,
        "the third reading over: {after} s"
    );
}

#[test]
fn a_disabled_instance_ends_without_an_event() {
    let mut r = Rig::new();
    let t = r
        .enable("ReachTarget", &[num(10.0), num(5.0)])
        .expect("starts");
    let f = r.enable("ForceAbove", &[num(1.0)]).expect("starts");
    r.run(1.0);
    assert!(r.moving());
    for task in [t, f] {
        assert!(r.send(task, Verb::Disable, "", &[]).is_empty());
    }
    assert!(r.arch.active_tasks().is_empty());
    r.io.force = [0.0, 0.0, 50.0];
    assert_eq!(r.run(2.0), Vec::new());
}

#[test]
fn a_jammed_gripper_or_a_seized_arm_times_out() {
    let mut r = Rig::new();
    r.io.seized = true;
    let t = r
        .enable("ReachTarget", &[num(10.0), num(5.0)])
        .expect("starts");
    assert_eq!(r.until_end(t, 70.0).map(|e| e.0), Some(fail("timeout")));
    r.io.object = Some(0.1);
    r.io.opening = 0.1;
    let t = r.enable("TakeObject", &[]).expect("starts");
    assert_eq!(r.until_end(t, 70.0).map(|e| e.0), Some(fail("timeout")));
    r.io.seized = false;
    r.io.object = None;
    r.io.opening = 0.2;
    r.io.jammed = true;
    let g = r.enable("Grasp", &[]).expect("starts");
    let (ended, after) = r.until_end(g, 70.0).expect("ends");
    assert_eq!(ended, fail("timeout"));
    assert!((59.9..=60.2).contains(&after), "after {after} s");
}

#[test]
fn every_primitive_disabled_is_silent_and_lets_go() {
    for (name, args) in [
        ("ReshapeHand", vec![text("length=0.12;orientation=30")]),
        ("ReachTarget", vec![num(10.0), num(5.0)]),
        ("Grasp", vec![]),
        ("TakeObject", vec![]),
        ("LostTargetContact", vec![]),
        ("ForceAbove", vec![num(1.0)]),
    ] {
        let mut r = Rig::new();
        r.io.object = Some(0.1);
        r.io.opening = 0.1;
        let t = r.enable(name, &args).expect("starts");
        r.run(0.5);
        assert!(r.send(t, Verb::Disable, "", &[]).is_empty());
        // What would end each: contact lost, a large force, the jaws closed on nothing.
        r.io.object = None;
        r.io.force = [0.0, 0.0, 50.0];
        assert_eq!(r.run(5.0), Vec::new(), "{name}: no event once disabled");
        assert!(r.arch.active_tasks().is_empty(), "{name}");
    }
}
