//! Every vehicle primitive through the architecture's own interface (actions in, events
//! out) against a scripted driver: the test moves the vehicle where it wants it (no
//! physics: a velocity the driver integrates and its DVL reports), the driver reports that
//! as measurements, and each primitive must end ok where it should, fail with its reason
//! where it should, refuse bad arguments with the reason, and stop (no event, no claim on
//! the thrusters) once disabled.

use aal::{ActionMsg, ArgMsg, EventMsg};
use mission::{Nanos, Verb};
use vehicle::{
    Allocator, ControlParams, Controller, Image, Measurement, Mode, Navigator, NavigatorParams,
    Path, PrimitiveParams, ThrusterModel, VehicleArchitecture, VehicleIo,
};

const CYCLE: Nanos = 100_000_000;

/// The world as the test sets it, reported at 10 Hz.
struct Script {
    t: Nanos,
    cycles: u64,
    /// NED (m).
    position: [f64; 3],
    /// NED (m/s): the script moves the vehicle at this velocity (heading north, body and
    /// NED axes agree).
    velocity: [f64; 3],
    /// Send DVL velocities.
    dvl: bool,
    yaw: f64,
    altitude: Option<f64>,
    /// Send a USBL fix every second.
    usbl: bool,
    battery: f64,
    leak: bool,
    thrusters: Vec<f64>,
    lights: Option<bool>,
    camera: Option<bool>,
    /// A bright box on the seabed (north, east, length along north, width; m) the camera
    /// sees while it is on.
    object: Option<[f64; 4]>,
}

impl VehicleIo for Script {
    fn now(&self) -> Nanos {
        self.t
    }
    fn measurements(&mut self, out: &mut Vec<Measurement>) {
        let t = self.t;
        self.cycles += 1;
        for (p, v) in self.position.iter_mut().zip(self.velocity) {
            *p += v * CYCLE as f64 * 1e-9;
        }
        out.push(Measurement::Ahrs {
            stamp: t,
            rpy: [0.0, 0.0, self.yaw],
            rates: [0.0; 3],
        });
        out.push(Measurement::Depth {
            stamp: t,
            depth: self.position[2],
        });
        if self.dvl {
            out.push(Measurement::Dvl {
                stamp: t,
                velocity: self.velocity,
            });
        }
        out.push(Measurement::Altitude {
            stamp: t,
            altitude: self.altitude,
        });
        out.push(Measurement::Safety {
            stamp: t,
            battery: self.battery,
            leak: self.leak,
            temperature: 20.0,
        });
        if self.usbl && self.cycles.is_multiple_of(10) {
            out.push(Measurement::Usbl {
                stamp: t,
                position: self.position,
            });
        }
    }
    fn set_thrusters(&mut self, commands: &[f64]) {
        self.thrusters = commands.to_vec();
    }
    fn set_lights(&mut self, on: bool) {
        self.lights = Some(on);
    }
    fn set_camera(&mut self, on: bool) {
        self.camera = Some(on);
    }
    fn images(&mut self, out: &mut Vec<Image>) {
        if self.camera != Some(true) {
            return;
        }
        let (Some([n, e, l, w]), Some(altitude)) = (self.object, self.altitude) else {
            return;
        };
        // At 2 Hz, as the camera gives them.
        if !self.cycles.is_multiple_of(5) {
            return;
        }
        // The box's top face, pixel by pixel (within its corners' pixels) through the
        // camera's geometry.
        let params = PrimitiveParams::default();
        let cam = params.camera.camera();
        let pose = camera::Pose {
            position: self.position,
            rpy: [0.0, 0.0, self.yaw],
        };
        let top = self.position[2] + altitude - params.target_height;
        let [width, height] = params.camera.resolution.map(|x| x as u32);
        let mut pixels = vec![40u8; (width * height) as usize];
        let corners: Vec<[f64; 2]> = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
            .iter()
            .filter_map(|(a, b)| cam.to_pixel(&pose, [n + a * l / 2.0, e + b * w / 2.0, top]))
            .collect();
        let span = |k: usize, size: u32| {
            let lo = corners.iter().map(|c| c[k]).fold(f64::INFINITY, f64::min);
            let hi = corners
                .iter()
                .map(|c| c[k])
                .fold(f64::NEG_INFINITY, f64::max);
            (lo.floor().max(0.0) as u32)..(hi.ceil().clamp(0.0, f64::from(size)) as u32)
        };
        for v in span(1, height) {
            for u in span(0, width) {
                let centre = [f64::from(u) + 0.5, f64::from(v) + 0.5];
                if let Some([pn, pe]) = cam.to_seabed(&pose, top, centre)
                    && (pn - n).abs() <= l / 2.0
                    && (pe - e).abs() <= w / 2.0
                {
                    pixels[(v * width + u) as usize] = 220;
                }
            }
        }
        out.push(Image {
            stamp: self.t,
            width,
            height,
            pixels,
        });
    }
}

