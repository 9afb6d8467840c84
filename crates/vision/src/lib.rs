//! Finding the target in a grey image: the vehicle's visual search (`SearchObject`, on the
//! camera's frames) and the target's pick on the mosaic (`rauvi-cli target`) use this one
//! detector.
//!
//! 1. **Bright regions against the local background**: a pixel is bright when it is above
//!    `ratio` × the mean of a window about 2.5 target lengths wide around it (integral
//!    images; the lights' cone and the daylight's gradient cancel out) and above `floor`
//!    (a dark frame finds nothing). Zero pixels are no data (a mosaic's uncovered area) and
//!    take no part in the means.
//! 2. **Regions of the characterised size**: 8-connected regions (`imageproc`), their
//!    centroid and long axis from the second moments, their length and width as the
//!    rectangle with the same moments; kept when both sides are within `size_tolerance` of
//!    the expected ones, the region fills its rectangle, has an edge (its mean grey level at
//!    least `min_edge_contrast` × the mean on a ring just outside it: the lights' bright
//!    spot, or a lighter patch of sand, fades out instead), an even face (`max_spread`;
//!    measured: the object 0.015, a strip of sand beside a rock 0.14 with an edge of 1.53
//!    against the object's 2.54) and does not touch the image's border (a target cut by the
//!    border has the wrong size and centroid).
//! 3. **The appearance** ([`Appearance`]): a grid of grey levels over the target's box and a
//!    margin, in the target's own frame (along and across its long axis, relative to its
//!    size), so that a grid cropped from the mosaic compares with one sampled in a camera
//!    frame at any scale and heading. The score is the normalised cross-correlation, the
//!    better of the axis' two directions; when the target's interior has a pattern of its
//!    own (the object's spot), the mean of the whole grid's and the interior's correlations,
//!    so that a plain box of the same size does not pass for it. A candidate below
//!    `min_score` is not the target.
//!
//! Angles are the long axis' direction from the image's up, clockwise (towards +x), in
//! (−π/2, π/2]; in a camera frame up is forward and x starboard, on a north-up mosaic that is
//! the heading.

#![deny(unsafe_code)]

use base64::Engine;
pub use image::GrayImage;

/// The detector's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// A pixel is bright above this × its background.
    pub ratio: f64,
    /// ... and above this grey level.
    pub floor: u8,
    /// A region's length and width may differ from the expected ones by this factor
    /// (ln-symmetric: 0.35 accepts 1/1.35 to 1.35 times).
    pub size_tolerance: f64,
    /// The least share of its moment rectangle a region covers.
    pub min_fill: f64,
    /// The least ratio of a region's mean grey level to the mean just outside it (on its
    /// moment rectangle grown by [`EDGE_MARGIN`]): a target has an edge, the lights' bright
    /// spot or a lighter patch of sand fades out.
    pub min_edge_contrast: f64,
    /// The most a region's grey levels may spread about their best plane (standard deviation
    /// over mean): a target's face is even, a strip of sand between ripples or beside a rock
    /// is not.
    pub max_spread: f64,
    /// The least appearance score of a target (when an appearance is given).
    pub min_score: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            ratio: 1.3,
            floor: 16,
            size_tolerance: 0.35,
            min_fill: 0.6,
            min_edge_contrast: 1.8,
            max_spread: 0.1,
            min_score: 0.5,
        }
    }
}

/// A region that may be the target, in the image's pixels (x right, y down).
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Centroid (px).
    pub centroid: [f64; 2],
    /// Length and width (px) of the rectangle with the region's second moments.
    pub size: [f64; 2],
    /// The long axis' direction from up, clockwise (rad, in (−π/2, π/2]).
    pub axis: f64,
    /// The region's area (px).
    pub area: usize,
    /// The appearance's score, when an appearance was given.
    pub score: Option<f64>,
}

/// Integral images of the grey levels and of the pixels with data.
struct Integral {
    w: usize,
    sum: Vec<u64>,
    count: Vec<u32>,
}

