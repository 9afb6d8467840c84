//! `rauvi-cli seabed`: the ground truth of the survey stage (the seabed's ortho-image and its
//! georeference).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use crate::{Exit, Fail};

/// Arguments of `seabed`.
#[derive(clap::Args)]
pub struct SeabedArgs {
    /// The scenario (TOML); the built-in nominal scenario if absent.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Seed of the world (overrides the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The area: NORTH_MIN,EAST_MIN,NORTH_MAX,EAST_MAX (m); the scenario's start, recovery
    /// point, object and obstacles with 8 m around them if absent.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "N0,E0,N1,E1",
        allow_hyphen_values = true
    )]
    pub area: Vec<f64>,
    /// Pixel size (m); the texture's own 5 mm if absent.
    #[arg(long, value_name = "M")]
    pub metres_per_pixel: Option<f64>,
    /// Output directory (created): seabed.png and georef.toml.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

/// The most pixels an ortho-image may have (a 40 m × 40 m area at 5 mm).
const MAX_PIXELS: f64 = 64e6;

/// Writes `bytes` to `path` whole ([`runner::survey_loop::write_whole`]).
pub(crate) fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), Fail> {
    runner::survey_loop::write_whole(path, bytes).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot write {}: {e}", path.display()),
        )
    })
}

/// A georeference file (the keys of `missions/hmi/mosaic_georef.toml`).
pub(crate) fn georef_toml(what: &str, origin: [f64; 2], metres_per_pixel: f64) -> String {
    // To the micrometre: what a georeference needs, without the float's last digits.
    let um = |x: f64| (x * 1e6).round() / 1e6;
    let g = mcl::hmi::Georef {
        origin_north: um(origin[0]),
        origin_east: um(origin[1]),
        metres_per_pixel,
        rotation_deg: 0.0,
    };
    format!(
        "# Georeference of {what}: the centre of pixel (0, 0) (x right, y down) is at\n\
         # origin_north, origin_east (m, mission frame); north is up (rotation_deg = 0).\n{}",
        toml::to_string(&g).unwrap_or_default()
    )
}

/// Reads and checks a georeference file (the keys of `missions/hmi/mosaic_georef.toml`).
pub(crate) fn read_georef(path: &Path) -> Result<mcl::hmi::Georef, Fail> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot read {}: {e}", path.display()),
        )
    })?;
    let g = mcl::hmi::Georef::from_toml(&text, &path.display().to_string())?;
    Ok(g)
}

/// Encodes a PNG.
pub(crate) fn png(image: &image::GrayImage) -> Result<Vec<u8>, Fail> {
    runner::survey_loop::png(image)
        .map_err(|e| Fail(Exit::BadInput, format!("cannot encode the image: {e}")))
}

/// `rauvi-cli seabed`.
pub fn seabed(a: SeabedArgs) -> Result<Exit, Fail> {
    let file = crate::run::scenario_file(a.scenario.as_deref(), a.seed)?;
    let scenario = file.scenario;
    let (north, east) = match a.area.as_slice() {
        [] => scenario.area(8.0),
        [n0, e0, n1, e1]
            if n1 > n0 && e1 > e0 && [n0, e0, n1, e1].iter().all(|x| x.is_finite()) =>
        {
            ([*n0, *n1], [*e0, *e1])
        }
        _ => {
            return Err(Fail(
                Exit::BadInput,
                "--area needs NORTH_MIN,EAST_MIN,NORTH_MAX,EAST_MAX with the maxima above the minima".into(),
            ));
        }
    };
    let m = a.metres_per_pixel.unwrap_or(sim::seabed::TEXEL);
    if !(m.is_finite() && m > 0.0) {
        return Err(Fail(
            Exit::BadInput,
            "--metres-per-pixel must be a positive size".into(),
        ));
    }
    let pixels = (north[1] - north[0]) * (east[1] - east[0]) / (m * m);
    if pixels > MAX_PIXELS {
        return Err(Fail(
            Exit::BadInput,
            format!(
                "the area is {:.0} × {:.0} m: {:.0} Mpx at {m} m per pixel, more than {:.0} Mpx; \
                 give a smaller --area or a larger --metres-per-pixel",
                north[1] - north[0],
                east[1] - east[0],
                pixels / 1e6,
                MAX_PIXELS / 1e6
            ),
        ));
    }
    let (object, obstacles) = scenario.footprints();
    let mut bed = sim::seabed::Seabed::new(scenario.seed);
    let ortho = bed.ortho(north, east, m, object.as_ref(), &obstacles);
    let bytes = png(&ortho.image)?;
    std::fs::create_dir_all(&a.output).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot create {}: {e}", a.output.display()),
        )
    })?;
    write_whole(&a.output.join("seabed.png"), &bytes)?;
    write_whole(
        &a.output.join("georef.toml"),
        georef_toml("the seabed's ground-truth ortho-image", ortho.origin, m).as_bytes(),
    )?;
    say!(
        "seabed: {} × {} px at {m} m per pixel, north {}..{} m, east {}..{} m → {}",
        ortho.image.width(),
        ortho.image.height(),
        north[0],
        north[1],
        east[0],
        east[1],
        a.output.display()
    );
    Ok(Exit::Ok)
}

