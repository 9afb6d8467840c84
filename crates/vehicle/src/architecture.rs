//! The vehicle architecture: the primitives of the catalog's `vehicle` subsystem
//! (`primitives/`, one file each), run from the executive's actions by the AAL's shared
//! skeleton ([`aal::Tasks`]), reporting their events; the navigation, the vision and the
//! thrusters around them.
//!
//! Each enabled primitive instance claims axes: *vertical* (`AchieveAltitude`,
//! `KeepAltitude`, `Surface`, `AbortMission`) and/or *horizontal* (position and heading:
//! `Goto`, `StationKeeping`, `SearchObject`, `Survey`, `Surface` and `AbortMission` hold
//! position). The most recently enabled claimant of an axis drives it. While a horizontal
//! primitive runs and none holds the vertical, the depth the vertical axis was left at is
//! held (a vehicle carrying an object would sink otherwise); an axis nobody claims otherwise
//! gets no force. Monitors (`HeartBeat`, `LowBattery`, `WaterLeakage`, `SurfaceOnLostLink`)
//! claim nothing. Commands (`Vehicle`, `Mode`, `Lights`, `Camera`) act at once.
//!
//! **The visual search**: from a `SearchObject` until the vehicle leaves the target (a
//! `Goto`, `Survey`, `Surface`, `AbortMission` or `Vehicle(OFF)`), the vehicle looks for
//! the characterised target in the camera's frames (the camera is on for it whatever
//! `Camera(…)` said): the `vision` crate's detector on the latest frame, its expected size
//! in pixels from the altitude, its appearance when the characterisation carries one. The
//! detections feed `SearchObject` and the fused target the arm aims at.

use aal::{ActionMsg, EventMsg, Handled, Outcome, Tasks};
use mission::Nanos;

use crate::camera_model::CameraTarget;
use crate::characterization::Characterization;
use crate::context::{Cx, Cycle, Senses, Vehicle, claim, claim_h, secs};
use crate::control::{Allocator, Controller, Goal, Setpoint};
use crate::io::{Image, Measurement, VehicleIo};
use crate::navigator::{NavState, Navigator};
use crate::params::PrimitiveParams;
use crate::primitives::VehiclePrimitive;
use crate::track::{Detection, Track};

/// The vehicle architecture.
pub struct VehicleArchitecture {
    tasks: Tasks<VehiclePrimitive>,
    v: Vehicle,
}

impl VehicleArchitecture {
    /// The architecture around a navigator, controller and allocator. It starts off
    /// (`Vehicle(ON)` switches the thrusters on).
    pub fn new(nav: Navigator, ctl: Controller, alloc: Allocator, params: PrimitiveParams) -> Self {
        Self {
            tasks: Tasks::new("vehicle"),
            v: Vehicle {
                nav,
                ctl,
                alloc,
                params,
                on: false,
                lights: false,
                senses: Senses::default(),
                inbox: Vec::new(),
                last_step: None,
                last_nav: None,
                depth_hold: None,
                detection: None,
                track: None,
                looking_for: None,
                recording: false,
                camera_on: false,
                frames: Vec::new(),
                executive_silence: None,
                failsafe: None,
                cycle: Cycle::default(),
            },
        }
    }

    /// How long the executive has not been heard, as its link measures it (the vehicle task
    /// tells it every cycle); `SurfaceOnLostLink` acts on it.
    pub fn set_executive_silence(&mut self, silence: Option<std::time::Duration>) {
        self.v.executive_silence = silence;
    }

    /// Whether the vehicle is surfacing on its own after a lost link.
    pub fn surfacing_on_lost_link(&self) -> bool {
        self.v.failsafe.is_some()
    }