impl Integral {
    fn new(image: &GrayImage) -> Self {
        let (w, h) = (image.width() as usize, image.height() as usize);
        let mut sum = vec![0u64; (w + 1) * (h + 1)];
        let mut count = vec![0u32; (w + 1) * (h + 1)];
        let px = image.as_raw();
        for y in 0..h {
            let (mut rs, mut rc) = (0u64, 0u32);
            for x in 0..w {
                let v = px[y * w + x];
                rs += u64::from(v);
                rc += u32::from(v > 0);
                let i = (y + 1) * (w + 1) + x + 1;
                sum[i] = sum[i - (w + 1)] + rs;
                count[i] = count[i - (w + 1)] + rc;
            }
        }
        Self {
            w: w + 1,
            sum,
            count,
        }
    }

    /// The mean over the pixels with data in `[x0, x1) × [y0, y1)`.
    fn mean(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
        let at = |x: usize, y: usize| y * self.w + x;
        let s = self.sum[at(x1, y1)] + self.sum[at(x0, y0)]
            - self.sum[at(x1, y0)]
            - self.sum[at(x0, y1)];
        let c = self.count[at(x1, y1)] + self.count[at(x0, y0)]
            - self.count[at(x1, y0)]
            - self.count[at(x0, y1)];
        if c == 0 { 0.0 } else { s as f64 / f64::from(c) }
    }
}

/// The bright pixels (255) against the background in a window `2 half + 1` wide.
pub fn bright_mask(image: &GrayImage, half: usize, options: &Options) -> GrayImage {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let integral = Integral::new(image);
    let px = image.as_raw();
    let mut out = vec![0u8; w * h];
    for y in 0..h {
        let (y0, y1) = (y.saturating_sub(half), (y + half + 1).min(h));
        for x in 0..w {
            let v = px[y * w + x];
            if v <= options.floor {
                continue;
            }
            let (x0, x1) = (x.saturating_sub(half), (x + half + 1).min(w));
            if f64::from(v) > options.ratio * integral.mean(x0, y0, x1, y1) {
                out[y * w + x] = 255;
            }
        }
    }
    GrayImage::from_raw(w as u32, h as u32, out).unwrap_or_default()
}

/// One region's moments and bounds.
#[derive(Clone, Copy, Default)]
struct Moments {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    syy: f64,
    sxy: f64,
    /// Σ grey level.
    sv: f64,
    /// Σ grey level², Σ x·v, Σ y·v.
    svv: f64,
    sxv: f64,
    syv: f64,
    min: [u32; 2],
    max: [u32; 2],
}

impl Moments {
    fn add(&mut self, x: u32, y: u32, v: u8) {
        self.sv += f64::from(v);
        self.svv += f64::from(v) * f64::from(v);
        self.sxv += f64::from(x) * f64::from(v);
        self.syv += f64::from(y) * f64::from(v);
        if self.n == 0.0 {
            self.min = [x, y];
            self.max = [x, y];
        }
        let (fx, fy) = (f64::from(x), f64::from(y));
        self.n += 1.0;
        self.sx += fx;
        self.sy += fy;
        self.sxx += fx * fx;
        self.syy += fy * fy;
        self.sxy += fx * fy;
        self.min = [self.min[0].min(x), self.min[1].min(y)];
        self.max = [self.max[0].max(x), self.max[1].max(y)];
    }

    /// The standard deviation of the grey levels about the plane that fits them best (the
    /// lights' gradient across a face is not its texture).
    fn residual_spread(&self) -> f64 {
        let n = self.n;
        let (cx, cy, cv) = (self.sx / n, self.sy / n, self.sv / n);
        // Centred second moments.
        let (xx, yy, xy) = (
            self.sxx / n - cx * cx,
            self.syy / n - cy * cy,
            self.sxy / n - cx * cy,
        );
        let (xv, yv, vv) = (
            self.sxv / n - cx * cv,
            self.syv / n - cy * cv,
            self.svv / n - cv * cv,
        );
        let det = xx * yy - xy * xy;
        let explained = if det > 1e-9 {
            let b = (yy * xv - xy * yv) / det;
            let c = (xx * yv - xy * xv) / det;
            b * xv + c * yv
        } else {
            0.0
        };
        (vv - explained).max(0.0).sqrt()
    }