/// Arguments of `mosaic`.
#[derive(clap::Args)]
pub struct MosaicArgs {
    /// The survey's MCAP log (a run of missions/survey.mcl).
    pub log: PathBuf,
    /// Output directory (created): mosaic.png, georef.toml, report.json.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// Pixel size (m); the images' median ground resolution if absent.
    #[arg(long, value_name = "M")]
    pub metres_per_pixel: Option<f64>,
    /// Place the images by the navigation alone (no registration): the baseline.
    #[arg(long)]
    pub navigation_only: bool,
    /// A `rauvi-cli seabed` directory of the same world: the report gives the mosaic's
    /// PSNR against its seabed.png.
    #[arg(long, value_name = "DIR")]
    pub truth: Option<PathBuf>,
}

/// `rauvi-cli mosaic`.
pub fn mosaic(a: MosaicArgs) -> Result<Exit, Fail> {
    let bad = |e: mosaic::Error| Fail(Exit::BadInput, e.to_string());
    let survey = mosaic::read_log(&a.log).map_err(bad)?;
    if let Some(m) = a.metres_per_pixel
        && !(m.is_finite() && m > 0.0)
    {
        return Err(Fail(
            Exit::BadInput,
            "--metres-per-pixel must be a positive size".into(),
        ));
    }
    let truth = match &a.truth {
        None => None,
        Some(dir) => {
            let img = image::open(dir.join("seabed.png"))
                .map_err(|e| {
                    Fail(
                        Exit::BadInput,
                        format!(
                            "--truth: cannot read {}: {e}",
                            dir.join("seabed.png").display()
                        ),
                    )
                })?
                .to_luma8();
            let g = read_georef(&dir.join("georef.toml"))?;
            if g.rotation_deg != 0.0 {
                return Err(Fail(
                    Exit::BadInput,
                    "--truth: only a north-up seabed (rotation_deg = 0) is compared".into(),
                ));
            }
            Some((img, g))
        }
    };
    let options = mosaic::Options {
        metres_per_pixel: a.metres_per_pixel,
        navigation_only: a.navigation_only,
        ..mosaic::Options::default()
    };
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(0);
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg:10} [{bar:40}] {pos}/{len}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut progress = |stage: mosaic::Stage, done: usize, total: usize| {
        if let Some(b) = &bar {
            b.set_message(match stage {
                mosaic::Stage::Features => "features",
                mosaic::Stage::Pairs => "pairs",
                mosaic::Stage::Blend => "blending",
            });
            b.set_length(total as u64);
            b.set_position(done as u64);
        }
    };
    let m = mosaic::build(&survey, &options, &mut progress)
        .map_err(|e| Fail(Exit::Failed, e.to_string()))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut report = serde_json::to_value(&m.report).unwrap_or_default();
    if let Some((img, g)) = &truth {
        let p = mosaic::quality::psnr(&m, img, [g.origin_north, g.origin_east], g.metres_per_pixel);
        report["psnr_db"] = serde_json::json!(p);
    }
    report["georef"] = serde_json::json!({
        "origin_north": m.origin[0], "origin_east": m.origin[1], "metres_per_pixel": m.metres_per_pixel, "rotation_deg": 0.0,
    });
    report["size_px"] = serde_json::json!([m.image.width(), m.image.height()]);
    let bytes = png(&m.image)?;
    std::fs::create_dir_all(&a.output).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot create {}: {e}", a.output.display()),
        )
    })?;
    write_whole(&a.output.join("mosaic.png"), &bytes)?;
    write_whole(
        &a.output.join("georef.toml"),
        georef_toml("the survey's mosaic", m.origin, m.metres_per_pixel).as_bytes(),
    )?;
    write_whole(
        &a.output.join("report.json"),
        serde_json::to_string_pretty(&report)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let r = &m.report;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    say!(
        "mosaic: {} × {} px at {} m per pixel from {} key images of {} ({} skipped); {} of {} pairs accepted, {:.0} inliers each on average, residual {:.2} px",
        m.image.width(),
        m.image.height(),
        m.metres_per_pixel,
        r.key_images.len(),
        r.images,
        r.skipped.len(),
        r.pairs_accepted,
        r.pairs_tried,
        r.mean_inliers,
        r.residual_rms_px
    );
    if let Some(c) = r.coverage {
        say!("coverage of the survey area: {:.1} %", c * 100.0);
    }
    if let Some(q) = &r.quality {
        say!(
            "against the truth: registration {:.2} px (navigation alone {:.2} px), absolute {:.2} px (navigation alone {:.2} px)",
            q.registration_rms_px,
            q.navigation_rms_px,
            q.absolute_rms_px,
            q.navigation_absolute_rms_px
        );
    }
    if let Some(p) = report["psnr_db"].as_f64() {
        say!("PSNR against the seabed: {p:.1} dB");
    }
    say!(
        "time: features {:.2} s, pairs {:.2} s ({:.0} pairs/s), alignment {:.2} s, blending {:.2} s → {}",
        r.seconds[0],
        r.seconds[1],
        r.pairs_per_second,
        r.seconds[2],
        r.seconds[3],
        a.output.display()
    );
    Ok(Exit::Ok)
}

