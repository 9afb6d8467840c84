//! The survey loop: the operator's pick on a mosaic done by a simple detector
//! ([`pick_target`], `rauvi-cli target`), and each drawn world of a campaign through the
//! whole loop of the paper's two stages ([`SurveyLoop`], `rauvi-cli campaign SURVEY
//! --intervention TEMPLATE`) — the survey run with its images logged, the mosaic built
//! from that log, the target found on the mosaic (the stand-in for the operator's pick),
//! TEMPLATE instantiated from that pick and the mosaic's georeference, and the intervention
//! run in the same world. A world succeeds when the intervention does.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcl::Catalog;
use petri::CertifiedNet;

use crate::campaign::{
    CampaignConfig, CampaignError, Success, World, WorldResult, run_world, write_world,
};

/// What every world's loop shares.
pub struct SurveyLoop<'a> {
    /// The survey mission, compiled and proved.
    pub survey: &'a CertifiedNet,
    /// The intervention template's source.
    pub template: String,
    /// Its file's name (for the instantiated mission's header and the errors).
    pub template_name: String,
    /// The intervention's parameters (its parameters file and `--param`s), to which each
    /// world's pick adds the target's.
    pub values: BTreeMap<String, String>,
    /// The parameters file they came from, if any.
    pub params: Option<PathBuf>,
    /// The catalog both missions compile against.
    pub catalog: &'a Catalog,
    /// The campaign: its worlds' base, vehicle, time limit, directory and logs.
    pub config: &'a CampaignConfig,
    /// The target's length and width the operator looks for (m).
    pub size: [f64; 2],
    /// The target's top above the seabed (m): the pick's parallax correction.
    pub height: f64,
    /// The campaign's directory: `world-KKKK/` holds a world's products while it runs,
    /// kept when it does not succeed.
    pub dir: PathBuf,
}

/// The height of the target's top above the seabed (m) for the pick's parallax correction:
/// the vehicle's own `target_height` (`vehicle::PrimitiveParams`, what the runs use), so the
/// pick on the mosaic and the vehicle's search place the target alike.
pub fn target_height() -> f64 {
    vehicle::PrimitiveParams::default().target_height
}

/// A world's directory of products in the campaign's.
pub fn world_dir(dir: &Path, index: usize) -> PathBuf {
    dir.join(format!("world-{index:04}"))
}

