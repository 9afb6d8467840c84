//! The vehicle architecture: the primitives of the catalog's `vehicle` subsystem, run from the
//! executive's actions, reporting their events.
//!
//! Each enabled primitive instance claims axes: *vertical* (`AchieveAltitude`,
//! `KeepAltitude`, `Surface`, `AbortMission`) and/or *horizontal* (position and heading:
//! `Goto`, `StationKeeping`, `SearchObject`, `Surface` and `AbortMission` hold position).
//! The most recently enabled claimant of an axis drives it. While a horizontal primitive
//! runs and none holds the vertical, the depth the vertical axis was left at is held (a
//! vehicle carrying an object would sink otherwise); an axis nobody claims otherwise gets
//! no force. Monitors (`HeartBeat`, `LowBattery`, `WaterLeakage`) claim nothing. Commands
//! (`Vehicle`, `Mode`, `Lights`, `Camera`) act at once.
//!
//! **The visual search**: from a `SearchObject` until the vehicle leaves the target (a
//! `Goto`, `Survey`, `Surface`, `AbortMission` or `Vehicle(OFF)`), the vehicle looks for
//! the characterised target in the camera's frames (the camera is on for it whatever
//! `Camera(…)` said): the `vision` crate's detector on the latest frame, its expected size
//! in pixels from the altitude, its appearance when the characterisation carries one. The
//! detections feed `SearchObject` and the fused target the arm aims at.

use aal::{ActionMsg, EventMsg};
use mission::{Nanos, TaskId, TaskOutcome, Verb};
use serde::{Deserialize, Serialize};

use crate::control::{Allocator, ControlParams, Controller, Goal, Setpoint};
use crate::io::{Image, Measurement, VehicleIo};
use crate::navigator::{Mode, NavState, Navigator};

/// The primitives this architecture provides (the AAL checks missions against it).
pub const PRIMITIVES: &[&str] = &[
    "Vehicle",
    "Mode",
    "Lights",
    "Camera",
    "HeartBeat",
    "AchieveAltitude",
    "KeepAltitude",
    "Goto",
    "SearchObject",
    "Survey",
    "StationKeeping",
    "Surface",
    "LowBattery",
    "WaterLeakage",
    "SurfaceOnLostLink",
    "AbortMission",
];

/// Tolerances, speeds and time limits of the primitives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrimitiveParams {
    /// Altitude tolerance (m) and how long it must hold (s).
    pub altitude_tolerance: [f64; 2],
    /// Horizontal position tolerance for `Goto` (m).
    pub position_tolerance: f64,
    /// `Goto`'s speed over ground (m/s).
    pub goto_speed: f64,
    /// The position loop's gain (1/s) `Goto` limits its speed with: the controller's
    /// `kp_position` for surge and sway.
    pub goto_gain: f64,
    /// Depth at which `Surface` is done (m).
    pub surface_depth: f64,
    /// `Goto` gives up after distance / `min_progress` + `slack` seconds.
    pub min_progress: f64,
    /// Seconds added to every time limit.
    pub slack: f64,
    /// `KeepAltitude` fails after this long without an altitude (s).
    pub altitude_lost: f64,
    /// `SearchObject`: the share of the camera's footprint on the seabed by which the
    /// spiral's neighbouring turns overlap (0..1): the spacing of the turns is the
    /// footprint's short side times (1 − overlap), so drifting off the path by less than
    /// half the overlap leaves no hole.
    pub search_overlap: f64,
    /// `SearchObject`'s speed along its path (m/s).
    pub search_speed: f64,
    /// The search path's point advances only while the vehicle is within this of it (m):
    /// in a current the vehicle falls behind, it does not cut across the pattern.
    pub search_lead: f64,
    /// `SearchObject` gives up after the path's length / speed × this factor + `slack`.
    pub search_time_factor: f64,
    /// Once the target is confirmed, `SearchObject` fails if the vehicle has not put it at
    /// the work point within this (s).
    pub place_time: f64,
    /// A detection matches when the length/width ratio is within this fraction of the
    /// characterisation's and the orientation within this angle (rad). The default angle
    /// (90°) accepts any heading: a mosaic's orientation is not the object's once it has
    /// been moved, and the arm turns the jaws to the heading the camera sees.
    pub match_tolerance: [f64; 2],
    /// Navigation is lost when a position σ exceeds this (m), once it has had a fix.
    pub max_position_sigma: f64,
    /// Before the navigator's first absolute fix (GPS at the surface, or USBL), a primitive
    /// that needs the position waits for one this long (s), then fails `no position fix`.
    pub fix_wait: f64,
    /// Camera frames showing a target that confirm it (the vehicle stops over a candidate
    /// until then).
    pub confirmations: u32,
    /// Frames without the candidate after which `SearchObject` gives it up and flies on.
    pub candidate_patience: u32,
    /// Where `SearchObject` leaves a confirmed target, in the body frame (m forward,
    /// starboard): the arm's workspace. `None`: report ok at confirmation, wherever the
    /// target is in the image.
    pub work_point: Option<[f64; 2]>,
    /// Once the target is confirmed, `SearchObject` turns the vehicle along the target's
    /// long axis (the nearer of its two headings) before placing it: the arm's tool leans
    /// 30-40° from the vertical in its grasp poses, so with the wrist turned far the fingers
    /// are at different heights and one lands on the object; along the axis the wrist
    /// stays near zero. `false`: hold the heading of the search.
    pub align_with_target: bool,
    /// Within this horizontal distance (m) of the place that puts the target at the work
    /// point, `SearchObject` reports ok.
    pub work_tolerance: f64,
    /// `Survey`'s speed along its tracks (m/s).
    pub survey_speed: f64,
    /// `Survey` refuses an area whose pattern would take the battery below this state of
    /// charge (0..1) at the rate it has drained so far.
    pub survey_reserve: f64,
    /// The downward camera, to place a detection on the seabed. Not read from a parameter
    /// file: a run takes it from the vehicle description the simulator renders with
    /// (`bridge::camera_model`), so the two cannot disagree.
    #[serde(skip)]
    pub camera: CameraModel,
    /// Height of the target's top above the seabed (m): the camera sees its top face, so a
    /// detection's centroid is placed where the camera's ray meets that plane (at the
    /// image's edge, projecting to the seabed put it 3-4 cm too far out).
    pub target_height: f64,
    /// A detection within this of the tracked target is fused into it (m).
    pub track_gate: f64,
    /// The tracked target is the mean of about this many last detections.
    pub track_window: u32,
}

/// A downward-looking pinhole camera, as mounted on the vehicle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Its position in the body frame (m); its optical axis is the body's z (down), the
    /// image's u starboard, v aft.
    pub position: [f64; 3],
    /// Image size (px).
    pub resolution: [f64; 2],
    /// Horizontal field of view (rad).
    pub hfov: f64,
    /// Radial distortion k1, k2 of normalised coordinates.
    #[serde(default)]
    pub distortion: [f64; 2],
}

/// A target the vehicle's vision found in a camera frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraTarget {
    /// Centroid (px; u starboard, v aft).
    pub centroid: [f64; 2],
    /// Length and width (px).
    pub size: [f64; 2],
    /// Orientation of the long axis (rad, relative to the vehicle's heading).
    pub orientation: f64,
}

