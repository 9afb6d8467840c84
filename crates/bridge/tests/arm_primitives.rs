//! The arm architecture: its kinematics against the simulator's arm and its own inverse, and
//! the manipulation primitives in the simulator (reshape, reach, grasp, take; a slip is
//! reported by LostTargetContact).

use aal::{ActionMsg, ArgMsg, EventMsg};
use arm::{ArmArchitecture, ArmModel, ArmPrimitiveParams, IkError, VehiclePose};
use bridge::SimDrivers;
use mission::Verb;
use nalgebra::Vector3;
use proptest::prelude::*;
use sim::{ArmParams, Scenario, Simulation, VehicleParams};
use vehicle::{
    ControlParams, Controller, Mode, Navigator, NavigatorParams, PrimitiveParams,
    VehicleArchitecture,
};

fn limits(m: &ArmModel) -> Vec<std::ops::RangeInclusive<f64>> {
    m.joints.iter().map(|j| j.limits[0]..=j.limits[1]).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    /// The arm's own forward kinematics and the simulator's agree everywhere in the range.
    #[test]
    fn forward_kinematics_agrees_with_the_simulated_arm(f in proptest::collection::vec(0.0f64..1.0, 4)) {
        let m = ArmModel::arm5e();
        let q: Vec<f64> = limits(&m).iter().zip(&f).map(|(l, f)| l.start() + f * (l.end() - l.start())).collect();
        let (p, _) = m.forward(&q);
        let s = sim::Arm::forward_kinematics(&ArmParams::arm5e(), &q).translation;
        prop_assert!((p - Vector3::new(s.x, s.y, s.z)).norm() < 1e-12);
    }

    /// Inverse kinematics finds the position of any pose in the range, from a far start.
    #[test]
    fn inverse_kinematics_reaches_what_forward_kinematics_gives(f in proptest::collection::vec(0.05f64..0.95, 3)) {
        let m = ArmModel::arm5e();
        let l = limits(&m);
        let q: Vec<f64> = (0..3).map(|k| l[k].start() + f[k] * (l[k].end() - l[k].start())).chain([0.0]).collect();
        let (target, _) = m.forward(&q);
        let sol = m.inverse(target, &[0.0, 0.1, 0.1, 0.0]).expect("reachable");
        let (p, _) = m.forward(&sol);
        prop_assert!((p - target).norm() < 0.01, "{} m off", (p - target).norm());
        for (k, qk) in sol.iter().enumerate() {
            prop_assert!(l[k].contains(qk));
        }
    }
}

#[test]
fn the_model_matches_the_shipped_description_and_refuses_what_it_cannot_reach() {
    let d = sim::VehicleDescription::from_toml(sim::GIRONA500_TOML).expect("valid");
    let a = d.arm.expect("arm");
    let m = ArmModel::arm5e();
    assert_eq!(a.mount_position, m.mount);
    for (x, y) in a.joints.iter().zip(&m.joints) {
        for (u, v) in [
            (x.a, y.a),
            (x.alpha, y.alpha),
            (x.d, y.d),
            (x.theta_offset, y.theta_offset),
        ] {
            assert!((u - v).abs() < 1e-12);
        }
    }
    let far = Vector3::new(3.0, 0.0, 0.5);
    let err = m.inverse(far, &[0.0; 4]).expect_err("too far");
    assert!(matches!(err, IkError::OutOfReach { .. }));
    assert!(err.to_string().contains("out of reach"), "{err}");
    // Within the sphere but behind the vehicle, against the slew limits.
    let behind = Vector3::new(0.1, 0.0, 0.35);
    assert!(m.inverse(behind, &[0.0; 4]).is_err());
}

/// The arm and the vehicle architectures over the simulated drivers: the vehicle holds its
/// station and altitude (so the arm's motion does not carry it away), and the arm reads the
/// vehicle's navigation estimate, never the simulator's truth.
struct Rig {
    drivers: SimDrivers,
    arch: ArmArchitecture,
    veh: VehicleArchitecture,
    events: Vec<EventMsg>,
    next: u32,
}

