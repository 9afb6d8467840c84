//! `ReshapeHand(characteristics)`: open the jaws for the object's length (with a margin) and
//! turn the wrist so the fingers close across its long axis.

use aal::{ActionMsg, Outcome, Primitive, Tick};
use mission::{Nanos, ParamSpec, ParamType, PrimitiveSpec, Subsystem};

use crate::context::{Cx, across};

/// Parses `length=0.19;orientation=-15.2551` (metres, degrees in the mission frame: what
/// `rauvi-cli instantiate` makes of the HMI's pixels); other keys (`p1=(n,e)`, `p2=...`) are
/// ignored.
pub fn hand_characterization(s: &str) -> Option<(f64, f64)> {
    let mut length = None;
    let mut orientation = 0.0;
    let number = |v: &str| v.trim().replace(',', ".").parse::<f64>().ok();
    for part in s.split(';') {
        let (k, v) = part.split_once('=')?;
        match k.trim() {
            "length" => length = Some(number(v)?),
            "orientation" => orientation = number(v)?.to_radians(),
            _ => {}
        }
    }
    length.filter(|l| *l > 0.0).map(|l| (l, orientation))
}

/// A running instance: the opening and the object's heading (mission frame).
pub(crate) struct ReshapeHand {
    opening: f64,
    rotation: f64,
}

impl Primitive<Cx<'_>> for ReshapeHand {
    const SPEC: PrimitiveSpec = PrimitiveSpec {
        name: "ReshapeHand",
        kind: "action",
        subsystem: Subsystem::Arm,
        doc: "Open the jaws and rotate the wrist for the object's size and orientation.",
        params: &[ParamSpec::of(
            "characteristics",
            ParamType::Text { keys: &["length"] },
        )],
    };

    fn start(a: &ActionMsg, _: Nanos, cx: &mut Cx<'_>) -> Result<Self, String> {
        cx.a.require_on()?;
        let p = &cx.a.params;
        let Some((length, orientation)) = a.text_arg(0).as_deref().and_then(hand_characterization)
        else {
            return Err("bad arguments: ReshapeHand(\"length=…;orientation=…\")".into());
        };
        let opening = length * (1.0 + p.opening_margin);
        if opening > p.jaw[1] {
            return Err(format!(
                "object too large: needs {opening:.2} m, the jaws open {:.2} m",
                p.jaw[1]
            ));
        }
        Ok(Self {
            opening: opening.max(p.jaw[0]),
            rotation: orientation,
        })
    }

    fn step(&mut self, tick: &Tick, cx: &mut Cx<'_>) -> Option<Outcome> {
        let a = &mut *cx.a;
        let (r, p) = (a.cycle.reading, &a.params);
        let q = r.joints;
        let yaw = a.cycle.vehicle.map_or(0.0, |v| v.rpy[2]);
        let mut t = q;
        t[3] = a.model.wrist_for_heading(&q, across(self.rotation, yaw));
        a.cycle.joint_target = Some(t);
        a.object_heading = Some(self.rotation);
        a.hand_opening = Some(self.opening);
        let e = self.opening - r.opening;
        a.cycle.jaw_speed = Some((2.0 * e).clamp(-p.jaw[2], p.jaw[2]));
        if e.abs() < 0.005 && (q[3] - t[3]).abs() < 0.02 {
            Some(Outcome::ok())
        } else if a.timed_out(tick) {
            Some(Outcome::fail("timeout"))
        } else {
            None
        }
    }
}