impl Default for CameraModel {
    /// The Girona 500's camera as the simulator mounts it.
    fn default() -> Self {
        Self {
            position: [0.3, 0.0, 0.5],
            resolution: [640.0, 480.0],
            hfov: 70f64.to_radians(),
            distortion: [0.0, 0.0],
        }
    }
}

impl CameraModel {
    /// The geometry (`camera::Camera`, the one the simulator renders with and the mosaic
    /// places images with) at this mount.
    pub fn camera(&self) -> camera::Camera {
        let [w, h] = self.resolution;
        camera::Camera {
            intrinsics: camera::Intrinsics::from_hfov(
                w as u32,
                h as u32,
                self.hfov,
                self.distortion,
            ),
            mount: self.position,
        }
    }

    /// The camera's footprint on a flat seabed at `altitude` below the vehicle's origin,
    /// looking straight down (m): along the body's x (the image's height) and y (its width).
    pub fn footprint(&self, altitude: f64) -> [f64; 2] {
        self.camera().footprint(altitude)
    }

    /// Where a detection at `centroid` (px) lies on a flat seabed at depth `seabed` (m),
    /// seen from a vehicle at `position` (NED, m) with attitude `rpy` (rad): the pixel's
    /// ray through the camera, turned into the mission frame, meets the seabed plane.
    /// `None` when the ray does not point down to it.
    pub fn on_seabed(
        &self,
        centroid: [f64; 2],
        position: [f64; 3],
        rpy: [f64; 3],
        seabed: f64,
    ) -> Option<[f64; 2]> {
        self.camera()
            .to_seabed(&camera::Pose { position, rpy }, seabed, centroid)
    }
}

impl Default for PrimitiveParams {
    fn default() -> Self {
        Self {
            altitude_tolerance: [0.25, 2.0],
            position_tolerance: 0.5,
            goto_speed: 0.35,
            goto_gain: ControlParams::default().kp_position[0],
            surface_depth: 0.5,
            min_progress: 0.1,
            slack: 60.0,
            altitude_lost: 5.0,
            search_overlap: 0.3,
            search_speed: 0.3,
            search_lead: 0.4,
            search_time_factor: 2.0,
            place_time: 90.0,
            match_tolerance: [0.3, 90f64.to_radians()],
            max_position_sigma: 5.0,
            fix_wait: 60.0,
            confirmations: 3,
            candidate_patience: 6,
            work_point: Some([0.85, -0.05]),
            align_with_target: true,
            work_tolerance: 0.03,
            camera: CameraModel::default(),
            target_height: 0.1,
            survey_speed: 0.3,
            survey_reserve: 0.25,
            track_gate: 0.3,
            track_window: 30,
        }
    }
}

/// A target description from the HMI: `width=…;height=…;orientation=…[;appearance=…]`,
/// sizes in metres (`instantiate` converts the HMI's pixels with the mosaic's georeference),
/// the orientation in degrees in the mission frame, the appearance a grid cropped from the
/// mosaic (`vision::Appearance`'s text). Other keys (the HMI's grasp points) are ignored.
#[derive(Clone, Debug, PartialEq)]
pub struct Characterization {
    /// Length and width (m; the longer side first).
    pub size: [f64; 2],
    /// Long over short side.
    pub aspect: f64,
    /// Heading of the long axis in the mission frame (rad).
    pub orientation: f64,
    /// What the target looks like, if the HMI cropped it from the mosaic.
    pub appearance: Option<vision::Appearance>,
}

/// The largest target side `SearchObject` looks for (m): the arm grasps objects, and a
/// larger number is the HMI's pixels left unconverted.
pub const MAX_TARGET_SIZE: f64 = 5.0;

impl Characterization {
    /// Parses `width=0.19;height=0.3;orientation=-15.2551[;appearance=16x10:…]` (any order;
    /// metres, degrees); the error says what is wrong.
    pub fn parse(s: &str) -> Result<Self, String> {
        let mut w = None;
        let mut h = None;
        let mut o = None;
        let mut appearance = None;
        for part in s.split(';').filter(|p| !p.trim().is_empty()) {
            let Some((k, v)) = part.split_once('=') else {
                return Err(format!("`{part}` is not key=value"));
            };
            let number = || {
                v.trim()
                    .replace(',', ".")
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("{} = `{}` is not a number", k.trim(), v.trim()))
            };
            match k.trim() {
                "width" => w = Some(number()?),
                "height" => h = Some(number()?),
                "orientation" => o = Some(number()?.to_radians()),
                "appearance" => {
                    appearance = Some(vision::Appearance::decode(v).map_err(|e| e.to_string())?);
                }
                _ => {}
            }
        }
        let (Some(w), Some(h)) = (w, h) else {
            return Err("no width or no height".into());
        };
        if !(w > 0.0 && h > 0.0 && w <= MAX_TARGET_SIZE && h <= MAX_TARGET_SIZE) {
            // The HMI's pixels are converted by `instantiate` with the mosaic's georeference.
            return Err(format!("{w} x {h} is not metres in (0, {MAX_TARGET_SIZE}]"));
        }
        Ok(Self {
            size: [w.max(h), w.min(h)],
            aspect: w.max(h) / w.min(h),
            orientation: o.unwrap_or(0.0),
            appearance,
        })
    }

    fn matches(&self, t: &CameraTarget, heading: f64, tol: [f64; 2]) -> bool {
        let [l, w] = t.size;
        if !(l > 0.0 && w > 0.0) {
            return false;
        }
        let aspect = l.max(w) / l.min(w);
        let angle = axis_difference(t.orientation + heading, self.orientation);
        (aspect - self.aspect).abs() <= tol[0] * self.aspect && angle <= tol[1]
    }
}

/// The difference between two headless axes (rad, in [0, π/2]).
fn axis_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d)
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    AchieveAltitude {
        target: f64,
        since: Option<Nanos>,
    },
    KeepAltitude {
        target: f64,
    },
    Goto {
        target: [f64; 2],
        deadline: Nanos,
    },
    SearchObject {
        what: Characterization,
        centre: [f64; 2],
        radius: f64,
        /// The spiral (planned at the first altitude: the camera's footprint follows from
        /// it), and how far along it the path's point is (m).
        path: Option<Path>,
        along: f64,
        seen: u32,
        /// The matching detections of the candidate, placed in the mission frame (summed).
        fixes: [f64; 2],
        /// A target seen but not confirmed yet: where (the latest detection), and the frames
        /// since that did not show it. The vehicle stops over it until it is confirmed or
        /// given up.
        candidate: Option<([f64; 2], u32)>,
        /// Confirmed: the target's position and the heading to hold, and when.
        found: Option<([f64; 2], f64)>,
        found_at: Nanos,
        deadline: Nanos,
    },
    Survey {
        /// The pattern, and how far along it the path's point is (m).
        path: Path,
        along: f64,
        /// The path's start was reached (the approach is over).
        started: bool,
        deadline: Nanos,
    },
    StationKeeping {
        hold: Option<([f64; 2], f64)>,
    },
    Surface {
        hold: Option<[f64; 2]>,
    },
    HeartBeat {
        deadline: Nanos,
    },
    LowBattery {
        level: f64,
    },
    WaterLeakage,
    /// The vehicle's own safety on a lost link: when the executive is not heard for this long
    /// (s, wall clock), every primitive stops and the vehicle surfaces by itself.
    SurfaceOnLostLink {
        timeout: f64,
    },
}

#[derive(Clone, Debug)]
struct Instance {
    task: u32,
    kind: Kind,
    started: Nanos,
    order: u64,
}