impl Rig {
    fn new() -> Self {
        let mut s = Scenario::default_scenario().expect("default");
        s.current = [0.05, 0.0, 0.0];
        let object = s.object.clone().expect("object");
        // Place the vehicle so that the grasp point lies mid-workspace: the tool point 0.85 m
        // ahead of the centre of gravity and 1.18 m below it (the arm reaches 1.29 m down).
        let params = ArmPrimitiveParams::default();
        let altitude = params.grasp_height + 0.06 + 1.18;
        s.start = [
            object.position[0] - 0.85,
            object.position[1],
            s.seabed_depth - altitude,
        ];
        let start = s.start;
        let p = VehicleParams::girona500();
        let alloc = bridge::allocator(&p);
        let sim = Simulation::new(s, p, Some(ArmParams::arm5e())).expect("valid");
        let nav = Navigator::new(NavigatorParams::default(), Mode::Usbl, start, 0.1);
        let mut rig = Self {
            drivers: SimDrivers::new(sim),
            arch: ArmArchitecture::new(ArmModel::arm5e(), params),
            veh: VehicleArchitecture::new(
                nav,
                Controller::new(ControlParams::default()),
                alloc,
                PrimitiveParams::default(),
            ),
            events: Vec::new(),
            next: 100,
        };
        // Let the navigator settle, then hold station and altitude.
        rig.vehicle(
            Verb::Execute,
            "Vehicle",
            &[ArgMsg::symbol("ON").expect("short")],
        );
        rig.run(1.0);
        rig.vehicle(Verb::Enable, "StationKeeping", &[]);
        rig.vehicle(Verb::Enable, "KeepAltitude", &[ArgMsg::number(altitude)]);
        rig.run(2.0);
        rig
    }

    fn vehicle(&mut self, v: Verb, primitive: &str, args: &[ArgMsg]) {
        self.next += 1;
        let a = ActionMsg::new(self.next, v, primitive, args).expect("fits");
        let now = self.drivers.sim.time_ns();
        let ev = self.veh.handle(now, &a, &mut self.drivers.vehicle());
        assert!(ev.is_empty(), "{ev:?}");
    }

    fn send(&mut self, v: Verb, primitive: &str, args: &[ArgMsg]) -> u32 {
        self.next += 1;
        let a = ActionMsg::new(self.next, v, primitive, args).expect("fits");
        let now = self.drivers.sim.time_ns();
        let ev = self.arch.handle(now, &a, &mut self.drivers.arm());
        self.events.extend(ev);
        self.next
    }

    /// One 20 Hz control cycle of both architectures (500 Hz physics).
    fn cycle(&mut self) {
        self.drivers.physics(25);
        let now = self.drivers.sim.time_ns();
        let ev = self.veh.step(now, &mut self.drivers.vehicle());
        assert!(ev.is_empty(), "the vehicle's behaviours do not end: {ev:?}");
        let nav = self.veh.navigation().expect("estimate");
        let pose = VehiclePose {
            position: nav.position,
            rpy: nav.rpy,
            altitude: nav.altitude,
            target: None,
        };
        let ev = self.arch.step(now, &mut self.drivers.arm(), Some(&pose));
        self.events.extend(ev);
    }

    fn run(&mut self, seconds: f64) {
        for _ in 0..(seconds * 20.0) as usize {
            self.cycle();
        }
    }

    /// Enables `primitive` and waits up to `limit` s for its ok; returns the task.
    fn expect_ok(&mut self, primitive: &str, args: &[ArgMsg], limit: f64) -> u32 {
        let task = self.send(Verb::Enable, primitive, args);
        let e = self
            .until(task, limit)
            .unwrap_or_else(|| panic!("{primitive} did not end"));
        assert_eq!(e.event.as_str(), "ok", "{primitive}: {e:?}");
        task
    }

