//! Target characterisation (Figs. 3–4 of the paper): the operator's clicks on the mosaic
//! become the target's rotated box and its grasp points, the Fig. 4 XML in the paper's form,
//! and a task of the library instantiated from it, compiled and proved.
//!
//! Everything is computed here, from the clicked mosaic pixels, so that a script posting the
//! same clicks to `POST /api/intervention` gets the same XML as the page, byte for byte.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// A task of the library (`missions/library.toml`).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// What requests name it by.
    pub id: String,
    /// The Fig. 4 XML's `Intervention/Type`.
    pub kind: String,
    /// The MCL template, relative to the repository.
    pub template: String,
    /// One sentence for the operator.
    pub doc: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Library {
    task: Vec<Task>,
}

/// The library of intervention tasks under `root` (`missions/library.toml`).
pub fn library(root: &Path) -> Result<Vec<Task>, String> {
    let path = root.join("missions/library.toml");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("the task library {}: {e}", path.display()))?;
    let lib: Library =
        toml::from_str(&text).map_err(|e| format!("the task library {}: {e}", path.display()))?;
    Ok(lib.task)
}

/// What the operator clicked, in mosaic pixels (x right, y down): the target's box as two
/// corners along one of its edges and a point on the opposite edge, then the two grasp
/// points.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clicks {
    /// Two corners of one edge of the box, then a point on the opposite edge.
    pub target: [[f64; 2]; 3],
    /// Grasp points 1 and 2.
    pub grasp: [[f64; 2]; 2],
}

/// The target's box from the clicks: centroid, length (the longer side), width, and the
/// long axis' direction from the image's up, clockwise (degrees, in (−90, 90]; the
/// convention of `vision::Candidate::axis`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TargetBox {
    /// Centroid (px).
    pub centroid: [f64; 2],
    /// Longer side (px): the Fig. 4 `TargetHeight`.
    pub length: f64,
    /// Shorter side (px): the Fig. 4 `TargetWidth`.
    pub width: f64,
    /// Long axis from up, clockwise (degrees): the Fig. 4 `TargetOrientation`.
    pub orientation_deg: f64,
    /// The four corners (px), in drawing order.
    pub corners: [[f64; 2]; 4],
}

/// Why clicks do not make a target.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ClickError {
    /// A value is not a finite number.
    #[error("{0} is not a finite pixel position")]
    NotFinite(&'static str),
    /// Too small to be a box.
    #[error(
        "the target's box is {length:.1} × {width:.1} px: each side must be at least {min} px (click two corners of one edge, then a point on the opposite edge)"
    )]
    Degenerate {
        /// Its sides.
        length: f64,
        /// Its sides.
        width: f64,
        /// The least side.
        min: f64,
    },
    /// A corner or a grasp point outside the mosaic.
    #[error("{what} at ({x:.1}, {y:.1}) px is outside the mosaic ({w} × {h} px)")]
    Outside {
        /// Which point.
        what: String,
        /// Where.
        x: f64,
        /// Where.
        y: f64,
        /// The mosaic's size.
        w: u32,
        /// The mosaic's size.
        h: u32,
    },
    /// The two grasp points coincide.
    #[error("the grasp points are {0:.2} px apart: place them on the target's two sides")]
    GraspTooShort(f64),
}

/// The least side of a target's box and the least grasp length (px).
pub const MIN_SIDE_PX: f64 = 2.0;

/// Rounds to hundredths of a pixel (what the XML writes).
fn px(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// An axis' direction `d` (x right, y down) from up, clockwise, in (−90, 90] degrees.
fn from_up_deg(d: [f64; 2]) -> f64 {
    let a = d[0].atan2(-d[1]).to_degrees();
    let a = if a > 90.0 {
        a - 180.0
    } else if a <= -90.0 {
        a + 180.0
    } else {
        a
    };
    (a * 1e4).round() / 1e4
}

/// The box the clicks draw, checked against a mosaic of `w` × `h` pixels.
pub fn target_box(clicks: &Clicks, w: u32, h: u32) -> Result<TargetBox, ClickError> {
    let names = ["the first corner", "the second corner", "the opposite edge"];
    for (p, name) in clicks.target.iter().zip(names) {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(ClickError::NotFinite(name));
        }
    }
    for (p, name) in clicks.grasp.iter().zip(["grasp point 1", "grasp point 2"]) {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(ClickError::NotFinite(name));
        }
    }
    let [a, b, c] = clicks.target;
    let edge = [b[0] - a[0], b[1] - a[1]];
    let along = edge[0].hypot(edge[1]);
    // The opposite edge's distance, signed towards the third click.
    let (normal, across) = if along > 0.0 {
        let n = [-edge[1] / along, edge[0] / along];
        let d = (c[0] - a[0]) * n[0] + (c[1] - a[1]) * n[1];
        (n, d)
    } else {
        ([0.0, 0.0], 0.0)
    };
    let (length, width) = (along.max(across.abs()), along.min(across.abs()));
    if width < MIN_SIDE_PX {
        return Err(ClickError::Degenerate {
            length,
            width,
            min: MIN_SIDE_PX,
        });
    }
    let shift = [normal[0] * across, normal[1] * across];
    let corners = [
        a,
        b,
        [b[0] + shift[0], b[1] + shift[1]],
        [a[0] + shift[0], a[1] + shift[1]],
    ];
    for (k, q) in corners.iter().enumerate() {
        if !inside(*q, w, h) {
            return Err(ClickError::Outside {
                what: format!("corner {} of the target's box", k + 1),
                x: q[0],
                y: q[1],
                w,
                h,
            });
        }
    }
    for (k, q) in clicks.grasp.iter().enumerate() {
        if !inside(*q, w, h) {
            return Err(ClickError::Outside {
                what: format!("grasp point {}", k + 1),
                x: q[0],
                y: q[1],
                w,
                h,
            });
        }
    }
    let centroid = [
        (a[0] + b[0]) / 2.0 + shift[0] / 2.0,
        (a[1] + b[1]) / 2.0 + shift[1] / 2.0,
    ];
    let axis = if along >= across.abs() { edge } else { shift };
    Ok(TargetBox {
        centroid: [px(centroid[0]), px(centroid[1])],
        length: px(length),
        width: px(width),
        orientation_deg: from_up_deg(axis),
        corners,
    })
}

