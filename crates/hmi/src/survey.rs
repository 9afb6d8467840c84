//! Survey planning (issue #16, part 1; Fig. 2a of the paper): the base map of a scenario (its
//! area, the known obstacles, the start and the recovery point — never the object, which the
//! survey is for), and the plan of a survey the operator draws on it: the lawnmower the
//! vehicle's `Survey` primitive will fly (`vehicle::Path::lawnmower`, the same
//! function), its length with the approach and the return, the duration at the primitives'
//! speeds, the energy, the seabed the camera covers and the images it takes; the survey XML
//! and `missions/survey.mcl` instantiated from it, compiled and proved.

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// The average electrical power of the default vehicle on the default world's missions, over
/// its hotel load (W): what the thrusters drew, measured from the battery (0.2 % of 2200 Wh
/// over a 100 s dive, transit and ascent: 158 W in all, 150 W of them hotel).
pub const PROPULSION_W: f64 = 8.0;

/// The vertical speed of dives and ascents (m/s), measured on the default world: 10 m down to
/// `AchieveAltitude(2)` in 34 s, back up in 32 s.
pub const VERTICAL_SPEED: f64 = 0.3;

/// `POST /api/survey`'s body: the rectangle (north, east in the mission frame, m), the
/// altitude above the seabed, the overlap of neighbouring tracks, and the scenario it is
/// planned in.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurveyRequest {
    /// `[north_min, east_min, north_max, east_max]` (m).
    pub area: [f64; 4],
    /// Altitude (m).
    pub altitude: f64,
    /// Overlap (0..0.9).
    pub overlap: f64,
    /// A shipped scenario; the built-in one if absent.
    #[serde(default)]
    pub scenario: Option<String>,
}

/// The plan's figures.
#[derive(Clone, Debug, Serialize)]
pub struct Plan {
    /// The pattern's corners (north, east).
    pub tracks: Vec<[f64; 2]>,
    /// How many tracks.
    pub track_count: usize,
    /// The camera's footprint at the altitude (along, across; m).
    pub footprint: [f64; 2],
    /// The pattern's length (m).
    pub pattern_m: f64,
    /// From the start to the pattern, and from its end to the recovery point (m).
    pub approach_m: f64,
    /// From the pattern's end to the recovery point (m).
    pub return_m: f64,
    /// All of it (m).
    pub distance_m: f64,
    /// Diving to the altitude and surfacing (s), at the vertical speed.
    pub vertical_s: f64,
    /// All of it (s).
    pub duration_s: f64,
    /// Energy (Wh) and share of the battery (%).
    pub energy_wh: f64,
    /// Share of the battery's capacity (%).
    pub battery_percent: f64,
    /// The seabed the camera sees along the pattern (m²), and the area asked (m²).
    pub covered_m2: f64,
    /// The rectangle's area (m²).
    pub area_m2: f64,
    /// Images taken on the pattern, at the camera's rate.
    pub images: usize,
}

/// The base map of `scenario`: its area (with a 5 m margin), obstacles, start, recovery.
pub fn base_map(s: &sim::Scenario) -> Value {
    let (n, e) = s.area(5.0);
    json!({
        "north": n,
        "east": e,
        "start": s.start,
        "recovery": s.recovery,
        "seabed_depth": s.seabed_depth,
        "obstacles": s.obstacles.iter().map(|o| json!({"position": o.position, "size": o.size, "yaw": o.yaw})).collect::<Vec<_>>(),
    })
}

/// The plan of `r` in scenario `s` for `vehicle`, or why it is not a survey.
pub fn plan(
    r: &SurveyRequest,
    s: &sim::Scenario,
    vehicle: &sim::VehicleDescription,
) -> Result<(mcl::hmi::SurveyRequest, Plan, Vec<String>), String> {
    let [n0, e0, n1, e1] = r.area;
    let request = mcl::hmi::SurveyRequest {
        north: [n0, n1],
        east: [e0, e1],
        altitude: r.altitude,
        overlap: r.overlap,
    };
    // The rules the survey XML's reader applies, so that what is planned also reads back.
    mcl::hmi::parse_survey("the plan", &mcl::hmi::write_survey(&request))
        .map_err(|e| e.to_string())?;
    let camera = bridge::camera_model(&vehicle.vehicle.camera);
    let footprint = camera.footprint(r.altitude);
    let path = vehicle::Path::lawnmower([n0, e0], [n1, e1], footprint, r.overlap);
    let tracks = path.corners();
    let first = tracks.first().copied().unwrap_or([n0, e0]);
    let last = tracks.last().copied().unwrap_or([n1, e1]);
    let p = vehicle::PrimitiveParams::default();
    let approach = (first[0] - s.start[0]).hypot(first[1] - s.start[1]);
    let back = (last[0] - s.recovery[0]).hypot(last[1] - s.recovery[1]);
    let depth = (s.seabed_depth - r.altitude).max(0.0);
    let vertical_s = 2.0 * depth / VERTICAL_SPEED;
    let duration_s = path.length() / p.survey_speed + (approach + back) / p.goto_speed + vertical_s;
    let power = s.battery.hotel_w + PROPULSION_W;
    let energy_wh = duration_s * power / 3600.0;
    let track_count = tracks.len() / 2;
    let covered_m2 = path.length() * footprint[1];
    let mut warnings = Vec::new();
    let (an, ae) = s.area(5.0);
    if n0 < an[0] || n1 > an[1] || e0 < ae[0] || e1 > ae[1] {
        warnings.push(format!(
            "the area reaches beyond the scenario's (north {}..{}, east {}..{})",
            an[0], an[1], ae[0], ae[1]
        ));
    }
    for o in &s.obstacles {
        let top = s.seabed_depth - (o.position[2] - o.size[2] / 2.0).min(s.seabed_depth);
        let inside = (n0..=n1).contains(&o.position[0]) && (e0..=e1).contains(&o.position[1]);
        if inside && o.size[2] >= r.altitude - 0.5 {
            warnings.push(format!(
                "an obstacle {:.1} m tall at ({:.1}, {:.1}) stands within 0.5 m of the altitude {} m (its top {:.1} m above the seabed)",
                o.size[2], o.position[0], o.position[1], r.altitude, top
            ));
        }
    }
    let battery_percent = 100.0 * energy_wh / s.battery.capacity_wh;
    if battery_percent > 80.0 {
        warnings.push(format!(
            "the survey takes about {battery_percent:.0} % of the battery"
        ));
    }
    let r4 = |x: f64| (x * 100.0).round() / 100.0;
    Ok((
        request,
        Plan {
            tracks,
            track_count,
            footprint: [r4(footprint[0]), r4(footprint[1])],
            pattern_m: r4(path.length()),
            approach_m: r4(approach),
            return_m: r4(back),
            distance_m: r4(path.length() + approach + back),
            vertical_s: r4(vertical_s),
            duration_s: r4(duration_s),
            energy_wh: r4(energy_wh),
            battery_percent: r4(battery_percent),
            covered_m2: r4(covered_m2),
            area_m2: r4((n1 - n0) * (e1 - e0)),
            images: (path.length() / p.survey_speed * vehicle.vehicle.camera.rate) as usize,
        },
        warnings,
    ))
}
