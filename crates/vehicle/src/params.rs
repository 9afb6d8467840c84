//! The primitives' tolerances, speeds and time limits ([`PrimitiveParams`]), read from a
//! vehicle's parameter file.

use serde::{Deserialize, Serialize};

use crate::camera_model::CameraModel;
use crate::control::ControlParams;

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