/// A point on the mosaic: pixel centres run from 0 to size − 1, a click may land half a
/// pixel beyond.
fn inside(p: [f64; 2], w: u32, h: u32) -> bool {
    (-0.5..=f64::from(w) - 0.5).contains(&p[0]) && (-0.5..=f64::from(h) - 0.5).contains(&p[1])
}

/// The Fig. 4 intervention of `kind` from the box and the grasp points, with the target's
/// appearance cropped from `mosaic` when the box lies far enough inside it.
pub fn intervention(
    kind: &str,
    target: &TargetBox,
    clicks: &Clicks,
    mosaic: &image::GrayImage,
) -> Result<mcl::hmi::Intervention, ClickError> {
    let [p1, p2] = clicks.grasp;
    let grasp = px((p2[0] - p1[0]).hypot(p2[1] - p1[1]));
    if grasp < MIN_SIDE_PX {
        return Err(ClickError::GraspTooShort(grasp));
    }
    let appearance = vision::Appearance::sample(
        mosaic,
        target.centroid,
        target.orientation_deg.to_radians(),
        [target.length, target.width],
    );
    Ok(mcl::hmi::Intervention {
        kind: kind.to_owned(),
        target_size_px: (target.width, target.length),
        target_centroid_px: (target.centroid[0], target.centroid[1]),
        target_orientation_deg: target.orientation_deg,
        grasp_length_px: grasp,
        grasp_points_px: [(px(p1[0]), px(p1[1])), (px(p2[0]), px(p2[1]))],
        appearance: appearance.map(|a| a.encode()),
    })
}

/// What the readouts show: the box and grasp in metres in the mission frame.
#[derive(Clone, Debug, Serialize)]
pub struct Readouts {
    /// The box, in pixels.
    pub target: TargetBox,
    /// Centroid (north, east; m).
    pub centroid_m: [f64; 2],
    /// Length and width (m).
    pub size_m: [f64; 2],
    /// The long axis' heading in the mission frame (degrees from north, clockwise).
    pub heading_deg: f64,
    /// Grasp points (north, east; m).
    pub grasp_m: [[f64; 2]; 2],
    /// The grasp length (m).
    pub grasp_length_m: f64,
    /// Whether the appearance could be cropped (the box is far enough from the edges).
    pub appearance: bool,
}

/// The readouts of an intervention on a mosaic with georeference `g`.
pub fn readouts(target: &TargetBox, i: &mcl::hmi::Intervention, g: &mcl::hmi::Georef) -> Readouts {
    let r = |x: f64| (x * 1e4).round() / 1e4;
    let w = |p: (f64, f64)| {
        let (n, e) = g.to_world(p);
        [r(n), r(e)]
    };
    Readouts {
        target: target.clone(),
        centroid_m: w(i.target_centroid_px),
        size_m: [
            r(target.length * g.metres_per_pixel),
            r(target.width * g.metres_per_pixel),
        ],
        heading_deg: r(target.orientation_deg + g.rotation_deg),
        grasp_m: [w(i.grasp_points_px[0]), w(i.grasp_points_px[1])],
        grasp_length_m: r(i.grasp_length_px * g.metres_per_pixel),
        appearance: i.appearance.is_some(),
    }
}

/// The values a template is instantiated with: its own `.params.toml` (the mission's other
/// parameters: timeouts, altitudes, the recovery point), then what the intervention defines
/// ([`mcl::hmi::bindings`]), then the operator's `params` (TOML text): the order of
/// `rauvi-cli instantiate --params-file … --param …`.
pub fn values(
    template: &Path,
    params: Option<&str>,
    i: &mcl::hmi::Intervention,
    g: &mcl::hmi::Georef,
) -> Result<BTreeMap<String, String>, String> {
    let mut values = BTreeMap::new();
    let own = template.with_extension("params.toml");
    if let Ok(text) = std::fs::read_to_string(&own) {
        values.extend(mcl::params_from_toml(&text, &own.display().to_string())?);
    }
    values.extend(mcl::hmi::bindings(i, g));
    if let Some(text) = params {
        values.extend(mcl::params_from_toml(text, "params")?);
    }
    Ok(values)
}
