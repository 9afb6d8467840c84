//! Each vehicle primitive in the simulator, driven by the actions the executive would send:
//! it reaches its goal under noise and current and reports ok; it fails with the right reason
//! when it cannot; it stops when disabled.

use aal::{ActionMsg, ArgMsg, EventMsg};
use bridge::SimDrivers;
use mission::Verb;
use sim::{Scenario, Simulation, VehicleParams};
use vehicle::{
    ControlParams, Controller, Mode, Navigator, NavigatorParams, PrimitiveParams,
    VehicleArchitecture,
};

struct Rig {
    /// The simulator behind the vehicle's driver interface.
    io: SimDrivers,
    arch: VehicleArchitecture,
    next_task: u32,
    /// Events of other tasks seen while waiting for one.
    events: Vec<EventMsg>,
}

fn rig(scenario: Scenario, params: PrimitiveParams) -> Rig {
    let p = VehicleParams::girona500();
    let alloc = bridge::allocator(&p);
    let nav = Navigator::new(NavigatorParams::default(), Mode::Usbl, scenario.start, 0.5);
    Rig {
        io: SimDrivers::new(Simulation::new(scenario, p, None).expect("valid")),
        arch: VehicleArchitecture::new(
            nav,
            Controller::new(ControlParams::default()),
            alloc,
            params,
        ),
        next_task: 0,
        events: Vec::new(),
    }
}

fn action(task: u32, v: Verb, primitive: &str, args: &[ArgMsg]) -> ActionMsg {
    ActionMsg::new(task, v, primitive, args).expect("fits")
}

fn num(x: f64) -> ArgMsg {
    ArgMsg::number(x)
}

fn sym(s: &str) -> ArgMsg {
    ArgMsg::symbol(s).expect("short")
}

fn txt(s: &str) -> ArgMsg {
    ArgMsg::text(s).expect("short")
}

impl Rig {
    fn send(&mut self, v: Verb, primitive: &str, args: &[ArgMsg]) -> u32 {
        self.next_task += 1;
        let t = self.next_task;
        self.send_to(t, v, primitive, args);
        t
    }

    fn send_to(&mut self, task: u32, v: Verb, primitive: &str, args: &[ArgMsg]) {
        let now = self.io.sim.time_ns();
        let a = action(task, v, primitive, args);
        let ev = self.arch.handle(now, &a, &mut self.io.vehicle());
        assert!(ev.is_empty(), "{primitive} refused: {ev:?}");
    }

    /// Runs until `task` reports, at most `limit` s; 10 Hz control at 500 Hz physics.
    fn until(&mut self, task: u32, limit: f64) -> Option<EventMsg> {
        for _ in 0..(limit * 10.0) as usize {
            if let Some(i) = self.events.iter().position(|e| e.task == task) {
                return Some(self.events.remove(i));
            }
            self.io.physics(50);
            let now = self.io.sim.time_ns();
            let events = self.arch.step(now, &mut self.io.vehicle());
            self.events.extend(events);
        }
        None
    }

    fn truth(&self) -> sim::VehicleTruth {
        self.io.sim.sim().vehicle()
    }
}

/// Prints when a phase ended (the figures in docs/vehicle.md) and checks it ended ok.
fn expect_ok(phase: &str, e: &EventMsg) {
    eprintln!(
        "{phase}: {} at t = {:.1} s",
        e.event.as_str(),
        e.stamp as f64 * 1e-9
    );
    assert_eq!(e.event.as_str(), "ok", "{phase}: {e:?}");
}

fn scenario() -> Scenario {
    let mut s = Scenario::default_scenario().expect("default");
    s.current = [0.1, 0.05, 0.0];
    s
}