struct Rig {
    arch: VehicleArchitecture,
    io: Script,
    next_task: u32,
}

/// How an instance ended: `ok`/`fail` and the reason.
type Ended = (String, String);

impl Rig {
    /// The vehicle at 10 m depth, 5 m above the seabed, with USBL fixes, its thrusters on.
    fn new(params: PrimitiveParams) -> Self {
        let nav = Navigator::new(
            NavigatorParams::default(),
            Mode::Usbl,
            [0.0, 0.0, 10.0],
            0.5,
        );
        Self::with(nav, params, true)
    }

    /// With navigator `nav`; USBL fixes if `usbl`.
    fn with(nav: Navigator, params: PrimitiveParams, usbl: bool) -> Self {
        let t = |p: [f64; 3], d: [f64; 3]| ThrusterModel {
            position: p,
            direction: d,
            max_thrust: 153.8,
        };
        let alloc = Allocator::new(vec![
            t([-0.33, -0.26, -0.02], [1.0, 0.0, 0.0]),
            t([-0.33, 0.26, -0.02], [1.0, 0.0, 0.0]),
            t([0.53, 0.0, -0.31], [0.0, 0.0, 1.0]),
            t([-0.58, 0.0, -0.31], [0.0, 0.0, 1.0]),
            t([-0.06, 0.03, -0.02], [0.0, 1.0, 0.0]),
        ]);
        let arch = VehicleArchitecture::new(
            nav,
            Controller::new(ControlParams::default()),
            alloc,
            params,
        );
        let mut rig = Self {
            arch,
            io: Script {
                t: 1_000_000_000,
                cycles: 0,
                position: [0.0, 0.0, 10.0],
                velocity: [0.0; 3],
                dvl: true,
                yaw: 0.0,
                altitude: Some(5.0),
                usbl,
                battery: 0.9,
                leak: false,
                thrusters: Vec::new(),
                lights: None,
                camera: None,
                object: None,
            },
            next_task: 100,
        };
        // A first fix (with USBL), then the thrusters on.
        rig.run(2.0);
        assert!(rig.command("Vehicle", &[sym("ON")]).is_empty());
        rig
    }

    fn send(&mut self, task: u32, verb: Verb, name: &str, args: &[ArgMsg]) -> Vec<EventMsg> {
        let a = ActionMsg::new(task, verb, name, args).expect("the action fits");
        self.arch.handle(self.io.t, &a, &mut self.io)
    }

    /// Executes a command; its refusal, if any.
    fn command(&mut self, name: &str, args: &[ArgMsg]) -> Vec<EventMsg> {
        self.next_task += 1;
        self.send(self.next_task, Verb::Execute, name, args)
    }

    /// Enables `name`: its task, or the refusal's reason.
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

    fn disable(&mut self, task: u32) {
        assert!(self.send(task, Verb::Disable, "", &[]).is_empty());
    }