/// What the architecture knows besides navigation.
#[derive(Clone, Copy, Debug, Default)]
struct Senses {
    battery: Option<f64>,
    /// The first battery reading (when, state of charge): the drain rate so far.
    battery_first: Option<(Nanos, f64)>,
    leak: bool,
    last_usbl_arrival: Option<Nanos>,
    target: Option<CameraTarget>,
    /// The vision looked at a frame this cycle (`target` is its finding).
    looked: bool,
    altitude_seen: Option<Nanos>,
}

/// The vehicle architecture.
pub struct VehicleArchitecture {
    nav: Navigator,
    ctl: Controller,
    alloc: Allocator,
    params: PrimitiveParams,
    active: Vec<Instance>,
    order: u64,
    on: bool,
    lights: bool,
    senses: Senses,
    inbox: Vec<Measurement>,
    last_step: Option<Nanos>,
    last_nav: Option<NavState>,
    /// The depth an unclaimed vertical axis holds while a horizontal primitive runs.
    depth_hold: Option<f64>,
    /// The last cycle's camera detection.
    detection: Option<Detection>,
    /// The target the vision looks for (from a `SearchObject` until the vehicle leaves it).
    looking_for: Option<Characterization>,
    /// The mission's `Camera(ON)`.
    recording: bool,
    /// What the camera was last told.
    camera_on: bool,
    /// Frames received this cycle.
    frames: Vec<Image>,
    /// The detections of one target, fused.
    track: Option<Track>,
    /// How long the executive has not been heard (its link's measure; `None`: unknown).
    executive_silence: Option<std::time::Duration>,
    /// Surfacing on its own after a lost link (`SurfaceOnLostLink`), holding this position
    /// once it has one, until the executive starts something again.
    failsafe: Option<Option<[f64; 2]>>,
}

/// One target's detections fused: a running mean over the last
/// [`PrimitiveParams::track_window`] frames of the detections within
/// [`PrimitiveParams::track_gate`] of it. One detection at the image's edge with a noisy
/// altitude was 7 cm off; the mean of a pass over the target is within 1-2 cm.
#[derive(Copy, Clone, Debug, PartialEq)]
struct Track {
    estimate: Detection,
    /// (cos 2θ, sin 2θ) of the long axis, averaged (an axis has no head).
    axis: [f64; 2],
    frames: u32,
}

impl Track {
    fn new(d: Detection) -> Self {
        Self {
            estimate: d,
            axis: [(2.0 * d.orientation).cos(), (2.0 * d.orientation).sin()],
            frames: 1,
        }
    }

    /// Folds `d` in if it is within `gate` of the track; a track older than `stale` (ns)
    /// or farther is replaced.
    fn update(track: &mut Option<Track>, d: Detection, gate: f64, window: u32, stale: Nanos) {
        let Some(t) = track.as_mut() else {
            *track = Some(Track::new(d));
            return;
        };
        let e = &mut t.estimate;
        let near = (d.position[0] - e.position[0]).hypot(d.position[1] - e.position[1]) < gate;
        if !near {
            if d.stamp.saturating_sub(e.stamp) > stale || t.frames < 3 {
                *track = Some(Track::new(d));
            }
            return;
        }
        t.frames += 1;
        let w = 1.0 / f64::from(t.frames.min(window.max(1)));
        let mix = |a: &mut f64, b: f64| *a += w * (b - *a);
        mix(&mut e.position[0], d.position[0]);
        mix(&mut e.position[1], d.position[1]);
        mix(&mut e.size[0], d.size[0]);
        mix(&mut e.size[1], d.size[1]);
        mix(&mut t.axis[0], (2.0 * d.orientation).cos());
        mix(&mut t.axis[1], (2.0 * d.orientation).sin());
        e.orientation = 0.5 * t.axis[1].atan2(t.axis[0]);
        e.stamp = d.stamp;
    }
}

/// A camera detection placed on the seabed.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Detection {
    /// When (the control cycle that read it).
    pub stamp: Nanos,
    /// North, east (m, mission frame).
    pub position: [f64; 2],
    /// The long axis' heading in the mission frame (rad).
    pub orientation: f64,
    /// Length and width in the image (px).
    pub size: [f64; 2],
}

fn secs(s: f64) -> Nanos {
    (s.max(0.0) * 1e9) as Nanos
}

impl VehicleArchitecture {
    /// The architecture around a navigator, controller and allocator. It starts off
    /// (`Vehicle(ON)` switches the thrusters on).
    pub fn new(nav: Navigator, ctl: Controller, alloc: Allocator, params: PrimitiveParams) -> Self {
        Self {
            nav,
            ctl,
            alloc,
            params,
            active: Vec::new(),
            order: 0,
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
        }
    }

    /// How long the executive has not been heard, as its link measures it (the vehicle task
    /// tells it every cycle); `SurfaceOnLostLink` acts on it.
    pub fn set_executive_silence(&mut self, silence: Option<std::time::Duration>) {
        self.executive_silence = silence;
    }

    /// Whether the vehicle is surfacing on its own after a lost link.
    pub fn surfacing_on_lost_link(&self) -> bool {
        self.failsafe.is_some()
    }

    /// `SurfaceOnLostLink`: when the executive has been silent for longer than a running
    /// watch's timeout, every running primitive ends (failed, the watch ok, each with the
    /// reason) and the vehicle surfaces by itself. The events are sent as any others; an
    /// executive cut off from the vehicle does not get them (it fails the vehicle's running
    /// primitives on its own when the vehicle falls silent).
    fn lost_link(&mut self, now: Nanos, events: &mut Vec<EventMsg>) {
        let Some(silence) = self.executive_silence else {
            return;
        };
        let s = silence.as_secs_f64();
        let tripped = self
            .active
            .iter()
            .any(|i| matches!(i.kind, Kind::SurfaceOnLostLink { timeout } if s > timeout));
        if !tripped {
            return;
        }
        for inst in self.active.drain(..) {
            let (outcome, why) = match inst.kind {
                Kind::SurfaceOnLostLink { .. } => (
                    TaskOutcome::Ok,
                    format!("no word from the executive for {s:.1} s: the vehicle surfaces"),
                ),
                _ => (
                    TaskOutcome::Fail,
                    format!("the link to the executive is lost ({s:.1} s): the vehicle surfaces"),
                ),
            };
            events.push(EventMsg::outcome(TaskId(inst.task), outcome, &why, now));
        }
        self.looking_for = None;
        self.failsafe = Some(None);
    }

