//! `rauvi-cli campaign`: the mission over many drawn worlds, in parallel; the success rate,
//! outcomes by reason, the worst worlds and what reproduces each.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use runner::campaign::{CampaignConfig, CampaignReport, Ranges, Success, Summary, world_files};

use crate::run::{default_params, out, runnable, vehicle_file};
use crate::{Exit, Fail, MissionArgs};

/// Options of `campaign`.
#[derive(clap::Args)]
pub struct CampaignArgs {
    #[command(flatten)]
    pub m: MissionArgs,
    /// The base world (TOML scenario); the built-in nominal scenario if absent. Its object
    /// is where the mission expects it; worlds move it.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// The vehicle description (TOML); the built-in Girona 500 with the ARM 5E if absent.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// How many worlds.
    #[arg(long, default_value_t = 20)]
    pub worlds: usize,
    /// The campaign's seed: world K of seed S is always the same world.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Changes what varies: NAME=MIN:MAX, NAME=MAX or NAME=off, for current (m/s), offset
    /// (m), depth (m), noise (factor on every sensor σ); yaw=on|off; faults=P (probability
    /// of one fault per world). Repeatable.
    #[arg(long, value_name = "NAME=RANGE")]
    pub vary: Vec<String>,
    /// Runs at once (the number of cores if absent).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Simulated-time limit of each run (s).
    #[arg(long, default_value_t = 3600.0, value_name = "SECONDS")]
    pub limit: f64,
    /// The directory for campaign.json and, for each world that did not succeed, its
    /// scenario and MCAP log; MISSION's name with `.campaign` if absent.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No logs of the failed worlds (their scenarios are still written).
    #[arg(long)]
    pub no_logs: bool,
    /// How many of the worst worlds to list.
    #[arg(long, default_value_t = 5)]
    pub worst: usize,
    /// What counts as a success: `held` (the object held at the end), `surfaced` (back at
    /// the surface), or `auto`: `held` for a mission that calls `Grasp`, `surfaced`
    /// otherwise. Always with the mission ended ok, not through its safety measures.
    #[arg(long, value_enum, default_value_t = SuccessArg::Auto)]
    pub success: SuccessArg,
    /// Exit with 1 when the success rate is below this (0..1).
    #[arg(long, default_value_t = 0.0, value_name = "RATE")]
    pub min_success: f64,
    /// The summary and every world as JSON on standard output (and nothing else there).
    #[arg(long)]
    pub json: bool,
    /// The whole survey loop in each world: MISSION is the survey (its images logged), then
    /// the mosaic from its log, the target found on the mosaic, this intervention template
    /// instantiated from that pick and run in the same world. The object is drawn 0–1.5 m
    /// from the base position unless `--vary offset=` says otherwise (the survey's area
    /// must contain it); a world succeeds when the intervention does.
    #[arg(long, value_name = "TEMPLATE.mcl")]
    pub intervention: Option<PathBuf>,
    /// With --intervention: the template's parameters file (TEMPLATE's
    /// `.params.toml` next to it if absent).
    #[arg(long, value_name = "FILE", requires = "intervention")]
    pub intervention_params: Option<PathBuf>,
    /// With --intervention: the target's LENGTH,WIDTH (m) the operator looks for on the
    /// mosaic; the base scenario's object if absent.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "LENGTH,WIDTH",
        requires = "intervention"
    )]
    pub target_size: Vec<f64>,
}

/// `--success`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SuccessArg {
    /// By the mission's primitives.
    Auto,
    /// The object held.
    Held,
    /// Back at the surface.
    Surfaced,
}

/// A shell word for `s` (quoted when it needs to be).
fn shell(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c))
    {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The object's largest distance from its base position in a survey-loop campaign (m):
/// the default survey area reaches 3 m east and west of it, 4 m north and south.
const LOOP_OFFSET: f64 = 1.5;

/// The survey loop of `--intervention`: the template read, its parameters bound, the
/// target's size.
fn survey_loop<'a>(
    a: &CampaignArgs,
    template: &Path,
    survey: &'a petri::CertifiedNet,
    catalog: &'a mcl::Catalog,
    config: &'a CampaignConfig,
    dir: &Path,
) -> Result<runner::survey_loop::SurveyLoop<'a>, Fail> {
    let source = std::fs::read_to_string(template).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot read {}: {e}", template.display()),
        )
    })?;
    let params = a
        .intervention_params
        .clone()
        .or_else(|| default_params(template));
    let values = crate::bindings(params.as_deref(), &[])?;
    let size = match a.target_size[..] {
        [] => {
            let Some(o) = &config.base.object else {
                return Err(Fail(
                    Exit::BadInput,
                    "--intervention: the base scenario has no object; give --target-size LENGTH,WIDTH".into(),
                ));
            };
            [o.size[0].max(o.size[1]), o.size[0].min(o.size[1])]
        }
        [l, w] if l > 0.0 && w > 0.0 && l.is_finite() && w.is_finite() => [l, w],
        _ => {
            return Err(Fail(
                Exit::BadInput,
                "--target-size needs LENGTH,WIDTH: two positive sizes in metres".into(),
            ));
        }
    };
    Ok(runner::survey_loop::SurveyLoop {
        survey,
        template: source,
        template_name: template.display().to_string(),
        values,
        params,
        catalog,
        config,
        size,
        height: runner::survey_loop::target_height(),
        dir: dir.to_owned(),
    })
}

