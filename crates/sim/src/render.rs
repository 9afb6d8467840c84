//! The downward camera's images: each pixel's ray, from the vehicle's true 6-DOF pose and
//! the camera's mount and intrinsics in the vehicle description, meets the object, an
//! obstacle or the seabed ([`crate::seabed`]); what it sees is lit by the vehicle's lights
//! (a cone with a smooth fall-off, only when they are on) and by what daylight reaches the
//! depth, attenuated along both paths through the water, veiled by backscatter, exposed
//! automatically (the mean grey level at [`AUTO_EXPOSURE_MEAN`], the gain within 1/64 and 8
//! times the nominal one), with the sensor's noise (amplified with a gain above the
//! nominal), quantised to 8 bits. Deterministic: the noise of frame `n` comes from its
//! own stream of the scenario's seed.

use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::params::CameraParams;
use crate::seabed::{OBSTACLE_ALBEDO, Seabed, TEXEL, object_albedo};

/// The water's optics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Optics {
    /// Beam attenuation coefficient (1/m): light loses `exp(−c·r)` over `r` metres.
    pub attenuation: f64,
    /// Daylight at the surface, relative to the lights' irradiance on axis at 2.5 m.
    pub daylight: f64,
    /// Diffuse attenuation of daylight with depth (1/m).
    pub daylight_decay: f64,
    /// Backscatter of the lights (radiance of an infinitely deep column, relative).
    pub backscatter: f64,
}

impl Default for Optics {
    /// Coastal water, about 5 m of visibility: the lights dominate below 10 m.
    fn default() -> Self {
        Self {
            attenuation: 0.2,
            daylight: 0.6,
            daylight_decay: 0.15,
            backscatter: 0.05,
        }
    }
}

/// One camera image.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// When it was exposed (ns of simulated time).
    pub stamp: u64,
    /// Its number in the run (0, 1, ...).
    pub seq: u32,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// 8-bit grey levels, row-major, row 0 at the image's top (forward).
    pub pixels: Vec<u8>,
    /// The vehicle's true pose at the exposure (for observers; the architectures never see
    /// it).
    pub truth: camera::Pose,
    /// The lights were on.
    pub lights: bool,
}

impl Frame {
    /// As an `image` buffer.
    pub fn image(&self) -> Option<image::GrayImage> {
        image::GrayImage::from_raw(self.width, self.height, self.pixels.clone())
    }
}

/// The geometry of [`CameraParams`].
pub fn camera_of(c: &CameraParams) -> camera::Camera {
    camera::Camera {
        intrinsics: camera::Intrinsics::from_hfov(
            c.resolution[0].round() as u32,
            c.resolution[1].round() as u32,
            c.hfov,
            c.distortion,
        ),
        mount: c.position,
    }
}

/// A body lying in the world, for the renderer: an oriented box.
#[derive(Clone, Copy, Debug)]
pub struct Body {
    /// Centre (NED, m).
    pub centre: [f64; 3],
    /// Orientation, body to world (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Length, width, height (m).
    pub size: [f64; 3],
    /// The object (drawn with its markings) or an obstacle.
    pub object: bool,
}