    /// Steps `seconds`, returning every event.
    fn run(&mut self, seconds: f64) -> Vec<EventMsg> {
        let mut events = Vec::new();
        for _ in 0..(seconds * 10.0).round() as u64 {
            self.io.t += CYCLE;
            events.extend(self.arch.step(self.io.t, &mut self.io));
        }
        events
    }

    /// Steps until `task` ends (at most `seconds`): how, and after how many seconds.
    fn until_end(&mut self, task: u32, seconds: f64) -> Option<(Ended, f64)> {
        for k in 1..=(seconds * 10.0).round() as u64 {
            self.io.t += CYCLE;
            let events = self.arch.step(self.io.t, &mut self.io);
            if let Some(e) = events.iter().find(|e| e.task == task) {
                let ended = (e.event.as_str().to_owned(), e.reason.as_str().to_owned());
                return Some((ended, k as f64 / 10.0));
            }
        }
        None
    }

    /// Moves the vehicle to `to` at 0.5 m/s, stepping; the events on the way.
    fn glide(&mut self, to: [f64; 3]) -> Vec<EventMsg> {
        let mut events = Vec::new();
        loop {
            let d: Vec<f64> = to
                .iter()
                .zip(self.io.position)
                .map(|(a, b)| a - b)
                .collect();
            let n = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n < 0.05 {
                break;
            }
            let k = 0.5_f64.min(n / 0.1) / n;
            self.io.velocity = [d[0] * k, d[1] * k, d[2] * k];
            events.extend(self.run(0.1));
        }
        self.io.velocity = [0.0; 3];
        events
    }

    /// Moves the vehicle along `path` at `speed` from its start (where it must be), stepping,
    /// until `task` ends or the path is done and `extra` seconds have passed.
    fn follow(&mut self, path: &Path, speed: f64, task: u32, extra: f64) -> Option<Ended> {
        let mut s = 0.0;
        let mut after = 0.0;
        while after < extra {
            s += speed * CYCLE as f64 * 1e-9;
            if s > path.length() {
                after += CYCLE as f64 * 1e-9;
            }
            let [n, e] = path.at(s.min(path.length()));
            let dt = CYCLE as f64 * 1e-9;
            self.io.velocity = [
                (n - self.io.position[0]) / dt,
                (e - self.io.position[1]) / dt,
                0.0,
            ];
            let events = self.run(0.1);
            self.io.velocity = [0.0; 3];
            if let Some(e) = events.iter().find(|e| e.task == task) {
                return Some((e.event.as_str().to_owned(), e.reason.as_str().to_owned()));
            }
        }
        None
    }

    /// Enables a Survey of north 2..6, east 1..5 at 3 m altitude (overlap 0.3) and glides the
    /// vehicle to its pattern's start: the task and the pattern, as the primitive plans it.
    fn survey_from_its_start(&mut self) -> (u32, Path) {
        let p = PrimitiveParams::default();
        let (min, max) = ([2.0, 1.0], [6.0, 5.0]);
        let path = Path::lawnmower(min, max, p.camera.footprint(3.0), 0.3);
        let area = [min[0], min[1], max[0], max[1], 3.0, 0.3].map(num);
        let task = self.enable("Survey", &area).expect("starts");
        let [n, e] = path.at(0.0);
        assert!(
            self.glide([n, e, 10.0]).is_empty(),
            "on its way to the start"
        );
        (task, path)
    }

