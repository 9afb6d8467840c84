//! `SearchObject(characteristics, radius)`: fly a spiral around where it starts, its turns
//! spaced by the camera's footprint, until the camera confirms a target matching the
//! characterisation; then put the target at the arm's work point, along its long axis.
//!
//! From its start until the vehicle leaves (a `Goto`, `Survey`, `Surface`, `AbortMission`
//! or `Vehicle(OFF)`), the vision looks for the characterised target in the camera's frames
//! (`VehicleArchitecture`'s step); this primitive reads what it found.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, ParamType, PrimitiveSpec, Subsystem};

use crate::characterization::{Characterization, nearest_axis};
use crate::context::{Cx, secs};
use crate::control::Setpoint;
use crate::path::Path;

/// A running search.
pub(crate) struct SearchObject {
    what: Characterization,
    centre: [f64; 2],
    radius: f64,
    /// The spiral (planned at the first altitude: the camera's footprint follows from it),
    /// and how far along it the path's point is (m).
    path: Option<Path>,
    along: f64,
    seen: u32,
    /// The matching detections of the candidate, placed in the mission frame (summed).
    fixes: [f64; 2],
    /// A target seen but not confirmed yet: where (the latest detection), and the frames
    /// since that did not show it. The vehicle stops over it until it is confirmed or given
    /// up.
    candidate: Option<([f64; 2], u32)>,
    /// Confirmed: the target's position and the heading to hold, and when.
    found: Option<([f64; 2], f64)>,
    found_at: Nanos,
    deadline: Nanos,
}

