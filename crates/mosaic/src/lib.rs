//! The survey's photo-mosaic, navigation-aided as the Girona group builds it (Ferrer et al.
//! 2007; Elibol et al. 2011):
//!
//! 1. [`read_log`] (`input.rs`): the images, each with the navigation estimate at its time, out of the log.
//! 2. Key images: one each time the footprint has moved a share of its length (or the
//!    heading has turned), so that neighbours overlap by about two thirds.
//! 3. Each key image rectified onto the seabed by its navigation (north up, the mosaic's
//!    pixel size), FAST-9 corners and BRIEF descriptors of it ([`features`]).
//! 4. Candidate pairs from the navigation: images whose footprints overlap (consecutive
//!    ones and those of neighbouring tracks); features matched near where the navigation
//!    predicts them; a similarity fitted by RANSAC ([`align`]).
//! 5. The global alignment: one similarity per image from all accepted pairs with the
//!    navigation as weighted priors, a linear least-squares problem. An image without an
//!    accepted pair (a textureless patch) stays where the navigation puts it, and the
//!    report says so.
//! 6. Blending: each image corrected for the lights' fall-off (the mean of all images is the
//!    illumination), feathered steeply towards its borders (the most central view of a point
//!    dominates); where the views disagree (what stands off the seabed, drawn elsewhere by
//!    each), the heaviest view alone, so the target is not drawn twice.
//!
//! [`quality`] measures the result against the truth when the log has it.

#![deny(unsafe_code)]

pub mod align;
pub mod features;
mod input;
pub mod quality;

use serde::{Deserialize, Serialize};

use align::{Link, Prior, Similarity};
pub use input::{Nav, Shot, Survey, Truth, read_bytes, read_log};

/// Why there is no mosaic.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input cannot be used.
    #[error("{0}")]
    Input(String),
    /// Nothing to build a mosaic from.
    #[error("no mosaic: {0}")]
    Empty(String),
}

/// How the mosaic is built.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Pixel size (m); the images' median ground resolution, to the millimetre, if `None`.
    pub metres_per_pixel: Option<f64>,
    /// A new key image each time the footprint's centre has moved this share of its length.
    pub key_spacing: f64,
    /// A pair is accepted with at least this many inliers.
    pub min_inliers: usize,
    /// What a pair's inliers weigh in the global alignment, as this many independent points
    /// (of σ 1.5 px): their errors are not independent (one fit, one texture, the same
    /// lighting), and weighed one by one their small shared biases turn and scale the
    /// mosaic against the navigation (with the true navigation, 0.5 % smaller at 40 points
    /// a pair, 0.05 % at 4).
    pub pair_points: f64,
    /// Features are matched within this of where the navigation puts them (m).
    pub gate: f64,
    /// Place the images by the navigation alone (the baseline).
    pub navigation_only: bool,
    /// Seed of RANSAC and of BRIEF's tests.
    pub seed: u64,
    /// σ of an image's heading from the navigation (rad): the AHRS's noise.
    pub heading_sigma: f64,
    /// σ of an image's scale from the navigation: the altitude's noise over the height.
    pub scale_sigma: f64,
    /// σ of the heading bias all images share (rad): a compass's, fixed over a survey. The
    /// images' headings are about it, and the mosaic's overall rotation comes from their
    /// positions (`None`: no shared bias, the mean heading is the navigation's).
    pub heading_bias_sigma: Option<f64>,
    /// σ of the scale bias all images share (the altitude's); used with the heading's.
    pub scale_bias_sigma: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            metres_per_pixel: None,
            key_spacing: 0.35,
            min_inliers: 15,
            pair_points: 4.0,
            gate: 0.3,
            navigation_only: false,
            seed: 1,
            heading_sigma: 0.6f64.to_radians(),
            scale_sigma: 0.012,
            heading_bias_sigma: Some(3f64.to_radians()),
            scale_bias_sigma: 0.03,
        }
    }
}

/// An image placed on the seabed by its navigation.
#[derive(Clone, Debug)]
pub struct Placement {
    /// Index in the survey's shots.
    pub shot: usize,
    /// The pose and the seabed's depth the navigation gives.
    pub pose: camera::Pose,
    /// The seabed's depth under it (m).
    pub seabed: f64,
    /// Seabed (north, east, 1) to the camera frame.
    pub homography: [[f64; 3]; 3],
    /// Its footprint's bounding box: north `[min, max]`, east `[min, max]` (m).
    pub bounds: ([f64; 2], [f64; 2]),
    /// Its footprint's centre (m).
    pub centre: [f64; 2],
    /// Its footprint's corners, in order (m).
    pub corners: [[f64; 2]; 4],
}