    fn thrusting(&self) -> bool {
        self.io.thrusters.iter().any(|c| c.abs() > 1e-9)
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

fn rig() -> Rig {
    Rig::new(PrimitiveParams::default())
}

#[test]
fn commands_act_at_once_and_refuse_what_they_do_not_know() {
    let mut r = rig();
    assert!(r.command("Lights", &[sym("ON")]).is_empty());
    assert_eq!(r.io.lights, Some(true));
    assert!(r.command("Camera", &[sym("ON")]).is_empty());
    assert_eq!(r.io.camera, Some(true));
    assert!(r.command("Camera", &[sym("OFF")]).is_empty());
    assert_eq!(r.io.camera, Some(false));
    assert!(r.command("Mode", &[sym("DEAD_RECKONING")]).is_empty());
    assert!(r.command("Mode", &[sym("DEAD_REACKONING")]).is_empty());
    let reason = |e: Vec<EventMsg>| {
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].event.as_str(), "fail");
        e[0].reason.as_str().to_owned()
    };
    assert_eq!(
        reason(r.command("Mode", &[sym("SONAR")])),
        "unknown navigation mode SONAR"
    );
    assert_eq!(
        reason(r.command("Lights", &[sym("DIM")])),
        "the vehicle has no command Lights(DIM)"
    );
    assert_eq!(
        reason(r.command("Vehicle", &[])),
        "the vehicle has no command Vehicle()"
    );
    assert_eq!(
        reason(r.command("Grasp", &[])),
        "the vehicle has no command Grasp()"
    );
    // A command is executed, not enabled; an action is enabled, not executed.
    assert_eq!(
        r.enable("Lights", &[sym("ON")]),
        Err("primitive Lights is not provided by the vehicle".into())
    );
    assert_eq!(
        reason(r.command("Goto", &[num(1.0), num(2.0)])),
        "the vehicle has no command Goto()"
    );
    assert!(r.arch.active_tasks().is_empty());

    // Vehicle(OFF) stops the thrusters even while a primitive claims them.
    let g = r.enable("Goto", &[num(20.0), num(0.0)]).expect("starts");
    r.run(1.0);
    assert!(r.thrusting());
    assert!(r.command("Vehicle", &[sym("OFF")]).is_empty());
    assert!(!r.thrusting());
    r.run(1.0);
    assert!(!r.thrusting(), "off: no thrust whatever runs");
    assert_eq!(r.arch.active_tasks(), vec![g]);
}

#[test]
fn bad_arguments_are_refused_with_the_usage() {
    let mut r = rig();
    for (name, args, why) in [
        ("Goto", vec![num(1.0)], "bad arguments: Goto(x, y)"),
        (
            "AchieveAltitude",
            vec![num(0.0)],
            "bad arguments: AchieveAltitude(altitude > 0)",
        ),
        (
            "KeepAltitude",
            vec![num(-2.0)],
            "bad arguments: KeepAltitude(altitude > 0)",
        ),
        (
            "HeartBeat",
            vec![num(-1.0)],
            "bad arguments: HeartBeat(timeout ≥ 0)",
        ),
        ("LowBattery", vec![], "bad arguments: LowBattery(level %)"),
        (
            "SurfaceOnLostLink",
            vec![num(0.0)],
            "bad arguments: SurfaceOnLostLink(timeout > 0)",
        ),
        (
            "SearchObject",
            vec![text("length=0.3;width=0.1;height=0.1"), num(500.0)],
            "bad arguments: SearchObject radius in [0, 100] m",
        ),
        (
            "Survey",
            vec![num(0.0), num(0.0), num(10.0), num(10.0), num(0.0), num(0.3)],
            "bad arguments: Survey(north_min, east_min, north_max, east_max, altitude > 0, overlap in [0, 0.9])",
        ),
        (
            "Survey",
            vec![num(10.0), num(0.0), num(0.0), num(10.0), num(3.0), num(0.3)],
            "empty survey area: north 10..0, east 0..10 (the maxima must be above the minima)",
        ),
        (
            "Teleport",
            vec![],
            "primitive Teleport is not provided by the vehicle",
        ),
    ] {
        assert_eq!(r.enable(name, &args), Err(why.to_owned()), "{name}");
    }
    let search = r.enable("SearchObject", &[]).expect_err("no target");
    assert!(search.starts_with("bad SearchObject target: "), "{search}");
    assert!(r.arch.active_tasks().is_empty());
}