    /// `SurfaceOnLostLink`: when the executive has been silent for longer than a running
    /// watch's timeout, every running primitive ends (failed, the watch ok, each with the
    /// reason) and the vehicle surfaces by itself. The events are sent as any others; an
    /// executive cut off from the vehicle does not get them (it fails the vehicle's running
    /// primitives on its own when the vehicle falls silent).
    fn lost_link(&mut self, now: Nanos, events: &mut Vec<EventMsg>) {
        let Some(silence) = self.v.executive_silence else {
            return;
        };
        let s = silence.as_secs_f64();
        let tripped = self.tasks.iter().any(
            |i| matches!(&i.primitive, VehiclePrimitive::SurfaceOnLostLink(w) if s > w.timeout),
        );
        if !tripped {
            return;
        }
        self.tasks.end_all(now, events, |p| match p {
            VehiclePrimitive::SurfaceOnLostLink(_) => Outcome::ok_because(format!(
                "no word from the executive for {s:.1} s: the vehicle surfaces"
            )),
            _ => Outcome::fail(format!(
                "the link to the executive is lost ({s:.1} s): the vehicle surfaces"
            )),
        });
        self.v.looking_for = None;
        self.v.failsafe = Some(None);
    }

    /// The last navigation estimate.
    pub fn navigation(&self) -> Option<NavState> {
        self.v.last_nav
    }

    /// The camera's detection of the last control cycle, placed on the seabed (`None` when
    /// the camera saw nothing then, or the altitude is unknown).
    pub fn detection(&self) -> Option<Detection> {
        self.v.detection
    }

    /// The fused estimate of the target the camera saw last (its stamp is its latest
    /// detection's): what the vehicle publishes for the arm.
    pub fn target(&self) -> Option<Detection> {
        self.v.track.map(|t| t.estimate)
    }

    /// The target the vision looks for in the camera's frames, if any.
    pub fn looking_for(&self) -> Option<&Characterization> {
        self.v.looking_for.as_ref()
    }

    /// Tasks running now.
    pub fn active_tasks(&self) -> Vec<u32> {
        self.tasks.ids()
    }

    /// Applies an action from the executive. Returns the events it causes at once (a
    /// primitive that cannot start fails with the reason).
    pub fn handle(&mut self, now: Nanos, a: &ActionMsg, io: &mut dyn VehicleIo) -> Vec<EventMsg> {
        let handled = self.tasks.handle(now, a, &mut Cx { v: &mut self.v, io });
        match handled {
            Handled::Enabled => {
                // The executive is back in charge: the vehicle's own surfacing ends. A new
                // claimant of an axis keeps the loops' integrators: they hold the current's
                // drag and the buoyancy, which do not change with the primitive (resetting
                // them at each hand-over let the vehicle drift 5-10 cm downstream before it
                // settled again).
                self.v.failsafe = None;
                self.v.switch_camera(io);
                Vec::new()
            }
            Handled::Refused(e) => vec![*e],
            Handled::Disabled | Handled::Executed => Vec::new(),
        }
    }

