//! `Survey(north_min, east_min, north_max, east_max, altitude, overlap)`: fly the lawnmower
//! over the rectangle, its tracks the camera's footprint at `altitude` less `overlap` apart;
//! refused when the area is empty or the battery, at the rate it has drained so far, would
//! not cover it.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};

use crate::context::{Cx, secs};
use crate::control::Setpoint;
use crate::path::Path;

/// A running survey.
pub(crate) struct Survey {
    /// The pattern, and how far along it the path's point is (m).
    path: Path,
    along: f64,
    /// The path's start was reached (the approach is over).
    started: bool,
    deadline: Nanos,
}

impl Primitive<Cx<'_>> for Survey {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "Survey",
        kind: "action",
        subsystem: Subsystem::Vehicle,
        doc: "Fly a lawnmower over the rectangle from (north_min, east_min) to (north_max, east_max) (mission frame), its tracks along the longer side, spaced by the camera's footprint at the altitude less the overlap; ok when the pattern is flown, fails with the reason (an empty area, one the battery cannot cover at the rate it has drained, a timeout, lost navigation). The altitude is held by a KeepAltitude beside it.",
        params: &[
            ParamSpec::number("north_min").unit("m"),
            ParamSpec::number("east_min").unit("m"),
            ParamSpec::number("north_max").unit("m"),
            ParamSpec::number("east_max").unit("m"),
            ParamSpec::number("altitude").unit("m").min(0.1).max(50.0),
            ParamSpec::number("overlap").min(0.0).max(0.9),
        ],
    };

    fn start(a: &ActionMsg, now: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        let v = &mut *cx.v;
        let p = &v.params;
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
        let here = v
            .last_nav
            .map_or([n0, e0], |n| [n.position[0], n.position[1]]);
        let approach = (here[0] - path.at(0.0)[0]).hypot(here[1] - path.at(0.0)[1]);
        let duration = path.length() / p.survey_speed + approach / p.goto_speed;
        // The battery: at the rate it has drained so far, would the pattern leave the reserve?
        if let (Some(level), Some((t0, first))) = (v.senses.battery, v.senses.battery_first) {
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
        let deadline = now + secs(approach / p.min_progress + p.slack);
        v.looking_for = None;
        Ok(Self {
            path,
            along: 0.0,
            started: false,
            deadline,
        })
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let (p, c) = (&cx.v.params, &mut cx.v.cycle);
        if let Some(wait) = c.waiting_for_fix(tick, p.fix_wait) {
            return wait;
        }
        let (now, order, here, path) = (tick.now, tick.order, c.here(), &self.path);
        let start = path.at(0.0);
        let to_start = (start[0] - here[0]).hypot(start[1] - here[1]);
        if !self.started && to_start < p.position_tolerance {
            // On the first track: the pattern's time starts now.
            self.started = true;
            self.deadline =
                now + secs(path.length() / p.survey_speed * p.search_time_factor + p.slack);
        }
        if self.started {
            let point = path.at(self.along);
            if (point[0] - here[0]).hypot(point[1] - here[1]) < p.search_lead {
                self.along = (self.along + p.survey_speed * c.dt).min(path.length());
            }
            let wp = path.at(self.along);
            // Along the track: the image's width lies across it.
            let yaw = path.direction(self.along);
            c.claim_horizontal(order, wp, Setpoint::Position(yaw));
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
            c.claim_horizontal(order, point, Setpoint::Position(yaw));
        }
        let end = path.at(path.length());
        if c.lost {
            Some(Outcome::fail("lost navigation"))
        } else if self.started
            && self.along >= path.length()
            && (end[0] - here[0]).hypot(end[1] - here[1]) < p.position_tolerance
        {
            Some(Outcome::ok())
        } else if now > self.deadline {
            Some(Outcome::fail(if self.started {
                format!(
                    "timeout: {:.0} of the pattern's {:.0} m flown",
                    self.along,
                    path.length()
                )
            } else {
                format!("timeout: the pattern's start is {to_start:.1} m away")
            }))
        } else {
            None
        }
    }
}