    /// `Survey(north_min, east_min, north_max, east_max, altitude, overlap)`: the lawnmower
    /// over the rectangle whose tracks are the camera's footprint at `altitude` less
    /// `overlap` apart, or why it cannot be flown.
    fn plan_survey(&self, now: Nanos, a: &ActionMsg) -> Result<Kind, String> {
        let p = &self.params;
        let args: Option<Vec<f64>> = (0..6).map(|i| a.number_arg(i)).collect();
        let usage = "bad arguments: Survey(north_min, east_min, north_max, east_max, altitude > 0, overlap in [0, 0.9])";
        let Some(&[n0, e0, n1, e1, altitude, overlap]) = args.as_deref() else {
            return Err(usage.into());
        };
        if ![n0, e0, n1, e1, altitude, overlap]
            .iter()
            .all(|x| x.is_finite())
            || altitude <= 0.0
            || !(0.0..=0.9).contains(&overlap)
        {
            return Err(usage.into());
        }
        if !(n1 > n0 && e1 > e0) {
            return Err(format!(
                "empty survey area: north {n0}..{n1}, east {e0}..{e1} (the maxima must be above the minima)"
            ));
        }
        let footprint = p.camera.footprint(altitude);
        let path = Path::lawnmower([n0, e0], [n1, e1], footprint, overlap);
        let here = self
            .last_nav
            .map_or([n0, e0], |n| [n.position[0], n.position[1]]);
        let approach = (here[0] - path.at(0.0)[0]).hypot(here[1] - path.at(0.0)[1]);
        let duration = path.length() / p.survey_speed + approach / p.goto_speed;
        // The battery: at the rate it has drained so far, would the pattern leave the reserve?
        if let (Some(level), Some((t0, first))) = (self.senses.battery, self.senses.battery_first) {
            let elapsed = now.saturating_sub(t0) as f64 * 1e-9;
            if elapsed > 30.0 && first > level {
                let rate = (first - level) / elapsed;
                let after = level - rate * duration;
                if after < p.survey_reserve {
                    return Err(format!(
                        "the survey cannot be flown within the battery: its {:.0} m pattern takes about {:.0} s, which at {:.3} %/s would leave {:.0} % (the reserve is {:.0} %)",
                        path.length(),
                        duration,
                        rate * 100.0,
                        after * 100.0,
                        p.survey_reserve * 100.0
                    ));
                }
            }
        }
        Ok(Kind::Survey {
            path,
            along: 0.0,
            started: false,
            deadline: now + secs(approach / p.min_progress + p.slack),
        })
    }

    /// The last navigation estimate.
    pub fn navigation(&self) -> Option<NavState> {
        self.last_nav
    }

    /// The camera's detection of the last control cycle, placed on the seabed (`None` when
    /// the camera saw nothing then, or the altitude is unknown).
    pub fn detection(&self) -> Option<Detection> {
        self.detection
    }

    /// The fused estimate of the target the camera saw last (its stamp is its latest
    /// detection's): what the vehicle publishes for the arm.
    pub fn target(&self) -> Option<Detection> {
        self.track.map(|t| t.estimate)
    }

    /// The target the vision looks for in the camera's frames, if any.
    pub fn looking_for(&self) -> Option<&Characterization> {
        self.looking_for.as_ref()
    }

    /// The camera on while the mission records or the vision looks for a target.
    fn switch_camera(&mut self, io: &mut dyn VehicleIo) {
        let on = self.recording || self.looking_for.is_some();
        if on != self.camera_on {
            self.camera_on = on;
            io.set_camera(on);
        }
    }