    /// `Manipulator(ON)`, `ReshapeHand` for the object, `ReachTarget` over it: both ok.
    fn reach_the_object(&mut self) {
        self.send(
            Verb::Execute,
            "Manipulator",
            &[ArgMsg::symbol("ON").expect("short")],
        );
        self.expect_ok(
            "ReshapeHand",
            &[text("length=0.19;orientation=-15.2551")],
            20.0,
        );
        let object = self.drivers.sim.scenario().object.clone().expect("object");
        self.expect_ok(
            "ReachTarget",
            &[
                ArgMsg::number(object.position[0]),
                ArgMsg::number(object.position[1]),
            ],
            40.0,
        );
    }

    fn until(&mut self, task: u32, limit: f64) -> Option<EventMsg> {
        for _ in 0..(limit * 20.0) as usize {
            if let Some(i) = self.events.iter().position(|e| e.task == task) {
                return Some(self.events.remove(i));
            }
            self.cycle();
        }
        None
    }
}

fn text(s: &str) -> ArgMsg {
    ArgMsg::text(s).expect("short")
}

#[test]
fn the_arm_reshapes_reaches_grasps_and_takes_the_object() {
    let mut r = Rig::new();
    assert_eq!(r.drivers.sim.sim().jaw_contacts(), [false, false]);
    let refused = r.send(Verb::Enable, "Grasp", &[]);
    let e = r.until(refused, 1.0).expect("refused");
    assert_eq!(
        (e.event.as_str(), e.reason.as_str()),
        ("fail", "the manipulator is off")
    );
    r.reach_the_object();
    let lost = r.send(Verb::Enable, "LostTargetContact", &[]);
    r.expect_ok("Grasp", &[], 20.0);
    assert!(r.drivers.sim.sim().holds_object(), "the simulator holds it");
    r.expect_ok("TakeObject", &[], 40.0);
    let z = r
        .drivers
        .sim
        .sim()
        .object_pose()
        .expect("object")
        .translation
        .z;
    // Its centre rested 5 cm above the seabed; stowed, it is at least 8 cm higher.
    assert!(
        z < r.drivers.sim.scenario().seabed_depth - 0.05 - 0.08,
        "lifted off the seabed: {z}"
    );
    // Contact was never lost: the monitor is still waiting.
    assert!(r.events.iter().all(|e| e.task != lost));
}

#[test]
fn a_slip_while_taking_the_object_is_seen_by_lost_target_contact() {
    let mut r = Rig::new();
    r.reach_the_object();
    let lost = r.send(Verb::Enable, "LostTargetContact", &[]);
    r.expect_ok("Grasp", &[], 20.0);
    let take = r.send(Verb::Enable, "TakeObject", &[]);
    r.run(1.5);
    // The slip fault, while the object is being lifted.
    assert!(r.drivers.sim.sim_mut().slip_object());
    let e = r.until(lost, 10.0).expect("contact lost");
    assert_eq!(e.event.as_str(), "ok");
    let e = r.until(take, 10.0).expect("TakeObject ended");
    assert_eq!(
        (e.event.as_str(), e.reason.as_str()),
        ("fail", "object lost")
    );
}