/// Runs `rauvi-cli campaign`. Exit codes: 0 done (and the success rate at least
/// --min-success), 1 below it, 2 bad input.
pub fn campaign(mut a: CampaignArgs) -> Result<Exit, Fail> {
    crate::run::seconds("--limit", a.limit)?;
    if a.worlds == 0 {
        return Err(Fail(
            Exit::BadInput,
            "--worlds 0: a campaign needs at least one world".into(),
        ));
    }
    if !(0.0..=1.0).contains(&a.min_success) {
        return Err(Fail(
            Exit::BadInput,
            format!("--min-success {}: a rate in [0, 1]", a.min_success),
        ));
    }
    if a.jobs == Some(0) {
        return Err(Fail(
            Exit::BadInput,
            "--jobs 0: at least one run at a time".into(),
        ));
    }
    let mut ranges = Ranges::default();
    if a.intervention.is_some() {
        ranges.offset = Some(runner::campaign::Interval {
            min: 0.0,
            max: LOOP_OFFSET,
        });
    }
    for v in &a.vary {
        ranges
            .vary(v)
            .map_err(|e| Fail(Exit::BadInput, format!("--vary {e}")))?;
    }
    if a.m.params_file.is_none() {
        a.m.params_file = default_params(&a.m.mission);
    }
    let (file, compiled) = runnable(&mut a.m, a.scenario.as_deref(), None)?;
    let catalog = crate::load_catalog(&a.m.catalogs)?;
    let vehicle = vehicle_file(a.vehicle.as_deref())?;
    let dir = a.out.clone().unwrap_or_else(|| {
        let stem = a.m.mission.file_stem().unwrap_or_default();
        PathBuf::from(stem).with_extension("campaign")
    });
    std::fs::create_dir_all(&dir).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot create {}: {e}", dir.display()),
        )
    })?;
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let config = CampaignConfig {
        base: file.scenario,
        vehicle,
        ranges,
        seed: a.seed,
        worlds: a.worlds,
        jobs,
        limit: a.limit,
        out: Some(dir.clone()),
        logs: !a.no_logs,
        success: match a.success {
            SuccessArg::Auto => Success::Auto,
            SuccessArg::Held => Success::Held,
            SuccessArg::Surfaced => Success::Surfaced,
        },
    };
    let bar = if !a.json && std::io::stderr().is_terminal() {
        let bar =
            ProgressBar::with_draw_target(Some(a.worlds as u64), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} {pos}/{len} worlds  {elapsed_precise} (eta {eta})  {wide_msg}",
        ) {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let done = |r: &runner::campaign::WorldResult| {
        bar.inc(1);
        if !r.success {
            bar.set_message(format!(
                "world {} {}: {}",
                r.world.index, r.outcome, r.reason
            ));
        }
    };
    let mut loop_size = [0.0; 2];
    let mut intervention_params = None;
    let report = match &a.intervention {
        None => runner::campaign::run_campaign(&compiled.net, &catalog, &config, &done),
        Some(template) => {
            let l = survey_loop(&a, template, &compiled.net, &catalog, &config, &dir)?;
            loop_size = l.size;
            intervention_params = l.params.clone();
            runner::campaign::run_worlds(&config, Success::Held, &|w| l.world(w), &done)
        }
    }
    .map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
    bar.finish_and_clear();
    let summary = report.summary(a.worst);
    // The worst worlds' scenarios too (the runner wrote those of the failures), so that
    // each has its command.
    for &k in &summary.worst {
        if !world_files(&dir, k).0.exists() {
            runner::campaign::write_world(&dir, &report.results[k].world)
                .map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
        }
    }
    let repro = |k: usize| -> String {
        let (scenario, _) = world_files(&dir, k);
        let mut cmd = format!(
            "rauvi-cli run {}",
            shell(&a.m.mission.display().to_string())
        );
        if let Some(p) = &a.m.params_file {
            cmd += &format!(" --params {}", shell(&p.display().to_string()));
        }
        for p in &a.m.params {
            cmd += &format!(" --param {}", shell(p));
        }
        // What every run of the world takes: the catalogs, the vehicle, the world.
        let mut world = String::new();
        for c in &a.m.catalogs {
            world += &format!(" --catalog {}", shell(&c.display().to_string()));
        }
        if let Some(v) = &a.vehicle {
            world += &format!(" --vehicle {}", shell(&v.display().to_string()));
        }
        world += &format!(" --scenario {}", shell(&scenario.display().to_string()));
        cmd += &world;
        let Some(template) = &a.intervention else {
            return cmd;
        };
        // The loop's stages, one command each, into the world's directory.
        let w = runner::survey_loop::world_dir(&dir, k);
        let at = |f: &str| shell(&w.join(f).display().to_string());
        cmd += &format!(" --log {}", at("survey.mcap"));
        cmd += &format!(
            " && rauvi-cli mosaic {} -o {}",
            at("survey.mcap"),
            at("mosaic")
        );
        let [l, wd] = loop_size;
        cmd += &format!(
            " && rauvi-cli target {} --size {l},{wd} -o {}",
            at("mosaic"),
            at("target.xml")
        );
        cmd += &format!(
            " && rauvi-cli instantiate --hmi {} --template {} --georef {}",
            at("target.xml"),
            shell(&template.display().to_string()),
            shell(&w.join("mosaic").join("georef.toml").display().to_string())
        );
        if let Some(p) = &intervention_params {
            cmd += &format!(" --params {}", shell(&p.display().to_string()));
        }
        cmd += &format!(" -o {}", at("mission.mcl"));
        cmd += &format!(" && rauvi-cli run {}{world}", at("mission.mcl"));
        cmd
    };
    let json = serde_json::json!({
        "summary": summary,
        "reproduce": report
            .results
            .iter()
            .filter(|r| !r.success || summary.worst.contains(&r.world.index))
            .map(|r| (r.world.index.to_string(), serde_json::Value::from(repro(r.world.index))))
            .collect::<serde_json::Map<_, _>>(),
        "campaign": report,
    });
    let json_path = dir.join("campaign.json");
    std::fs::write(
        &json_path,
        serde_json::to_string_pretty(&json).map_err(|e| Fail(Exit::BadInput, e.to_string()))?
            + "\n",
    )
    .map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot write {}: {e}", json_path.display()),
        )
    })?;
    let text = if a.json {
        serde_json::to_string_pretty(&json).map_err(|e| Fail(Exit::BadInput, e.to_string()))? + "\n"
    } else {
        table(&report, &summary, &dir, &repro)
    };
    let _ = out(&text);
    Ok(if summary.success_rate < a.min_success {
        Exit::Failed
    } else {
        Exit::Ok
    })
}