    /// One control step at `now`: measurements in, navigation, the primitives' goals and
    /// outcomes, thrusters out. Returns the events of primitives that ended.
    pub fn step(&mut self, now: Nanos, io: &mut dyn VehicleIo) -> Vec<EventMsg> {
        let v = &mut self.v;
        io.measurements(&mut v.inbox);
        for m in v.inbox.drain(..) {
            match m {
                Measurement::Safety {
                    battery,
                    leak,
                    stamp,
                    ..
                } => {
                    v.senses.battery = Some(battery);
                    v.senses.battery_first.get_or_insert((stamp, battery));
                    v.senses.leak |= leak;
                }
                Measurement::Usbl { .. } => v.senses.last_usbl_arrival = Some(now),
                Measurement::Altitude {
                    altitude: Some(_), ..
                } => v.senses.altitude_seen = Some(now),
                _ => {}
            }
            v.nav.measure(m);
        }
        let nav = v.nav.estimate(now);
        v.last_nav = Some(nav);
        v.switch_camera(io);
        io.images(&mut v.frames);
        // The latest frame only: an older one shows where the vehicle was.
        let latest = v.frames.drain(..).next_back();
        if let Some(frame) = latest {
            v.senses.looked = v.looking_for.is_some();
            v.senses.target = v.see(frame, &nav);
        }
        // This cycle's camera detection, placed on the seabed (the arm refines its target
        // with it).
        v.detection = v.senses.target.zip(nav.altitude).and_then(|(t, alt)| {
            // The echo sounder measures along the body's z.
            let seabed = nav.position[2] + alt * nav.rpy[0].cos() * nav.rpy[1].cos();
            let position = v.params.camera.on_seabed(
                t.centroid,
                nav.position,
                nav.rpy,
                seabed - v.params.target_height,
            )?;
            Some(Detection {
                stamp: now,
                position,
                orientation: t.orientation + nav.rpy[2],
                size: t.size,
            })
        });
        if let Some(d) = v.detection {
            let p = &v.params;
            Track::update(&mut v.track, d, p.track_gate, p.track_window, secs(30.0));
        }
        let dt = v.last_step.map_or(0.1, |t| {
            (now.saturating_sub(t) as f64 * 1e-9).clamp(1e-3, 1.0)
        });
        v.last_step = Some(now);

        let mut events = Vec::new();
        self.lost_link(now, &mut events);
        let v = &mut self.v;
        let p = &v.params;
        // Lost: it had a fix and its σ has grown past the limit. Before the first fix the
        // position is unknown, not lost (the primitives wait for it).
        let lost =
            nav.valid && nav.position_sigma[0].max(nav.position_sigma[1]) > p.max_position_sigma;
        v.cycle = Cycle {
            nav,
            lost,
            dt,
            vertical: None,
            horizontal: None,
        };
        self.tasks.step(now, &mut Cx { v, io }, &mut events);
        let v = &mut self.v;
        v.senses.target = None;
        v.senses.looked = false;
        let Cycle {
            mut vertical,
            mut horizontal,
            ..
        } = v.cycle;

        // Surfacing on its own: up, holding the position it had when it knew it.
        if let Some(hold) = &mut v.failsafe {
            vertical = claim(vertical, 0, Setpoint::Position(0.0));
            if nav.valid {
                let pos = *hold.get_or_insert([nav.position[0], nav.position[1]]);
                horizontal = claim_h(horizontal, 0, pos, Setpoint::Position(nav.rpy[2]));
            }
        }
        // A primitive moving in the plane with none holding the vertical holds the depth the
        // vertical axis was left at (carrying an object, the vehicle would otherwise sink).
        match (vertical, horizontal) {
            (Some(_), _) => v.depth_hold = Some(nav.position[2]),
            (None, Some(_)) => {
                let d = *v.depth_hold.get_or_insert(nav.position[2]);
                vertical = Some((0, Setpoint::Position(d)));
            }
            (None, None) => {}
        }
        let goal = Goal {
            north_east: horizontal.map(|(_, ne, _)| ne),
            horizontal_velocity: [0.0; 2],
            depth: vertical.map_or(Setpoint::Off, |(_, s)| s),
            yaw: horizontal.map_or(Setpoint::Off, |(_, _, y)| y),
        };
        let commands = if v.on && (horizontal.is_some() || vertical.is_some()) {
            let mut wrench = v.ctl.wrench(&goal, &nav, dt);
            if horizontal.is_none() {
                wrench[0] = 0.0;
                wrench[1] = 0.0;
                wrench[5] = 0.0;
            }
            let thrusts = v.alloc.thrusts(wrench);
            v.alloc.commands(&thrusts)
        } else {
            vec![0.0; v.alloc.len()]
        };
        io.set_thrusters(&commands);
        events
    }
}

impl Vehicle {
    /// The target in `frame`, if the vision looks for one and sees it: the best candidate
    /// of the characterised size at the altitude `nav` gives (the frame is this cycle's, so
    /// its pose is the estimate's).
    pub(crate) fn see(&self, frame: Image, nav: &NavState) -> Option<CameraTarget> {
        let what = self.looking_for.as_ref()?;
        let altitude = nav.altitude?;
        let image = vision::GrayImage::from_raw(frame.width, frame.height, frame.pixels)?;
        let camera = self.params.camera.camera();
        // The echo sounder measures along the body's z; from the camera down to the
        // target's top, along the optical axis.
        let tilt = (nav.rpy[0].cos() * nav.rpy[1].cos()).max(0.5);
        let range = (altitude * tilt - camera.mount[2] - self.params.target_height) / tilt;
        if range < 0.1 {
            return None;
        }
        let scale = camera.intrinsics.f / range;
        let best = vision::find(
            &image,
            [what.size[0] * scale, what.size[1] * scale],
            what.appearance.as_ref(),
            &vision::Options::default(),
        )
        .into_iter()
        .next()?;
        Some(CameraTarget {
            centroid: best.centroid,
            size: best.size,
            orientation: best.axis,
        })
    }
}