    /// The target in `frame`, if the vision looks for one and sees it: the best candidate
    /// of the characterised size at the altitude `nav` gives (the frame is this cycle's, so
    /// its pose is the estimate's).
    fn see(&self, frame: Image, nav: &NavState) -> Option<CameraTarget> {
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

    /// Tasks running now.
    pub fn active_tasks(&self) -> Vec<u32> {
        self.active.iter().map(|i| i.task).collect()
    }

    /// Applies an action from the executive. Returns the events it causes at once (a
    /// primitive that cannot start fails with the reason).
    pub fn handle(&mut self, now: Nanos, a: &ActionMsg, io: &mut dyn VehicleIo) -> Vec<EventMsg> {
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
                match (name, a.text_arg(0).as_deref()) {
                    ("Vehicle", Some("ON")) => self.on = true,
                    ("Vehicle", Some("OFF")) => {
                        self.on = false;
                        self.looking_for = None;
                        io.set_thrusters(&vec![0.0; self.alloc.len()]);
                    }
                    ("Lights", Some(s @ ("ON" | "OFF"))) => {
                        self.lights = s == "ON";
                        io.set_lights(self.lights);
                    }
                    ("Camera", Some(s @ ("ON" | "OFF"))) => {
                        self.recording = s == "ON";
                        self.switch_camera(io);
                    }
                    ("Mode", Some(m)) => match Mode::from_symbol(m) {
                        Some(mode) => self.nav.set_mode(mode),
                        None => return fail(&format!("unknown navigation mode {m}")),
                    },
                    // A command the vehicle does not run (or with an argument it does not
                    // know): the executive reports the failure; the command's own net does not
                    // wait for it, so it is counted as an unexpected event.
                    (other, arg) => {
                        return fail(&format!(
                            "the vehicle has no command {other}({})",
                            arg.unwrap_or_default()
                        ));
                    }
                }
                Vec::new()
            }
            Ok(Verb::Enable) => {
                let p = &self.params;
                let nav = self.last_nav;
                let kind = match name {
                    "AchieveAltitude" => match a.number_arg(0) {
                        Some(t) if t > 0.0 => Kind::AchieveAltitude {
                            target: t,
                            since: None,
                        },
                        _ => return fail("bad arguments: AchieveAltitude(altitude > 0)"),
                    },
                    "KeepAltitude" => match a.number_arg(0) {
                        Some(t) if t > 0.0 => Kind::KeepAltitude { target: t },
                        _ => return fail("bad arguments: KeepAltitude(altitude > 0)"),
                    },
                    "Goto" => match (a.number_arg(0), a.number_arg(1)) {
                        (Some(x), Some(y)) => {
                            let d = nav.map_or(0.0, |n| {
                                ((x - n.position[0]).powi(2) + (y - n.position[1]).powi(2)).sqrt()
                            });
                            Kind::Goto {
                                target: [x, y],
                                deadline: now + secs(d / p.min_progress + p.slack),
                            }
                        }
                        _ => return fail("bad arguments: Goto(x, y)"),
                    },
                    "SearchObject" => {
                        let what = a
                            .text_arg(0)
                            .ok_or_else(|| "no characterisation".to_string())
                            .and_then(|t| Characterization::parse(&t));
                        let radius = a.number_arg(1).unwrap_or(2.0);
                        match what {
                            Err(why) => {
                                return fail(&format!("bad SearchObject target: {why}"));
                            }
                            _ if !(radius.is_finite() && (0.0..=100.0).contains(&radius)) => {
                                return fail("bad arguments: SearchObject radius in [0, 100] m");
                            }
                            Ok(what) => Kind::SearchObject {
                                what,
                                centre: nav.map_or([0.0; 2], |n| [n.position[0], n.position[1]]),
                                radius,
                                path: None,
                                along: 0.0,
                                seen: 0,
                                fixes: [0.0; 2],
                                candidate: None,
                                found: None,
                                found_at: now,
                                deadline: now,
                            },
                        }
                    }
                    "Survey" => match self.plan_survey(now, a) {
                        Ok(kind) => kind,
                        Err(why) => return fail(&why),
                    },
                    "StationKeeping" => Kind::StationKeeping { hold: None },
                    "Surface" | "AbortMission" => Kind::Surface { hold: None },
                    "HeartBeat" => match a.number_arg(0) {
                        Some(t) if t >= 0.0 => Kind::HeartBeat {
                            deadline: now + secs(t),
                        },
                        _ => return fail("bad arguments: HeartBeat(timeout ≥ 0)"),
                    },
                    "LowBattery" => match a.number_arg(0) {
                        Some(l) => Kind::LowBattery { level: l / 100.0 },
                        None => return fail("bad arguments: LowBattery(level %)"),
                    },
                    "WaterLeakage" => Kind::WaterLeakage,
                    "SurfaceOnLostLink" => match a.number_arg(0) {
                        Some(t) if t > 0.0 => Kind::SurfaceOnLostLink { timeout: t },
                        _ => return fail("bad arguments: SurfaceOnLostLink(timeout > 0)"),
                    },
                    other => {
                        return fail(&format!("primitive {other} is not provided by the vehicle"));
                    }
                };
                self.order += 1;
                // The executive is back in charge: the vehicle's own surfacing ends.
                self.failsafe = None;
                // A new claimant of an axis keeps the loops' integrators: they hold the
                // current's drag and the buoyancy, which do not change with the primitive
                // (resetting them at each hand-over let the vehicle drift 5-10 cm
                // downstream before it settled again).
                self.active.retain(|i| i.task != a.task);
                match &kind {
                    Kind::SearchObject { what, .. } => self.looking_for = Some(what.clone()),
                    Kind::Goto { .. } | Kind::Survey { .. } | Kind::Surface { .. } => {
                        self.looking_for = None;
                    }
                    _ => {}
                }
                self.switch_camera(io);
                self.active.push(Instance {
                    task: a.task,
                    kind,
                    started: now,
                    order: self.order,
                });
                Vec::new()
            }
            // A code this architecture does not speak (a newer or broken executive): reported
            // as a failure of the task with the reason, never ignored.
            Err(code) => fail(&format!(
                "unknown verb code {code} for {name}: the vehicle architecture speaks enable, disable and execute"
            )),
        }
    }

    /// One control step at `now`: measurements in, navigation, the primitives' goals and
    /// outcomes, thrusters out. Returns the events of primitives that ended.
    pub fn step(&mut self, now: Nanos, io: &mut dyn VehicleIo) -> Vec<EventMsg> {
        io.measurements(&mut self.inbox);
        for m in self.inbox.drain(..) {
            match m {
                Measurement::Safety {
                    battery,
                    leak,
                    stamp,
                    ..
                } => {
                    self.senses.battery = Some(battery);
                    self.senses.battery_first.get_or_insert((stamp, battery));
                    self.senses.leak |= leak;
                }
                Measurement::Usbl { .. } => self.senses.last_usbl_arrival = Some(now),
                Measurement::Altitude {
                    altitude: Some(_), ..
                } => self.senses.altitude_seen = Some(now),
                _ => {}
            }
            self.nav.measure(m);
        }
        let nav = self.nav.estimate(now);
        self.last_nav = Some(nav);
        self.switch_camera(io);
        io.images(&mut self.frames);
        // The latest frame only: an older one shows where the vehicle was.
        let latest = self.frames.drain(..).next_back();
        if let Some(frame) = latest {
            self.senses.looked = self.looking_for.is_some();
            self.senses.target = self.see(frame, &nav);
        }
        // This cycle's camera detection, placed on the seabed (the arm refines its target
        // with it).
        self.detection = self.senses.target.zip(nav.altitude).and_then(|(t, alt)| {
            // The echo sounder measures along the body's z.
            let seabed = nav.position[2] + alt * nav.rpy[0].cos() * nav.rpy[1].cos();
            let position = self.params.camera.on_seabed(
                t.centroid,
                nav.position,
                nav.rpy,
                seabed - self.params.target_height,
            )?;
            Some(Detection {
                stamp: now,
                position,
                orientation: t.orientation + nav.rpy[2],
                size: t.size,
            })
        });
        if let Some(d) = self.detection {
            let p = &self.params;
            Track::update(&mut self.track, d, p.track_gate, p.track_window, secs(30.0));
        }
        let dt = self.last_step.map_or(0.1, |t| {
            (now.saturating_sub(t) as f64 * 1e-9).clamp(1e-3, 1.0)
        });
        self.last_step = Some(now);

        let mut events = Vec::new();
        self.lost_link(now, &mut events);
        let mut vertical: Option<(u64, Setpoint)> = None;
        let mut horizontal: Option<(u64, [f64; 2], Setpoint)> = None;
        let p = self.params.clone();
        // Lost: it had a fix and its σ has grown past the limit. Before the first fix the
        // position is unknown, not lost (below).
        let lost =
            nav.valid && nav.position_sigma[0].max(nav.position_sigma[1]) > p.max_position_sigma;
        let senses = self.senses;
        let detection = self.detection;
        let track = self.track;
        let mut ended = Vec::new();
        for inst in &mut self.active {
            let order = inst.order;
            let here = [nav.position[0], nav.position[1]];
            let depth_for = |alt: f64| nav.altitude.map(|a| nav.position[2] + a - alt);
            // No fix yet: what moves in the plane waits (it neither drives on a position it
            // does not have nor holds one it would capture wrong) for at most `fix_wait`.
            if !nav.valid
                && matches!(
                    inst.kind,
                    Kind::Goto { .. }
                        | Kind::SearchObject { .. }
                        | Kind::Survey { .. }
                        | Kind::StationKeeping { .. }
                )
            {
                if now.saturating_sub(inst.started) > secs(p.fix_wait) {
                    let why = "no position fix (GPS at the surface, or USBL)";
                    events.push(EventMsg::outcome(
                        TaskId(inst.task),
                        TaskOutcome::Fail,
                        why,
                        now,
                    ));
                    ended.push(inst.task);
                }
                continue;
            }
            let outcome: Option<(TaskOutcome, String)> = match &mut inst.kind {
                Kind::AchieveAltitude { target, since } => {
                    match depth_for(*target) {
                        Some(d) => vertical = claim(vertical, order, Setpoint::Position(d)),
                        // No bottom in sight yet: descend slowly.
                        None => vertical = claim(vertical, order, Setpoint::Velocity(0.2)),
                    }
                    let within = nav
                        .altitude
                        .is_some_and(|a| (a - *target).abs() < p.altitude_tolerance[0]);
                    match (within, *since) {
                        (true, None) => *since = Some(now),
                        (false, _) => *since = None,
                        _ => {}
                    }
                    let timeout = now.saturating_sub(inst.started) > secs(p.slack * 3.0);
                    if since.is_some_and(|s| now - s >= secs(p.altitude_tolerance[1])) {
                        Some((TaskOutcome::Ok, String::new()))
                    } else if timeout {
                        Some((TaskOutcome::Fail, "timeout".into()))
                    } else {
                        None
                    }
                }
                Kind::KeepAltitude { target } => {
                    if let Some(d) = depth_for(*target) {
                        vertical = claim(vertical, order, Setpoint::Position(d));
                    } else {
                        vertical = claim(vertical, order, Setpoint::Velocity(0.0));
                    }
                    let seen = senses.altitude_seen.unwrap_or(inst.started);
                    (now.saturating_sub(seen) > secs(p.altitude_lost))
                        .then(|| (TaskOutcome::Fail, "altitude lost".to_string()))
                }
                Kind::Goto { target, deadline } => {
                    let heading = (target[1] - here[1]).atan2(target[0] - here[0]);
                    let d = ((target[0] - here[0]).powi(2) + (target[1] - here[1]).powi(2)).sqrt();
                    let yaw = if d > 1.0 {
                        Setpoint::Position(heading)
                    } else {
                        Setpoint::Position(nav.rpy[2])
                    };
                    // A point no farther ahead than makes the position loop ask for
                    // `goto_speed` (at full speed, a vehicle carrying an object under its
                    // bow pitched 26° nose down and sank to 1.7 m on the way back).
                    let reach = p.goto_speed / p.goto_gain;
                    let point = if d > reach {
                        let k = reach / d;
                        [
                            here[0] + k * (target[0] - here[0]),
                            here[1] + k * (target[1] - here[1]),
                        ]
                    } else {
                        *target
                    };
                    horizontal = claim_h(horizontal, order, point, yaw);
                    if lost {
                        Some((TaskOutcome::Fail, "lost navigation".into()))
                    } else if d < p.position_tolerance {
                        Some((TaskOutcome::Ok, String::new()))
                    } else if now > *deadline {
                        Some((TaskOutcome::Fail, "timeout".into()))
                    } else {
                        None
                    }
                }
                Kind::SearchObject {
                    what,
                    centre,
                    radius,
                    path,
                    along,
                    seen,
                    fixes,
                    candidate,
                    found,
                    found_at,
                    deadline,
                } => 'search: {
                    let yaw = nav.rpy[2];
                    if path.is_none() {
                        let Some(altitude) = nav.altitude else {
                            break 'search (now.saturating_sub(inst.started)
                                > secs(p.altitude_lost))
                            .then(|| {
                                (
                                    TaskOutcome::Fail,
                                    "no altitude: the camera's footprint is unknown".into(),
                                )
                            });
                        };
                        *centre = here;
                        let planned = Path::search(
                            *centre,
                            *radius,
                            p.camera.footprint(altitude),
                            p.search_overlap,
                        );
                        let limit = planned.length() / p.search_speed.max(0.01)
                            * p.search_time_factor
                            + p.slack;
                        *deadline = now + secs(limit);
                        *path = Some(planned);
                    }
                    let Some(path) = path.as_ref() else {
                        break 'search None;
                    };
                    let matching = senses
                        .target
                        .filter(|tg| what.matches(tg, yaw, p.match_tolerance))
                        .and(detection.map(|d| d.position));
                    let tracked = track.map(|t| t.estimate.position);
                    if found.is_none() {
                        // A candidate is confirmed by `confirmations` frames that show it
                        // before `candidate_patience` frames that do not (a cycle without a
                        // frame changes nothing).
                        match matching {
                            Some(f) => {
                                *seen += 1;
                                fixes[0] += f[0];
                                fixes[1] += f[1];
                                *candidate = Some((f, 0));
                            }
                            None if senses.looked => {
                                let give_up = match candidate.as_mut() {
                                    Some((_, misses)) => {
                                        *misses += 1;
                                        *misses > p.candidate_patience
                                    }
                                    None => true,
                                };
                                if give_up {
                                    *candidate = None;
                                    *seen = 0;
                                    *fixes = [0.0; 2];
                                }
                            }
                            None => {}
                        }
                        let wp = match candidate {
                            // Stop with the candidate under the camera: the frames at 2 Hz
                            // of a vehicle flying on show it whole once or twice.
                            Some((c, _)) => {
                                let m = p.camera.position;
                                let (cy, sy) = (yaw.cos(), yaw.sin());
                                [
                                    c[0] - (cy * m[0] - sy * m[1]),
                                    c[1] - (sy * m[0] + cy * m[1]),
                                ]
                            }
                            None => {
                                // The path's point moves on only while the vehicle keeps up.
                                let point = path.at(*along);
                                if (point[0] - here[0]).hypot(point[1] - here[1]) < p.search_lead {
                                    *along += p.search_speed * dt;
                                }
                                path.at(*along)
                            }
                        };
                        horizontal = claim_h(horizontal, order, wp, Setpoint::Position(yaw));
                        if *seen >= p.confirmations {
                            let n = f64::from(*seen);
                            let mean = [fixes[0] / n, fixes[1] / n];
                            let heading = track.map_or(yaw, |t| {
                                if p.align_with_target {
                                    nearest_axis(t.estimate.orientation, yaw)
                                } else {
                                    yaw
                                }
                            });
                            *found = Some((tracked.unwrap_or(mean), heading));
                            *found_at = now;
                        }
                    } else if let (Some(_), Some(t), Some((target, heading))) =
                        (matching, track, found.as_mut())
                    {
                        // Seen again while being placed: the track's estimate.
                        *target = t.estimate.position;
                        if p.align_with_target {
                            *heading = nearest_axis(t.estimate.orientation, *heading);
                        }
                    }
                    // Confirmed: put the target at the work point, holding the heading.
                    let placed = found.map(|(target, heading)| {
                        let offset = p.work_point.map_or([0.0; 2], |w| {
                            let (c, s) = (heading.cos(), heading.sin());
                            [c * w[0] - s * w[1], s * w[0] + c * w[1]]
                        });
                        let goal = [target[0] - offset[0], target[1] - offset[1]];
                        horizontal = claim_h(horizontal, order, goal, Setpoint::Position(heading));
                        let d = ((goal[0] - here[0]).powi(2) + (goal[1] - here[1]).powi(2)).sqrt();
                        (p.work_point.is_none() || d < p.work_tolerance, d, target)
                    });
                    match placed {
                        Some((true, _, _)) => Some((TaskOutcome::Ok, String::new())),
                        Some((false, d, target))
                            if now.saturating_sub(*found_at) > secs(p.place_time) =>
                        {
                            Some((
                                TaskOutcome::Fail,
                                format!(
                                    "found the target at ({:.2}, {:.2}) but could not place it at the work point: {d:.2} m off after {:.0} s",
                                    target[0], target[1], p.place_time
                                ),
                            ))
                        }
                        _ if lost => Some((TaskOutcome::Fail, "lost navigation".into())),
                        None if *along >= path.length() && candidate.is_none() => Some((
                            TaskOutcome::Fail,
                            format!(
                                "no matching target within {:.1} m of ({:.1}, {:.1}): the search pattern is done",
                                radius, centre[0], centre[1]
                            ),
                        )),
                        None if now > *deadline => Some((
                            TaskOutcome::Fail,
                            format!(
                                "timeout: the search pattern around ({:.1}, {:.1}) was not flown in time ({:.0} of {:.0} m)",
                                centre[0],
                                centre[1],
                                along,
                                path.length()
                            ),
                        )),
                        _ => None,
                    }
                }
                Kind::Survey {
                    path,
                    along,
                    started,
                    deadline,
                } => {
                    let start = path.at(0.0);
                    let to_start = (start[0] - here[0]).hypot(start[1] - here[1]);
                    if !*started && to_start < p.position_tolerance {
                        // On the first track: the pattern's time starts now.
                        *started = true;
                        *deadline = now
                            + secs(path.length() / p.survey_speed * p.search_time_factor + p.slack);
                    }
                    if *started {
                        let point = path.at(*along);
                        if (point[0] - here[0]).hypot(point[1] - here[1]) < p.search_lead {
                            *along = (*along + p.survey_speed * dt).min(path.length());
                        }
                        let wp = path.at(*along);
                        // Along the track: the image's width lies across it.
                        let yaw = path.direction(*along);
                        horizontal = claim_h(horizontal, order, wp, Setpoint::Position(yaw));
                    } else {
                        // The approach, as Goto flies it.
                        let heading = (start[1] - here[1]).atan2(start[0] - here[0]);
                        let reach = p.goto_speed / p.goto_gain;
                        let k = (reach / to_start.max(1e-9)).min(1.0);
                        let point = [
                            here[0] + k * (start[0] - here[0]),
                            here[1] + k * (start[1] - here[1]),
                        ];
                        let yaw = if to_start > 1.0 {
                            heading
                        } else {
                            path.direction(0.0)
                        };
                        horizontal = claim_h(horizontal, order, point, Setpoint::Position(yaw));
                    }
                    let end = path.at(path.length());
                    if lost {
                        Some((TaskOutcome::Fail, "lost navigation".into()))
                    } else if *started
                        && *along >= path.length()
                        && (end[0] - here[0]).hypot(end[1] - here[1]) < p.position_tolerance
                    {
                        Some((TaskOutcome::Ok, String::new()))
                    } else if now > *deadline {
                        Some((
                            TaskOutcome::Fail,
                            if *started {
                                format!(
                                    "timeout: {:.0} of the pattern's {:.0} m flown",
                                    along,
                                    path.length()
                                )
                            } else {
                                format!("timeout: the pattern's start is {to_start:.1} m away")
                            },
                        ))
                    } else {
                        None
                    }
                }
                Kind::StationKeeping { hold } => {
                    let (pos, yaw) = *hold.get_or_insert((here, nav.rpy[2]));
                    horizontal = claim_h(horizontal, order, pos, Setpoint::Position(yaw));
                    lost.then(|| (TaskOutcome::Fail, "lost navigation".to_string()))
                }
                Kind::Surface { hold } => {
                    // Rising needs no position: without a fix it rises without holding one.
                    if nav.valid {
                        let pos = *hold.get_or_insert(here);
                        horizontal =
                            claim_h(horizontal, order, pos, Setpoint::Position(nav.rpy[2]));
                    }
                    vertical = claim(vertical, order, Setpoint::Position(0.0));
                    (nav.position[2] < p.surface_depth).then(|| (TaskOutcome::Ok, String::new()))
                }
                Kind::HeartBeat { deadline } => {
                    if senses.last_usbl_arrival.is_some_and(|t| t >= inst.started) {
                        Some((TaskOutcome::Ok, String::new()))
                    } else if now >= *deadline {
                        Some((TaskOutcome::Fail, "no USBL fix".into()))
                    } else {
                        None
                    }
                }
                Kind::LowBattery { level } => senses
                    .battery
                    .is_some_and(|b| b < *level)
                    .then(|| (TaskOutcome::Ok, String::new())),
                Kind::WaterLeakage => senses.leak.then(|| (TaskOutcome::Ok, String::new())),
                // It acts before this loop (`lost_link`).
                Kind::SurfaceOnLostLink { .. } => None,
            };
            if let Some((e, why)) = outcome {
                events.push(EventMsg::outcome(TaskId(inst.task), e, &why, now));
                ended.push(inst.task);
            }
        }
        // An ended action stops driving (its disable comes from the executive later).
        self.active.retain(|i| !ended.contains(&i.task));
        self.senses.target = None;
        self.senses.looked = false;

        // Surfacing on its own: up, holding the position it had when it knew it.
        if let Some(hold) = &mut self.failsafe {
            vertical = claim(vertical, 0, Setpoint::Position(0.0));
            if nav.valid {
                let pos = *hold.get_or_insert([nav.position[0], nav.position[1]]);
                horizontal = claim_h(horizontal, 0, pos, Setpoint::Position(nav.rpy[2]));
            }
        }
        // A primitive moving in the plane with none holding the vertical holds the depth the
        // vertical axis was left at (carrying an object, the vehicle would otherwise sink).
        match (vertical, horizontal) {
            (Some(_), _) => self.depth_hold = Some(nav.position[2]),
            (None, Some(_)) => {
                let d = *self.depth_hold.get_or_insert(nav.position[2]);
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
        let commands = if self.on && (horizontal.is_some() || vertical.is_some()) {
            let mut wrench = self.ctl.wrench(&goal, &nav, dt);
            if horizontal.is_none() {
                wrench[0] = 0.0;
                wrench[1] = 0.0;
                wrench[5] = 0.0;
            }
            let thrusts = self.alloc.thrusts(wrench);
            self.alloc.commands(&thrusts)
        } else {
            vec![0.0; self.alloc.len()]
        };
        io.set_thrusters(&commands);
        events
    }
}

