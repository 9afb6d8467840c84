//! A simple detector of a bright box on the mosaic (the test's stand-in for the operator, who
//! picks the target in the HMI): the connected bright region whose area is nearest the
//! expected one, its centroid and its long axis from the second moments.

use serde::Serialize;

/// A target found on the mosaic, in its pixels (x right, y down).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Found {
    /// Centroid (px).
    pub centroid: [f64; 2],
    /// Length and width (px) of the rectangle with the region's second moments.
    pub size: [f64; 2],
    /// The long axis' angle from the image's up, clockwise (degrees, in (−90, 90]).
    pub orientation_deg: f64,
    /// The region's area (px).
    pub area: usize,
}

/// The threshold between the seabed and a bright target: 1.5 × the median grey level of the
/// covered (non-zero) pixels.
pub fn threshold(image: &image::GrayImage) -> u8 {
    let mut hist = [0usize; 256];
    for p in image.pixels() {
        hist[p[0] as usize] += 1;
    }
    let covered: usize = hist[1..].iter().sum();
    let mut seen = 0;
    for (v, &n) in hist.iter().enumerate().skip(1) {
        seen += n;
        if 2 * seen >= covered {
            return (v as f64 * 1.5).min(250.0) as u8;
        }
    }
    200
}

/// The bright region (grey level above `threshold`) of the image whose area is nearest
/// `expected_area` px, within a factor of 3; `None` if there is none.
pub fn bright_box(image: &image::GrayImage, threshold: u8, expected_area: f64) -> Option<Found> {
    let bright = image::GrayImage::from_fn(image.width(), image.height(), |x, y| {
        image::Luma([if image.get_pixel(x, y)[0] > threshold {
            255
        } else {
            0
        }])
    });
    let labels = imageproc::region_labelling::connected_components(
        &bright,
        imageproc::region_labelling::Connectivity::Eight,
        image::Luma([0u8]),
    );
    // Per label: count, Σx, Σy, Σxx, Σyy, Σxy.
    let mut stats: std::collections::BTreeMap<u32, [f64; 6]> = std::collections::BTreeMap::new();
    for (x, y, l) in labels.enumerate_pixels() {
        if l[0] == 0 {
            continue;
        }
        let s = stats.entry(l[0]).or_insert([0.0; 6]);
        let (x, y) = (x as f64, y as f64);
        s[0] += 1.0;
        s[1] += x;
        s[2] += y;
        s[3] += x * x;
        s[4] += y * y;
        s[5] += x * y;
    }
    let best = stats
        .values()
        .filter(|s| s[0] > expected_area / 3.0 && s[0] < expected_area * 3.0)
        .min_by(|a, b| {
            (a[0] / expected_area)
                .ln()
                .abs()
                .total_cmp(&(b[0] / expected_area).ln().abs())
        })?;
    let n = best[0];
    let (cx, cy) = (best[1] / n, best[2] / n);
    let (sxx, syy, sxy) = (
        best[3] / n - cx * cx,
        best[4] / n - cy * cy,
        best[5] / n - cx * cy,
    );
    // The principal axes; a uniform rectangle of length L has variance L²/12 along it.
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    let (l1, l2) = (tr / 2.0 + disc, (tr / 2.0 - disc).max(0.0));
    // The long axis' direction in image coordinates (x right, y down).
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    // From up (−y), clockwise towards +x: the direction (sin a, −cos a) = (cos θ, sin θ).
    let mut a = theta.cos().atan2(-theta.sin()).to_degrees();
    while a > 90.0 {
        a -= 180.0;
    }
    while a <= -90.0 {
        a += 180.0;
    }
    Some(Found {
        centroid: [cx, cy],
        size: [(12.0 * l1).sqrt(), (12.0 * l2).sqrt()],
        orientation_deg: a,
        area: n as usize,
    })
}