impl SurveyLoop<'_> {
    fn write(&self, path: &Path, bytes: &[u8]) -> Result<(), CampaignError> {
        write_whole(path, bytes).map_err(|e| CampaignError::Write {
            path: path.to_owned(),
            why: e.to_string(),
        })
    }

    /// World `world` through the loop.
    pub fn world(&self, world: World) -> Result<WorldResult, CampaignError> {
        let base = &self.config.base;
        let k = world.index;
        let wdir = world_dir(&self.dir, k);
        std::fs::create_dir_all(&wdir).map_err(|e| CampaignError::Write {
            path: wdir.clone(),
            why: e.to_string(),
        })?;
        let survey_log = wdir.join("survey.mcap");
        let survey = run_world(
            self.survey,
            self.catalog,
            self.config,
            &world,
            Some(&survey_log),
        )?;
        let mut figures = BTreeMap::new();
        figures.insert("survey_s".to_owned(), survey.duration);
        let at_surface = WorldResult::judged(world.clone(), &survey, base, Success::Surfaced);
        let failed = |figures: &BTreeMap<String, f64>, stage: &str, why: String| {
            self.failed(&world, &survey, figures, &wdir, format!("{stage}: {why}"))
        };
        if !at_surface.success {
            return failed(&figures, "survey", at_surface.reason);
        }
        // The mosaic, from the log alone.
        let m = match mosaic::read_log(&survey_log)
            .and_then(|s| mosaic::build(&s, &mosaic::Options::default(), &mut |_, _, _| {}))
        {
            Ok(m) => m,
            Err(e) => return failed(&figures, "mosaic", e.to_string()),
        };
        if let Some(q) = &m.report.quality {
            figures.insert("registration_px".to_owned(), q.registration_rms_px);
            figures.insert("navigation_px".to_owned(), q.navigation_rms_px);
        }
        if let Some(c) = m.report.coverage {
            figures.insert("coverage".to_owned(), c);
        }
        let g = mcl::hmi::Georef {
            origin_north: m.origin[0],
            origin_east: m.origin[1],
            metres_per_pixel: m.metres_per_pixel,
            rotation_deg: 0.0,
        };
        if let Ok(png) = png(&m.image) {
            self.write(&wdir.join("mosaic.png"), &png)?;
        }
        let picked = match pick_target(&m.image, &g, Some(&m.report.views), self.size, self.height)
        {
            Ok(p) => p,
            Err(why) => return failed(&figures, "target", why),
        };
        if let Some(o) = &world.scenario.object {
            let (n, e) = picked.position;
            figures.insert(
                "target_off_m".to_owned(),
                (n - o.position[0]).hypot(e - o.position[1]),
            );
            let turn = vision::headless(picked.heading_deg.to_radians() - o.yaw);
            figures.insert("target_off_deg".to_owned(), turn.to_degrees().abs());
        }
        figures.insert("target_width_found_m".to_owned(), picked.size[1]);
        let xml = mcl::hmi::write_intervention(&picked.intervention);
        self.write(&wdir.join("target.xml"), xml.as_bytes())?;
        // The intervention: the template with the pick's bindings over its own parameters.
        let mut values = self.values.clone();
        values.extend(mcl::hmi::bindings(&picked.intervention, &g));
        let header = format!(
            "Instantiated by rauvi-cli campaign (world {k}) from the target found on its mosaic, with template {}.",
            self.template_name
        );
        let first = |d: &[mcl::Diagnostic]| {
            d.first()
                .map_or_else(String::new, |d| format!(": {} {}", d.code, d.message))
        };
        let done = match mcl::hmi::instantiate(&self.template, &header, &values, self.catalog) {
            Ok(d) => d,
            Err(mcl::hmi::InstantiateError::Template(d)) => {
                let why = format!(
                    "the template {} does not compile{}",
                    self.template_name,
                    first(&d)
                );
                return failed(&figures, "instantiate", why);
            }
            Err(mcl::hmi::InstantiateError::Result { diagnostics, .. }) => {
                let why = format!(
                    "the instantiated mission does not compile{}",
                    first(&diagnostics)
                );
                return failed(&figures, "instantiate", why);
            }
        };
        self.write(&wdir.join("mission.mcl"), done.source.as_bytes())?;
        let unbound = done.compiled.unbound();
        if !unbound.is_empty() {
            return failed(
                &figures,
                "instantiate",
                format!("unbound parameters {}", unbound.join(", ")),
            );
        }
        if !done.compiled.net.certificate().is_proved() {
            return failed(
                &figures,
                "instantiate",
                "the mission is not proved correct by construction".into(),
            );
        }
        let log = self.config.logs.then(|| wdir.join("intervention.mcap"));
        // A mission this world's pick made that cannot run is this world's failure, not the
        // campaign's.
        let net = &done.compiled.net;
        let run = match run_world(net, self.catalog, self.config, &world, log.as_deref()) {
            Ok(run) => run,
            Err(CampaignError::Run { source, .. }) => {
                return failed(&figures, "intervention", source.to_string());
            }
            Err(e) => return Err(e),
        };
        figures.insert("intervention_s".to_owned(), run.duration);
        let mut r = WorldResult::judged(world.clone(), &run, base, Success::Held);
        // The loop's duration is both runs'.
        r.duration += survey.duration;
        r.energy_wh += at_surface.energy_wh;
        r.figures = figures;
        if r.success {
            let _ = std::fs::remove_dir_all(&wdir);
        } else {
            self.keep(&world, &wdir)?;
        }
        Ok(r)
    }

    /// A world that did not succeed at a stage before the intervention: judged on the
    /// survey's run, with `reason`.
    fn failed(
        &self,
        world: &World,
        survey: &crate::Report,
        figures: &BTreeMap<String, f64>,
        wdir: &Path,
        reason: String,
    ) -> Result<WorldResult, CampaignError> {
        let base = &self.config.base;
        let mut r = WorldResult::failed_at(world.clone(), survey, base, Success::Held, reason);
        r.figures = figures.clone();
        self.keep(world, wdir)?;
        Ok(r)
    }

    /// A world that did not succeed: its scenario beside the others', its products kept
    /// (without the logs under `--no-logs`).
    fn keep(&self, world: &World, wdir: &Path) -> Result<(), CampaignError> {
        write_world(&self.dir, world)?;
        if !self.config.logs {
            let _ = std::fs::remove_file(wdir.join("survey.mcap"));
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory, so that a
/// reader never sees half a file.
pub fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

/// A grey image as PNG bytes.
pub fn png(image: &image::GrayImage) -> Result<Vec<u8>, image::ImageError> {
    let mut out = std::io::Cursor::new(Vec::new());
    image.write_to(&mut out, image::ImageFormat::Png)?;
    Ok(out.into_inner())
}

/// The pick's [`vision::Options::min_edge_contrast`] on a mosaic (the vehicle's is 1.8).
const MOSAIC_EDGE_CONTRAST: f64 = 1.5;
/// The pick's [`vision::Options::max_spread`] on a mosaic (the vehicle's is 0.1).
const MOSAIC_SPREAD: f64 = 0.2;
/// The pick's [`vision::Options::size_tolerance`] on a mosaic (the vehicle's is 0.35):
/// 1/1.5 to 1.5 times the expected length and width.
const MOSAIC_SIZE_TOLERANCE: f64 = 0.5;

/// The target found on a mosaic: the intervention's characterisation (Fig. 4) and where it
/// is.
pub struct Picked {
    /// The intervention XML's content.
    pub intervention: mcl::hmi::Intervention,
    /// The centroid (north, east; m), corrected for the target's height.
    pub position: (f64, f64),
    /// The long axis' heading (degrees from north, clockwise, in (−90, 90]).
    pub heading_deg: f64,
    /// Length and width found (m).
    pub size: [f64; 2],
    /// What the pick has to say (a line each): the height correction, other candidates.
    pub notes: Vec<String>,
}

/// The operator's pick on a mosaic, done by a simple detector: the bright box nearest
/// `size` (length, width; m), its centroid put back under its top `height` above the seabed
/// through `views` (none: no correction). `Err` says why nothing was found.
pub fn pick_target(
    image: &image::GrayImage,
    g: &mcl::hmi::Georef,
    views: Option<&[mosaic::View]>,
    size: [f64; 2],
    height: f64,
) -> Result<Picked, String> {
    let [length, width] = size;
    let m = g.metres_per_pixel;
    // The vehicle's own detector (`SearchObject` runs it on the camera's frames), with a
    // lower edge contrast, a less even face and a wider size tolerance: on a mosaic the
    // blending's illumination correction takes some of the contrast, a seam across the
    // target (its parts from views exposed differently) or its top from two views at once
    // marks the face, and the top's extent is drawn from views that each project it
    // elsewhere (10 cm above the seabed seen from 2.5 m: up to 5 cm off at the border of a
    // footprint, a quarter of the target's width), with its side face in some of them.
    let expected = [length.max(width) / m, length.min(width) / m];
    let options = vision::Options {
        min_edge_contrast: MOSAIC_EDGE_CONTRAST,
        max_spread: MOSAIC_SPREAD,
        size_tolerance: MOSAIC_SIZE_TOLERANCE,
        ..vision::Options::default()
    };
    let found = vision::find(image, expected, None, &options);
    let Some(f) = found.first() else {
        return Err(format!(
            "no bright region of about {length} × {width} m ({:.0} × {:.0} px)",
            expected[0], expected[1]
        ));
    };
    let mut notes = Vec::new();
    if found.len() > 1 {
        notes.push(format!(
            "warning: {} regions of that size on the mosaic; the one nearest the size is taken",
            found.len()
        ));
    }
    let appearance = vision::Appearance::sample(image, f.centroid, f.axis, f.size);
    if appearance.is_none() {
        notes.push(
            "warning: the target is too near the mosaic's edge to crop its appearance".into(),
        );
    }
    // The centroid put back under the target's top (the parallax of its height).
    let centroid = match views.filter(|_| height > 0.0) {
        None => f.centroid,
        Some(views) => {
            let drawn = g.to_world((f.centroid[0], f.centroid[1]));
            match mosaic::above_seabed(views, [drawn.0, drawn.1], height) {
                Some(q) => {
                    let px = g.to_pixel(q[0], q[1]);
                    notes.push(format!(
                        "target: its top {height} m up: under ({:.3}, {:.3}) m, {:.1} cm from where the mosaic draws it",
                        q[0],
                        q[1],
                        100.0 * (q[0] - drawn.0).hypot(q[1] - drawn.1)
                    ));
                    [px.0, px.1]
                }
                None => {
                    notes.push("warning: no view sees the target: its centroid is not corrected for its height".into());
                    f.centroid
                }
            }
        }
    };
    let orientation_deg = f.axis.to_degrees();
    // The characterisation carries the size the operator gave, the region found being
    // within the tolerance of it: the mosaic's measure of a box that stands above the
    // seabed is biased by the parallax of its top and by its side faces (seed 4's world:
    // 0.272 × 0.138 m found for 0.3 × 0.19), and the vehicle's search and the hand's
    // opening need the box's real width (with 0.138 m the jaws closed on its edge and
    // pushed it away). The position and the axis are the pixels'.
    let [len_px, wid_px] = expected;
    // The grasp points: across the long axis through the centroid, the width apart.
    let across = [f.axis.cos(), f.axis.sin()];
    let half = wid_px / 2.0;
    let p = |s: f64| {
        (
            (centroid[0] + s * half * across[0]).max(0.0),
            (centroid[1] + s * half * across[1]).max(0.0),
        )
    };
    let r = |x: f64| (x * 100.0).round() / 100.0;
    let intervention = mcl::hmi::Intervention {
        kind: "Object recovery".into(),
        target_size_px: (r(wid_px), r(len_px)),
        target_centroid_px: (r(centroid[0]), r(centroid[1])),
        target_orientation_deg: r(orientation_deg),
        grasp_length_px: r(wid_px),
        grasp_points_px: [(r(p(1.0).0), r(p(1.0).1)), (r(p(-1.0).0), r(p(-1.0).1))],
        appearance: appearance.map(|a| a.encode()),
    };
    let position = g.to_world(intervention.target_centroid_px);
    notes.push(format!(
        "target: {} px region at ({:.1}, {:.1}) px = ({:.3}, {:.3}) m, {:.3} × {:.3} m found (characterised as the {length} × {width} m given), heading {:.1}°",
        f.area,
        centroid[0],
        centroid[1],
        position.0,
        position.1,
        f.size[0] * m,
        f.size[1] * m,
        orientation_deg
    ));
    Ok(Picked {
        intervention,
        position,
        heading_deg: orientation_deg,
        size: [f.size[0] * m, f.size[1] * m],
        notes,
    })
}

#[cfg(test)]
mod tests {
    /// The characterisation of the largest appearance grid (a square region: 16 × 16
    /// cells) fits in an action's text argument. Seen in a loop campaign: a region of
    /// 0.23 × 0.19 m on a mosaic gave a 16 × 13 grid, 400 bytes, which did not fit in 320.
    #[test]
    fn the_largest_characterisation_fits_an_actions_text() {
        let image = image::GrayImage::from_fn(400, 400, |x, y| {
            image::Luma([((x * 7 + y * 13) % 250 + 1) as u8])
        });
        let a = vision::Appearance::sample(&image, [200.0, 200.0], 0.3, [80.0, 80.0])
            .expect("inside the image");
        assert_eq!(a.cells(), [16, 16]);
        let i = mcl::hmi::Intervention {
            kind: "Object recovery".into(),
            target_size_px: (79.99, 80.01),
            target_centroid_px: (1234.56, 2345.67),
            target_orientation_deg: -89.99,
            grasp_length_px: 79.99,
            grasp_points_px: [(1.0, 2.0), (3.0, 4.0)],
            appearance: Some(a.encode()),
        };
        let g = mcl::hmi::Georef {
            origin_north: -123.456,
            origin_east: -234.567,
            metres_per_pixel: 0.0043,
            rotation_deg: -12.34,
        };
        let b = mcl::hmi::bindings(&i, &g);
        let text = &b["OBJECT_CHARACTERISTICS"];
        assert!(text.len() > 320, "{}", text.len());
        aal::Text::new(text).expect("fits");
    }
}
