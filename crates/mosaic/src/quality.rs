//! The mosaic measured against the truth (a simulated run's log has each image's true
//! pose): the registration error of every key image, the mosaic's coverage of the survey
//! area, its PSNR against the seabed's ortho-image.

use serde::Serialize;

use crate::align::Similarity;
use crate::{Mosaic, Survey, corrected};

/// One point of an image: where the mosaic puts it, where the navigation alone does, where
/// it is (m).
type Point3 = ([f64; 2], [f64; 2], [f64; 2]);
/// Picks one of a [`Point3`]'s positions.
type Pick<'a> = &'a dyn Fn(&Point3) -> [f64; 2];

/// Registration errors (mosaic px).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Quality {
    /// Key images with a true pose.
    pub images: usize,
    /// Mean over the images of the RMS distance between where the mosaic puts 5 × 4 points
    /// of each image and where they are, after the one similarity that best maps the whole
    /// mosaic onto the truth (the registration, free of the mosaic's overall placement).
    pub registration_rms_px: f64,
    /// The same for the images placed by the navigation alone.
    pub navigation_rms_px: f64,
    /// The same without removing the overall similarity (the georeference's error too).
    pub absolute_rms_px: f64,
    /// The same for the navigation alone.
    pub navigation_absolute_rms_px: f64,
    /// The worst image's registration RMS (px) and its number.
    pub worst: (f64, u32),
    /// The similarity that best maps the mosaic onto the truth (its overall placement
    /// error): translation north, east (m), rotation (degrees), scale − 1.
    pub placement: [f64; 4],
}