    /// Centroid, length and width, the long axis from up clockwise.
    fn shape(&self) -> ([f64; 2], [f64; 2], f64) {
        let n = self.n;
        let (cx, cy) = (self.sx / n, self.sy / n);
        let (vxx, vyy, vxy) = (
            self.sxx / n - cx * cx,
            self.syy / n - cy * cy,
            self.sxy / n - cx * cy,
        );
        let tr = vxx + vyy;
        let det = vxx * vyy - vxy * vxy;
        let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
        let (l1, l2) = (tr / 2.0 + disc, (tr / 2.0 - disc).max(0.0));
        // The long axis in image coordinates (x right, y down) is (cos θ, sin θ); from up
        // (−y) clockwise towards +x, the direction (sin a, −cos a).
        let theta = 0.5 * (2.0 * vxy).atan2(vxx - vyy);
        let axis = headless(theta.cos().atan2(-theta.sin()));
        // A uniform rectangle of side L has the variance L²/12 along it.
        ([cx, cy], [(12.0 * l1).sqrt(), (12.0 * l2).sqrt()], axis)
    }
}

/// An axis' direction in (−π/2, π/2].
pub fn headless(a: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let r = (a + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2;
    if r <= -FRAC_PI_2 { r + PI } else { r }
}

/// The regions of `image` that may be a target of `expected` length and width (px), best
/// first: by appearance score when `appearance` is given (candidates below
/// `options.min_score` left out), else by how near their size is to the expected one.
pub fn find(
    image: &GrayImage,
    expected: [f64; 2],
    appearance: Option<&Appearance>,
    options: &Options,
) -> Vec<Candidate> {
    let [el, ew] = expected;
    if !(el > 1.0 && ew > 1.0 && el.is_finite() && ew.is_finite()) {
        return Vec::new();
    }
    let (w, h) = (image.width(), image.height());
    if w < 3 || h < 3 {
        return Vec::new();
    }
    let half = ((1.25 * el.max(ew)).ceil() as usize).max(4);
    let mask = bright_mask(image, half, options);
    let labels = imageproc::region_labelling::connected_components(
        &mask,
        imageproc::region_labelling::Connectivity::Eight,
        image::Luma([0u8]),
    );
    let mut regions: Vec<Moments> = Vec::new();
    for (x, y, l) in labels.enumerate_pixels() {
        let l = l[0] as usize;
        if l == 0 {
            continue;
        }
        if regions.len() < l {
            regions.resize(l, Moments::default());
        }
        regions[l - 1].add(x, y, image.get_pixel(x, y)[0]);
    }
    let tolerance = (1.0 + options.size_tolerance).ln();
    // Smaller than this fraction of the expected area, a region cannot be the target.
    let least = 0.25 * el * ew;
    let mut out: Vec<(f64, Candidate)> = regions
        .iter()
        .filter(|m| m.n >= least && m.n >= 4.0)
        .filter(|m| m.min[0] > 0 && m.min[1] > 0 && m.max[0] < w - 1 && m.max[1] < h - 1)
        .filter_map(|m| {
            let (centroid, size, axis) = m.shape();
            let off = [(size[0] / el).ln().abs(), (size[1] / ew).ln().abs()];
            if off[0] > tolerance || off[1] > tolerance {
                return None;
            }
            if m.n < options.min_fill * size[0] * size[1] {
                return None;
            }
            let axis = edge_axis(image, centroid, axis, size).unwrap_or(axis);
            let outside = ring_mean(image, centroid, axis, size)?;
            let mean = m.sv / m.n;
            if mean < options.min_edge_contrast * outside {
                return None;
            }
            if m.residual_spread() > options.max_spread * mean {
                return None;
            }
            let score = match appearance {
                Some(a) => {
                    let s = a.score(image, centroid, axis, size)?;
                    if s < options.min_score {
                        return None;
                    }
                    Some(s)
                }
                None => None,
            };
            let rank = score.map_or(-(off[0] + off[1]), |s| s);
            Some((
                rank,
                Candidate {
                    centroid,
                    size,
                    axis,
                    area: m.n as usize,
                    score,
                },
            ))
        })
        .collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out.into_iter().map(|(_, c)| c).collect()
}

/// The box's axis from its long edges: the moments' axis tilts when part of the face is
/// shaded or cut off by the bright mask (a mosaic's seam across the target, the lights'
/// fall-off), its straight edges do not. Along scanlines across the moments' axis, each
/// long edge is where the grey level first falls halfway from the scanline's middle to
/// the ring outside (subpixel, so shading along the face does not move it); a line fitted
/// robustly to each edge's points ([`robust_line`]: a scanline may meet an end or a
/// shaded part instead) gives its direction. `None` (keep the moments') when an edge has fewer than 8 points or the
/// correction is more than 20°.
fn edge_axis(image: &GrayImage, centre: [f64; 2], axis: f64, size: [f64; 2]) -> Option<f64> {
    let (s, c) = axis.sin_cos();
    let (e1, e2) = ([s, -c], [c, s]);
    let (hl, hw) = (size[0] / 2.0, size[1] / 2.0);
    let at = |a: f64, b: f64| {
        bilinear(
            image,
            centre[0] + a * e1[0] + b * e2[0],
            centre[1] + a * e1[1] + b * e2[1],
        )
    };
    const LINES: usize = 24;
    let mut slopes = Vec::new();
    for side in [1.0, -1.0] {
        let mut pts: Vec<[f64; 2]> = Vec::new();
        for k in 0..LINES {
            let a = (k as f64 + 0.5) / LINES as f64 * 1.6 * hl - 0.8 * hl;
            let (Some(inside), Some(outside)) = (at(a, 0.0), at(a, side * EDGE_MARGIN * hw)) else {
                continue;
            };
            if inside <= outside {
                continue;
            }
            let mid = (inside + outside) / 2.0;
            // Half-pixel steps out from the middle line.
            let steps = (2.0 * EDGE_MARGIN * hw).ceil() as usize;
            let mut prev = inside;
            for j in 1..=steps {
                let b = j as f64 * 0.5;
                let Some(v) = at(a, side * b) else { break };
                if v < mid {
                    let f = (prev - mid) / (prev - v).max(1e-9);
                    pts.push([a, b - 0.5 + 0.5 * f]);
                    break;
                }
                prev = v;
            }
        }
        let fit = robust_line(&pts)?;
        // The edge at +b leans by atan(slope) from the axis; at −b the sign turns.
        slopes.push(side * fit.1);
    }
    let turn = ((slopes[0] + slopes[1]) / 2.0).atan();
    if turn.abs() > 20f64.to_radians() {
        return None;
    }
    // b grows along e2 (clockwise of e1): a positive slope turns the axis clockwise.
    let mut best = axis + turn;
    let half = std::f64::consts::FRAC_PI_2;
    if best > half {
        best -= std::f64::consts::PI;
    } else if best <= -half {
        best += std::f64::consts::PI;
    }
    Some(best)
}

/// The line through the most of `pts` within 1 px (every pair tried), fitted again by
/// least squares on those; `None` under 8 of them.
fn robust_line(pts: &[[f64; 2]]) -> Option<(f64, f64)> {
    let mut best: Vec<[f64; 2]> = Vec::new();
    for (i, p) in pts.iter().enumerate() {
        for q in &pts[i + 1..] {
            if (q[0] - p[0]).abs() < 1e-9 {
                continue;
            }
            let c1 = (q[1] - p[1]) / (q[0] - p[0]);
            let c0 = p[1] - c1 * p[0];
            let near: Vec<[f64; 2]> = pts
                .iter()
                .copied()
                .filter(|r| (r[1] - (c0 + c1 * r[0])).abs() <= 1.0)
                .collect();
            if near.len() > best.len() {
                best = near;
            }
        }
    }
    if best.len() < 8 {
        return None;
    }
    line(&best)
}

/// The least-squares line `y = c0 + c1·x` through `pts` ([x, y]); `None` under 2 points
/// or when they stand on one x.
fn line(pts: &[[f64; 2]]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let (mx, my) = (
        pts.iter().map(|p| p[0]).sum::<f64>() / n,
        pts.iter().map(|p| p[1]).sum::<f64>() / n,
    );
    let sxx: f64 = pts.iter().map(|p| (p[0] - mx).powi(2)).sum();
    if sxx <= 1e-9 {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p[0] - mx) * (p[1] - my)).sum();
    let c1 = sxy / sxx;
    Some((my - c1 * mx, c1))
}