#[test]
fn goto_ends_ok_at_the_goal_and_fails_on_timeout() {
    let mut r = rig();
    let g = r.enable("Goto", &[num(3.0), num(4.0)]).expect("starts");
    assert_eq!(r.until_end(g, 1.0), None, "5 m away: not there");
    assert!(r.thrusting());
    let events = r.glide([3.0, 4.2, 10.0]);
    let ended = events
        .iter()
        .find(|e| e.task == g)
        .expect("ends on the way in");
    assert_eq!(ended.event.as_str(), "ok");
    assert!(r.arch.active_tasks().is_empty(), "an ended instance stops");

    // 10 m away and never closer: the time 0.1 m/s would take plus 60 s of slack.
    let g = r.enable("Goto", &[num(3.0), num(14.2)]).expect("starts");
    let (ended, after) = r.until_end(g, 300.0).expect("times out");
    assert_eq!(ended, fail("timeout"));
    assert!((159.0..=161.5).contains(&after), "after {after} s");
}

#[test]
fn goto_and_station_keeping_fail_when_navigation_is_lost() {
    let mut r = Rig::new(PrimitiveParams {
        max_position_sigma: 0.8,
        ..PrimitiveParams::default()
    });
    let g = r.enable("Goto", &[num(50.0), num(0.0)]).expect("starts");
    let s = r.enable("StationKeeping", &[]).expect("starts");
    r.run(5.0);
    // No more USBL fixes nor DVL: dead reckoning's uncertainty grows past the limit.
    r.io.usbl = false;
    r.io.dvl = false;
    let mut ended = Vec::new();
    for _ in 0..6000 {
        r.io.t += CYCLE;
        for e in r.arch.step(r.io.t, &mut r.io) {
            ended.push((
                e.task,
                e.event.as_str().to_owned(),
                e.reason.as_str().to_owned(),
            ));
        }
        if ended.len() == 2 {
            break;
        }
    }
    ended.sort();
    assert_eq!(
        ended,
        vec![
            (g, "fail".into(), "lost navigation".into()),
            (s, "fail".into(), "lost navigation".into()),
        ]
    );
}

#[test]
fn altitude_primitives_end_on_the_altitude_they_see() {
    let mut r = rig();
    let a = r.enable("AchieveAltitude", &[num(2.0)]).expect("starts");
    assert_eq!(r.until_end(a, 3.0), None, "at 5 m");
    r.io.altitude = Some(2.1);
    let (ended, after) = r.until_end(a, 10.0).expect("ends within tolerance");
    assert_eq!(ended, ok());
    assert!(
        after >= 2.0,
        "held within tolerance for its time: {after} s"
    );

    // Never there: fails after three times the slack.
    r.io.altitude = Some(5.0);
    let a = r.enable("AchieveAltitude", &[num(2.0)]).expect("starts");
    let (ended, after) = r.until_end(a, 400.0).expect("times out");
    assert_eq!(ended, fail("timeout"));
    assert!((180.0..=181.0).contains(&after), "after {after} s");

    // KeepAltitude runs until disabled, and fails once the altitude is not measured.
    let k = r.enable("KeepAltitude", &[num(5.0)]).expect("starts");
    assert_eq!(r.until_end(k, 30.0), None);
    r.io.altitude = None;
    let (ended, after) = r.until_end(k, 30.0).expect("altitude lost");
    assert_eq!(ended, fail("altitude lost"));
    assert!((5.0..=6.0).contains(&after), "after {after} s");
}

#[test]
fn monitors_end_ok_on_what_they_watch() {
    let mut r = rig();
    let b = r.enable("LowBattery", &[num(30.0)]).expect("starts");
    let w = r.enable("WaterLeakage", &[]).expect("starts");
    let h = r.enable("HeartBeat", &[num(5.0)]).expect("starts");
    let (ended, _) = r.until_end(h, 2.0).expect("a USBL fix every second");
    assert_eq!(ended, ok());
    assert_eq!(r.run(2.0), Vec::new(), "battery at 90 %, no leak");
    assert!(!r.thrusting(), "monitors claim no thruster");
    r.io.battery = 0.25;
    assert_eq!(r.until_end(b, 1.0).map(|e| e.0), Some(ok()));
    r.io.leak = true;
    assert_eq!(r.until_end(w, 1.0).map(|e| e.0), Some(ok()));

    r.io.usbl = false;
    let h = r.enable("HeartBeat", &[num(5.0)]).expect("starts");
    let (ended, after) = r.until_end(h, 10.0).expect("ends");
    assert_eq!(ended, fail("no USBL fix"));
    assert!((4.9..=5.2).contains(&after), "after {after} s");
}