impl Primitive<Cx<'_>> for SearchObject {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "SearchObject",
        kind: "action",
        subsystem: Subsystem::Vehicle,
        doc: "Fly a spiral around the current position, its turns spaced by the camera's footprint, out to the radius, until the camera confirms a target matching the characterization; then put the target at the arm's work point.",
        params: &[
            ParamSpec::of(
                "characteristics",
                ParamType::Text {
                    keys: &["width", "height"],
                },
            ),
            ParamSpec::number("radius")
                .unit("m")
                .min(0.0)
                .max(100.0)
                .default(2.0),
        ],
    };

    fn start(a: &ActionMsg, now: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        let what = a
            .text_arg(0)
            .ok_or_else(|| "no characterisation".to_string())
            .and_then(|t| Characterization::parse(&t))
            .map_err(|why| format!("bad SearchObject target: {why}"))?;
        let radius = a.number_arg(1).unwrap_or(2.0);
        if !(radius.is_finite() && (0.0..=100.0).contains(&radius)) {
            return Err("bad arguments: SearchObject radius in [0, 100] m".into());
        }
        cx.v.looking_for = Some(what.clone());
        Ok(Self {
            what,
            centre: cx
                .v
                .last_nav
                .map_or([0.0; 2], |n| [n.position[0], n.position[1]]),
            radius,
            path: None,
            along: 0.0,
            seen: 0,
            fixes: [0.0; 2],
            candidate: None,
            found: None,
            found_at: now,
            deadline: now,
        })
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let v = &mut *cx.v;
        let (p, c) = (&v.params, &mut v.cycle);
        if let Some(wait) = c.waiting_for_fix(tick, p.fix_wait) {
            return wait;
        }
        let (now, order) = (tick.now, tick.order);
        let here = c.here();
        let yaw = c.nav.rpy[2];
        if self.path.is_none() {
            let Some(altitude) = c.nav.altitude else {
                return (tick.elapsed() > secs(p.altitude_lost))
                    .then(|| Outcome::fail("no altitude: the camera's footprint is unknown"));
            };
            self.centre = here;
            let planned = Path::search(
                self.centre,
                self.radius,
                p.camera.footprint(altitude),
                p.search_overlap,
            );
            let limit =
                planned.length() / p.search_speed.max(0.01) * p.search_time_factor + p.slack;
            self.deadline = now + secs(limit);
            self.path = Some(planned);
        }
        let path = self.path.as_ref()?;
        let matching = v
            .senses
            .target
            .filter(|tg| self.what.matches(tg, yaw, p.match_tolerance))
            .and(v.detection.map(|d| d.position));
        let track = v.track;
        let tracked = track.map(|t| t.estimate.position);
        if self.found.is_none() {
            // A candidate is confirmed by `confirmations` frames that show it before
            // `candidate_patience` frames that do not (a cycle without a frame changes
            // nothing).
            match matching {
                Some(f) => {
                    self.seen += 1;
                    self.fixes[0] += f[0];
                    self.fixes[1] += f[1];
                    self.candidate = Some((f, 0));
                }
                None if v.senses.looked => {
                    let give_up = match self.candidate.as_mut() {
                        Some((_, misses)) => {
                            *misses += 1;
                            *misses > p.candidate_patience
                        }
                        None => true,
                    };
                    if give_up {
                        self.candidate = None;
                        self.seen = 0;
                        self.fixes = [0.0; 2];
                    }
                }
                None => {}
            }
            let wp = match self.candidate {
                // Stop with the candidate under the camera: the frames at 2 Hz of a vehicle
                // flying on show it whole once or twice.
                Some((t, _)) => {
                    let m = p.camera.position;
                    let (cy, sy) = (yaw.cos(), yaw.sin());
                    [
                        t[0] - (cy * m[0] - sy * m[1]),
                        t[1] - (sy * m[0] + cy * m[1]),
                    ]
                }
                None => {
                    // The path's point moves on only while the vehicle keeps up.
                    let point = path.at(self.along);
                    if (point[0] - here[0]).hypot(point[1] - here[1]) < p.search_lead {
                        self.along += p.search_speed * c.dt;
                    }
                    path.at(self.along)
                }
            };
            c.claim_horizontal(order, wp, Setpoint::Position(yaw));
            if self.seen >= p.confirmations {
                let n = f64::from(self.seen);
                let mean = [self.fixes[0] / n, self.fixes[1] / n];
                let heading = track.map_or(yaw, |t| {
                    if p.align_with_target {
                        nearest_axis(t.estimate.orientation, yaw)
                    } else {
                        yaw
                    }
                });
                self.found = Some((tracked.unwrap_or(mean), heading));
                self.found_at = now;
            }
        } else if let (Some(_), Some(t), Some((target, heading))) =
            (matching, track, self.found.as_mut())
        {
            // Seen again while being placed: the track's estimate.
            *target = t.estimate.position;
            if p.align_with_target {
                *heading = nearest_axis(t.estimate.orientation, *heading);
            }
        }
        // Confirmed: put the target at the work point, holding the heading.
        let placed = self.found.map(|(target, heading)| {
            let offset = p.work_point.map_or([0.0; 2], |w| {
                let (c, s) = (heading.cos(), heading.sin());
                [c * w[0] - s * w[1], s * w[0] + c * w[1]]
            });
            let goal = [target[0] - offset[0], target[1] - offset[1]];
            c.claim_horizontal(order, goal, Setpoint::Position(heading));
            let d = ((goal[0] - here[0]).powi(2) + (goal[1] - here[1]).powi(2)).sqrt();
            (p.work_point.is_none() || d < p.work_tolerance, d, target)
        });
        match placed {
            Some((true, _, _)) => Some(Outcome::ok()),
            Some((false, d, target)) if now.saturating_sub(self.found_at) > secs(p.place_time) => {
                Some(Outcome::fail(format!(
                    "found the target at ({:.2}, {:.2}) but could not place it at the work point: {d:.2} m off after {:.0} s",
                    target[0], target[1], p.place_time
                )))
            }
            _ if c.lost => Some(Outcome::fail("lost navigation")),
            None if self.along >= path.length() && self.candidate.is_none() => {
                Some(Outcome::fail(format!(
                    "no matching target within {:.1} m of ({:.1}, {:.1}): the search pattern is done",
                    self.radius, self.centre[0], self.centre[1]
                )))
            }
            None if now > self.deadline => Some(Outcome::fail(format!(
                "timeout: the search pattern around ({:.1}, {:.1}) was not flown in time ({:.0} of {:.0} m)",
                self.centre[0],
                self.centre[1],
                self.along,
                path.length()
            ))),
            _ => None,
        }
    }
}
