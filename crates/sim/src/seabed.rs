//! The seabed's appearance: a procedural albedo texture, seeded from the scenario, that the
//! camera renders and that `rauvi-cli seabed` writes as the ground-truth ortho-image.
//!
//! The texture is a raster of texels [`TEXEL`] metres wide on the seabed plane (texel
//! `(i, j)` covers north `[i·TEXEL, (i+1)·TEXEL)`, east `[j·TEXEL, (j+1)·TEXEL)`), each a pure
//! function of the seed and its indices, generated in tiles on demand and kept. What it
//! holds: sand with a slowly varying tone and fine grain, ripples whose crests meander, dark
//! low-texture patches (silt: registration has little to hold on to there), rocks with
//! irregular outlines and shells. The object and the obstacles are not in the raster: the
//! camera renders them as boxes where the physics has them ([`Seabed::paint_bodies`] draws
//! them on an ortho-image).

use std::collections::HashMap;

/// Texel size (m): 5 mm, finer than the camera's footprint of a pixel at survey altitudes.
pub const TEXEL: f64 = 0.005;

/// Texels per tile side.
const TILE: usize = 256;

/// Albedo of the object's top face and of its outline.
pub const OBJECT_ALBEDO: f32 = 0.93;
const OBJECT_OUTLINE: f32 = 0.12;
/// Albedo of an obstacle (a dark block).
pub const OBSTACLE_ALBEDO: f32 = 0.3;

/// A box lying on the seabed, seen from above: centre (north, east; m), heading (rad),
/// length and width (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// North, east of the centre (m).
    pub centre: [f64; 2],
    /// Heading of the long side (rad, from north towards east).
    pub yaw: f64,
    /// Length, width (m).
    pub size: [f64; 2],
}

impl Footprint {
    /// Local coordinates (along the long side, across it) of a point, m.
    pub fn local(&self, north: f64, east: f64) -> (f64, f64) {
        let (s, c) = self.yaw.sin_cos();
        let (dn, de) = (north - self.centre[0], east - self.centre[1]);
        (dn * c + de * s, -dn * s + de * c)
    }
}

/// The albedo of the object's top face at local coordinates (m from its centre along and
/// across its long side): bright, with a dark outline and a dark spot towards one end (so
/// its appearance, cropped from a mosaic, is recognisable, and its bright part is one
/// region).
pub fn object_albedo(size: [f64; 2], along: f64, across: f64) -> f32 {
    let (hl, hw) = (size[0] / 2.0, size[1] / 2.0);
    let border = 0.012;
    let spot = (along - hl * 0.55).hypot(across);
    if hl - along.abs() < border || hw - across.abs() < border {
        OBJECT_OUTLINE
    } else if spot < 0.2 * hw {
        0.2
    } else {
        OBJECT_ALBEDO
    }
}

/// An ortho-image of the seabed, north up.
#[derive(Clone, Debug)]
pub struct Ortho {
    /// The image.
    pub image: image::GrayImage,
    /// North, east of pixel (0, 0)'s centre (m).
    pub origin: [f64; 2],
    /// Pixel size (m).
    pub metres_per_pixel: f64,
}

/// The procedural seabed of one scenario: the procedure and the tiles generated so far.
#[derive(Debug)]
pub struct Seabed {
    procedure: Procedure,
    tiles: HashMap<(i64, i64), Box<[u8]>>,
}

/// The albedo as a function of the position.
#[derive(Clone, Copy, Debug)]
struct Procedure {
    seed: u64,
}