/// The heading along the axis `axis` (rad, headless) nearest `yaw`.
fn nearest_axis(axis: f64, yaw: f64) -> f64 {
    let d = (axis - yaw).rem_euclid(std::f64::consts::PI);
    if d > std::f64::consts::FRAC_PI_2 {
        yaw + d - std::f64::consts::PI
    } else {
        yaw + d
    }
}

fn claim(cur: Option<(u64, Setpoint)>, order: u64, s: Setpoint) -> Option<(u64, Setpoint)> {
    match cur {
        Some((o, _)) if o > order => cur,
        _ => Some((order, s)),
    }
}

fn claim_h(
    cur: Option<(u64, [f64; 2], Setpoint)>,
    order: u64,
    ne: [f64; 2],
    yaw: Setpoint,
) -> Option<(u64, [f64; 2], Setpoint)> {
    match cur {
        Some((o, _, _)) if o > order => cur,
        _ => Some((order, ne, yaw)),
    }
}

/// A search path: a polyline in the mission frame, walked by arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    points: Vec<[f64; 2]>,
    /// Arc length at each point (m).
    lengths: Vec<f64>,
}

impl Path {
    /// The Archimedean spiral out from `centre`, its turns `pitch` m apart, until it is
    /// `radius` m out; points at most 5 cm apart.
    pub fn spiral(centre: [f64; 2], pitch: f64, radius: f64) -> Self {
        let pitch = pitch.max(0.01);
        let c = pitch / std::f64::consts::TAU;
        let mut points = vec![centre];
        let mut lengths = vec![0.0];
        let mut theta: f64 = 0.0;
        while c * theta < radius && points.len() < 1_000_000 {
            // dθ so that a step is about 5 cm: ds ≈ c·√(1+θ²)·dθ.
            theta += 0.05 / (c * (1.0 + theta * theta).sqrt());
            let r = (c * theta).min(radius);
            let p = [centre[0] + r * theta.cos(), centre[1] + r * theta.sin()];
            let last = points[points.len() - 1];
            lengths.push(lengths[lengths.len() - 1] + (p[0] - last[0]).hypot(p[1] - last[1]));
            points.push(p);
        }
        Self { points, lengths }
    }

