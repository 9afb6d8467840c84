//! Each image rectified onto the seabed by its navigation (north up, the mosaic's pixel
//! size), FAST-9 corners spread over it and BRIEF descriptors of them (`imageproc`), and
//! the matching of two images' features near where the navigation predicts them.

use imageproc::binary_descriptors::BinaryDescriptor;
use imageproc::binary_descriptors::brief::{BriefDescriptor, TestPair, brief};
use imageproc::point::Point;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::Placement;

/// FAST's threshold (grey levels): low, the strongest corners of each cell are kept (a
/// fixed 12 left a noise-free, smooth image without a pair; 16-to-4 adapted per image was
/// slower and no better on the default survey).
const FAST_THRESHOLD: u8 = 8;

/// BRIEF patches are 31 px across; a keypoint needs this much valid image around it.
const PATCH: i64 = 17;

/// The features of one image.
#[derive(Clone)]
pub struct Features {
    /// Each keypoint's position on the seabed as the navigation places the image (north,
    /// east; m).
    pub ground: Vec<[f64; 2]>,
    /// Their descriptors.
    pub descriptors: Vec<BriefDescriptor>,
}

/// BRIEF's test pairs, drawn once from a fixed seed (imageproc would draw them from the
/// thread's random generator, and the mosaic must not depend on it).
pub fn test_pairs(seed: u64) -> Vec<TestPair> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(16.0f64, 6.6).unwrap_or_else(|_| unreachable!("a valid σ"));
    let mut pairs = Vec::with_capacity(256);
    while pairs.len() < 256 {
        let v: Vec<f64> = (0..4).map(|_| n.sample(&mut rng)).collect();
        if v.iter().all(|x| (0.0..31.0).contains(x)) {
            pairs.push(TestPair {
                p0: Point::new(v[0] as u32, v[1] as u32),
                p1: Point::new(v[2] as u32, v[3] as u32),
            });
        }
    }
    pairs
}

/// The image rectified onto the seabed through its placement by the navigation and
/// corrected for the illumination (grey level over `illumination` at its pixel, so that its
/// darker borders keep their contrast): pixel `(c, r)` of the result is the seabed point
/// north `top − (r + ½)·m`, east `left + (c + ½)·m`. Returns the image, its validity mask
/// and `(top, left)`.
pub fn rectify(
    image: &image::GrayImage,
    camera: &camera::Camera,
    p: &Placement,
    illumination: &[f32],
    m: f64,
) -> (image::GrayImage, Vec<bool>, [f64; 2]) {
    let (n, e) = p.bounds;
    let (top, left) = (n[1], e[0]);
    let cols = ((e[1] - e[0]) / m).ceil() as u32;
    let rows = ((n[1] - n[0]) / m).ceil() as u32;
    let mut out = image::GrayImage::new(cols, rows);
    let mut mask = vec![false; (cols * rows) as usize];
    // Seabed → camera direction by the navigation's homography; along a row it changes by
    // a constant step.
    let h = &p.homography;
    let step = [h[0][1] * m, h[1][1] * m, h[2][1] * m];
    let k = &camera.intrinsics;
    let (w, hh) = (k.width as f64, k.height as f64);
    for r in 0..rows {
        let north = top - (r as f64 + 0.5) * m;
        let mut d = camera::apply(h, north, left + 0.5 * m);
        for c in 0..cols {
            let here = d;
            d = [d[0] + step[0], d[1] + step[1], d[2] + step[2]];
            let Some(px) = k.project(here) else { continue };
            if !(px[0] >= 0.5 && px[1] >= 0.5 && px[0] <= w - 0.5 && px[1] <= hh - 0.5) {
                continue;
            }
            let v = crate::lit_sample(image, k, illumination, px);
            out.put_pixel(c, r, image::Luma([v.round().clamp(0.0, 255.0) as u8]));
            mask[(r * cols + c) as usize] = true;
        }
    }
    (out, mask, [top, left])
}

/// FAST-9 corners of the rectified image spread over a
/// grid (at most `per_cell` in each 48-px cell, the strongest), away from the invalid
/// border, with their descriptors.
pub fn detect(
    rect: &image::GrayImage,
    mask: &[bool],
    origin: [f64; 2],
    m: f64,
    pairs: &[TestPair],
    per_cell: usize,
) -> Features {
    let (w, h) = rect.dimensions();
    let valid = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w as i64 && y < h as i64 && mask[(y * w as i64 + x) as usize]
    };
    const CELL: u32 = 48;
    let (gw, gh) = (w.div_ceil(CELL), h.div_ceil(CELL));
    let corners = imageproc::corners::corners_fast9(rect, FAST_THRESHOLD);
    let mut cells: Vec<Vec<imageproc::corners::Corner>> = vec![Vec::new(); (gw * gh) as usize];
    for c in corners {
        let (x, y) = (c.x as i64, c.y as i64);
        // The patch's four corners inside the valid (convex) region: the whole patch is.
        if [
            (-PATCH, -PATCH),
            (PATCH, -PATCH),
            (-PATCH, PATCH),
            (PATCH, PATCH),
        ]
        .iter()
        .all(|(dx, dy)| valid(x + dx, y + dy))
        {
            cells[((c.y / CELL) * gw + c.x / CELL) as usize].push(c);
        }
    }
    let mut keypoints = Vec::new();
    for cell in &mut cells {
        cell.sort_by(|a, b| {
            b.score
                .total_cmp(&a.score)
                .then((a.y, a.x).cmp(&(b.y, b.x)))
        });
        keypoints.extend(cell.iter().take(per_cell).map(|c| Point::new(c.x, c.y)));
    }
    let descriptors = match brief(rect, &keypoints, 256, Some(&pairs.to_vec())) {
        Ok((d, _)) => d,
        Err(_) => Vec::new(),
    };
    let ground = descriptors
        .iter()
        .map(|d| {
            let p = d.position();
            [
                origin[0] - (p.y as f64 + 0.5) * m,
                origin[1] + (p.x as f64 + 0.5) * m,
            ]
        })
        .collect();
    Features {
        ground,
        descriptors,
    }
}

/// Matches of `a`'s features in `b` (indices), each within `gate` m of where the
/// navigation puts it, the best by Hamming distance if it is clearly better than the second
/// (ratio 0.8) and at most 70 bits off.
pub fn matches(a: &Features, b: &Features, gate: f64) -> Vec<(usize, usize)> {
    // A grid over b's keypoints, cells of `gate`.
    let key = |g: [f64; 2]| ((g[0] / gate).floor() as i64, (g[1] / gate).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    for (k, g) in b.ground.iter().enumerate() {
        grid.entry(key(*g)).or_default().push(k);
    }
    let mut out = Vec::new();
    for (i, g) in a.ground.iter().enumerate() {
        let (ci, cj) = key(*g);
        let (mut best, mut second, mut at) = (u32::MAX, u32::MAX, usize::MAX);
        for di in -1..=1 {
            for dj in -1..=1 {
                let Some(cell) = grid.get(&(ci + di, cj + dj)) else {
                    continue;
                };
                for &k in cell {
                    let h = b.ground[k];
                    if (h[0] - g[0]).hypot(h[1] - g[1]) > gate {
                        continue;
                    }
                    let d = a.descriptors[i].hamming_distance(&b.descriptors[k]);
                    if d < best {
                        second = best;
                        best = d;
                        at = k;
                    } else if d < second {
                        second = d;
                    }
                }
            }
        }
        if best <= 70 && (second == u32::MAX || (best as f64) < 0.8 * second as f64) {
            out.push((i, at));
        }
    }
    out
}