/// 64-bit mix (splitmix64's finaliser).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) for integer lattice point `(x, y)` of layer `layer`.
fn hash01(seed: u64, layer: u64, x: i64, y: i64) -> f64 {
    let h =
        mix(seed ^ mix(layer.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ mix(x as u64 ^ mix(y as u64))));
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Smooth value noise in [0, 1] with unit lattice spacing.
fn value_noise(seed: u64, layer: u64, x: f64, y: f64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let s = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (sx, sy) = (s(fx), s(fy));
    let (i, j) = (x0 as i64, y0 as i64);
    let a = hash01(seed, layer, i, j);
    let b = hash01(seed, layer, i + 1, j);
    let c = hash01(seed, layer, i, j + 1);
    let d = hash01(seed, layer, i + 1, j + 1);
    let top = a + (b - a) * sx;
    let bottom = c + (d - c) * sx;
    top + (bottom - top) * sy
}

/// Fractal noise in about [0, 1]: `octaves` layers from wavelength `scale` (m) down.
fn fbm(seed: u64, layer: u64, x: f64, y: f64, scale: f64, octaves: u32) -> f64 {
    let (mut sum, mut amp, mut norm, mut f) = (0.0, 1.0, 0.0, 1.0 / scale);
    for o in 0..octaves {
        sum += amp * value_noise(seed, layer * 16 + o as u64, x * f, y * f);
        norm += amp;
        amp *= 0.5;
        f *= 2.0;
    }
    sum / norm
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The slowly varying fields of the texture (metres and more): computed on a coarse grid
/// per tile and interpolated.
#[derive(Clone, Copy, Debug, Default)]
struct Slow {
    silt: f64,
    tone: f64,
    phase: f64,
    ripples: f64,
}

impl Slow {
    fn lerp(a: &Slow, b: &Slow, t: f64) -> Slow {
        let l = |x: f64, y: f64| x + (y - x) * t;
        Slow {
            silt: l(a.silt, b.silt),
            tone: l(a.tone, b.tone),
            phase: l(a.phase, b.phase),
            ripples: l(a.ripples, b.ripples),
        }
    }
}

impl Procedure {
    fn slow(&self, x: f64, y: f64) -> Slow {
        let seed = self.seed;
        // Silt patches: dark and nearly without texture.
        let silt = smoothstep(0.58, 0.66, fbm(seed, 1, x, y, 6.0, 3));
        // Sand's slow tone.
        let tone = fbm(seed, 2, x, y, 1.5, 3);
        // Ripples: crests about 12 cm apart across a direction that turns slowly.
        let dir = 0.6 + 1.2 * (fbm(seed, 5, x, y, 8.0, 2) - 0.5);
        let (s, c) = f64::sin_cos(dir);
        let phase = (x * c + y * s) / 0.12 + 6.0 * fbm(seed, 6, x, y, 2.0, 2);
        let ripples = smoothstep(0.35, 0.6, fbm(seed, 7, x, y, 4.0, 2));
        Slow {
            silt,
            tone,
            phase,
            ripples,
        }
    }

    fn albedo(&self, north: f64, east: f64) -> f64 {
        self.albedo_with(north, east, &self.slow(north, east))
    }

    fn albedo_with(&self, x: f64, y: f64, slow: &Slow) -> f64 {
        let seed = self.seed;
        let Slow {
            silt,
            tone,
            phase,
            ripples,
        } = *slow;
        let grain = fbm(seed, 3, x, y, 0.04, 3);
        let speck = value_noise(seed, 4, x / 0.011, y / 0.011);
        let ripple = (phase * std::f64::consts::TAU).sin();
        let sand = 0.5
            + 0.14 * (tone - 0.5)
            + 0.16 * (grain - 0.5)
            + 0.1 * (speck - 0.5)
            + 0.1 * ripples * ripple;
        let mud = 0.3 + 0.04 * (tone - 0.5) + 0.015 * (grain - 0.5);
        let mut a = sand * (1.0 - silt) + mud * silt;
        // Rocks: at most one per 1.6 m cell, irregular outlines, a dark rim.
        a = self.rocks(x, y, a);
        // Shells: small bright ellipses, at most one per 0.35 m cell.
        a = self.shells(x, y, a, silt);
        a.clamp(0.02, 0.98)
    }

    fn rocks(&self, x: f64, y: f64, mut a: f64) -> f64 {
        const CELL: f64 = 1.6;
        let (ci, cj) = ((x / CELL).floor() as i64, (y / CELL).floor() as i64);
        for di in -1..=1 {
            for dj in -1..=1 {
                let (i, j) = (ci + di, cj + dj);
                let h = |k: u64| hash01(self.seed, 100 + k, i, j);
                if h(0) > 0.4 {
                    continue;
                }
                let cx = (i as f64 + 0.15 + 0.7 * h(1)) * CELL;
                let cy = (j as f64 + 0.15 + 0.7 * h(2)) * CELL;
                let r0 = 0.08 + 0.3 * h(3) * h(3);
                let (dx, dy) = (x - cx, y - cy);
                let d = (dx * dx + dy * dy).sqrt();
                if d > r0 * 1.6 {
                    continue;
                }
                let t = dy.atan2(dx);
                let r = r0
                    * (1.0
                        + 0.22 * (2.0 * t + 6.3 * h(4)).sin()
                        + 0.12 * (3.0 * t + 6.3 * h(5)).sin()
                        + 0.06 * (5.0 * t + 6.3 * h(6)).sin());
                if d < r {
                    let body = 0.22 + 0.2 * h(7);
                    let tex = fbm(self.seed, 8, x, y, 0.05, 3) - 0.5;
                    let shade = 1.0 - 0.35 * (d / r).powi(4);
                    a = (body + 0.22 * tex) * shade;
                } else if d < r + 0.03 {
                    // The shadow and scour round its foot.
                    a *= 0.75 + 0.25 * (d - r) / 0.03;
                }
            }
        }
        a
    }

    fn shells(&self, x: f64, y: f64, a: f64, silt: f64) -> f64 {
        const CELL: f64 = 0.35;
        let (i, j) = ((x / CELL).floor() as i64, (y / CELL).floor() as i64);
        let h = |k: u64| hash01(self.seed, 200 + k, i, j);
        if h(0) > 0.3 * (1.0 - silt) {
            return a;
        }
        let cx = (i as f64 + 0.2 + 0.6 * h(1)) * CELL;
        let cy = (j as f64 + 0.2 + 0.6 * h(2)) * CELL;
        let (s, c) = (std::f64::consts::PI * h(3)).sin_cos();
        let (dx, dy) = (x - cx, y - cy);
        let (u, v) = (dx * c + dy * s, -dx * s + dy * c);
        let (ra, rb) = (0.008 + 0.014 * h(4), 0.005 + 0.007 * h(5));
        let q = (u / ra).powi(2) + (v / rb).powi(2);
        if q < 1.0 {
            0.78 + 0.15 * h(6) - 0.15 * q
        } else {
            a
        }
    }
}

impl Seabed {
    /// The seabed of the scenario seeded `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            procedure: Procedure {
                seed: mix(seed ^ 0x5eab_ed00),
            },
            tiles: HashMap::new(),
        }
    }

    /// The albedo (0..1) at a point of the seabed (north, east; m), from the procedure
    /// itself (the raster holds it at texel centres, quantised, with the slow fields
    /// interpolated from a 4 cm grid).
    pub fn albedo(&self, north: f64, east: f64) -> f64 {
        self.procedure.albedo(north, east)
    }

    fn tile(&mut self, ti: i64, tj: i64) -> &[u8] {
        let this = self.procedure;
        self.tiles.entry((ti, tj)).or_insert_with(|| {
            // The slow fields every SLOW texels (their own scale is metres), interpolated.
            const SLOW: usize = 8;
            const N: usize = TILE / SLOW + 1;
            let (bi, bj) = (ti * TILE as i64, tj * TILE as i64);
            let at = |k: i64| (k as f64 + 0.5) * TEXEL;
            let mut grid = vec![Slow::default(); N * N];
            for a in 0..N {
                for b in 0..N {
                    grid[a * N + b] =
                        this.slow(at(bi + (a * SLOW) as i64), at(bj + (b * SLOW) as i64));
                }
            }
            let mut t = vec![0u8; TILE * TILE].into_boxed_slice();
            for r in 0..TILE {
                let (a, fa) = (r / SLOW, (r % SLOW) as f64 / SLOW as f64);
                let north = at(bi + r as i64);
                for c in 0..TILE {
                    let (b, fb) = (c / SLOW, (c % SLOW) as f64 / SLOW as f64);
                    let top = Slow::lerp(&grid[a * N + b], &grid[a * N + b + 1], fb);
                    let bottom = Slow::lerp(&grid[(a + 1) * N + b], &grid[(a + 1) * N + b + 1], fb);
                    let slow = Slow::lerp(&top, &bottom, fa);
                    let east = at(bj + c as i64);
                    t[r * TILE + c] = (this.albedo_with(north, east, &slow) * 255.0).round() as u8;
                }
            }
            t
        })
    }

    /// Texel `(i, j)` (north, east indices), quantised to 0..=255.
    pub fn texel(&mut self, i: i64, j: i64) -> u8 {
        let (ti, tj) = (i.div_euclid(TILE as i64), j.div_euclid(TILE as i64));
        let (r, c) = (i.rem_euclid(TILE as i64), j.rem_euclid(TILE as i64));
        self.tile(ti, tj)[r as usize * TILE + c as usize]
    }

    /// The texels of the window whose first texel is `(i0, j0)`, `rows` × `cols`, row-major
    /// (row = north index, increasing northwards).
    pub fn window(&mut self, i0: i64, j0: i64, rows: usize, cols: usize) -> Vec<u8> {
        let mut out = vec![0u8; rows * cols];
        let t = TILE as i64;
        let (ti0, ti1) = (i0.div_euclid(t), (i0 + rows as i64 - 1).div_euclid(t));
        let (tj0, tj1) = (j0.div_euclid(t), (j0 + cols as i64 - 1).div_euclid(t));
        for ti in ti0..=ti1 {
            for tj in tj0..=tj1 {
                let tile = self.tile(ti, tj);
                let r0 = (ti * t).max(i0);
                let r1 = ((ti + 1) * t).min(i0 + rows as i64);
                let c0 = (tj * t).max(j0);
                let c1 = ((tj + 1) * t).min(j0 + cols as i64);
                for i in r0..r1 {
                    let src = ((i - ti * t) as usize) * TILE + (c0 - tj * t) as usize;
                    let dst = ((i - i0) as usize) * cols + (c0 - j0) as usize;
                    let n = (c1 - c0) as usize;
                    out[dst..dst + n].copy_from_slice(&tile[src..src + n]);
                }
            }
        }
        out
    }

    /// The ortho-image of the area north `[north[0], north[1]]` × east `[east[0], east[1]]`
    /// (m) at `metres_per_pixel`, north up, the object and obstacles drawn on it: pixel
    /// `(c, r)`'s centre is at north `origin[0] − r·m`, east `origin[1] + c·m`. Texels are
    /// interpolated bilinearly (at 5 mm per pixel on the texel grid, they are the texels).
    pub fn ortho(
        &mut self,
        north: [f64; 2],
        east: [f64; 2],
        metres_per_pixel: f64,
        object: Option<&Footprint>,
        obstacles: &[Footprint],
    ) -> Ortho {
        let m = metres_per_pixel;
        let cols = ((east[1] - east[0]) / m).round().max(1.0) as u32;
        let rows = ((north[1] - north[0]) / m).round().max(1.0) as u32;
        let origin = [north[1] - m / 2.0, east[0] + m / 2.0];
        let i0 = ((north[0] - m) / TEXEL).floor() as i64 - 1;
        let i1 = ((north[1] + m) / TEXEL).ceil() as i64 + 1;
        let j0 = ((east[0] - m) / TEXEL).floor() as i64 - 1;
        let j1 = ((east[1] + m) / TEXEL).ceil() as i64 + 1;
        let (nr, nc) = ((i1 - i0) as usize, (j1 - j0) as usize);
        let texels = self.window(i0, j0, nr, nc);
        let mut image = image::GrayImage::new(cols, rows);
        for r in 0..rows {
            let n = origin[0] - r as f64 * m;
            let u = n / TEXEL - 0.5 - i0 as f64;
            let a = (u.floor().max(0.0) as usize).min(nr - 2);
            let fa = (u - a as f64).clamp(0.0, 1.0);
            for c in 0..cols {
                let e = origin[1] + c as f64 * m;
                let v = e / TEXEL - 0.5 - j0 as f64;
                let b = (v.floor().max(0.0) as usize).min(nc - 2);
                let fb = (v - b as f64).clamp(0.0, 1.0);
                let t = |r: usize, c: usize| texels[r * nc + c] as f64;
                let top = t(a, b) * (1.0 - fb) + t(a, b + 1) * fb;
                let bottom = t(a + 1, b) * (1.0 - fb) + t(a + 1, b + 1) * fb;
                let x = top * (1.0 - fa) + bottom * fa;
                image.put_pixel(c, r, image::Luma([x.round() as u8]));
            }
        }
        let to_world = |c: f64, r: f64| (origin[0] - (r - 0.5) * m, origin[1] + (c - 0.5) * m);
        Self::paint_bodies(&mut image, to_world, object, obstacles);
        Ortho {
            image,
            origin,
            metres_per_pixel: m,
        }
    }

    /// Tiles generated so far.
    pub fn tiles(&self) -> usize {
        self.tiles.len()
    }

    /// Draws boxes lying on the seabed (the object, obstacles) onto an ortho-image whose
    /// pixel `(col, row)` centre is at `to_world(col + 0.5, row + 0.5)` (north, east).
    pub fn paint_bodies(
        image: &mut image::GrayImage,
        to_world: impl Fn(f64, f64) -> (f64, f64),
        object: Option<&Footprint>,
        obstacles: &[Footprint],
    ) {
        let (w, h) = image.dimensions();
        for row in 0..h {
            for col in 0..w {
                let (n, e) = to_world(col as f64 + 0.5, row as f64 + 0.5);
                let inside = |f: &Footprint| {
                    let (a, b) = f.local(n, e);
                    a.abs() <= f.size[0] / 2.0 && b.abs() <= f.size[1] / 2.0
                };
                let value = if let Some(o) = object.filter(|o| inside(o)) {
                    let (a, b) = o.local(n, e);
                    Some(object_albedo(o.size, a, b))
                } else if obstacles.iter().any(inside) {
                    Some(OBSTACLE_ALBEDO)
                } else {
                    None
                };
                if let Some(v) = value {
                    image.put_pixel(col, row, image::Luma([(v * 255.0).round() as u8]));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_texels_and_another_differs() {
        let (mut a, mut b, mut c) = (Seabed::new(1), Seabed::new(1), Seabed::new(2));
        let wa = a.window(-100, 2000, 300, 400);
        // Generated in another order (one texel first), the same values.
        let _ = b.texel(5000, -7);
        assert_eq!(wa, b.window(-100, 2000, 300, 400));
        let wc = c.window(-100, 2000, 300, 400);
        let differ = wa.iter().zip(&wc).filter(|(x, y)| x != y).count();
        assert!(differ > wa.len() / 2, "{differ} of {} differ", wa.len());
    }

    #[test]
    fn window_agrees_with_texel_across_tile_edges() {
        let mut s = Seabed::new(7);
        let w = s.window(-3, 250, 10, 12);
        for r in 0..10 {
            for c in 0..12 {
                assert_eq!(w[r * 12 + c], s.texel(-3 + r as i64, 250 + c as i64));
            }
        }
    }

    #[test]
    fn the_texture_has_detail_at_the_texel_scale_and_dark_patches() {
        let mut s = Seabed::new(3);
        // 10 m × 10 m at 2 cm steps: the albedo spans dark and bright, and neighbouring
        // texels differ (texture for feature detectors).
        let mut hist = [0usize; 4];
        let mut diffs = 0.0;
        let mut n = 0.0;
        for i in (0..2000).step_by(4) {
            for j in (0..2000).step_by(4) {
                let a = s.texel(i, j);
                hist[(a / 64) as usize] += 1;
                diffs += (a as f64 - s.texel(i, j + 1) as f64).abs();
                n += 1.0;
            }
        }
        assert!(hist[0] > 0 && hist[1] > 0 && hist[2] > 0, "{hist:?}");
        let mean_diff = diffs / n;
        assert!(
            mean_diff > 2.0,
            "neighbouring texels differ by {mean_diff} on average"
        );
    }
}
