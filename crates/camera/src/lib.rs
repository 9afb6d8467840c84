//! The downward camera's geometry, one description for the simulator that renders its
//! images, the vehicle architecture that places what it sees on the seabed, and the mosaic
//! that puts images together.
//!
//! Frames: the mission frame is NED (north, east, down; m); the body frame x forward, y
//! starboard, z down. The camera looks along the body's z; its image's u (columns) runs
//! starboard and v (rows) aft, so the top of an image is forward. Pixel coordinates are
//! continuous with pixel `(c, r)` covering `[c, c+1) × [r, r+1)`: its centre is
//! `(c + 0.5, r + 0.5)`.

#![deny(unsafe_code)]

use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics with radial distortion (`x_d = x·(1 + k1·r² + k2·r⁴)` on normalised
/// coordinates, the "plumb bob" model without tangential terms).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Focal length (px; square pixels).
    pub f: f64,
    /// Principal point (px).
    pub cx: f64,
    /// Principal point (px).
    pub cy: f64,
    /// Radial distortion coefficients.
    pub k: [f64; 2],
}

impl Intrinsics {
    /// A camera of `width` × `height` px with horizontal field of view `hfov` (rad), the
    /// principal point at the image's centre.
    pub fn from_hfov(width: u32, height: u32, hfov: f64, k: [f64; 2]) -> Self {
        Self {
            width,
            height,
            f: (width as f64 / 2.0) / (hfov / 2.0).tan(),
            cx: width as f64 / 2.0,
            cy: height as f64 / 2.0,
            k,
        }
    }

    fn distort_factor(&self, r2: f64) -> f64 {
        1.0 + self.k[0] * r2 + self.k[1] * r2 * r2
    }

    /// The pixel of a direction in the camera frame (x along u, y along v, z the optical
    /// axis); `None` behind the camera.
    pub fn project(&self, d: [f64; 3]) -> Option<[f64; 2]> {
        if d[2] <= 1e-9 {
            return None;
        }
        let (x, y) = (d[0] / d[2], d[1] / d[2]);
        let s = self.distort_factor(x * x + y * y);
        Some([self.cx + self.f * x * s, self.cy + self.f * y * s])
    }

    /// The direction (camera frame, z = 1) of pixel coordinates `p`: the distortion undone
    /// by Newton's method on the radius (exact without distortion).
    pub fn ray(&self, p: [f64; 2]) -> [f64; 3] {
        let (xd, yd) = ((p[0] - self.cx) / self.f, (p[1] - self.cy) / self.f);
        let rd = (xd * xd + yd * yd).sqrt();
        if self.k == [0.0, 0.0] || rd == 0.0 {
            return [xd, yd, 1.0];
        }
        // Solve r·(1 + k1·r² + k2·r⁴) = rd.
        let [k1, k2] = self.k;
        let mut r = rd;
        for _ in 0..30 {
            let r2 = r * r;
            let g = r * (1.0 + k1 * r2 + k2 * r2 * r2) - rd;
            let dg = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2;
            if dg.abs() < 1e-12 {
                break;
            }
            r -= g / dg;
        }
        let s = r / rd;
        [xd * s, yd * s, 1.0]
    }

    /// The matrix K, row-major (as `foxglove.CameraCalibration` wants it).
    pub fn k_matrix(&self) -> [f64; 9] {
        [self.f, 0.0, self.cx, 0.0, self.f, self.cy, 0.0, 0.0, 1.0]
    }
}

/// Where a vehicle is: position (NED, m) and attitude (roll, pitch, yaw; rad, ZYX).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// North, east, down (m).
    pub position: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
}

impl Pose {
    fn rotation(&self) -> Rotation3<f64> {
        Rotation3::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2])
    }
}

/// The camera as mounted: intrinsics and its position in the body frame (optical axis along
/// the body's z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Position of the optical centre in the body frame (m).
    pub mount: [f64; 3],
}

/// A camera-frame direction in the body frame.
fn body_of(d: [f64; 3]) -> Vector3<f64> {
    Vector3::new(-d[1], d[0], d[2])
}

/// A body-frame direction in the camera frame.
fn camera_of(b: Vector3<f64>) -> [f64; 3] {
    [b.y, -b.x, b.z]
}

impl Camera {
    /// The optical centre (NED, m) and the ray of pixel `p` (NED, not normalised) for a
    /// vehicle at `pose`.
    pub fn ray(&self, pose: &Pose, p: [f64; 2]) -> ([f64; 3], [f64; 3]) {
        let r = pose.rotation();
        let o = Vector3::from(pose.position) + r * Vector3::from(self.mount);
        let d = r * body_of(self.intrinsics.ray(p));
        (o.into(), d.into())
    }

    /// Where pixel `p` sees a flat seabed at depth `seabed` (north, east; m); `None` when
    /// its ray does not go down to it.
    pub fn to_seabed(&self, pose: &Pose, seabed: f64, p: [f64; 2]) -> Option<[f64; 2]> {
        let (o, d) = self.ray(pose, p);
        let t = (seabed - o[2]) / d[2];
        (d[2] > 1e-9 && t > 0.0).then(|| [o[0] + t * d[0], o[1] + t * d[1]])
    }