/// The campaign's table for a person.
fn table(
    report: &CampaignReport,
    s: &Summary,
    dir: &Path,
    repro: &dyn Fn(usize) -> String,
) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} worlds (seed {}), {} at a time: {:.1} min wall, {:.1} worlds/min",
        s.worlds,
        report.seed,
        report.jobs,
        report.wall / 60.0,
        s.worlds_per_minute
    );
    let _ = writeln!(
        t,
        "success {}/{} ({:.1} %); of the {} that did not succeed, {} ended surfaced",
        s.successes,
        s.worlds,
        s.success_rate * 100.0,
        s.worlds - s.successes,
        s.failures_surfaced
    );
    let _ = writeln!(
        t,
        "(a success: the mission ended ok, not through its safety measures, {})",
        match report.success {
            Success::Held | Success::Auto => "with the object held",
            Success::Surfaced => "back at the surface",
        }
    );
    let _ = writeln!(t, "\noutcomes:");
    for (what, n) in &s.outcomes {
        let _ = writeln!(t, "  {n:>5}  {what}");
    }
    let _ = writeln!(
        t,
        "\n{:<28} {:>8} {:>8} {:>8} {:>8}",
        "", "p50", "p90", "max", "mean"
    );
    for (name, v) in [
        ("duration (s simulated)", &s.duration),
        ("energy (Wh)", &s.energy_wh),
        ("from the recovery point (m)", &s.from_recovery),
    ] {
        let _ = writeln!(
            t,
            "{name:<28} {:>8.1} {:>8.1} {:>8.1} {:>8.1}",
            v.p50, v.p90, v.max, v.mean
        );
    }
    for (name, v) in &s.figures {
        let _ = writeln!(
            t,
            "{name:<28} {:>8.3} {:>8.3} {:>8.3} {:>8.3}",
            v.p50, v.p90, v.max, v.mean
        );
    }
    if !s.worst.is_empty() {
        let _ = writeln!(t, "\nworst worlds:");
        for &k in &s.worst {
            let r = &report.results[k];
            let how = if r.success {
                format!("ok in {:.0} s", r.duration)
            } else {
                format!(
                    "{} ({}) after {:.0} s, ended at {:.1} m depth",
                    r.outcome, r.reason, r.duration, r.final_depth
                )
            };
            let _ = writeln!(t, "  world {k}: {how}\n    {}", r.world.summary());
            let _ = writeln!(t, "    {}", repro(k));
        }
    }
    let _ = writeln!(t, "\n{}", dir.join("campaign.json").display());
    t
}