impl Body {
    /// Where a ray (origin `o`, direction `d`, NED) first enters the box: distance along `d`,
    /// the albedo there and the cosine factor of the face towards the ray.
    fn hit(&self, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<(f64, f64, Vector3<f64>)> {
        let [w, x, y, z] = self.quaternion;
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let inv = q.inverse();
        let lo = inv * (o - Vector3::from(self.centre));
        let ld = inv * d;
        let h = Vector3::from(self.size) / 2.0;
        let (mut t0, mut t1, mut axis, mut sign) = (f64::NEG_INFINITY, f64::INFINITY, 0, 1.0);
        for k in 0..3 {
            if ld[k].abs() < 1e-12 {
                if lo[k].abs() > h[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((-h[k] - lo[k]) / ld[k], (h[k] - lo[k]) / ld[k]);
            let (near, far) = if a < b { (a, b) } else { (b, a) };
            if near > t0 {
                t0 = near;
                axis = k;
                sign = if ld[k] > 0.0 { -1.0 } else { 1.0 };
            }
            t1 = t1.min(far);
        }
        if t0 > t1 || t0 <= 0.0 {
            return None;
        }
        let p = lo + ld * t0;
        let mut n = Vector3::zeros();
        n[axis] = sign;
        let albedo = if !self.object {
            OBSTACLE_ALBEDO as f64
        } else if axis == 2 && sign < 0.0 {
            // The top face (−z in the body's NED-like frame).
            object_albedo([self.size[0], self.size[1]], p.x, p.y) as f64
        } else {
            0.45
        };
        Some((t0, albedo, q * n))
    }
}

/// The renderer of one camera.
#[derive(Debug)]
pub struct Renderer {
    camera: camera::Camera,
    /// Each pixel's ray in the body frame.
    rays: Vec<Vector3<f64>>,
    optics: Optics,
    noise: f64,
    half_angle: f64,
    seed: u64,
    /// Grey level per unit radiance.
    gain: f64,
}

/// The mean grey level auto-exposure aims at.
pub const AUTO_EXPOSURE_MEAN: f64 = 90.0;
/// The share of an image's pixels the auto-exposure lets clip.
pub const AUTO_EXPOSURE_CLIP: f64 = 0.005;
/// Reference range of the lights' irradiance (m).
const LIGHT_REFERENCE: f64 = 2.5;
/// The most texels one image reads (a camera high above the seabed sees it as dark water
/// beyond this).
const MAX_WINDOW: usize = 3000;

impl Renderer {
    /// The renderer of `params` in water `optics`, its noise seeded from `seed`.
    pub fn new(params: &CameraParams, optics: Optics, seed: u64) -> Self {
        let camera = camera_of(params);
        let i = camera.intrinsics;
        let mut rays = Vec::with_capacity((i.width * i.height) as usize);
        for r in 0..i.height {
            for c in 0..i.width {
                let d = i.ray([c as f64 + 0.5, r as f64 + 0.5]);
                rays.push(Vector3::new(-d[1], d[0], d[2]));
            }
        }
        // Mid-grey sand (albedo 0.5) straight below at the reference range, lights on: 120
        // (the object's bright top, 0.93, at 223: not clipped).
        let t = (-optics.attenuation * LIGHT_REFERENCE).exp();
        let gain = 120.0 / (0.5 * t * t);
        Self {
            camera,
            rays,
            optics,
            noise: params.noise,
            half_angle: params.light_half_angle,
            seed,
            gain,
        }
    }

    /// The camera's geometry.
    pub fn camera(&self) -> &camera::Camera {
        &self.camera
    }

    /// The image seen from the vehicle at `pose` (true), the seabed at depth `seabed_depth`,
    /// with these bodies, the lights on or off; frame number `seq` at `stamp`.
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &self,
        seabed: &mut Seabed,
        seabed_depth: f64,
        pose: &camera::Pose,
        bodies: &[Body],
        lights: bool,
        seq: u32,
        stamp: u64,
    ) -> Frame {
        let i = self.camera.intrinsics;
        let (w, h) = (i.width as usize, i.height as usize);
        let rot = nalgebra::Rotation3::from_euler_angles(pose.rpy[0], pose.rpy[1], pose.rpy[2]);
        let o = Vector3::from(pose.position) + rot * Vector3::from(self.camera.mount);
        let axis = rot * Vector3::z();
        // The texels this image can see: the footprint of its border on the seabed.
        let window = self.window(pose, seabed_depth);
        let (i0, j0, rows, cols, texels) = match window {
            Some((i0, j0, rows, cols)) => (i0, j0, rows, cols, seabed.window(i0, j0, rows, cols)),
            None => (0, 0, 0, 0, Vec::new()),
        };
        let sample = |n: f64, e: f64| -> Option<f64> {
            // Bilinear between texel centres.
            let (u, v) = (n / TEXEL - 0.5 - i0 as f64, e / TEXEL - 0.5 - j0 as f64);
            let (a, b) = (u.floor(), v.floor());
            if a < 0.0 || b < 0.0 || a + 1.0 >= rows as f64 || b + 1.0 >= cols as f64 {
                return None;
            }
            let (fa, fb) = (u - a, v - b);
            let (a, b) = (a as usize, b as usize);
            let t = |r: usize, c: usize| texels[r * cols + c] as f64;
            let top = t(a, b) * (1.0 - fb) + t(a, b + 1) * fb;
            let bottom = t(a + 1, b) * (1.0 - fb) + t(a + 1, b + 1) * fb;
            Some((top * (1.0 - fa) + bottom * fa) / 255.0)
        };
        let c = self.optics.attenuation;
        let ln2 = std::f64::consts::LN_2;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ (0x1ca3_e7a0_0000_0000 + seq as u64));
        let normal = Normal::new(0.0, self.noise.max(0.0)).ok();
        let mut radiances = vec![0f64; w * h];
        for (k, out) in radiances.iter_mut().enumerate() {
            let d = (rot * self.rays[k]).normalize();
            // The nearest surface along the ray.
            let mut hit: Option<(f64, f64, Vector3<f64>)> = None;
            for b in bodies {
                if let Some(x) = b.hit(&o, &d)
                    && hit.is_none_or(|h| x.0 < h.0)
                {
                    hit = Some(x);
                }
            }
            if hit.is_none() && d.z > 1e-9 {
                let t = (seabed_depth - o.z) / d.z;
                if t > 0.0 {
                    let p = o + d * t;
                    if let Some(a) = sample(p.x, p.y) {
                        hit = Some((t, a, -Vector3::z()));
                    }
                }
            }
            let transmit = |r: f64| (-c * r).exp();
            let mut radiance = 0.0;
            if let Some((r, albedo, n)) = hit {
                let p = o + d * r;
                let cos_i = n.dot(&(-d)).max(0.0);
                let mut e = 0.0;
                if lights {
                    let off = d.dot(&axis).clamp(-1.0, 1.0).acos();
                    let cone = (-ln2 * (off / self.half_angle).powi(2)).exp();
                    e += cone * cos_i * (LIGHT_REFERENCE / r).powi(2) * transmit(r);
                }
                let up = (-n.z).max(0.0);
                e += self.optics.daylight * (-self.optics.daylight_decay * p.z.max(0.0)).exp() * up;
                radiance = albedo * e * transmit(r);
                if lights {
                    radiance += self.optics.backscatter * (1.0 - transmit(r));
                }
            } else if lights {
                radiance = self.optics.backscatter;
            }
            *out = radiance;
        }
        // Auto-exposure: the gain that puts the image's mean at AUTO_EXPOSURE_MEAN, within
        // [1/64, 8] of the nominal gain (mid-grey sand 2.5 m below, lights on, at 120), and
        // highlights first: at most AUTO_EXPOSURE_CLIP of the pixels above 250 (close to the
        // seabed the lights' spot and a bright object were white, lost to the vision).
        let mean = radiances.iter().sum::<f64>() / radiances.len().max(1) as f64;
        let mut sorted = radiances.clone();
        let k = ((1.0 - AUTO_EXPOSURE_CLIP) * (sorted.len().max(1) - 1) as f64) as usize;
        let bright = if sorted.is_empty() {
            0.0
        } else {
            *sorted.select_nth_unstable_by(k, f64::total_cmp).1
        };
        let gain = if mean > 0.0 {
            let g = AUTO_EXPOSURE_MEAN / mean;
            let g = if bright > 0.0 {
                g.min(250.0 / bright)
            } else {
                g
            };
            g.clamp(self.gain / 64.0, self.gain * 8.0)
        } else {
            self.gain * 8.0
        };
        // A gain above the nominal amplifies the sensor's noise too.
        let amplify = (gain / self.gain).max(1.0).sqrt();
        let mut pixels = vec![0u8; w * h];
        for (px, r) in pixels.iter_mut().zip(&radiances) {
            let mut v = gain * r;
            if let Some(nd) = &normal {
                v += amplify * nd.sample(&mut rng);
            }
            *px = v.round().clamp(0.0, 255.0) as u8;
        }
        Frame {
            stamp,
            seq,
            width: i.width,
            height: i.height,
            pixels,
            truth: *pose,
            lights,
        }
    }

    /// The texel window (first row, first column, rows, columns) under the image's border,
    /// with a margin; `None` when the camera does not see the seabed or would see more than
    /// [`MAX_WINDOW`] texels across.
    fn window(&self, pose: &camera::Pose, depth: f64) -> Option<(i64, i64, usize, usize)> {
        let i = self.camera.intrinsics;
        let (w, h) = (i.width as f64, i.height as f64);
        let mut n = (f64::INFINITY, f64::NEG_INFINITY);
        let mut e = (f64::INFINITY, f64::NEG_INFINITY);
        let steps = 16;
        for s in 0..=steps {
            let f = s as f64 / steps as f64;
            for p in [[f * w, 0.0], [f * w, h], [0.0, f * h], [w, f * h]] {
                let g = self.camera.to_seabed(pose, depth, p)?;
                n = (n.0.min(g[0]), n.1.max(g[0]));
                e = (e.0.min(g[1]), e.1.max(g[1]));
            }
        }
        let margin = 0.05;
        let i0 = ((n.0 - margin) / TEXEL).floor() as i64;
        let i1 = ((n.1 + margin) / TEXEL).ceil() as i64;
        let j0 = ((e.0 - margin) / TEXEL).floor() as i64;
        let j1 = ((e.1 + margin) / TEXEL).ceil() as i64;
        let (rows, cols) = ((i1 - i0) as usize, (j1 - j0) as usize);
        (rows <= MAX_WINDOW && cols <= MAX_WINDOW).then_some((i0, j0, rows, cols))
    }
}