/// The views of a mosaic's report.json.
fn read_views(path: &Path) -> Result<Vec<mosaic::View>, Fail> {
    let bad = |why: String| Fail(Exit::BadInput, format!("{}: {why}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let views = v.get("views").ok_or_else(|| {
        bad("no `views` (a mosaic from before they were written? build it again, or give --height 0)".into())
    })?;
    serde_json::from_value(views.clone()).map_err(|e| bad(format!("bad `views`: {e}")))
}

/// Arguments of `target`.
#[derive(clap::Args)]
pub struct TargetArgs {
    /// A `rauvi-cli mosaic` directory (mosaic.png, georef.toml, report.json).
    pub mosaic: PathBuf,
    /// The target's expected size: LENGTH,WIDTH (m).
    #[arg(long, value_delimiter = ',', value_name = "LENGTH,WIDTH")]
    pub size: Vec<f64>,
    /// Height of the target's top above the seabed (m): the mosaic draws it where the
    /// cameras projected it onto the seabed, further out from their nadirs; the centroid is
    /// put back under it through the views in report.json. 0: no correction. The default is
    /// the vehicle's `target_height`.
    #[arg(long, default_value_t = runner::survey_loop::target_height(), value_name = "M")]
    pub height: f64,
    /// The intervention XML (Fig. 4) to write; standard output if absent.
    #[arg(short = 'o', long = "output", value_name = "FILE.xml")]
    pub output: Option<PathBuf>,
}

/// `rauvi-cli target`: the operator's pick, done by a simple detector (the brightest box of
/// about the expected size) until the HMI does it.
pub fn target(a: TargetArgs) -> Result<Exit, Fail> {
    let [length, width] = a.size[..] else {
        return Err(Fail(
            Exit::BadInput,
            "--size needs LENGTH,WIDTH in metres".into(),
        ));
    };
    if !(length > 0.0 && width > 0.0 && length.is_finite() && width.is_finite()) {
        return Err(Fail(
            Exit::BadInput,
            "--size needs two positive sizes in metres".into(),
        ));
    }
    if !(a.height.is_finite() && (0.0..=1.0).contains(&a.height)) {
        return Err(Fail(
            Exit::BadInput,
            format!(
                "--height {} is not a height in metres within 0..1",
                a.height
            ),
        ));
    }
    let path = a.mosaic.join("mosaic.png");
    let image = image::open(&path)
        .map_err(|e| {
            Fail(
                Exit::BadInput,
                format!("cannot read {}: {e}", path.display()),
            )
        })?
        .to_luma8();
    let g = read_georef(&a.mosaic.join("georef.toml"))?;
    // The views are needed only once a target is found: a mosaic without them (from before
    // they were written) still says whether the target is on it.
    let views = (a.height > 0.0).then(|| read_views(&a.mosaic.join("report.json")));
    let usable = views.as_ref().and_then(|v| v.as_ref().ok());
    let picked = runner::survey_loop::pick_target(
        &image,
        &g,
        usable.map(Vec::as_slice),
        [length, width],
        a.height,
    )
    .map_err(|why| Fail(Exit::Failed, format!("{why} on {}", path.display())))?;
    if let Some(Err(e)) = views {
        return Err(e);
    }
    for n in &picked.notes {
        eprintln!("{n}");
    }
    let xml = mcl::hmi::write_intervention(&picked.intervention);
    match &a.output {
        Some(out) => write_whole(out, xml.as_bytes())?,
        None => say!("{xml}"),
    }
    Ok(Exit::Ok)
}