    /// `SearchObject`'s pattern: the spiral whose turns are the footprint's short side less
    /// `overlap` apart, out to half a turn beyond `radius`, so that every point of the disc
    /// is within half a turn of the path.
    pub fn search(centre: [f64; 2], radius: f64, footprint: [f64; 2], overlap: f64) -> Self {
        let pitch = footprint[0].min(footprint[1]) * (1.0 - overlap.clamp(0.0, 0.9));
        Self::spiral(centre, pitch, radius + pitch / 2.0)
    }

    /// `Survey`'s pattern over the rectangle from `min` to `max` (north, east; m): tracks
    /// along its longer side, `footprint` (along, across the body; m) less `overlap` apart
    /// across it, the first half a spacing in from the edge so that the footprint reaches
    /// `overlap`/2 of its width beyond each edge; each track runs from edge to edge (the
    /// footprint's length beyond the ends); points at most 5 cm apart.
    pub fn lawnmower(min: [f64; 2], max: [f64; 2], footprint: [f64; 2], overlap: f64) -> Self {
        let size = [max[0] - min[0], max[1] - min[1]];
        // Tracks along `long` (0 north, 1 east), stepping across `short`.
        let (long, short) = if size[0] >= size[1] { (0, 1) } else { (1, 0) };
        let spacing = (footprint[1] * (1.0 - overlap.clamp(0.0, 0.9))).max(0.05);
        let tracks = (size[short] / spacing).ceil().max(1.0) as usize;
        let spacing = size[short] / tracks as f64;
        let mut corners = Vec::with_capacity(2 * tracks);
        for k in 0..tracks {
            let across = min[short] + spacing * (k as f64 + 0.5);
            let (a, b) = if k % 2 == 0 {
                (min[long], max[long])
            } else {
                (max[long], min[long])
            };
            for along in [a, b] {
                let mut p = [0.0; 2];
                p[long] = along;
                p[short] = across;
                corners.push(p);
            }
        }
        Self::polyline(&corners, 0.05)
    }

