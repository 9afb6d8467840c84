//! The downward camera as the vehicle knows it ([`CameraModel`]): its mount, image size and
//! field of view, the footprint on the seabed and where a pixel lies on it; and a target
//! the vision found in a frame ([`CameraTarget`]).

use serde::{Deserialize, Serialize};

/// A downward-looking pinhole camera, as mounted on the vehicle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Its position in the body frame (m); its optical axis is the body's z (down), the
    /// image's u starboard, v aft.
    pub position: [f64; 3],
    /// Image size (px).
    pub resolution: [f64; 2],
    /// Horizontal field of view (rad).
    pub hfov: f64,
    /// Radial distortion k1, k2 of normalised coordinates.
    #[serde(default)]
    pub distortion: [f64; 2],
}

/// A target the vehicle's vision found in a camera frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraTarget {
    /// Centroid (px; u starboard, v aft).
    pub centroid: [f64; 2],
    /// Length and width (px).
    pub size: [f64; 2],
    /// Orientation of the long axis (rad, relative to the vehicle's heading).
    pub orientation: f64,
}

impl Default for CameraModel {
    /// The Girona 500's camera as the simulator mounts it.
    fn default() -> Self {
        Self {
            position: [0.3, 0.0, 0.5],
            resolution: [640.0, 480.0],
            hfov: 70f64.to_radians(),
            distortion: [0.0, 0.0],
        }
    }
}

impl CameraModel {
    /// The geometry (`camera::Camera`, the one the simulator renders with and the mosaic
    /// places images with) at this mount.
    pub fn camera(&self) -> camera::Camera {
        let [w, h] = self.resolution;
        camera::Camera {
            intrinsics: camera::Intrinsics::from_hfov(
                w as u32,
                h as u32,
                self.hfov,
                self.distortion,
            ),
            mount: self.position,
        }
    }

    /// The camera's footprint on a flat seabed at `altitude` below the vehicle's origin,
    /// looking straight down (m): along the body's x (the image's height) and y (its width).
    pub fn footprint(&self, altitude: f64) -> [f64; 2] {
        self.camera().footprint(altitude)
    }

    /// Where a detection at `centroid` (px) lies on a flat seabed at depth `seabed` (m),
    /// seen from a vehicle at `position` (NED, m) with attitude `rpy` (rad): the pixel's
    /// ray through the camera, turned into the mission frame, meets the seabed plane.
    /// `None` when the ray does not point down to it.
    pub fn on_seabed(
        &self,
        centroid: [f64; 2],
        position: [f64; 3],
        rpy: [f64; 3],
        seabed: f64,
    ) -> Option<[f64; 2]> {
        self.camera()
            .to_seabed(&camera::Pose { position, rpy }, seabed, centroid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_footprint_grows_with_the_altitude_below_the_camera() {
        let c = CameraModel::default();
        let [along, across] = c.footprint(1.25);
        // 0.75 m under the camera, 70° across 640 px, 480 px along.
        assert!((across - 2.0 * 0.75 * 35f64.to_radians().tan()).abs() < 1e-9);
        assert!((along / across - 0.75).abs() < 1e-9);
        assert!(c.footprint(2.5)[0] > along);
    }
}