#[test]
fn surface_and_abort_mission_end_at_the_surface() {
    for name in ["Surface", "AbortMission"] {
        let mut r = rig();
        let s = r.enable(name, &[]).expect("starts");
        assert_eq!(r.until_end(s, 3.0), None, "{name}: at 10 m");
        assert!(r.thrusting(), "{name} drives up");
        let events = r.glide([0.0, 0.0, 0.3]);
        let ended = events
            .iter()
            .find(|e| e.task == s)
            .expect("ends on the way up");
        assert_eq!(ended.event.as_str(), "ok", "{name}");
        assert!(
            r.io.position[2] < 0.6,
            "{name} ended at {} m",
            r.io.position[2]
        );
    }
}

#[test]
fn survey_and_search_fail_with_their_reasons() {
    let mut r = rig();
    // The pattern's start is 30 m away and the vehicle never gets there.
    let s = r
        .enable(
            "Survey",
            &[
                num(30.0),
                num(0.0),
                num(40.0),
                num(10.0),
                num(3.0),
                num(0.3),
            ],
        )
        .expect("starts");
    let (ended, _) = r.until_end(s, 600.0).expect("times out");
    assert_eq!(ended, fail("timeout: the pattern's start is 30.0 m away"));

    // No altitude: the camera's footprint is unknown.
    r.io.altitude = None;
    r.run(1.0);
    let o = r
        .enable(
            "SearchObject",
            &[text("length=0.3;width=0.1;height=0.1"), num(2.0)],
        )
        .expect("starts");
    let (ended, _) = r.until_end(o, 30.0).expect("ends");
    assert_eq!(
        ended,
        fail("no altitude: the camera's footprint is unknown")
    );
}

#[test]
fn a_disabled_instance_ends_without_an_event_and_lets_go() {
    let mut r = rig();
    let g = r.enable("Goto", &[num(20.0), num(0.0)]).expect("starts");
    let b = r.enable("LowBattery", &[num(95.0)]).expect("starts");
    r.run(1.0);
    assert!(r.thrusting());
    r.disable(g);
    r.disable(b);
    assert_eq!(r.run(2.0), Vec::new(), "no event from a disabled instance");
    assert!(!r.thrusting(), "nothing claims the thrusters");
    assert!(r.arch.active_tasks().is_empty());
    // Disabling what does not run is harmless.
    r.disable(g);
}

#[test]
fn surface_on_lost_link_surfaces_when_the_executive_is_silent() {
    let mut r = rig();
    let l = r.enable("SurfaceOnLostLink", &[num(5.0)]).expect("starts");
    let k = r.enable("KeepAltitude", &[num(5.0)]).expect("starts");
    r.arch
        .set_executive_silence(Some(std::time::Duration::from_secs(2)));
    assert_eq!(r.run(1.0), Vec::new(), "2 s of silence is within 5 s");
    r.arch
        .set_executive_silence(Some(std::time::Duration::from_secs(6)));
    let mut events = r.run(0.1);
    events.sort_by_key(|e| e.task);
    let got: Vec<(u32, &str)> = events.iter().map(|e| (e.task, e.event.as_str())).collect();
    assert_eq!(got, vec![(l, "ok"), (k, "fail")]);
    assert!(r.arch.surfacing_on_lost_link());
    assert!(r.thrusting(), "it surfaces on its own");
    // The executive back: a new primitive ends the vehicle's own surfacing.
    r.enable("StationKeeping", &[]).expect("starts");
    assert!(!r.arch.surfacing_on_lost_link());
}