#[test]
fn the_search_phase_of_the_mission_reaches_each_goal() {
    let mut r = rig(scenario(), PrimitiveParams::default());
    r.send(Verb::Execute, "Vehicle", &[sym("ON")]);
    r.send(Verb::Execute, "Mode", &[sym("USBL")]);
    let alt = r.send(Verb::Enable, "AchieveAltitude", &[num(3.0)]);
    let e = r.until(alt, 180.0).expect("AchieveAltitude ended");
    expect_ok("AchieveAltitude", &e);
    let depth = r.truth().position[2];
    assert!(
        (12.0 - depth - 3.0).abs() < 0.35,
        "altitude {}",
        12.0 - depth
    );
    r.send_to(alt, Verb::Disable, "AchieveAltitude", &[]);

    let keep = r.send(Verb::Enable, "KeepAltitude", &[num(3.0)]);
    let goto = r.send(Verb::Enable, "Goto", &[num(10.0), num(-4.0)]);
    let e = r.until(goto, 240.0).expect("Goto ended");
    expect_ok("Goto", &e);
    let p = r.truth().position;
    assert!(
        ((p[0] - 10.0).powi(2) + (p[1] + 4.0).powi(2)).sqrt() < 0.8,
        "at {p:?}"
    );
    assert!(
        (12.0 - p[2] - 3.0).abs() < 0.4,
        "KeepAltitude held: altitude {}",
        12.0 - p[2]
    );
    r.send_to(goto, Verb::Disable, "Goto", &[]);

    r.send(Verb::Execute, "Lights", &[sym("ON")]);
    let search = r.send(
        Verb::Enable,
        "SearchObject",
        &[txt("width=0.19;height=0.3;orientation=-15.2551")],
    );
    let e = r.until(search, 300.0).expect("SearchObject ended");
    expect_ok("SearchObject", &e);
    // The object (12, −4) is under the camera.
    let p = r.truth().position;
    let d = ((p[0] + 0.3 - 12.0).powi(2) + (p[1] + 4.0).powi(2)).sqrt();
    assert!(d < 2.5, "found it from {d} m away");
    r.send_to(search, Verb::Disable, "SearchObject", &[]);
    let station = r.send(Verb::Enable, "StationKeeping", &[]);
    assert!(
        r.until(station, 20.0).is_none(),
        "station keeping runs until disabled"
    );
    r.send_to(station, Verb::Disable, "StationKeeping", &[]);
    r.send_to(keep, Verb::Disable, "KeepAltitude", &[]);

    let surface = r.send(Verb::Enable, "Surface", &[]);
    let e = r.until(surface, 180.0).expect("Surface ended");
    expect_ok("Surface", &e);
    assert!(r.truth().position[2] < 0.6);
}

#[test]
fn primitives_fail_with_their_reason_and_stop_when_disabled() {
    // No target of that shape: the search flies its pattern and fails, saying so.
    let mut s = scenario();
    s.start = [10.0, -4.0, 8.0];
    let mut r = rig(s, PrimitiveParams::default());
    r.send(Verb::Execute, "Vehicle", &[sym("ON")]);
    r.send(Verb::Execute, "Lights", &[sym("ON")]);
    let search = r.send(
        Verb::Enable,
        "SearchObject",
        &[txt("width=0.1;height=0.6;orientation=0"), num(0.5)],
    );
    let e = r.until(search, 60.0).expect("ended");
    assert_eq!(e.event.as_str(), "fail");
    assert!(
        e.reason
            .as_str()
            .starts_with("no matching target within 0.5 m"),
        "{e:?}"
    );

    // Bad arguments are refused at once, with the signature.
    let a = action(99, Verb::Enable, "Goto", &[num(1.0)]);
    let now = r.io.sim.time_ns();
    let ev = r.arch.handle(now, &a, &mut r.io.vehicle());
    assert_eq!(ev.len(), 1);
    assert!(ev[0].reason.as_str().contains("Goto(x, y)"), "{ev:?}");
    // A target in the HMI's pixels, or with a broken appearance: refused with the reason.
    for (text, why) in [
        ("width=103;height=161", "103 x 161 is not metres"),
        (
            "width=0.2;height=0.3;appearance=4x4:###",
            "the appearance's data",
        ),
        ("width=0.2", "no width or no height"),
    ] {
        let a = action(98, Verb::Enable, "SearchObject", &[txt(text)]);
        let ev = r.arch.handle(now, &a, &mut r.io.vehicle());
        assert_eq!(ev.len(), 1);
        assert!(ev[0].reason.as_str().contains(why), "{text}: {ev:?}");
    }

    // Disabled mid-way: the Goto stops driving, the thrusters fall idle, no event.
    let goto = r.send(Verb::Enable, "Goto", &[num(40.0), num(-4.0)]);
    assert!(r.until(goto, 5.0).is_none());
    r.send_to(goto, Verb::Disable, "Goto", &[]);
    assert!(r.until(goto, 1.0).is_none());
    let thrust: f64 =
        r.io.sim
            .sim()
            .thrusters()
            .iter()
            .map(|t| t.command.abs())
            .sum();
    assert_eq!(thrust, 0.0, "idle after the disable");

    // A heartbeat fails without USBL fixes, a leak monitor fires on the leak.
    let mut s = scenario();
    s.faults = vec![
        sim::FaultSpec {
            at: 0.0,
            kind: sim::FaultKind::UsblOutage { duration: 100.0 },
        },
        sim::FaultSpec {
            at: 3.0,
            kind: sim::FaultKind::Leak,
        },
    ];
    let mut r = rig(s, PrimitiveParams::default());
    let hb = r.send(Verb::Enable, "HeartBeat", &[num(5.0)]);
    let leak = r.send(Verb::Enable, "WaterLeakage", &[]);
    let e = r.until(hb, 10.0).expect("heartbeat ended");
    assert_eq!(
        (e.event.as_str(), e.reason.as_str()),
        ("fail", "no USBL fix")
    );
    let e = r.until(leak, 10.0).expect("leak seen");
    assert_eq!(e.event.as_str(), "ok");
    assert!(e.stamp >= 3_000_000_000);

    // KeepAltitude over a seabed out of the echo sounder's range: altitude lost.
    let mut s = scenario();
    s.seabed_depth = 80.0;
    s.start = [0.0, 0.0, 5.0];
    let mut r = rig(s, PrimitiveParams::default());
    r.send(Verb::Execute, "Vehicle", &[sym("ON")]);
    let keep = r.send(Verb::Enable, "KeepAltitude", &[num(3.0)]);
    let e = r.until(keep, 10.0).expect("ended");
    assert_eq!(
        (e.event.as_str(), e.reason.as_str()),
        ("fail", "altitude lost")
    );
}

