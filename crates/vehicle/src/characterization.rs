//! The target `SearchObject` looks for, as the HMI characterised it ([`Characterization`]),
//! and the headless axes it is compared by.

use crate::camera_model::CameraTarget;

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

    pub(crate) fn matches(&self, t: &CameraTarget, heading: f64, tol: [f64; 2]) -> bool {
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
pub(crate) fn axis_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d)
}

/// The heading along the axis `axis` (rad, headless) nearest `yaw`.
pub(crate) fn nearest_axis(axis: f64, yaw: f64) -> f64 {
    let d = (axis - yaw).rem_euclid(std::f64::consts::PI);
    if d > std::f64::consts::FRAC_PI_2 {
        yaw + d - std::f64::consts::PI
    } else {
        yaw + d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_heading_along_an_axis() {
        let pi = std::f64::consts::PI;
        assert!((nearest_axis(0.2, 0.0) - 0.2).abs() < 1e-12);
        // The axis at 3 rad is the same as −0.14 rad: the nearer of the two.
        assert!((nearest_axis(3.0, 0.0) - (3.0 - pi)).abs() < 1e-12);
        assert!((nearest_axis(-1.0, 2.5) - (pi - 1.0)).abs() < 1e-12);
    }
}
