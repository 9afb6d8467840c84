//! `ReachTarget(x, y)`: bring the tool to the pre-grasp pose over a target on the seabed
//! (mission frame), then down to the grasp pose, the jaws across the object; the target is
//! refined with the vehicle camera's detection when that is near it. Fails without the
//! vehicle's navigation or altitude, when the target stays out of reach, or at the time
//! limit.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, PrimitiveSpec, Subsystem};
use nalgebra::Vector3;

use crate::FINGER_MID;
use crate::context::{Cx, across, rotation};
use crate::io::Seen;

/// A running instance.
pub(crate) struct ReachTarget {
    target: [f64; 2],
    /// The camera's refinement of `target`, once seen.
    aim: Option<Seen>,
    pregrasp: bool,
    /// Since when the target has been out of reach.
    unreachable: Option<Nanos>,
}

impl Primitive<Cx<'_>> for ReachTarget {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "ReachTarget",
        kind: "action",
        subsystem: Subsystem::Arm,
        doc: "Move the end effector to the pre-grasp then grasp pose over a target (mission frame, m).",
        params: &[
            ParamSpec::number("x").unit("m"),
            ParamSpec::number("y").unit("m"),
        ],
    };

    fn start(a: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        cx.a.require_on()?;
        match (a.number_arg(0), a.number_arg(1)) {
            (Some(x), Some(y)) => Ok(Self {
                target: [x, y],
                aim: None,
                pregrasp: true,
                unreachable: None,
            }),
            _ => Err("bad arguments: ReachTarget(x, y)".into()),
        }
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let a = &mut *cx.a;
        let (r, p) = (a.cycle.reading, &a.params);
        let q = r.joints;
        // The jaws open to the hand's shape again (after a lost grasp they are closed).
        if let Some(o) = a.hand_opening {
            a.cycle.jaw_speed = Some((2.0 * (o - r.opening)).clamp(-p.jaw[2], p.jaw[2]));
        }
        let Some((v, altitude)) = a.cycle.vehicle.and_then(|v| v.altitude.map(|alt| (v, alt)))
        else {
            return Some(Outcome::fail("no navigation or altitude for the target"));
        };
        // The target in the body frame, from the navigation (recomputed every step: this
        // compensates the vehicle's station-keeping motion).
        let seabed = v.position[2] + altitude;
        let height = p.grasp_height
            + if self.pregrasp {
                p.pregrasp_height
            } else {
                0.0
            };
        // The camera's detection, when it is near the given target.
        if let Some(seen) = v.target {
            let d = (seen.position[0] - self.target[0]).hypot(seen.position[1] - self.target[1]);
            if d < p.refine_radius {
                self.aim = Some(seen);
            }
        }
        let [ax, ay] = self.aim.map_or(self.target, |s| s.position);
        let heading = self.aim.map(|s| s.orientation).or(a.object_heading);
        let world = Vector3::new(ax, ay, seabed - height);
        let r_wb = rotation(v.rpy);
        let body = r_wb.transpose() * (world - Vector3::from(v.position));
        // The fingers' mid-length is the grasp point: aim the tool 6 cm above.
        let tool = body - Vector3::new(0.0, 0.0, FINGER_MID);
        match a.model.inverse(tool, &q) {
            // Out of reach: the arm holds still; the vehicle may bring the target back (it
            // moves under the arm while holding station), else the primitive fails with the
            // reason.
            Err(e) => {
                let since = *self.unreachable.get_or_insert(tick.now);
                (tick.now.saturating_sub(since) >= (p.reach_patience * 1e9) as u64)
                    .then(|| Outcome::fail(e.to_string()))
            }
            Ok(sol) => {
                self.unreachable = None;
                let pose = [sol[0], sol[1], sol[2], q[3]];
                let jaw = heading.map_or(q[3], |h| {
                    a.model.wrist_for_heading(&pose, across(h, v.rpy[2]))
                });
                a.cycle.joint_target = Some([sol[0], sol[1], sol[2], jaw]);
                let (now_p, _) = a.model.forward(&q);
                if (now_p - tool).norm() < p.position_tolerance {
                    if self.pregrasp {
                        self.pregrasp = false;
                        None
                    } else {
                        Some(Outcome::ok())
                    }
                } else if a.timed_out(tick) {
                    Some(Outcome::fail("timeout"))
                } else {
                    None
                }
            }
        }
    }
}