impl Placement {
    fn new(shot: usize, camera: &camera::Camera, pose: camera::Pose, seabed: f64) -> Option<Self> {
        let k = &camera.intrinsics;
        let (w, h) = (k.width as f64, k.height as f64);
        let corner = |p| camera.to_seabed(&pose, seabed, p);
        let corners = [
            corner([0.0, 0.0])?,
            corner([w, 0.0])?,
            corner([w, h])?,
            corner([0.0, h])?,
        ];
        let centre = camera.to_seabed(&pose, seabed, [w / 2.0, h / 2.0])?;
        let mut n = [f64::INFINITY, f64::NEG_INFINITY];
        let mut e = [f64::INFINITY, f64::NEG_INFINITY];
        // The border, not only the corners (distortion bends it).
        for s in 0..=8 {
            let f = s as f64 / 8.0;
            for p in [[f * w, 0.0], [f * w, h], [0.0, f * h], [w, f * h]] {
                let g = camera.to_seabed(&pose, seabed, p)?;
                n = [n[0].min(g[0]), n[1].max(g[0])];
                e = [e[0].min(g[1]), e[1].max(g[1])];
            }
        }
        Some(Self {
            shot,
            pose,
            seabed,
            homography: camera.seabed_homography(&pose, seabed),
            bounds: (n, e),
            centre,
            corners,
        })
    }

    /// The image's pixel coordinates of a seabed point, if the image sees it.
    pub fn pixel(&self, camera: &camera::Camera, north: f64, east: f64) -> Option<[f64; 2]> {
        let d = camera::apply(&self.homography, north, east);
        let p = camera.intrinsics.project(d)?;
        let k = &camera.intrinsics;
        (p[0] >= 0.5
            && p[1] >= 0.5
            && p[0] <= k.width as f64 - 0.5
            && p[1] <= k.height as f64 - 0.5)
            .then_some(p)
    }

    /// The map from corrected seabed coordinates (north, east, 1) to the camera frame: the
    /// inverse of the correction `s` about `c`, then the navigation's homography.
    pub fn corrected_homography(&self, s: &Similarity) -> [[f64; 3]; 3] {
        let q = s.a * s.a + s.b * s.b;
        let inv = [[s.a / q, s.b / q], [-s.b / q, s.a / q]];
        let c = self.centre;
        let ct = [c[0] + s.t[0], c[1] + s.t[1]];
        let b = [
            c[0] - (inv[0][0] * ct[0] + inv[0][1] * ct[1]),
            c[1] - (inv[1][0] * ct[0] + inv[1][1] * ct[1]),
        ];
        let affine = [
            [inv[0][0], inv[0][1], b[0]],
            [inv[1][0], inv[1][1], b[1]],
            [0.0, 0.0, 1.0],
        ];
        mul3(&self.homography, &affine)
    }

    /// Ground resolution at the centre (m per pixel).
    fn resolution(&self, camera: &camera::Camera) -> f64 {
        let k = &camera.intrinsics;
        let a = camera.to_seabed(&self.pose, self.seabed, [k.cx - 50.0, k.cy]);
        let b = camera.to_seabed(&self.pose, self.seabed, [k.cx + 50.0, k.cy]);
        match (a, b) {
            (Some(a), Some(b)) => (a[0] - b[0]).hypot(a[1] - b[1]) / 100.0,
            _ => f64::NAN,
        }
    }
}

