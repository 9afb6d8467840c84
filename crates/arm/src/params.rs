//! The arm primitives' tolerances and figures ([`ArmPrimitiveParams`]).

use serde::{Deserialize, Serialize};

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