    /// Straight segments through `corners`, points at most `step` m apart.
    fn polyline(corners: &[[f64; 2]], step: f64) -> Self {
        let mut points = vec![corners[0]];
        let mut lengths = vec![0.0];
        for w in corners.windows(2) {
            let (a, b) = (w[0], w[1]);
            let d = (b[0] - a[0]).hypot(b[1] - a[1]);
            let n = (d / step).ceil().max(1.0) as usize;
            for i in 1..=n {
                let t = i as f64 / n as f64;
                points.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                lengths.push(lengths[lengths.len() - 1] + d / n as f64);
            }
        }
        Self { points, lengths }
    }

    /// The heading of the path `s` m along it (rad; the last segment's beyond its end).
    pub fn direction(&self, s: f64) -> f64 {
        let i = self
            .lengths
            .partition_point(|&l| l <= s)
            .clamp(1, self.points.len().max(2) - 1);
        if self.points.len() < 2 {
            return 0.0;
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        (b[1] - a[1]).atan2(b[0] - a[0])
    }

    /// Where it turns: its first point, each point after which the direction changes, its
    /// last point (for drawing; the path is the straight segments between them).
    pub fn corners(&self) -> Vec<[f64; 2]> {
        let p = &self.points;
        let mut out: Vec<[f64; 2]> = p.first().copied().into_iter().collect();
        for w in p.windows(3) {
            let (a, b, c) = (w[0], w[1], w[2]);
            let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
            let dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]);
            if cross.abs() > 1e-9 || dot < 0.0 {
                out.push(b);
            }
        }
        if p.len() > 1 {
            out.extend(p.last().copied());
        }
        out
    }

    /// Its length (m).
    pub fn length(&self) -> f64 {
        self.lengths[self.lengths.len() - 1]
    }

    /// The point `s` m along it (its end beyond).
    pub fn at(&self, s: f64) -> [f64; 2] {
        let i = self.lengths.partition_point(|&l| l <= s);
        if i == 0 {
            return self.points[0];
        }
        if i >= self.points.len() {
            return self.points[self.points.len() - 1];
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        let span = self.lengths[i] - self.lengths[i - 1];
        let t = if span > 0.0 {
            (s - self.lengths[i - 1]) / span
        } else {
            0.0
        };
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_search_spiral_covers_its_disc_with_turns_a_pitch_apart() {
        let (centre, radius) = ([12.0, -4.0], 3.5);
        let footprint = CameraModel::default().footprint(1.25);
        let pitch = footprint[0] * 0.7;
        let path = Path::search(centre, radius, footprint, 0.3);
        // Its length is the area it covers over the pitch, about.
        let outer = radius + pitch / 2.0;
        let area = std::f64::consts::PI * outer * outer / pitch;
        assert!(
            (path.length() - area).abs() < 0.05 * area,
            "{}",
            path.length()
        );
        // Every point of the disc is within half a pitch (and a step) of the path: no hole
        // a camera seeing one pitch across would miss.
        let samples: Vec<[f64; 2]> = (0..=(path.length() / 0.02) as usize)
            .map(|k| path.at(k as f64 * 0.02))
            .collect();
        for i in -30..=30 {
            for j in -30..=30 {
                let p = [centre[0] + i as f64 * 0.1, centre[1] + j as f64 * 0.1];
                if (p[0] - centre[0]).hypot(p[1] - centre[1]) > radius {
                    continue;
                }
                let d = samples
                    .iter()
                    .map(|s| (s[0] - p[0]).hypot(s[1] - p[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    d <= pitch / 2.0 + 0.03,
                    "({i}, {j}): {d:.3} m from the path"
                );
            }
        }
        // Walked by arc length: the start, a point between two, past the end.
        assert_eq!(path.at(0.0), centre);
        let a = path.at(1.0);
        let b = path.at(1.04);
        assert!(((a[0] - b[0]).hypot(a[1] - b[1]) - 0.04).abs() < 1e-3);
        assert_eq!(path.at(1e9), path.at(path.length()));
    }

    #[test]
    fn the_footprint_grows_with_the_altitude_below_the_camera() {
        let c = CameraModel::default();
        let [along, across] = c.footprint(1.25);
        // 0.75 m under the camera, 70° across 640 px, 480 px along.
        assert!((across - 2.0 * 0.75 * 35f64.to_radians().tan()).abs() < 1e-9);
        assert!((along / across - 0.75).abs() < 1e-9);
        assert!(c.footprint(2.5)[0] > along);
    }

    fn det(stamp_s: f64, position: [f64; 2], orientation: f64) -> Detection {
        Detection {
            stamp: secs(stamp_s),
            position,
            orientation,
            size: [100.0, 60.0],
        }
    }

    #[test]
    fn the_track_averages_one_target_and_keeps_out_another() {
        let mut t = None;
        // Detections around (12, -4), the axis either side of ±90°.
        for k in 0..10 {
            let e = if k % 2 == 0 { 0.02 } else { -0.02 };
            let axis = if k % 2 == 0 { 1.55 } else { -1.55 };
            Track::update(
                &mut t,
                det(k as f64, [12.0 + e, -4.0 - e], axis),
                0.3,
                30,
                secs(30.0),
            );
        }
        let e = t.expect("a track").estimate;
        assert!((e.position[0] - 12.0).abs() < 0.005 && (e.position[1] + 4.0).abs() < 0.005);
        // The mean of ±1.55 rad axes is the vertical axis, not zero.
        assert!(
            axis_difference(e.orientation, std::f64::consts::FRAC_PI_2) < 0.01,
            "{e:?}"
        );
        // Another object 1 m away is kept out while the track is fresh, and replaces it once
        // the track is stale.
        Track::update(&mut t, det(11.0, [13.0, -4.0], 0.0), 0.3, 30, secs(30.0));
        assert!((t.expect("a track").estimate.position[0] - 12.0).abs() < 0.01);
        Track::update(&mut t, det(50.0, [13.0, -4.0], 0.0), 0.3, 30, secs(30.0));
        assert_eq!(t.expect("a track").estimate.position, [13.0, -4.0]);
    }

    #[test]
    fn the_nearest_heading_along_an_axis() {
        let pi = std::f64::consts::PI;
        assert!((nearest_axis(0.2, 0.0) - 0.2).abs() < 1e-12);
        // The axis at 3 rad is the same as −0.14 rad: the nearer of the two.
        assert!((nearest_axis(3.0, 0.0) - (3.0 - pi)).abs() < 1e-12);
        assert!((nearest_axis(-1.0, 2.5) - (pi - 1.0)).abs() < 1e-12);
    }
}