#[test]
fn moving_primitives_wait_for_a_first_fix_and_then_give_up() {
    // A vehicle that never had a fix: its position is unknown, not lost.
    let mut r = Rig::with(
        Navigator::awaiting_fix(NavigatorParams::default(), Mode::Usbl),
        PrimitiveParams::default(),
        false,
    );
    let fix = "no position fix (GPS at the surface, or USBL)";
    let g = r.enable("Goto", &[num(5.0), num(0.0)]).expect("starts");
    let s = r.enable("StationKeeping", &[]).expect("starts");
    let v = r
        .enable(
            "Survey",
            &[num(0.0), num(0.0), num(10.0), num(10.0), num(3.0), num(0.3)],
        )
        .expect("starts");
    let o = r
        .enable(
            "SearchObject",
            &[text("length=0.3;width=0.1;height=0.1"), num(2.0)],
        )
        .expect("starts");
    assert_eq!(r.run(59.0), Vec::new(), "they wait for fix_wait (60 s)");
    let mut events = r.run(2.0);
    events.sort_by_key(|e| e.task);
    let got: Vec<(u32, &str, &str)> = events
        .iter()
        .map(|e| (e.task, e.event.as_str(), e.reason.as_str()))
        .collect();
    assert_eq!(
        got,
        vec![
            (g, "fail", fix),
            (s, "fail", fix),
            (v, "fail", fix),
            (o, "fail", fix)
        ]
    );
}

#[test]
fn survey_ends_ok_once_the_pattern_is_flown() {
    let mut r = rig();
    let (v, path) = r.survey_from_its_start();
    let speed = PrimitiveParams::default().survey_speed;
    assert_eq!(r.follow(&path, speed, v, 5.0), Some(ok()));
}

#[test]
fn survey_fails_when_navigation_is_lost_or_the_battery_would_not_last() {
    let mut r = Rig::new(PrimitiveParams {
        max_position_sigma: 0.8,
        ..PrimitiveParams::default()
    });
    // 1 % a second for 40 s: a 10 × 10 m pattern would leave less than the reserve.
    for _ in 0..40 {
        r.io.battery -= 0.01;
        r.run(1.0);
    }
    let area = [num(0.0), num(0.0), num(40.0), num(40.0), num(3.0), num(0.3)];
    let why = r.enable("Survey", &area).expect_err("refused");
    assert!(
        why.starts_with("the survey cannot be flown within the battery: "),
        "{why}"
    );
    let mut r2 = Rig::new(PrimitiveParams {
        max_position_sigma: 0.8,
        ..PrimitiveParams::default()
    });
    let v = r2.enable("Survey", &area).expect("starts");
    r2.io.usbl = false;
    r2.io.dvl = false;
    assert_eq!(
        r2.until_end(v, 600.0).map(|e| e.0),
        Some(fail("lost navigation"))
    );
}

#[test]
fn search_object_fails_when_the_pattern_is_done_or_not_flown_in_time() {
    let mut r = rig();
    let p = PrimitiveParams::default();
    let o = r
        .enable(
            "SearchObject",
            &[text("length=0.3;width=0.1;height=0.1"), num(2.0)],
        )
        .expect("starts");
    let path = Path::search([0.0, 0.0], 2.0, p.camera.footprint(5.0), p.search_overlap);
    let ended = r.follow(&path, p.search_speed, o, 5.0).expect("ends");
    assert_eq!(ended.0, "fail");
    assert!(
        ended.1.starts_with("no matching target within 2.0 m of (")
            && ended.1.ends_with("): the search pattern is done"),
        "{}",
        ended.1
    );

    // The vehicle does not move: the pattern's time runs out.
    let o = r
        .enable(
            "SearchObject",
            &[text("length=0.3;width=0.1;height=0.1"), num(2.0)],
        )
        .expect("starts");
    let (ended, _) = r.until_end(o, 600.0).expect("times out");
    assert_eq!(ended.0, "fail");
    assert!(
        ended.1.starts_with("timeout: the search pattern around (")
            && ended.1.contains("was not flown in time"),
        "{}",
        ended.1
    );
}

