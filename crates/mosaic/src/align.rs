//! Robust pairwise fits and the global alignment.
//!
//! Every image gets a similarity `T_i(g) = c_i + S_i·(g − c_i) + t_i` (`S_i` = `[a −b; b a]`)
//! that moves the seabed points where its navigation puts them to where they are. A pair of
//! overlapping images whose matched features agree on one similarity (RANSAC over two-point
//! samples, then least squares on the inliers) gives equations `T_i(g_i) = T_j(g_j)` for its
//! inliers; the navigation gives priors `S_i = I`, `t_i = 0` weighted by its σ. All of them
//! together are one linear least-squares problem (Ferrer et al. 2007; Elibol et al. 2011),
//! solved by Cholesky on the normal equations.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A similarity `y = [a −b; b a]·x + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// Scale × cos(angle).
    pub a: f64,
    /// Scale × sin(angle).
    pub b: f64,
    /// Translation (m).
    pub t: [f64; 2],
}

impl Similarity {
    /// `y` of `x`.
    pub fn apply(&self, x: [f64; 2]) -> [f64; 2] {
        [
            self.a * x[0] - self.b * x[1] + self.t[0],
            self.b * x[0] + self.a * x[1] + self.t[1],
        ]
    }

    /// The least-squares similarity taking `xs` to `ys` (`None` when degenerate).
    pub fn fit(xs: &[[f64; 2]], ys: &[[f64; 2]]) -> Option<Self> {
        let n = xs.len() as f64;
        if xs.len() < 2 {
            return None;
        }
        let mx = xs
            .iter()
            .fold([0.0; 2], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
        let my = ys
            .iter()
            .fold([0.0; 2], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
        let (mut sxx, mut sa, mut sb) = (0.0, 0.0, 0.0);
        for (x, y) in xs.iter().zip(ys) {
            let (dx, dy) = ([x[0] - mx[0], x[1] - mx[1]], [y[0] - my[0], y[1] - my[1]]);
            sxx += dx[0] * dx[0] + dx[1] * dx[1];
            sa += dx[0] * dy[0] + dx[1] * dy[1];
            sb += dx[0] * dy[1] - dx[1] * dy[0];
        }
        if sxx < 1e-12 {
            return None;
        }
        let (a, b) = (sa / sxx, sb / sxx);
        Some(Self {
            a,
            b,
            t: [
                my[0] - (a * mx[0] - b * mx[1]),
                my[1] - (b * mx[0] + a * mx[1]),
            ],
        })
    }

    /// Its rotation (rad) and scale.
    pub fn angle_scale(&self) -> (f64, f64) {
        (self.b.atan2(self.a), self.a.hypot(self.b))
    }
}

/// RANSAC for the similarity taking `xs` to `ys`: `iterations` two-point samples from a
/// generator seeded `seed`, inliers within `threshold`, refit on the best inlier set and
/// its inliers counted again. Returns the fit and the inliers' indices.
pub fn ransac(
    xs: &[[f64; 2]],
    ys: &[[f64; 2]],
    threshold: f64,
    iterations: usize,
    seed: u64,
) -> Option<(Similarity, Vec<usize>)> {
    let n = xs.len();
    if n < 2 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let inliers = |s: &Similarity| -> Vec<usize> {
        (0..n)
            .filter(|&k| {
                let p = s.apply(xs[k]);
                (p[0] - ys[k][0]).hypot(p[1] - ys[k][1]) < threshold
            })
            .collect()
    };
    let mut best: Vec<usize> = Vec::new();
    for _ in 0..iterations {
        let i = rng.random_range(0..n);
        let j = rng.random_range(0..n);
        if i == j {
            continue;
        }
        let Some(s) = Similarity::fit(&[xs[i], xs[j]], &[ys[i], ys[j]]) else {
            continue;
        };
        let inl = inliers(&s);
        if inl.len() > best.len() {
            best = inl;
        }
    }
    let pick = |idx: &[usize]| -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
        (
            idx.iter().map(|&k| xs[k]).collect(),
            idx.iter().map(|&k| ys[k]).collect(),
        )
    };
    let (bx, by) = pick(&best);
    let s = Similarity::fit(&bx, &by)?;
    let again = inliers(&s);
    let (ax, ay) = pick(&again);
    let s = Similarity::fit(&ax, &ay).unwrap_or(s);
    Some((s, again))
}

/// One equation set of the global problem: point `gi` of image `i` and `gj` of image `j`
/// are the same seabed point.
#[derive(Clone, Copy, Debug)]
pub struct Link {
    /// The images.
    pub i: usize,
    /// The images.
    pub j: usize,
    /// Where each image's navigation puts the point (m).
    pub gi: [f64; 2],
    /// Where each image's navigation puts the point (m).
    pub gj: [f64; 2],
    /// σ of the point's position in either image (m).
    pub sigma: f64,
}

/// The priors of one image: its centre and the σ of its navigation's translation (m),
/// rotation (rad) and scale.
#[derive(Clone, Copy, Debug)]
pub struct Prior {
    /// The centre the similarity turns about (m).
    pub centre: [f64; 2],
    /// σ of the translation (m).
    pub sigma_t: f64,
    /// σ of the rotation (rad).
    pub sigma_r: f64,
    /// σ of the scale.
    pub sigma_s: f64,
}

/// What all images' navigation shares: a heading bias (a compass's, the same for the whole
/// survey) and a scale bias (the altitude's). Each image's own prior is about the shared
/// part, and the shared part has a prior of its own, this wide: the overall rotation and
/// scale of the mosaic then come from the images' positions over the whole area (where the
/// navigation's fixes are unbiased), not from the mean of the headings, which is the bias.
#[derive(Clone, Copy, Debug)]
pub struct Common {
    /// σ of the heading bias (rad).
    pub sigma_r: f64,
    /// σ of the scale bias.
    pub sigma_s: f64,
}

/// The navigation's motion between two images (`i` to `j`) as a prior: their corrections'
/// translations differ by no more than `sigma` (m). Dead reckoning's errors are correlated in
/// time: between consecutive images it is much better than its absolute σ says.
#[derive(Clone, Copy, Debug)]
pub struct Odometry {
    /// The images.
    pub i: usize,
    /// The images.
    pub j: usize,
    /// σ of the relative translation (m).
    pub sigma: f64,
}

/// Solves the global alignment: each image's correction (its similarity about its centre,
/// as `(S, t)` with `T(g) = c + S·(g − c) + t`), from the links (each with its σ),
/// the priors, what the priors share (`common`; `None`: nothing, the priors are about `I`)
/// and the navigation's motion between consecutive images. `None` when the normal equations
/// are singular.
pub fn solve(
    priors: &[Prior],
    common: Option<Common>,
    odometry: &[Odometry],
    links: &[Link],
) -> Option<Vec<Similarity>> {
    let n = priors.len();
    let size = 4 * n + if common.is_some() { 2 } else { 0 };
    let mut a = DMatrix::<f64>::zeros(size, size);
    let mut rhs = DVector::<f64>::zeros(size);
    // Unknowns of image k: 4k + (0 a, 1 b, 2 tx, 3 ty); the shared scale bias at 4n and
    // heading bias at 4n + 1, with the priors a_k = 1 + bias_s and b_k = bias_r.
    let (gs, gr) = (4 * n, 4 * n + 1);
    if let Some(c) = common {
        a[(gs, gs)] += 1.0 / (c.sigma_s * c.sigma_s);
        a[(gr, gr)] += 1.0 / (c.sigma_r * c.sigma_r);
    }
    for (k, p) in priors.iter().enumerate() {
        let w = [
            1.0 / (p.sigma_s * p.sigma_s),
            1.0 / (p.sigma_r * p.sigma_r),
            1.0 / (p.sigma_t * p.sigma_t),
            1.0 / (p.sigma_t * p.sigma_t),
        ];
        for (q, wq) in w.iter().enumerate() {
            a[(4 * k + q, 4 * k + q)] += wq;
        }
        rhs[4 * k] += w[0];
        if common.is_some() {
            // (a_k − bias_s − 1)² and (b_k − bias_r)².
            for (q, g) in [(0, gs), (1, gr)] {
                a[(4 * k + q, g)] -= w[q];
                a[(g, 4 * k + q)] -= w[q];
                a[(g, g)] += w[q];
            }
            rhs[gs] -= w[0];
        }
    }
    for o in odometry {
        let w = 1.0 / (o.sigma * o.sigma);
        for q in [2, 3] {
            let (p, r) = (4 * o.i + q, 4 * o.j + q);
            a[(p, p)] += w;
            a[(r, r)] += w;
            a[(p, r)] -= w;
            a[(r, p)] -= w;
        }
    }
    for l in links {
        let w = 1.0 / (l.sigma * l.sigma);
        let (ci, cj) = (priors[l.i].centre, priors[l.j].centre);
        let u = [l.gi[0] - ci[0], l.gi[1] - ci[1]];
        let v = [l.gj[0] - cj[0], l.gj[1] - cj[1]];
        // Row x: a_i·u.x − b_i·u.y + tx_i − a_j·v.x + b_j·v.y − tx_j = cj.x − ci.x
        // Row y: b_i·u.x + a_i·u.y + ty_i − b_j·v.x − a_j·v.y − ty_j = cj.y − ci.y
        let rows: [([(usize, f64); 6], f64); 2] = [
            (
                [
                    (4 * l.i, u[0]),
                    (4 * l.i + 1, -u[1]),
                    (4 * l.i + 2, 1.0),
                    (4 * l.j, -v[0]),
                    (4 * l.j + 1, v[1]),
                    (4 * l.j + 2, -1.0),
                ],
                cj[0] - ci[0],
            ),
            (
                [
                    (4 * l.i, u[1]),
                    (4 * l.i + 1, u[0]),
                    (4 * l.i + 3, 1.0),
                    (4 * l.j, -v[1]),
                    (4 * l.j + 1, -v[0]),
                    (4 * l.j + 3, -1.0),
                ],
                cj[1] - ci[1],
            ),
        ];
        for (row, b) in &rows {
            for &(p, x) in row {
                for &(q, y) in row {
                    a[(p, q)] += w * x * y;
                }
                rhs[p] += w * x * b;
            }
        }
    }
    let chol = a.cholesky()?;
    let x = chol.solve(&rhs);
    Some(
        (0..n)
            .map(|k| Similarity {
                a: x[4 * k],
                b: x[4 * k + 1],
                t: [x[4 * k + 2], x[4 * k + 3]],
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ransac_finds_the_similarity_among_outliers() {
        let truth = Similarity {
            a: 1.01 * 0.05f64.cos(),
            b: 1.01 * 0.05f64.sin(),
            t: [0.3, -0.2],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let xs: Vec<[f64; 2]> = (0..100)
            .map(|_| [rng.random_range(0.0..3.0), rng.random_range(0.0..3.0)])
            .collect();
        let mut ys: Vec<[f64; 2]> = xs.iter().map(|x| truth.apply(*x)).collect();
        for y in ys.iter_mut().take(40) {
            *y = [rng.random_range(0.0..3.0), rng.random_range(0.0..3.0)];
        }
        let (s, inl) = ransac(&xs, &ys, 0.01, 200, 7).expect("fit");
        assert_eq!(inl.len(), 60);
        assert!((s.a - truth.a).abs() < 1e-9 && (s.t[0] - truth.t[0]).abs() < 1e-9);
    }

    /// A navigation prior at `c`: σ `sigma_t` (m) on the translation, `sigma_rs` on the
    /// rotation (rad) and the scale.
    fn prior(c: [f64; 2], sigma_t: f64, sigma_rs: f64) -> Prior {
        Prior {
            centre: c,
            sigma_t,
            sigma_r: sigma_rs,
            sigma_s: sigma_rs,
        }
    }

    #[test]
    fn the_links_correct_a_drifted_chain_and_the_priors_hold_it() {
        // Three images in a row; the middle one's navigation is 5 cm off to the east (and
        // less sure: σ 10 cm against 5 mm). The links (points seen by two images) say so;
        // the priors of the outer ones hold them.
        let priors = [
            prior([0.0, 0.0], 0.005, 0.02),
            prior([1.0, 0.0], 0.1, 0.02),
            prior([2.0, 0.0], 0.005, 0.02),
        ];
        let mut links = Vec::new();
        for k in 0..10 {
            let p = [0.5 + 0.05 * k as f64, (k % 3) as f64 * 0.3];
            // Image 1 puts the point 5 cm east of where it is.
            links.push(Link {
                i: 0,
                j: 1,
                gi: p,
                gj: [p[0], p[1] + 0.05],
                sigma: 0.002,
            });
            let q = [1.5 + 0.05 * k as f64, (k % 3) as f64 * 0.3];
            links.push(Link {
                i: 1,
                j: 2,
                gi: [q[0], q[1] + 0.05],
                gj: q,
                sigma: 0.002,
            });
        }
        let s = solve(&priors, None, &[], &links).expect("solved");
        assert!((s[1].t[1] + 0.05).abs() < 2e-3, "{:?}", s[1]);
        assert!(s[0].t[1].abs() < 2e-3 && s[2].t[1].abs() < 2e-3, "{s:?}");
    }

    #[test]
    fn odometry_carries_a_correction_to_an_image_without_links() {
        // Image 2 is held (σ 1 mm); the links say image 0 sits 5 cm east of where its
        // navigation puts it; image 1 has no link, only the navigation's motion from image 0.
        let priors = [
            prior([0.0, 0.0], 0.5, 0.01),
            prior([1.0, 0.0], 0.5, 0.01),
            prior([0.0, 1.0], 0.001, 0.01),
        ];
        let links: Vec<Link> = (0..10)
            .map(|k| {
                let p = [0.1 * k as f64 - 0.5, 0.5 + 0.02 * (k % 3) as f64];
                Link {
                    i: 0,
                    j: 2,
                    gi: [p[0], p[1] - 0.05],
                    gj: p,
                    sigma: 0.002,
                }
            })
            .collect();
        let odometry = [Odometry {
            i: 0,
            j: 1,
            sigma: 0.005,
        }];
        let with = solve(&priors, None, &odometry, &links).expect("solved");
        assert!((with[0].t[1] - 0.05).abs() < 3e-3, "{:?}", with[0]);
        assert!((with[1].t[1] - with[0].t[1]).abs() < 3e-3, "{:?}", with[1]);
        let without = solve(&priors, None, &[], &links).expect("solved");
        assert!(without[1].t[1].abs() < 1e-3, "{:?}", without[1]);
    }

    #[test]
    fn a_heading_bias_all_images_share_does_not_turn_the_mosaic() {
        // A 4 × 4 grid of images 1 m apart whose navigation has their positions right (σ
        // 3 cm) and every heading 1° off (σ 0.6° each): the truth is the identity, and the
        // links between neighbours say so. With the shared bias free, the positions over the
        // grid decide the rotation; without it the mean of the headings does.
        let bias = 1f64.to_radians();
        let c = |k: usize| [(k / 4) as f64, (k % 4) as f64];
        let priors: Vec<Prior> = (0..16)
            .map(|k| Prior {
                centre: c(k),
                sigma_t: 0.03,
                sigma_r: 0.6f64.to_radians(),
                sigma_s: 0.01,
            })
            .collect();
        // The navigation turns each image by the bias about its centre: a point g of image i
        // is where the navigation puts it, and R(−bias)·(g − c_i) + c_i is where it is.
        let nav = |k: usize, p: [f64; 2]| {
            let (s, co) = bias.sin_cos();
            let d = [p[0] - c(k)[0], p[1] - c(k)[1]];
            [
                c(k)[0] + co * d[0] - s * d[1],
                c(k)[1] + s * d[0] + co * d[1],
            ]
        };
        let mut links = Vec::new();
        for i in 0..16 {
            for j in i + 1..16 {
                let (ci, cj) = (c(i), c(j));
                if (ci[0] - cj[0]).abs() + (ci[1] - cj[1]).abs() != 1.0 {
                    continue;
                }
                for q in 0..6 {
                    let m = [(ci[0] + cj[0]) / 2.0, (ci[1] + cj[1]) / 2.0];
                    let p = [m[0] + 0.05 * q as f64 - 0.12, m[1] + 0.04 * (q % 3) as f64];
                    links.push(Link {
                        i,
                        j,
                        gi: nav(i, p),
                        gj: nav(j, p),
                        sigma: 0.002,
                    });
                }
            }
        }
        // The mosaic's rotation: the mean of the corrections' angles, the bias undone at −1°.
        let turn = |s: &[Similarity]| {
            s.iter().map(|x| x.angle_scale().0).sum::<f64>() / s.len() as f64 + bias
        };
        let common = Common {
            sigma_r: 3f64.to_radians(),
            sigma_s: 0.03,
        };
        let with = solve(&priors, Some(common), &[], &links).expect("solved");
        let without = solve(&priors, None, &[], &links).expect("solved");
        assert!(
            turn(&with).abs() < 0.15f64.to_radians(),
            "{}",
            turn(&with).to_degrees()
        );
        assert!(
            turn(&without).abs() > 0.7f64.to_radians(),
            "{}",
            turn(&without).to_degrees()
        );
    }
}