/// The ring [`Options::min_edge_contrast`] looks at: the moment rectangle grown by this.
pub const EDGE_MARGIN: f64 = 1.3;

/// The mean grey level on the rectangle of `size` × [`EDGE_MARGIN`] around `centre` along
/// `axis` (64 points); `None` when fewer than half of them are in the image with data.
fn ring_mean(image: &GrayImage, centre: [f64; 2], axis: f64, size: [f64; 2]) -> Option<f64> {
    let (s, c) = axis.sin_cos();
    let (e1, e2) = ([s, -c], [c, s]);
    let (hl, hw) = (EDGE_MARGIN * size[0] / 2.0, EDGE_MARGIN * size[1] / 2.0);
    const N: usize = 16;
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..N {
        let t = (k as f64 + 0.5) / N as f64 * 2.0 - 1.0;
        for (a, b) in [(t * hl, hw), (t * hl, -hw), (hl, t * hw), (-hl, t * hw)] {
            let x = centre[0] + a * e1[0] + b * e2[0];
            let y = centre[1] + a * e1[1] + b * e2[1];
            if let Some(v) = bilinear(image, x, y) {
                sum += v;
                n += 1;
            }
        }
    }
    (n >= 2 * N).then(|| sum / n as f64)
}

/// How far the appearance's grid reaches: this × the target's length and width.
pub const MARGIN: f64 = 1.5;
/// Cells of the appearance's grid along the long axis.
pub const ALONG: usize = 16;