#[test]
fn force_above_sees_the_object_s_weight_and_not_the_noise() {
    let mut r = Rig::new();
    r.send(
        Verb::Execute,
        "Manipulator",
        &[ArgMsg::symbol("ON").expect("short")],
    );
    // Reaching moves the arm through the water: drag and noise (σ 0.25 N) stay under 8 N.
    let early = r.send(Verb::Enable, "ForceAbove", &[ArgMsg::number(8.0)]);
    r.reach_the_object();
    assert!(r.events.iter().all(|e| e.task != early), "{:?}", r.events);
    let stop = ActionMsg::new(early, Verb::Disable, "ForceAbove", &[]).expect("fits");
    let now = r.drivers.sim.time_ns();
    r.arch.handle(now, &stop, &mut r.drivers.arm());
    r.expect_ok("Grasp", &[], 20.0);
    let low = r.send(Verb::Enable, "ForceAbove", &[ArgMsg::number(8.0)]);
    let high = r.send(Verb::Enable, "ForceAbove", &[ArgMsg::number(40.0)]);
    r.expect_ok("TakeObject", &[], 40.0);
    r.run(1.0);
    // Lifted, the wrist carries the object's 12.7 N wet weight.
    let e = r.until(low, 1.0).expect("the weight is seen");
    assert_eq!(e.event.as_str(), "ok");
    assert!(e.reason.as_str().starts_with("wrist force"), "{e:?}");
    assert!(r.events.iter().all(|e| e.task != high), "{:?}", r.events);
    let bad = r.send(Verb::Enable, "ForceAbove", &[ArgMsg::number(-1.0)]);
    let e = r.until(bad, 1.0).expect("refused");
    assert_eq!(e.event.as_str(), "fail");
}

/// The wrist angle puts the fingers' axis at the heading asked for (modulo π: the fingers are
/// symmetric), on the forward kinematics, in leaning grasp poses and with the slew turned;
/// the slew plus the angle (what the arm used before) is off by up to tens of degrees there.
#[test]
fn the_wrist_turns_the_fingers_to_the_heading_asked_for() {
    let m = ArmModel::arm5e();
    let heading_of = |q: &[f64]| {
        let (_, r) = m.forward(q);
        r[(1, 1)].atan2(r[(0, 1)])
    };
    let off = |a: f64, b: f64| {
        let d = (a - b).rem_euclid(std::f64::consts::PI);
        d.min(std::f64::consts::PI - d)
    };
    let mut worst_naive: f64 = 0.0;
    for slew in [-1.2, -0.5, 0.0, 0.4] {
        for (shoulder, elbow) in [(0.2, 1.45), (0.8, 0.9), (0.5, 1.2)] {
            for k in 0..12 {
                let heading = -1.5 + k as f64 * 0.25;
                let mut q = vec![slew, shoulder, elbow, 0.3];
                let w = m.wrist_for_heading(&q, heading);
                q[3] = w;
                let e = off(heading_of(&q), heading);
                assert!(e < 1e-6, "slew {slew}, heading {heading}: {e} rad off");
                // Near the wrist angle it started from.
                assert!((w - 0.3).abs() <= std::f64::consts::FRAC_PI_2 + 1e-6, "{w}");
                // The old rule: the fingers' axis heads −π/2 + slew + wrist.
                let mut naive = q.clone();
                naive[3] = heading + std::f64::consts::FRAC_PI_2 - slew;
                worst_naive = worst_naive.max(off(heading_of(&naive), heading));
            }
        }
    }
    assert!(worst_naive > 0.1, "the tool leans: {worst_naive}");
}

#[test]
fn unknown_verbs_and_commands_fail_with_the_reason() {
    let mut r = Rig::new();
    let mut odd = ActionMsg::new(900, Verb::Enable, "Grasp", &[]).expect("fits");
    odd.verb = 0;
    let cases = [
        (odd, "unknown verb code 0"),
        (
            ActionMsg::new(901, Verb::Execute, "Hand", &[]).expect("fits"),
            "no command Hand",
        ),
        (
            ActionMsg::new(
                902,
                Verb::Execute,
                "Manipulator",
                &[ArgMsg::symbol("UP").expect("short")],
            )
            .expect("fits"),
            "ON or OFF, not UP",
        ),
    ];
    for (a, why) in cases {
        let now = r.drivers.sim.time_ns();
        let ev = r.arch.handle(now, &a, &mut r.drivers.arm());
        assert_eq!(ev.len(), 1, "{a:?}: {ev:?}");
        assert_eq!((ev[0].task, ev[0].event.as_str()), (a.task, "fail"));
        assert!(ev[0].reason.as_str().contains(why), "{:?}", ev[0].reason);
    }
}