#[test]
fn search_object_finds_the_target_in_the_frames_and_places_it() {
    // The box 0.5 m north and 0.3 m east of the vehicle, 2 m below it: in view at once.
    let target = "width=0.3;height=0.1;orientation=0";
    let place = |work_point| {
        let mut r = Rig::new(PrimitiveParams {
            work_point,
            ..PrimitiveParams::default()
        });
        r.io.altitude = Some(2.0);
        r.io.object = Some([0.5, 0.3, 0.3, 0.1]);
        r.run(1.0);
        let o = r
            .enable("SearchObject", &[text(target), num(2.0)])
            .expect("starts");
        let ended = r.until_end(o, 200.0).expect("ends");
        (ended, r)
    };
    // Found and confirmed; with no work point, placed where it is.
    let ((ended, _), r) = place(None);
    assert_eq!(ended, ok());
    let t = r.arch.target().expect("the fused target");
    assert!(
        (t.position[0] - 0.5).abs() < 0.05 && (t.position[1] - 0.3).abs() < 0.05,
        "seen at {:?}",
        t.position
    );
    // The vehicle (scripted) does not move to the work point: fails after place_time.
    let ((ended, after), _) = place(Some([0.85, -0.05]));
    assert_eq!(ended.0, "fail");
    assert!(
        ended.1.starts_with(
            "found the target at (0.50, 0.30) but could not place it at the work point: "
        ) && ended.1.ends_with(" m off after 90 s"),
        "{}",
        ended.1
    );
    assert!((90.0..=95.0).contains(&after), "after {after} s");
}

#[test]
fn every_primitive_disabled_is_silent_and_lets_go() {
    let target = text("width=0.3;height=0.1");
    let area = [num(0.0), num(0.0), num(10.0), num(10.0), num(3.0), num(0.3)];
    for (name, args) in [
        ("HeartBeat", vec![num(1.0)]),
        ("AchieveAltitude", vec![num(2.0)]),
        ("KeepAltitude", vec![num(3.0)]),
        ("Goto", vec![num(20.0), num(0.0)]),
        ("SearchObject", vec![target, num(2.0)]),
        ("Survey", area.to_vec()),
        ("StationKeeping", vec![]),
        ("Surface", vec![]),
        ("LowBattery", vec![num(95.0)]),
        ("WaterLeakage", vec![]),
        ("SurfaceOnLostLink", vec![num(1.0)]),
        ("AbortMission", vec![]),
    ] {
        let mut r = rig();
        r.io.usbl = false;
        let t = r.enable(name, &args).expect("starts");
        r.run(0.5);
        r.disable(t);
        r.io.leak = true;
        r.arch
            .set_executive_silence(Some(std::time::Duration::from_secs(5)));
        assert_eq!(r.run(3.0), Vec::new(), "{name}: no event once disabled");
        assert!(r.arch.active_tasks().is_empty(), "{name}");
        assert!(!r.thrusting(), "{name}: nothing claims the thrusters");
    }
}

#[test]
fn search_fails_when_navigation_is_lost_and_survey_when_its_pattern_is_not_flown() {
    let mut r = Rig::new(PrimitiveParams {
        max_position_sigma: 0.8,
        ..PrimitiveParams::default()
    });
    let o = r
        .enable("SearchObject", &[text("width=0.3;height=0.1"), num(2.0)])
        .expect("starts");
    r.run(2.0);
    r.io.usbl = false;
    r.io.dvl = false;
    assert_eq!(
        r.until_end(o, 600.0).map(|e| e.0),
        Some(fail("lost navigation"))
    );

    // On the pattern's first track, then the vehicle stops.
    let mut r = rig();
    let (v, _) = r.survey_from_its_start();
    let (ended, _) = r.until_end(v, 600.0).expect("times out");
    assert_eq!(ended.0, "fail");
    assert!(
        ended.1.starts_with("timeout: ") && ended.1.contains(" of the pattern's "),
        "{}",
        ended.1
    );
}