/// Why an appearance's text does not read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AppearanceError {
    /// Not `ALONGxACROSS:BASE64`.
    #[error("an appearance is ALONGxACROSS:BASE64 (e.g. 16x10:…), not `{0}`")]
    Form(String),
    /// The grid is empty or too large.
    #[error("an appearance grid of {0} x {1} cells: each side must be 2 to 64")]
    Grid(usize, usize),
    /// The bytes are not base64 or not as many as the cells.
    #[error("the appearance's data: {0}")]
    Data(String),
}

/// The target's appearance: grey levels on a grid over its box and a margin, in its own
/// frame (rows along the long axis from its head, columns across it from its left).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Appearance {
    along: usize,
    across: usize,
    values: Vec<u8>,
}

/// The grid's sample points: cell centres, each the mean of 3 × 3 bilinear samples; `None`
/// when any cell leaves the image.
fn grid(
    image: &GrayImage,
    centre: [f64; 2],
    axis: f64,
    size: [f64; 2],
    cells: [usize; 2],
) -> Option<Vec<f64>> {
    grid_cells(image, centre, axis, size, cells)
        .into_iter()
        .collect()
}

/// [`grid`]'s cells one by one: `None` for a cell partly outside the image or on pixels
/// without data.
fn grid_cells(
    image: &GrayImage,
    centre: [f64; 2],
    axis: f64,
    size: [f64; 2],
    cells: [usize; 2],
) -> Vec<Option<f64>> {
    let (s, c) = axis.sin_cos();
    // Along: from up clockwise (sin a, −cos a); across: that turned a right angle clockwise.
    let e1 = [s, -c];
    let e2 = [c, s];
    let [na, nc] = cells;
    let (step_a, step_c) = (MARGIN * size[0] / na as f64, MARGIN * size[1] / nc as f64);
    let mut out = Vec::with_capacity(na * nc);
    for i in 0..na {
        for j in 0..nc {
            let mut acc = Some(0.0);
            for di in 0..3 {
                for dj in 0..3 {
                    let a = (i as f64 + (di as f64 + 0.5) / 3.0 - na as f64 / 2.0) * step_a;
                    let b = (j as f64 + (dj as f64 + 0.5) / 3.0 - nc as f64 / 2.0) * step_c;
                    let x = centre[0] + a * e1[0] + b * e2[0];
                    let y = centre[1] + a * e1[1] + b * e2[1];
                    acc = acc.zip(bilinear(image, x, y)).map(|(s, v)| s + v);
                }
            }
            out.push(acc.map(|s| s / 9.0));
        }
    }
    out
}