    /// The pixel that sees point `q` (NED, m); `None` behind the camera.
    pub fn to_pixel(&self, pose: &Pose, q: [f64; 3]) -> Option<[f64; 2]> {
        let r = pose.rotation();
        let o = Vector3::from(pose.position) + r * Vector3::from(self.mount);
        let b = r.inverse() * (Vector3::from(q) - o);
        self.intrinsics.project(camera_of(b))
    }

    /// The map from a flat seabed at depth `seabed` to the camera frame for a vehicle at
    /// `pose`: `M·(north, east, 1)` is the direction (camera frame, not normalised) of that
    /// seabed point, so `Intrinsics::project` of it is its pixel. A homography: apply it with
    /// [`apply`].
    pub fn seabed_homography(&self, pose: &Pose, seabed: f64) -> [[f64; 3]; 3] {
        let r = pose.rotation();
        let o = Vector3::from(pose.position) + r * Vector3::from(self.mount);
        let rt = r.inverse();
        let cols = [
            rt * Vector3::x(),
            rt * Vector3::y(),
            rt * (Vector3::new(0.0, 0.0, seabed) - o),
        ];
        let mut m = [[0.0; 3]; 3];
        for (j, c) in cols.iter().enumerate() {
            let cam = camera_of(*c);
            for i in 0..3 {
                m[i][j] = cam[i];
            }
        }
        m
    }

    /// The footprint on a flat seabed `altitude` below the vehicle's origin, looking
    /// straight down (m): along the body's x (the image's height) and y (its width).
    pub fn footprint(&self, altitude: f64) -> [f64; 2] {
        let z = (altitude - self.mount[2]).max(0.05);
        let i = &self.intrinsics;
        [z * i.height as f64 / i.f, z * i.width as f64 / i.f]
    }
}

/// `m·(x, y, 1)`.
pub fn apply(m: &[[f64; 3]; 3], x: f64, y: f64) -> [f64; 3] {
    [
        m[0][0] * x + m[0][1] * y + m[0][2],
        m[1][0] * x + m[1][1] * y + m[1][2],
        m[2][0] * x + m[2][1] * y + m[2][2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn camera(k: [f64; 2]) -> Camera {
        Camera {
            intrinsics: Intrinsics::from_hfov(640, 480, 70f64.to_radians(), k),
            mount: [0.3, 0.0, 0.5],
        }
    }

    #[test]
    fn straight_down_the_image_top_is_forward_and_its_right_starboard() {
        let c = camera([0.0, 0.0]);
        let pose = Pose {
            position: [10.0, 5.0, 8.0],
            rpy: [0.0, 0.0, 0.0],
        };
        let centre = c
            .to_seabed(&pose, 11.5, [320.0, 240.0])
            .expect("sees the seabed");
        assert!((centre[0] - 10.3).abs() < 1e-9 && (centre[1] - 5.0).abs() < 1e-9);
        let top = c
            .to_seabed(&pose, 11.5, [320.0, 0.0])
            .expect("sees the seabed");
        let right = c
            .to_seabed(&pose, 11.5, [640.0, 240.0])
            .expect("sees the seabed");
        assert!(top[0] > centre[0] && (top[1] - centre[1]).abs() < 1e-9);
        assert!(right[1] > centre[1] && (right[0] - centre[0]).abs() < 1e-9);
        // 3 m below the camera the image is 2·3·tan(35°) wide.
        let width = 2.0 * 3.0 * 35f64.to_radians().tan();
        assert!((right[1] - centre[1] - width / 2.0).abs() < 1e-9);
        assert!((c.footprint(3.5)[1] - width).abs() < 1e-9);
    }

    proptest! {
        #[test]
        fn a_pixel_goes_to_the_seabed_and_back(
            u in 0.0..640.0f64, v in 0.0..480.0f64,
            roll in -0.2..0.2f64, pitch in -0.2..0.2f64, yaw in -3.2..3.2f64,
            k1 in -0.1..0.1f64, k2 in -0.02..0.02f64,
        ) {
            let c = camera([k1, k2]);
            let pose = Pose { position: [1.0, -2.0, 9.0], rpy: [roll, pitch, yaw] };
            let g = c.to_seabed(&pose, 12.0, [u, v]).expect("sees the seabed");
            let p = c.to_pixel(&pose, [g[0], g[1], 12.0]).expect("sees the seabed");
            prop_assert!((p[0] - u).abs() < 1e-6 && (p[1] - v).abs() < 1e-6, "{p:?} for {u}, {v}");
            let h = c.seabed_homography(&pose, 12.0);
            let q = c.intrinsics.project(apply(&h, g[0], g[1])).expect("in front");
            prop_assert!((q[0] - u).abs() < 1e-6 && (q[1] - v).abs() < 1e-6, "{q:?} for {u}, {v}");
        }
    }
}
