//! A camera detection placed on the seabed ([`Detection`]) and one target's detections
//! fused into a track.

use mission::Nanos;

/// One target's detections fused: a running mean over the last
/// [`crate::PrimitiveParams::track_window`] frames of the detections within
/// [`crate::PrimitiveParams::track_gate`] of it. One detection at the image's edge with a noisy
/// altitude was 7 cm off; the mean of a pass over the target is within 1-2 cm.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) struct Track {
    pub(crate) estimate: Detection,
    /// (cos 2θ, sin 2θ) of the long axis, averaged (an axis has no head).
    axis: [f64; 2],
    frames: u32,
}

impl Track {
    pub(crate) fn new(d: Detection) -> Self {
        Self {
            estimate: d,
            axis: [(2.0 * d.orientation).cos(), (2.0 * d.orientation).sin()],
            frames: 1,
        }
    }

    /// Folds `d` in if it is within `gate` of the track; a track older than `stale` (ns)
    /// or farther is replaced.
    pub(crate) fn update(
        track: &mut Option<Track>,
        d: Detection,
        gate: f64,
        window: u32,
        stale: Nanos,
    ) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::characterization::axis_difference;
    use crate::context::secs;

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
}