/// Bilinear interpolation at continuous coordinates of pixel centres (clamped at the edge).
fn bilinear(image: &image::GrayImage, x: f64, y: f64) -> f64 {
    let (w, h) = image.dimensions();
    let raw = image.as_raw();
    let x = x.clamp(0.0, w as f64 - 1.0);
    let y = y.clamp(0.0, h as f64 - 1.0);
    let (x0, y0) = (x as usize, y as usize);
    let (x1, y1) = ((x0 + 1).min(w as usize - 1), (y0 + 1).min(h as usize - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let w = w as usize;
    let p = |x: usize, y: usize| raw[y * w + x] as f64;
    let top = p(x0, y0) * (1.0 - fx) + p(x1, y0) * fx;
    let bottom = p(x0, y1) * (1.0 - fx) + p(x1, y1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The grey level at pixel coordinates `p` (bilinear between pixel centres) over the
/// illumination (normalised to mean 1) at its nearest pixel.
pub(crate) fn lit_sample(
    image: &image::GrayImage,
    k: &camera::Intrinsics,
    illumination: &[f32],
    p: [f64; 2],
) -> f64 {
    let (x, y) = (p[0] - 0.5, p[1] - 0.5);
    let (xi, yi) = (
        (x.round().max(0.0) as u32).min(k.width - 1),
        (y.round().max(0.0) as u32).min(k.height - 1),
    );
    let light = illumination
        .get((yi * k.width + xi) as usize)
        .copied()
        .unwrap_or(1.0) as f64;
    bilinear(image, x, y) / light
}

/// `a·b` of 3 × 3 matrices.
fn mul3(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// A pair tried.
#[derive(Clone, Debug, Serialize)]
pub struct PairReport {
    /// The images (their numbers in the run).
    pub images: [u32; 2],
    /// Matched features.
    pub matches: usize,
    /// RANSAC's inliers.
    pub inliers: usize,
    /// Accepted for the global alignment.
    pub accepted: bool,
    /// Why the global alignment dropped it after all, if it did.
    pub rejected: Option<String>,
    /// The fitted similarity from the first image's navigation frame to the second's:
    /// rotation (degrees), scale, translation north, east (m).
    pub fit: Option<[f64; 4]>,
    /// RMS distance of the inliers after the global alignment (mosaic px).
    pub residual_px: Option<f64>,
}

/// Where a key image saw the seabed from, after the global alignment (`report.json`'s
/// `views`): what the parallax of a point above the seabed depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct View {
    /// The image's number in the run.
    pub image: u32,
    /// The point of the seabed straight below the camera (north, east; m).
    pub nadir: [f64; 2],
    /// The camera's height above the seabed (m).
    pub height: f64,
    /// The footprint's corners, in order (north, east; m).
    pub corners: [[f64; 2]; 4],
}

/// Where a point is that the mosaic draws at `p` (north, east; m) when it stands `height`
/// above the seabed (an object's top face): each view projects it onto the seabed plane
/// from its camera, `height / (camera height − height)` of its distance from the nadir
/// further out, and the blending takes it mostly from the view that sees it nearest the
/// centre (weights as steep as the blending's: the distance to the footprint's border to
/// the `BLEND_POWER`). `None` when no view sees the point.
pub fn above_seabed(views: &[View], p: [f64; 2], height: f64) -> Option<[f64; 2]> {
    let mut q = p;
    for _ in 0..4 {
        // The mosaic's point is the weighted mean of the views' projections
        // n + λ·(q − n), λ = H / (H − h): solve it for q.
        let (mut w, mut wl, mut wn) = (0.0, 0.0, [0.0; 2]);
        for v in views {
            let lambda = v.height / (v.height - height);
            if !(lambda.is_finite() && lambda > 0.0) {
                continue;
            }
            let seen = [
                v.nadir[0] + lambda * (q[0] - v.nadir[0]),
                v.nadir[1] + lambda * (q[1] - v.nadir[1]),
            ];
            let Some(border) = inside(&v.corners, seen) else {
                continue;
            };
            let wk = border.powi(BLEND_POWER);
            w += wk;
            wl += wk * lambda;
            wn[0] += wk * (1.0 - lambda) * v.nadir[0];
            wn[1] += wk * (1.0 - lambda) * v.nadir[1];
        }
        if w <= 0.0 {
            return None;
        }
        q = [(p[0] - wn[0] / w) / (wl / w), (p[1] - wn[1] / w) / (wl / w)];
    }
    Some(q)
}

/// The distance from `p` to the border of the convex polygon `poly` when `p` is inside.
fn inside(poly: &[[f64; 2]; 4], p: [f64; 2]) -> Option<f64> {
    let mut d = f64::INFINITY;
    let orient = signed_area(poly).signum();
    for k in 0..4 {
        let (a, b) = (poly[k], poly[(k + 1) % 4]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = ex.hypot(ey);
        if len <= 0.0 {
            return None;
        }
        // Signed distance, positive inside.
        let cross = (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / len * orient;
        if cross < 0.0 {
            return None;
        }
        d = d.min(cross);
    }
    Some(d)
}

/// What was done, for `report.json`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// Images in the log.
    pub images: usize,
    /// Key images used.
    pub key_images: Vec<u32>,
    /// Images not used, and why.
    pub skipped: Vec<(u32, String)>,
    /// Pixel size (m).
    pub metres_per_pixel: f64,
    /// Pairs tried and accepted.
    pub pairs_tried: usize,
    /// Pairs accepted.
    pub pairs_accepted: usize,
    /// Each pair tried.
    pub pairs: Vec<PairReport>,
    /// Mean inliers over the accepted pairs.
    pub mean_inliers: f64,
    /// RMS of the accepted pairs' inliers after the global alignment (mosaic px).
    pub residual_rms_px: f64,
    /// Key images without an accepted pair: placed by the navigation only.
    pub navigation_only: Vec<u32>,
    /// Warnings (images placed by the navigation only, corrupt images, ...).
    pub warnings: Vec<String>,
    /// Share of the survey's area the mosaic covers, if the log has the area.
    pub coverage: Option<f64>,
    /// Quality against the truth, if the log has it.
    pub quality: Option<quality::Quality>,
    /// Seconds per stage: features, pairs, alignment, blending.
    pub seconds: [f64; 4],
    /// Pairs matched and fitted per second.
    pub pairs_per_second: f64,
    /// Each key image's view of the seabed, after the alignment.
    pub views: Vec<View>,
}

/// The mosaic.
#[derive(Clone, Debug)]
pub struct Mosaic {
    /// The image, north up; uncovered pixels are 0.
    pub image: image::GrayImage,
    /// Which pixels an image covers.
    pub covered: Vec<bool>,
    /// North, east of pixel (0, 0)'s centre (m).
    pub origin: [f64; 2],
    /// Pixel size (m).
    pub metres_per_pixel: f64,
    /// The key images' placements by the navigation and their corrections.
    pub placements: Vec<(Placement, Similarity)>,
    /// What was done.
    pub report: Report,
}

impl Mosaic {
    /// The seabed point (north, east) of a continuous pixel position (x right, y down).
    pub fn to_world(&self, x: f64, y: f64) -> [f64; 2] {
        [
            self.origin[0] - y * self.metres_per_pixel,
            self.origin[1] + x * self.metres_per_pixel,
        ]
    }

    /// The pixel position of a seabed point.
    pub fn to_pixel(&self, north: f64, east: f64) -> [f64; 2] {
        [
            (east - self.origin[1]) / self.metres_per_pixel,
            (self.origin[0] - north) / self.metres_per_pixel,
        ]
    }
}

/// The stages, for a progress bar.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Rectifying and detecting features.
    Features,
    /// Matching and fitting pairs.
    Pairs,
    /// Blending.
    Blend,
}

/// `T(g) = c + S·(g − c) + t`.
fn corrected(c: [f64; 2], s: &Similarity, g: [f64; 2]) -> [f64; 2] {
    let d = [g[0] - c[0], g[1] - c[1]];
    let r = Similarity { t: [0.0; 2], ..*s }.apply(d);
    [c[0] + r[0] + s.t[0], c[1] + r[1] + s.t[1]]
}

fn area(poly: &[[f64; 2]]) -> f64 {
    signed_area(poly).abs()
}

/// The shoelace area of `poly`, positive when its corners turn one way, negative the other.
fn signed_area(poly: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for k in 0..poly.len() {
        let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
        a += p[0] * q[1] - q[0] * p[1];
    }
    a / 2.0
}

/// The overlap of two footprints as a share of the smaller (bounding boxes of the
/// quadrilaterals, scaled by how much of its box each fills).
fn overlap(a: &Placement, b: &Placement) -> f64 {
    let (an, ae) = a.bounds;
    let (bn, be) = b.bounds;
    let dn = (an[1].min(bn[1]) - an[0].max(bn[0])).max(0.0);
    let de = (ae[1].min(be[1]) - ae[0].max(be[0])).max(0.0);
    let box_area = |n: [f64; 2], e: [f64; 2]| (n[1] - n[0]) * (e[1] - e[0]);
    let fill = |p: &Placement| area(&p.corners) / box_area(p.bounds.0, p.bounds.1);
    dn * de * fill(a).min(fill(b)) / area(&a.corners).min(area(&b.corners))
}

/// Builds the mosaic of `survey`; `progress(stage, done, total)` is told along the way.
pub fn build(
    survey: &Survey,
    options: &Options,
    progress: &mut dyn FnMut(Stage, usize, usize),
) -> Result<Mosaic, Error> {
    let cam = &survey.camera;
    let mut report = Report {
        images: survey.shots.len(),
        warnings: survey.warnings.clone(),
        ..Report::default()
    };
    // Placements by the navigation, then key images.
    let mut all = Vec::new();
    for (k, shot) in survey.shots.iter().enumerate() {
        let why = match shot.nav {
            None => Some("no navigation at its time".to_string()),
            Some(n) => match n.seabed_depth() {
                None => Some("no altitude at its time".into()),
                Some(d) => match Placement::new(k, cam, n.pose, d) {
                    None => Some("the camera does not look down at the seabed".into()),
                    Some(p) => {
                        let mean = shot.image.as_raw().iter().map(|&x| x as f64).sum::<f64>()
                            / shot.image.as_raw().len().max(1) as f64;
                        if mean < 8.0 {
                            Some(format!(
                                "too dark (mean grey level {mean:.1}: the lights off?)"
                            ))
                        } else {
                            all.push(p);
                            None
                        }
                    }
                },
            },
        };
        if let Some(w) = why {
            report.skipped.push((shot.seq, w));
        }
    }
    if all.is_empty() {
        return Err(Error::Empty(format!(
            "none of the {} images has a usable navigation and exposure",
            survey.shots.len()
        )));
    }
    let mut keys: Vec<Placement> = Vec::new();
    for p in all {
        let keep = match keys.last() {
            None => true,
            Some(last) => {
                let len = cam.footprint(p.seabed - p.pose.position[2])[0].max(0.05);
                let moved = (p.centre[0] - last.centre[0]).hypot(p.centre[1] - last.centre[1]);
                let turned = (p.pose.rpy[2] - last.pose.rpy[2] + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                moved >= options.key_spacing * len || turned.abs() > 0.35
            }
        };
        if keep {
            keys.push(p);
        }
    }
    report.key_images = keys.iter().map(|p| survey.shots[p.shot].seq).collect();
    let mut res: Vec<f64> = keys
        .iter()
        .map(|p| p.resolution(cam))
        .filter(|r| r.is_finite())
        .collect();
    res.sort_by(f64::total_cmp);
    let m = options.metres_per_pixel.unwrap_or_else(|| {
        (res.get(res.len() / 2).copied().unwrap_or(0.005) * 1000.0)
            .round()
            .max(1.0)
            / 1000.0
    });
    if !(m.is_finite() && m > 0.0) {
        return Err(Error::Input(format!(
            "the pixel size must be positive, not {m}"
        )));
    }
    report.metres_per_pixel = m;

    // The illumination: the mean image (the lights' cone, the vignetting).
    let illumination = illumination(survey, &keys);

    let t0 = std::time::Instant::now();
    let pairs_tests = features::test_pairs(options.seed);
    let mut feats = Vec::with_capacity(keys.len());
    if !options.navigation_only {
        for (k, p) in keys.iter().enumerate() {
            let (rect, mask, origin) =
                features::rectify(&survey.shots[p.shot].image, cam, p, &illumination, m);
            feats.push(features::detect(&rect, &mask, origin, m, &pairs_tests, 10));
            progress(Stage::Features, k + 1, keys.len());
        }
    }
    let t1 = std::time::Instant::now();

    // Pairs predicted by the navigation.
    let mut links: Vec<Link> = Vec::new();
    let mut linked = vec![false; keys.len()];
    let mut pair_links: Vec<(usize, std::ops::Range<usize>)> = Vec::new();
    if !options.navigation_only {
        let mut candidates = Vec::new();
        for i in 0..keys.len() {
            for j in i + 1..keys.len() {
                if overlap(&keys[i], &keys[j]) > 0.2 {
                    candidates.push((i, j));
                }
            }
        }
        for (done, &(i, j)) in candidates.iter().enumerate() {
            let ms = features::matches(&feats[i], &feats[j], options.gate);
            let xs: Vec<[f64; 2]> = ms.iter().map(|&(a, _)| feats[i].ground[a]).collect();
            let ys: Vec<[f64; 2]> = ms.iter().map(|&(_, b)| feats[j].ground[b]).collect();
            let seed = options.seed ^ ((i as u64) << 32 | j as u64);
            let fit = align::ransac(&xs, &ys, 2.5 * m, 300, seed);
            let inliers = fit.as_ref().map_or(0, |(_, inl)| inl.len());
            let sane = fit.as_ref().is_some_and(|(s, _)| {
                let (angle, scale) = s.angle_scale();
                angle.abs() < 0.2 && (scale - 1.0).abs() < 0.1
            });
            let accepted = sane && inliers >= options.min_inliers;
            let start = links.len();
            if let (true, Some((_, inl))) = (accepted, &fit) {
                // At most 40 inliers per pair, spread over the list, together as heavy as
                // `pair_points` independent points.
                let step = (inl.len() / 40).max(1);
                let used = inl.len().div_ceil(step) as f64;
                let sigma = 1.5 * m * (used / options.pair_points).max(1.0).sqrt();
                for &k in inl.iter().step_by(step) {
                    links.push(Link {
                        i,
                        j,
                        gi: xs[k],
                        gj: ys[k],
                        sigma,
                    });
                }
                linked[i] = true;
                linked[j] = true;
            }
            pair_links.push((report.pairs.len(), start..links.len()));
            report.pairs.push(PairReport {
                images: [
                    survey.shots[keys[i].shot].seq,
                    survey.shots[keys[j].shot].seq,
                ],
                matches: ms.len(),
                inliers,
                accepted,
                rejected: None,
                fit: fit.as_ref().map(|(s, _)| {
                    let (angle, scale) = s.angle_scale();
                    [angle.to_degrees(), scale, s.t[0], s.t[1]]
                }),
                residual_px: None,
            });
            progress(Stage::Pairs, done + 1, candidates.len());
        }
    }
    report.pairs_tried = report.pairs.len();
    let t2 = std::time::Instant::now();

    // The global alignment.
    let priors: Vec<Prior> = keys
        .iter()
        .map(|p| {
            let s = survey.shots[p.shot].nav.map_or([0.05; 3], |n| n.sigma);
            Prior {
                centre: p.centre,
                // Per axis: the larger of the north and east σ.
                sigma_t: s[0].max(s[1]).max(0.01),
                sigma_r: options.heading_sigma,
                sigma_s: options.scale_sigma,
            }
        })
        .collect();
    let common = options.heading_bias_sigma.map(|r| align::Common {
        sigma_r: r,
        sigma_s: options.scale_bias_sigma,
    });
    // The navigation's motion between consecutive key images: 5 mm plus 1 % of the distance.
    let odometry: Vec<align::Odometry> = keys
        .windows(2)
        .enumerate()
        .map(|(k, w)| align::Odometry {
            i: k,
            j: k + 1,
            sigma: 0.005
                + 0.01 * (w[1].centre[0] - w[0].centre[0]).hypot(w[1].centre[1] - w[0].centre[1]),
        })
        .collect();
    // Solved, then solved again without the pairs the solution disagrees with (a wrong fit
    // that RANSAC accepted bends the mosaic around it): at most three rounds.
    let residual = |corrections: &[Similarity], range: &std::ops::Range<usize>| -> f64 {
        let e: f64 = links[range.clone()]
            .iter()
            .map(|l| {
                let a = corrected(keys[l.i].centre, &corrections[l.i], l.gi);
                let b = corrected(keys[l.j].centre, &corrections[l.j], l.gj);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)) / (m * m)
            })
            .sum();
        (e / range.len().max(1) as f64).sqrt()
    };
    let mut active: Vec<bool> = pair_links.iter().map(|(_, r)| !r.is_empty()).collect();
    let mut corrections = vec![
        Similarity {
            a: 1.0,
            b: 0.0,
            t: [0.0; 2]
        };
        keys.len()
    ];
    if !options.navigation_only {
        for _ in 0..3 {
            let used: Vec<Link> = pair_links
                .iter()
                .zip(&active)
                .filter(|(_, a)| **a)
                .flat_map(|((_, r), _)| links[r.clone()].iter().copied())
                .collect();
            corrections = align::solve(&priors, common, &odometry, &used)
                .ok_or_else(|| Error::Empty("the global alignment is singular".into()))?;
            let mut res: Vec<(usize, f64)> = pair_links
                .iter()
                .enumerate()
                .filter(|(k, _)| active[*k])
                .map(|(k, (_, r))| (k, residual(&corrections, r)))
                .collect();
            let mut sorted: Vec<f64> = res.iter().map(|r| r.1).collect();
            sorted.sort_by(f64::total_cmp);
            let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
            let limit = (3.0 * median).max(3.0);
            res.retain(|r| r.1 > limit);
            if res.is_empty() {
                break;
            }
            for (k, r) in res {
                active[k] = false;
                let pr = &mut report.pairs[pair_links[k].0];
                pr.accepted = false;
                pr.rejected = Some(format!(
                    "the global alignment disagrees: {r:.1} px (limit {limit:.1} px)"
                ));
            }
        }
        linked = vec![false; keys.len()];
        for ((_, r), a) in pair_links.iter().zip(&active) {
            if *a && let Some(l) = links.get(r.start) {
                linked[l.i] = true;
                linked[l.j] = true;
            }
        }
    }
    let mut sq = 0.0;
    let mut n = 0usize;
    for ((r, range), a) in pair_links.iter().zip(&active) {
        if !*a {
            continue;
        }
        let e = residual(&corrections, range);
        sq += e * e * range.len() as f64;
        n += range.len();
        report.pairs[*r].residual_px = Some(e);
    }
    report.residual_rms_px = if n == 0 { 0.0 } else { (sq / n as f64).sqrt() };
    report.pairs_accepted = report.pairs.iter().filter(|p| p.accepted).count();
    report.mean_inliers = if report.pairs_accepted > 0 {
        report
            .pairs
            .iter()
            .filter(|p| p.accepted)
            .map(|p| p.inliers as f64)
            .sum::<f64>()
            / report.pairs_accepted as f64
    } else {
        0.0
    };
    if !options.navigation_only {
        for (k, p) in keys.iter().enumerate() {
            if !linked[k] {
                report.navigation_only.push(survey.shots[p.shot].seq);
            }
        }
        if !report.navigation_only.is_empty() {
            report.warnings.push(format!(
                "{} of {} key images matched no neighbour (a textureless patch?) and are placed by the navigation only: {:?}",
                report.navigation_only.len(),
                keys.len(),
                report.navigation_only
            ));
        }
    }
    let t3 = std::time::Instant::now();

    let placements: Vec<(Placement, Similarity)> = keys.into_iter().zip(corrections).collect();
    report.views = placements
        .iter()
        .map(|(p, s)| {
            let o = cam.ray(&p.pose, [0.0, 0.0]).0;
            View {
                image: survey.shots[p.shot].seq,
                nadir: corrected(p.centre, s, [o[0], o[1]]),
                height: p.seabed - o[2],
                corners: p.corners.map(|c| corrected(p.centre, s, c)),
            }
        })
        .collect();
    let (image, covered, origin) = blend(survey, &placements, &illumination, m, progress);
    let t4 = std::time::Instant::now();
    report.seconds = [
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        (t3 - t2).as_secs_f64(),
        (t4 - t3).as_secs_f64(),
    ];
    report.pairs_per_second = report.pairs_tried as f64 / (t2 - t1).as_secs_f64().max(1e-9);
    let mut mosaic = Mosaic {
        image,
        covered,
        origin,
        metres_per_pixel: m,
        placements,
        report,
    };
    mosaic.report.coverage = survey.area.map(|(n, e)| quality::coverage(&mosaic, n, e));
    mosaic.report.quality = quality::Quality::of(survey, &mosaic);
    Ok(mosaic)
}

/// The blending's weight of a view at a point: (its distance to the view's border / 50 px)
/// to this power.
const BLEND_POWER: i32 = 6;

/// The mean image over the key images, normalised to mean 1: how the lights and the lens
/// shade every image alike.
fn illumination(survey: &Survey, keys: &[Placement]) -> Vec<f32> {
    let k = &survey.camera.intrinsics;
    let n = (k.width * k.height) as usize;
    let mut sum = vec![0f64; n];
    for p in keys {
        for (s, &v) in sum.iter_mut().zip(survey.shots[p.shot].image.as_raw()) {
            *s += v as f64;
        }
    }
    // Smoothed: a box filter over 15 px takes out the texture the mean still has.
    let (w, h) = (k.width as usize, k.height as usize);
    let mut smooth = vec![0f64; n];
    let r = 15i64;
    for y in 0..h {
        for x in 0..w {
            let (mut s, mut c) = (0.0, 0.0);
            for dy in (-r..=r).step_by(5) {
                for dx in (-r..=r).step_by(5) {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    if xx >= 0 && yy >= 0 && (xx as usize) < w && (yy as usize) < h {
                        s += sum[yy as usize * w + xx as usize];
                        c += 1.0;
                    }
                }
            }
            smooth[y * w + x] = s / c;
        }
    }
    // Normalised to its mean: the mosaic keeps the images' mean grey level.
    let mean = smooth.iter().sum::<f64>() / n as f64;
    smooth
        .iter()
        .map(|&s| {
            if mean > 0.0 {
                (s / mean).max(0.05) as f32
            } else {
                1.0
            }
        })
        .collect()
}

/// Below this spread of the views' grey levels at a pixel (weighted standard deviation) the
/// mosaic shows their weighted mean; from it to `GHOST_FULL` above it, more and more the
/// value of the view that weighs most there.
const GHOST_SPREAD: f32 = 8.0;
/// See [`GHOST_SPREAD`].
const GHOST_FULL: f32 = 12.0;

/// A pixel's grey level from the views' `Σ w·v`, `Σ w·v²`, `Σ w` and the value `top` of the
/// view that weighs most there. Where the views agree (the seabed, registered to a pixel)
/// it is their weighted mean; where they disagree by more than texture and exposure do, it
/// is `top`'s. What stands off the seabed — the target, 10 cm above it — is drawn by each
/// view somewhere else (its parallax, `h / (H − h)` of the distance between the views'
/// nadirs: 4.4 cm between neighbouring tracks of the shipped survey), and a mean of two such
/// views draws two half-bright copies with a narrower bright part where they overlap (a
/// loop-campaign world's target: not found on the mosaic); one view draws it once.
fn deghosted(acc: f32, acc2: f32, wsum: f32, top: f32) -> f32 {
    let mean = acc / wsum;
    let spread = (acc2 / wsum - mean * mean).max(0.0).sqrt();
    let t = ((spread - GHOST_SPREAD) / (GHOST_FULL - GHOST_SPREAD)).clamp(0.0, 1.0);
    mean + t * (top - mean)
}

/// Each image, corrected for the illumination, into the mosaic, feathered towards its
/// borders; where the views disagree, the one that weighs most ([`deghosted`]). Returns the image, the covered pixels and the origin.
fn blend(
    survey: &Survey,
    placements: &[(Placement, Similarity)],
    illumination: &[f32],
    m: f64,
    progress: &mut dyn FnMut(Stage, usize, usize),
) -> (image::GrayImage, Vec<bool>, [f64; 2]) {
    let cam = &survey.camera;
    let (kw, kh) = (cam.intrinsics.width, cam.intrinsics.height);
    let mut n = [f64::INFINITY, f64::NEG_INFINITY];
    let mut e = [f64::INFINITY, f64::NEG_INFINITY];
    for (p, s) in placements {
        for c in &p.corners {
            let g = corrected(p.centre, s, *c);
            n = [n[0].min(g[0]), n[1].max(g[0])];
            e = [e[0].min(g[1]), e[1].max(g[1])];
        }
    }
    let origin = [
        (n[1] / m).ceil() * m - m / 2.0,
        (e[0] / m).floor() * m + m / 2.0,
    ];
    let cols = ((e[1] - e[0]) / m).ceil() as usize + 2;
    let rows = ((n[1] - n[0]) / m).ceil() as usize + 2;
    // Per pixel, side by side (one stream of memory, not five): Σ w·v, Σ w·v², Σ w, and the
    // weight and value of the view that weighs most there (for the ghosts).
    let mut sums = vec![[0f32; 5]; rows * cols];
    for (done, (p, s)) in placements.iter().enumerate() {
        let img = &survey.shots[p.shot].image;
        let (mut pn, mut pe) = (
            [f64::INFINITY, f64::NEG_INFINITY],
            [f64::INFINITY, f64::NEG_INFINITY],
        );
        for c in &p.corners {
            let g = corrected(p.centre, s, *c);
            pn = [pn[0].min(g[0]), pn[1].max(g[0])];
            pe = [pe[0].min(g[1]), pe[1].max(g[1])];
        }
        let r0 = (((origin[0] - pn[1]) / m).floor().max(0.0)) as usize;
        let r1 = (((origin[0] - pn[0]) / m).ceil() as usize + 1).min(rows);
        let c0 = (((pe[0] - origin[1]) / m).floor().max(0.0)) as usize;
        let c1 = (((pe[1] - origin[1]) / m).ceil() as usize + 1).min(cols);
        // Mosaic pixel → camera direction, one homography; along a row it changes by a
        // constant step.
        let h = p.corrected_homography(s);
        let step = [h[0][1] * m, h[1][1] * m, h[2][1] * m];
        let (kwf, khf) = (kw as f64, kh as f64);
        for r in r0..r1 {
            let mut d = camera::apply(&h, origin[0] - r as f64 * m, origin[1] + c0 as f64 * m);
            for c in c0..c1 {
                let here = d;
                d = [d[0] + step[0], d[1] + step[1], d[2] + step[2]];
                let Some(px) = cam.intrinsics.project(here) else {
                    continue;
                };
                if !(px[0] >= 0.5 && px[1] >= 0.5 && px[0] <= kwf - 0.5 && px[1] <= khf - 0.5) {
                    continue;
                }
                let (x, y) = (px[0] - 0.5, px[1] - 0.5);
                let v = bilinear(img, x, y);
                let (xi, yi) = (
                    (x.round() as u32).min(kw - 1),
                    (y.round() as u32).min(kh - 1),
                );
                let light = illumination[(yi * kw + xi) as usize];
                let border = x
                    .min(kw as f64 - 1.0 - x)
                    .min(y)
                    .min(kh as f64 - 1.0 - y)
                    .max(0.0)
                    + 1.0;
                // Steeply: where images overlap, the one that sees the point nearest its
                // centre dominates (what stands off the seabed, seen from different
                // places, would blur otherwise).
                let w = ((border / 50.0) as f32).powi(BLEND_POWER);
                let v = v as f32 / light;
                let p = &mut sums[r * cols + c];
                p[0] += w * v;
                p[1] += w * v * v;
                p[2] += w;
                if w > p[3] {
                    p[3] = w;
                    p[4] = v;
                }
            }
        }
        progress(Stage::Blend, done + 1, placements.len());
    }
    let mut image = image::GrayImage::new(cols as u32, rows as u32);
    let mut covered = vec![false; rows * cols];
    for (k, px) in image.pixels_mut().enumerate() {
        let [acc, acc2, wsum, _, top] = sums[k];
        if wsum > 0.0 {
            px[0] = deghosted(acc, acc2, wsum, top).round().clamp(1.0, 255.0) as u8;
            covered[k] = true;
        }
    }
    (image, covered, origin)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Views that agree are averaged; views that disagree (one sees the standing target,
    /// the other the seabed beside it) give the heavier view's value, not a half-bright
    /// ghost; in between, a mix.
    #[test]
    fn disagreeing_views_give_the_heavier_ones_value() {
        let sums = |views: &[(f32, f32)]| {
            let (mut a, mut a2, mut w, mut top) = (0.0, 0.0, 0.0, (0.0f32, 0.0f32));
            for &(wi, v) in views {
                a += wi * v;
                a2 += wi * v * v;
                w += wi;
                if wi > top.0 {
                    top = (wi, v);
                }
            }
            deghosted(a, a2, w, top.1)
        };
        // Texture and exposure: a few grey levels apart, the mean.
        assert!((sums(&[(1.0, 100.0), (0.8, 104.0)]) - 101.78).abs() < 0.01);
        // The target (200) in one view, the seabed (60) in the other.
        assert_eq!(sums(&[(1.0, 200.0), (0.9, 60.0)]), 200.0);
        assert_eq!(sums(&[(0.9, 200.0), (1.0, 60.0)]), 60.0);
        // 20 apart with equal weights: spread 10, half-way between the mean and the top.
        let v = sums(&[(1.0, 110.0), (1.0 - 1e-6, 90.0)]);
        assert!((v - 105.0).abs() < 0.01, "{v}");
    }

    /// A view from 2 m above the seabed with its nadir at `n` and a 3 × 2 m footprint.
    fn view(n: [f64; 2]) -> View {
        View {
            image: 0,
            nadir: n,
            height: 2.0,
            corners: [
                [n[0] + 1.5, n[1] - 1.0],
                [n[0] + 1.5, n[1] + 1.0],
                [n[0] - 1.5, n[1] + 1.0],
                [n[0] - 1.5, n[1] - 1.0],
            ],
        }
    }

    #[test]
    fn a_point_above_the_seabed_is_put_back_under_its_projection() {
        // A top face 0.1 m up at (0.7, 0.2), seen from a camera whose nadir is the origin:
        // drawn 0.1 / 1.9 further out on the seabed plane.
        let v = [view([0.0, 0.0])];
        let q = [0.7, 0.2];
        let drawn = [q[0] * 2.0 / 1.9, q[1] * 2.0 / 1.9];
        let back = above_seabed(&v, drawn, 0.1).expect("seen");
        assert!(
            (back[0] - q[0]).abs() < 1e-9 && (back[1] - q[1]).abs() < 1e-9,
            "{back:?}"
        );
        // On the seabed, nothing moves; outside every footprint, nothing is known.
        assert_eq!(above_seabed(&v, drawn, 0.0), Some(drawn));
        assert_eq!(above_seabed(&v, [5.0, 0.0], 0.1), None);
    }

    #[test]
    fn the_most_central_view_decides() {
        // Two views: one with the point near its centre, one with it near its border. The
        // mosaic shows the first's projection (the blending's weights); putting it back
        // through the second's geometry would miss by centimetres.
        let near = view([0.6, 0.0]);
        let far = view([-0.7, 0.5]);
        let q = [0.65, 0.1];
        let seen = |v: &View| {
            let l = v.height / (v.height - 0.1);
            [
                v.nadir[0] + l * (q[0] - v.nadir[0]),
                v.nadir[1] + l * (q[1] - v.nadir[1]),
            ]
        };
        let back = above_seabed(&[near.clone(), far.clone()], seen(&near), 0.1).expect("seen");
        let off = (back[0] - q[0]).hypot(back[1] - q[1]);
        assert!(off < 2e-3, "{back:?}: {off} m off");
        let wrong = above_seabed(&[far], seen(&near), 0.1).expect("seen");
        assert!((wrong[0] - q[0]).hypot(wrong[1] - q[1]) > 0.02, "{wrong:?}");
    }
}