#[test]
fn unknown_verbs_and_commands_fail_with_the_reason() {
    // What the vehicle cannot do is answered with a `fail` naming why, never ignored: a verb
    // code it does not speak, a command it does not have, an argument a command does not take.
    let mut r = rig(scenario(), PrimitiveParams::default());
    let now = r.io.sim.time_ns();
    let mut odd = action(1, Verb::Enable, "Goto", &[num(1.0), num(2.0)]);
    odd.verb = 9;
    assert_eq!(odd.kind(), Err(9));
    let cases = [
        (odd, "unknown verb code 9"),
        (
            action(2, Verb::Execute, "Sonar", &[sym("ON")]),
            "no command Sonar(ON)",
        ),
        (
            action(3, Verb::Execute, "Lights", &[sym("DIM")]),
            "no command Lights(DIM)",
        ),
        (
            action(4, Verb::Execute, "Mode", &[sym("GPS2")]),
            "unknown navigation mode GPS2",
        ),
    ];
    for (a, why) in cases {
        let ev = r.arch.handle(now, &a, &mut r.io.vehicle());
        assert_eq!(ev.len(), 1, "{a:?}: {ev:?}");
        assert_eq!((ev[0].task, ev[0].event.as_str()), (a.task, "fail"));
        assert!(ev[0].reason.as_str().contains(why), "{:?}", ev[0].reason);
    }
    assert!(r.arch.active_tasks().is_empty(), "nothing started");
}

#[test]
fn without_a_position_fix_goto_waits_then_fails_and_surface_still_rises() {
    // Started 10 m deep with no USBL fix ever (every fix lost) and no GPS under water: the
    // navigator never learns where it is.
    let mut s = scenario();
    s.start = [0.0, 0.0, 10.0];
    s.current = [0.0; 3];
    s.sensors.usbl_dropout = 1.0;
    let p = VehicleParams::girona500();
    let alloc = bridge::allocator(&p);
    let mut r = Rig {
        io: SimDrivers::new(Simulation::new(s, p, None).expect("valid")),
        arch: VehicleArchitecture::new(
            Navigator::awaiting_fix(NavigatorParams::default(), Mode::Usbl),
            Controller::new(ControlParams::default()),
            alloc,
            PrimitiveParams::default(),
        ),
        next_task: 0,
        events: Vec::new(),
    };
    r.send(Verb::Execute, "Vehicle", &[sym("ON")]);
    let goto = r.send(Verb::Enable, "Goto", &[num(5.0), num(0.0)]);
    let e = r.until(goto, 90.0).expect("Goto ended");
    assert_eq!(e.event.as_str(), "fail");
    assert!(e.reason.as_str().contains("no position fix"), "{e:?}");
    // It waited for the fix, it did not drive on a position it does not have.
    assert!(e.stamp as f64 * 1e-9 > 60.0, "{e:?}");
    let moved = r.truth().position;
    assert!(moved[0].hypot(moved[1]) < 1.0, "drove to {moved:?}");
    // Surfacing needs no position.
    r.send_to(goto, Verb::Disable, "Goto", &[]);
    let up = r.send(Verb::Enable, "Surface", &[]);
    let e = r.until(up, 120.0).expect("Surface ended");
    expect_ok("Surface", &e);
}

