//! A search or survey path ([`Path`]): a polyline in the mission frame walked by arc
//! length — `SearchObject`'s spiral, `Survey`'s lawnmower.

/// A search path: a polyline in the mission frame, walked by arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    points: Vec<[f64; 2]>,
    /// Arc length at each point (m).
    lengths: Vec<f64>,
}

impl Path {
    /// The Archimedean spiral out from `centre`, its turns `pitch` m apart, until it is
    /// `radius` m out; points at most 5 cm apart.
    pub fn spiral(centre: [f64; 2], pitch: f64, radius: f64) -> Self {
        let pitch = pitch.max(0.01);
        let c = pitch / std::f64::consts::TAU;
        let mut points = vec![centre];
        let mut lengths = vec![0.0];
        let mut theta: f64 = 0.0;
        while c * theta < radius && points.len() < 1_000_000 {
            // dθ so that a step is about 5 cm: ds ≈ c·√(1+θ²)·dθ.
            theta += 0.05 / (c * (1.0 + theta * theta).sqrt());
            let r = (c * theta).min(radius);
            let p = [centre[0] + r * theta.cos(), centre[1] + r * theta.sin()];
            let last = points[points.len() - 1];
            lengths.push(lengths[lengths.len() - 1] + (p[0] - last[0]).hypot(p[1] - last[1]));
            points.push(p);
        }
        Self { points, lengths }
    }

    /// `SearchObject`'s pattern: the spiral whose turns are the footprint's short side less
    /// `overlap` apart, out to half a turn beyond `radius`, so that every point of the disc
    /// is within half a turn of the path.
    pub fn search(centre: [f64; 2], radius: f64, footprint: [f64; 2], overlap: f64) -> Self {
        let pitch = footprint[0].min(footprint[1]) * (1.0 - overlap.clamp(0.0, 0.9));
        Self::spiral(centre, pitch, radius + pitch / 2.0)
    }

    /// `Survey`'s pattern over the rectangle from `min` to `max` (north, east; m): tracks
    /// along its longer side, `footprint` (along, across the body; m) less `overlap` apart
    /// across it, the first half a spacing in from the edge so that the footprint reaches
    /// `overlap`/2 of its width beyond each edge; each track runs from edge to edge (the
    /// footprint's length beyond the ends); points at most 5 cm apart.
    pub fn lawnmower(min: [f64; 2], max: [f64; 2], footprint: [f64; 2], overlap: f64) -> Self {
        let size = [max[0] - min[0], max[1] - min[1]];
        // Tracks along `long` (0 north, 1 east), stepping across `short`.
        let (long, short) = if size[0] >= size[1] { (0, 1) } else { (1, 0) };
        let spacing = (footprint[1] * (1.0 - overlap.clamp(0.0, 0.9))).max(0.05);
        let tracks = (size[short] / spacing).ceil().max(1.0) as usize;
        let spacing = size[short] / tracks as f64;
        let mut corners = Vec::with_capacity(2 * tracks);
        for k in 0..tracks {
            let across = min[short] + spacing * (k as f64 + 0.5);
            let (a, b) = if k % 2 == 0 {
                (min[long], max[long])
            } else {
                (max[long], min[long])
            };
            for along in [a, b] {
                let mut p = [0.0; 2];
                p[long] = along;
                p[short] = across;
                corners.push(p);
            }
        }
        Self::polyline(&corners, 0.05)
    }

    /// Straight segments through `corners`, points at most `step` m apart.
    fn polyline(corners: &[[f64; 2]], step: f64) -> Self {
        let mut points = vec![corners[0]];
        let mut lengths = vec![0.0];
        for w in corners.windows(2) {
            let (a, b) = (w[0], w[1]);
            let d = (b[0] - a[0]).hypot(b[1] - a[1]);
            let n = (d / step).ceil().max(1.0) as usize;
            for i in 1..=n {
                let t = i as f64 / n as f64;
                points.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                lengths.push(lengths[lengths.len() - 1] + d / n as f64);
            }
        }
        Self { points, lengths }
    }

    /// The heading of the path `s` m along it (rad; the last segment's beyond its end).
    pub fn direction(&self, s: f64) -> f64 {
        let i = self
            .lengths
            .partition_point(|&l| l <= s)
            .clamp(1, self.points.len().max(2) - 1);
        if self.points.len() < 2 {
            return 0.0;
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        (b[1] - a[1]).atan2(b[0] - a[0])
    }

    /// Where it turns: its first point, each point after which the direction changes, its
    /// last point (for drawing; the path is the straight segments between them).
    pub fn corners(&self) -> Vec<[f64; 2]> {
        let p = &self.points;
        let mut out: Vec<[f64; 2]> = p.first().copied().into_iter().collect();
        for w in p.windows(3) {
            let (a, b, c) = (w[0], w[1], w[2]);
            let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
            let dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]);
            if cross.abs() > 1e-9 || dot < 0.0 {
                out.push(b);
            }
        }
        if p.len() > 1 {
            out.extend(p.last().copied());
        }
        out
    }

    /// Its length (m).
    pub fn length(&self) -> f64 {
        self.lengths[self.lengths.len() - 1]
    }

    /// The point `s` m along it (its end beyond).
    pub fn at(&self, s: f64) -> [f64; 2] {
        let i = self.lengths.partition_point(|&l| l <= s);
        if i == 0 {
            return self.points[0];
        }
        if i >= self.points.len() {
            return self.points[self.points.len() - 1];
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        let span = self.lengths[i] - self.lengths[i - 1];
        let t = if span > 0.0 {
            (s - self.lengths[i - 1]) / span
        } else {
            0.0
        };
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera_model::CameraModel;

    #[test]
    fn the_search_spiral_covers_its_disc_with_turns_a_pitch_apart() {
        let (centre, radius) = ([12.0, -4.0], 3.5);
        let footprint = CameraModel::default().footprint(1.25);
        let pitch = footprint[0] * 0.7;
        let path = Path::search(centre, radius, footprint, 0.3);
        // Its length is the area it covers over the pitch, about.
        let outer = radius + pitch / 2.0;
        let area = std::f64::consts::PI * outer * outer / pitch;
        assert!(
            (path.length() - area).abs() < 0.05 * area,
            "{}",
            path.length()
        );
        // Every point of the disc is within half a pitch (and a step) of the path: no hole
        // a camera seeing one pitch across would miss.
        let samples: Vec<[f64; 2]> = (0..=(path.length() / 0.02) as usize)
            .map(|k| path.at(k as f64 * 0.02))
            .collect();
        for i in -30..=30 {
            for j in -30..=30 {
                let p = [centre[0] + i as f64 * 0.1, centre[1] + j as f64 * 0.1];
                if (p[0] - centre[0]).hypot(p[1] - centre[1]) > radius {
                    continue;
                }
                let d = samples
                    .iter()
                    .map(|s| (s[0] - p[0]).hypot(s[1] - p[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    d <= pitch / 2.0 + 0.03,
                    "({i}, {j}): {d:.3} m from the path"
                );
            }
        }
        // Walked by arc length: the start, a point between two, past the end.
        assert_eq!(path.at(0.0), centre);
        let a = path.at(1.0);
        let b = path.at(1.04);
        assert!(((a[0] - b[0]).hypot(a[1] - b[1]) - 0.04).abs() < 1e-3);
        assert_eq!(path.at(1e9), path.at(path.length()));
    }
}