/// [`Appearance::score`] needs at least this share of the grid's cells in the image (a
/// target seen near the frame's edge, close below the camera, has part of its margin
/// outside), and every cell of its interior.
pub const MIN_COVER: f64 = 0.6;

/// The grey level at (x, y) (pixel centres at integers), `None` outside the image or on a
/// pixel without data.
fn bilinear(image: &GrayImage, x: f64, y: f64) -> Option<f64> {
    let (w, h) = (f64::from(image.width()), f64::from(image.height()));
    if !(x >= 0.0 && y >= 0.0 && x <= w - 1.0 && y <= h - 1.0) {
        return None;
    }
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as u32, y0 as u32);
    let (x1, y1) = (
        (x0 + 1).min(image.width() - 1),
        (y0 + 1).min(image.height() - 1),
    );
    let p = |x: u32, y: u32| f64::from(image.get_pixel(x, y)[0]);
    let v = [p(x0, y0), p(x1, y0), p(x0, y1), p(x1, y1)];
    if v.contains(&0.0) {
        return None;
    }
    Some((v[0] * (1.0 - fx) + v[1] * fx) * (1.0 - fy) + (v[2] * (1.0 - fx) + v[3] * fx) * fy)
}

/// The normalised cross-correlation of two equally long series (0 when either is flat).
fn ncc(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (x, y) = (x - ma, y - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa <= 1e-9 || sbb <= 1e-9 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// The standard deviation of a series.
fn spread(v: &[f64]) -> f64 {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

impl Appearance {
    /// The grid's cells across for a target of `size` (length, width): as square as the
    /// box allows, 2 to 16.
    fn cells_across(size: [f64; 2]) -> usize {
        ((ALONG as f64 * size[1] / size[0]).round() as usize).clamp(2, ALONG)
    }

    /// The appearance of the target at `centre` (px) with its long axis at `axis` and its
    /// `size` (length, width; px) in `image`; `None` when the grid leaves the image or its
    /// data.
    pub fn sample(image: &GrayImage, centre: [f64; 2], axis: f64, size: [f64; 2]) -> Option<Self> {
        if !(size[0] > 0.0 && size[1] > 0.0) {
            return None;
        }
        let across = Self::cells_across(size);
        let g = grid(image, centre, axis, size, [ALONG, across])?;
        Some(Self {
            along: ALONG,
            across,
            values: g
                .iter()
                .map(|v| v.round().clamp(0.0, 255.0) as u8)
                .collect(),
        })
    }

    /// How much the region at `centre`, `axis`, `size` in `image` looks like this target:
    /// the normalised cross-correlation of the grids, the better of the two directions of
    /// the axis (in [−1, 1]), over the cells in the image; `None` when fewer than
    /// [`MIN_COVER`] of them or not all of the interior's are.
    pub fn score(
        &self,
        image: &GrayImage,
        centre: [f64; 2],
        axis: f64,
        size: [f64; 2],
    ) -> Option<f64> {
        let cells = grid_cells(image, centre, axis, size, [self.along, self.across]);
        let inside = self.interior();
        let seen = cells.iter().filter(|c| c.is_some()).count();
        if (seen as f64) < MIN_COVER * cells.len() as f64
            || inside.iter().any(|&i| cells[i].is_none())
        {
            return None;
        }
        let t: Vec<f64> = self.values.iter().map(|&v| f64::from(v)).collect();
        let ti: Vec<f64> = inside.iter().map(|&i| t[i]).collect();
        let gi: Vec<f64> = inside.iter().filter_map(|&i| cells[i]).collect();
        // The interior's own pattern counts when the target has one (a plain box's
        // interior is flat: its correlation would be the noise's).
        let patterned = spread(&ti) > 0.15 * spread(&t);
        let both = |t: &[f64], ti: &[f64]| {
            // The whole grid over the cells in the image.
            let (a, b): (Vec<f64>, Vec<f64>) = cells
                .iter()
                .zip(t)
                .filter_map(|(c, t)| c.map(|c| (c, *t)))
                .unzip();
            let whole = ncc(&a, &b);
            if patterned {
                0.5 * (whole + ncc(&gi, ti))
            } else {
                whole
            }
        };
        // The other direction of the axis: the grid turned half a turn is the reversed
        // series (the interior is symmetric, so its cells reverse too).
        let rev = |v: &[f64]| -> Vec<f64> { v.iter().rev().copied().collect() };
        Some(both(&t, &ti).max(both(&rev(&t), &rev(&ti))))
    }

    /// The cells inside the target's outline (their centres within 0.4 of its length and
    /// width from the centre), in row-major order.
    fn interior(&self) -> Vec<usize> {
        let at = |k: usize, n: usize| ((k as f64 + 0.5) / n as f64 - 0.5) * MARGIN;
        (0..self.along)
            .flat_map(|i| (0..self.across).map(move |j| (i, j)))
            .filter(|&(i, j)| at(i, self.along).abs() < 0.4 && at(j, self.across).abs() < 0.4)
            .map(|(i, j)| i * self.across + j)
            .collect()
    }

    /// The grid's cells (along, across).
    pub fn cells(&self) -> [usize; 2] {
        [self.along, self.across]
    }

    /// As text: `ALONGxACROSS:BASE64` (standard alphabet, no padding; no `;` nor `=`, so it
    /// sits in a characterisation's `key=value;…` list).
    pub fn encode(&self) -> String {
        format!(
            "{}x{}:{}",
            self.along,
            self.across,
            base64::engine::general_purpose::STANDARD_NO_PAD.encode(&self.values)
        )
    }

    /// Reads [`Appearance::encode`]'s text.
    pub fn decode(text: &str) -> Result<Self, AppearanceError> {
        let form = || AppearanceError::Form(text.chars().take(40).collect());
        let (dims, data) = text.trim().split_once(':').ok_or_else(form)?;
        let (a, c) = dims.split_once('x').ok_or_else(form)?;
        let along: usize = a.trim().parse().map_err(|_| form())?;
        let across: usize = c.trim().parse().map_err(|_| form())?;
        if !(2..=64).contains(&along) || !(2..=64).contains(&across) {
            return Err(AppearanceError::Grid(along, across));
        }
        let values = base64::engine::general_purpose::STANDARD_NO_PAD
            .decode(data.trim())
            .map_err(|e| AppearanceError::Data(e.to_string()))?;
        if values.len() != along * across {
            return Err(AppearanceError::Data(format!(
                "{} bytes for {along} x {across} cells",
                values.len()
            )));
        }
        Ok(Self {
            along,
            across,
            values,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headless_axes_fold_into_half_a_turn() {
        use std::f64::consts::{FRAC_PI_2, PI};
        for a in [-3.0, -FRAC_PI_2, -0.3, 0.0, 0.4, FRAC_PI_2, 2.0, 7.0] {
            let h = headless(a);
            assert!(
                h > -FRAC_PI_2 - 1e-12 && h <= FRAC_PI_2 + 1e-12,
                "{a} → {h}"
            );
            let k = (a - h) / PI;
            assert!((k - k.round()).abs() < 1e-9, "{a} → {h}");
        }
    }

    #[test]
    fn bad_appearance_texts_say_why() {
        assert!(matches!(
            Appearance::decode("abc"),
            Err(AppearanceError::Form(_))
        ));
        assert!(matches!(
            Appearance::decode("1x4:AAAA"),
            Err(AppearanceError::Grid(1, 4))
        ));
        assert!(matches!(
            Appearance::decode("2x2:!!!!"),
            Err(AppearanceError::Data(_))
        ));
        assert!(matches!(
            Appearance::decode("2x2:AAA"),
            Err(AppearanceError::Data(_))
        ));
        let a = Appearance {
            along: 2,
            across: 3,
            values: vec![1, 2, 3, 250, 0, 9],
        };
        assert_eq!(Appearance::decode(&a.encode()), Ok(a));
    }
}