#[test]
fn survey_flies_its_pattern_with_the_camera_recording_and_refuses_what_it_cannot_fly() {
    // A 2 m × 3 m area from where the vehicle is, at 2 m altitude, in a current.
    let mut s = scenario();
    s.start = [10.0, -4.0, 9.8];
    let mut r = rig(s.clone(), PrimitiveParams::default());
    // Keep the images (the drivers drop them unless someone listens).
    r.io.tap();
    r.send(Verb::Execute, "Vehicle", &[sym("ON")]);
    r.send(Verb::Execute, "Camera", &[sym("ON")]);
    assert!(r.io.sim.recording(), "Camera(ON) starts recording");
    let keep = r.send(Verb::Enable, "KeepAltitude", &[num(2.0)]);
    let area = [10.0, -4.5, 13.0, -2.5];
    let survey = r.send(
        Verb::Enable,
        "Survey",
        &[
            num(area[0]),
            num(area[1]),
            num(area[2]),
            num(area[3]),
            num(2.0),
            num(0.5),
        ],
    );
    // The camera centre's track over the area: it passes within half the track spacing of
    // every point of the area.
    let mut seen: Vec<[f64; 2]> = Vec::new();
    let mut ended = None;
    for _ in 0..300 {
        if let Some(e) = r.until(survey, 1.0) {
            ended = Some(e);
            break;
        }
        let t = r.truth();
        let yaw = t.rpy[2];
        seen.push([
            t.position[0] + 0.3 * yaw.cos(),
            t.position[1] + 0.3 * yaw.sin(),
        ]);
    }
    let e = ended.expect("Survey ended");
    expect_ok("Survey", &e);
    let spacing = 2.0 * 1.5 * 35f64.to_radians().tan() * 0.5;
    for i in 0..=6 {
        for j in 0..=4 {
            let p = [area[0] + 0.5 * i as f64, area[1] + 0.5 * j as f64];
            let d = seen
                .iter()
                .map(|q| (q[0] - p[0]).hypot(q[1] - p[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(
                d < spacing / 2.0 + 0.25,
                "({:.1}, {:.1}) is {d:.2} m from the track",
                p[0],
                p[1]
            );
        }
    }
    r.send_to(survey, Verb::Disable, "Survey", &[]);
    r.send_to(keep, Verb::Disable, "KeepAltitude", &[]);
    // 2 images a second while it flew.
    let frames = r.io.take_frames();
    let flown = e.stamp as f64 * 1e-9;
    assert!(
        (frames.len() as f64 - 2.0 * flown).abs() < 3.0,
        "{} images in {flown:.1} s",
        frames.len()
    );
    r.send(Verb::Execute, "Camera", &[sym("OFF")]);
    assert!(!r.io.sim.recording());

    // What it refuses, with the reason.
    let mut r = rig(s, PrimitiveParams::default());
    let now = r.io.sim.time_ns();
    for (args, says) in [
        (
            vec![num(5.0), num(0.0), num(5.0), num(4.0), num(2.0), num(0.5)],
            "empty survey area",
        ),
        (
            vec![num(0.0), num(0.0), num(4.0), num(4.0), num(2.0), num(0.95)],
            "bad arguments",
        ),
        (vec![num(0.0), num(0.0), num(4.0)], "bad arguments"),
    ] {
        let a = action(99, Verb::Enable, "Survey", &args);
        let ev = r.arch.handle(now, &a, &mut r.io.vehicle());
        assert_eq!(ev.len(), 1, "{args:?}");
        assert!(
            ev[0].reason.as_str().contains(says),
            "{}",
            ev[0].reason.as_str()
        );
    }
    let a = action(98, Verb::Execute, "Camera", &[sym("DIM")]);
    let ev = r.arch.handle(now, &a, &mut r.io.vehicle());
    assert!(
        ev[0].reason.as_str().contains("no command Camera(DIM)"),
        "{ev:?}"
    );
}

#[test]
fn survey_refuses_an_area_the_battery_cannot_cover() {
    // The battery drains 40 % in the first minute: a 20 m × 20 m pattern would empty it.
    let mut s = scenario();
    s.start = [10.0, -4.0, 9.8];
    s.battery.initial = 0.9;
    s.faults.push(sim::FaultSpec {
        at: 0.0,
        kind: sim::FaultKind::BatteryDrain { factor: 60.0 },
    });
    let mut r = rig(s, PrimitiveParams::default());
    r.send(Verb::Execute, "Vehicle", &[sym("ON")]);
    let keep = r.send(Verb::Enable, "KeepAltitude", &[num(2.0)]);
    let _ = r.until(keep, 60.0);
    let now = r.io.sim.time_ns();
    let a = action(
        77,
        Verb::Enable,
        "Survey",
        &[
            num(0.0),
            num(-10.0),
            num(20.0),
            num(10.0),
            num(2.0),
            num(0.5),
        ],
    );
    let ev = r.arch.handle(now, &a, &mut r.io.vehicle());
    assert_eq!(ev.len(), 1, "refused at once");
    let why = ev[0].reason.as_str();
    assert!(why.contains("cannot be flown within the battery"), "{why}");
    // A small one fits.
    let a = action(
        78,
        Verb::Enable,
        "Survey",
        &[
            num(10.0),
            num(-4.0),
            num(11.0),
            num(-3.0),
            num(2.0),
            num(0.5),
        ],
    );
    assert!(r.arch.handle(now, &a, &mut r.io.vehicle()).is_empty());
}