impl Quality {
    /// The quality of `mosaic` if the survey's log has the truth.
    pub fn of(survey: &Survey, mosaic: &Mosaic) -> Option<Quality> {
        let cam = &survey.camera;
        let k = &cam.intrinsics;
        let m = mosaic.metres_per_pixel;
        // Per image: (estimated, navigation-only, true) points.
        let mut sets = Vec::new();
        for (p, s) in &mosaic.placements {
            let shot = &survey.shots[p.shot];
            let Some(t) = shot.truth else { continue };
            let mut pts = Vec::new();
            for a in 0..5 {
                for b in 0..4 {
                    let px = [
                        (a as f64 + 0.5) / 5.0 * k.width as f64,
                        (b as f64 + 0.5) / 4.0 * k.height as f64,
                    ];
                    let (Some(nav), Some(truth)) = (
                        cam.to_seabed(&p.pose, p.seabed, px),
                        cam.to_seabed(&t.pose, t.seabed_depth, px),
                    ) else {
                        continue;
                    };
                    pts.push((corrected(p.centre, s, nav), nav, truth));
                }
            }
            sets.push((shot.seq, pts));
        }
        if sets.is_empty() {
            return None;
        }
        let all =
            |f: Pick| -> Vec<[f64; 2]> { sets.iter().flat_map(|(_, p)| p.iter().map(f)).collect() };
        let truth = all(&|p| p.2);
        let gauge = |est: &[[f64; 2]]| {
            Similarity::fit(est, &truth).unwrap_or(Similarity {
                a: 1.0,
                b: 0.0,
                t: [0.0; 2],
            })
        };
        let g_est = gauge(&all(&|p| p.0));
        let g_nav = gauge(&all(&|p| p.1));
        let rms = |pick: Pick, g: Option<&Similarity>| -> Vec<f64> {
            sets.iter()
                .map(|(_, pts)| {
                    let e: f64 = pts
                        .iter()
                        .map(|p| {
                            let q = pick(p);
                            let q = g.map_or(q, |g| g.apply(q));
                            ((q[0] - p.2[0]).powi(2) + (q[1] - p.2[1]).powi(2)) / (m * m)
                        })
                        .sum();
                    (e / pts.len().max(1) as f64).sqrt()
                })
                .collect()
        };
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let reg = rms(&|p| p.0, Some(&g_est));
        let worst = reg
            .iter()
            .zip(&sets)
            .map(|(r, (seq, _))| (*r, *seq))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
        Some(Quality {
            images: sets.len(),
            registration_rms_px: mean(&reg),
            navigation_rms_px: mean(&rms(&|p| p.1, Some(&g_nav))),
            absolute_rms_px: mean(&rms(&|p| p.0, None)),
            navigation_absolute_rms_px: mean(&rms(&|p| p.1, None)),
            worst,
            placement: {
                let (angle, scale) = g_est.angle_scale();
                // The translation at the mosaic's centre of the points.
                let n = truth.len() as f64;
                let c = truth
                    .iter()
                    .fold([0.0; 2], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
                let moved = g_est.apply(c);
                [
                    moved[0] - c[0],
                    moved[1] - c[1],
                    angle.to_degrees(),
                    scale - 1.0,
                ]
            },
        })
    }
}

/// The share of the area north `n` × east `e` (m) the mosaic covers.
pub fn coverage(mosaic: &Mosaic, n: [f64; 2], e: [f64; 2]) -> f64 {
    let m = mosaic.metres_per_pixel;
    let (w, h) = mosaic.image.dimensions();
    let (mut inside, mut total) = (0usize, 0usize);
    let step = m * 4.0;
    let mut north = n[0] + step / 2.0;
    while north < n[1] {
        let mut east = e[0] + step / 2.0;
        while east < e[1] {
            total += 1;
            let p = mosaic.to_pixel(north, east);
            let (x, y) = (p[0].round(), p[1].round());
            if x >= 0.0
                && y >= 0.0
                && (x as u32) < w
                && (y as u32) < h
                && mosaic.covered[y as usize * w as usize + x as usize]
            {
                inside += 1;
            }
            east += step;
        }
        north += step;
    }
    inside as f64 / total.max(1) as f64
}

/// The PSNR (dB) of the mosaic against a ground-truth ortho-image (pixel (0, 0)'s centre at
/// `origin`, `metres_per_pixel`) over the covered pixels, after the gain and offset that best
/// map the truth's grey levels onto the mosaic's (the mosaic's exposure is not the
/// texture's albedo scale). `None` when they share no pixel.
pub fn psnr(
    mosaic: &Mosaic,
    truth: &image::GrayImage,
    origin: [f64; 2],
    metres_per_pixel: f64,
) -> Option<f64> {
    let (w, h) = mosaic.image.dimensions();
    let (tw, th) = truth.dimensions();
    let mut pairs = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !mosaic.covered[(y * w + x) as usize] {
                continue;
            }
            let g = mosaic.to_world(x as f64, y as f64);
            let tx = (g[1] - origin[1]) / metres_per_pixel;
            let ty = (origin[0] - g[0]) / metres_per_pixel;
            if tx < 0.0 || ty < 0.0 || tx > tw as f64 - 1.0 || ty > th as f64 - 1.0 {
                continue;
            }
            pairs.push((
                crate::bilinear(truth, tx, ty),
                mosaic.image.get_pixel(x, y)[0] as f64,
            ));
        }
    }
    if pairs.len() < 2 {
        return None;
    }
    let n = pairs.len() as f64;
    let (mx, my) = pairs
        .iter()
        .fold((0.0, 0.0), |s, p| (s.0 + p.0 / n, s.1 + p.1 / n));
    let (sxx, sxy) = pairs.iter().fold((0.0, 0.0), |s, p| {
        (s.0 + (p.0 - mx).powi(2), s.1 + (p.0 - mx) * (p.1 - my))
    });
    let gain = if sxx > 0.0 { sxy / sxx } else { 1.0 };
    let mse = pairs
        .iter()
        .map(|p| (my + gain * (p.0 - mx) - p.1).powi(2))
        .sum::<f64>()
        / n;
    Some(10.0 * (255.0f64 * 255.0 / mse.max(1e-12)).log10())
}
