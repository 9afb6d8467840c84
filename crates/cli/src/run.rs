//! `rauvi-cli run`: the mission against the built-in simulator, in lockstep simulated time.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use runner::{Observer, Record, RunConfig, RunOutcome, Sample, ScenarioFile};
use sim::{Scenario, VehicleDescription};

use crate::{Fail, MissionArgs, compile};

/// Options of `run`.
#[derive(clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub m: MissionArgs,
    /// The scenario (TOML: world, sensors, faults); the built-in nominal scenario if absent.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// The vehicle description (TOML); the built-in Girona 500 with the ARM 5E if absent.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Seed of the sensors' noise (overrides the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Simulated-time limit (s): a mission still running then ends the run with exit code 4.
    #[arg(long, default_value_t = 3600.0, value_name = "SECONDS")]
    pub limit: f64,
    /// The MCAP log (opens in Foxglove); MISSION's name with `.mcap` in the current
    /// directory if absent.
    #[arg(long, value_name = "FILE.mcap", conflicts_with = "no_log")]
    pub log: Option<PathBuf>,
    /// Write no log.
    #[arg(long)]
    pub no_log: bool,
    /// Run the periodic tasks on wall-clock deadlines (a thread each, SCHED_FIFO and locked
    /// memory when granted) instead of lockstep simulated time; the report gives each
    /// task's lateness. The mission then takes its real duration.
    #[arg(long)]
    pub realtime: bool,
    /// Only the end report's first line.
    #[arg(long, short = 'q', conflicts_with = "json")]
    pub quiet: bool,
    /// The end report as JSON on standard output (and nothing else there).
    #[arg(long)]
    pub json: bool,
}

/// The progress bar and the mission's lines.
struct Console {
    bar: ProgressBar,
    lines: bool,
    next_draw: u64,
}

impl Observer for Console {
    fn sample(&mut self, s: &Sample) {
        if s.t >= self.next_draw {
            self.bar.set_position(s.t / 1_000_000_000);
            let depth = s.truth.position[2];
            self.bar.set_message(format!(
                "depth {depth:5.2} m  {}",
                s.active
                    .iter()
                    .filter(|a| !is_plumbing(a))
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            self.next_draw = s.t + 500_000_000;
        }
    }

    fn record(&mut self, r: &Record) {
        if !self.lines {
            return;
        }
        if let Some(line) = r.line() {
            self.bar
                .println(format!("{:8.2} s  {line}", r.t as f64 * 1e-9));
        }
    }
}

/// The executive's own bookkeeping primitives, left out of the progress line.
fn is_plumbing(call: &str) -> bool {
    ["True(", "False(", "Timeout(", "HeartBeat("]
        .iter()
        .any(|p| call.starts_with(p))
}

fn read(path: &Path, what: &str) -> Result<String, Fail> {
    std::fs::read_to_string(path)
        .map_err(|e| Fail(2, format!("cannot read {what} {}: {e}", path.display())))
}

/// The parameters file next to the mission (`object_recovery.mcl` →
/// `object_recovery.params.toml`), used when none is given.
fn default_params(mission: &Path) -> Option<PathBuf> {
    let p = mission.with_extension("params.toml");
    p.is_file().then_some(p)
}

/// Runs `rauvi-cli run`. Exit codes: 0 ok, 1 the mission failed, 3 aborted, 4 still
/// running at the limit, 5 ended ok through its safety measures (a catch block ran), 130
/// interrupted, 2 bad input.
pub fn run(mut a: RunArgs) -> Result<u8, Fail> {
    if !(a.limit > 0.0 && a.limit.is_finite()) {
        return Err(Fail(
            2,
            format!("--limit {}: must be a positive number of seconds", a.limit),
        ));
    }
    if a.m.params_file.is_none()
        && let Some(p) = default_params(&a.m.mission)
    {
        if !a.quiet && !a.json {
            eprintln!("parameters from {}", p.display());
        }
        a.m.params_file = Some(p);
    }
    let file = match &a.scenario {
        Some(p) => ScenarioFile::parse(&read(p, "scenario")?, &p.display().to_string())
            .map_err(|e| Fail(2, e.to_string()))?,
        None => ScenarioFile {
            scenario: Scenario::default_scenario()?,
            params: Default::default(),
        },
    };
    let mut scenario = file.scenario;
    // The scenario's parameters, under the command line's.
    let given: Vec<String> = std::mem::take(&mut a.m.params);
    a.m.params = file
        .params
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .chain(given)
        .collect();
    let (_, compiled) = compile(&a.m)?;
    let unbound = compiled.unbound();
    if !unbound.is_empty() {
        return Err(Fail(
            2,
            format!(
                "{} cannot run: unbound parameters {} (bind them with --param NAME=VALUE or --params FILE)",
                a.m.mission.display(),
                unbound.join(", ")
            ),
        ));
    }
    if !compiled.net.certificate.is_proved() {
        return Err(Fail(
            1,
            format!(
                "{} is not proved correct by construction; run `rauvi-cli verify` to see why",
                a.m.mission.display()
            ),
        ));
    }
    let catalog = crate::load_catalog(&a.m.catalogs)?;
    if let Some(seed) = a.seed {
        scenario.seed = seed;
    }
    let vehicle = match &a.vehicle {
        Some(p) => VehicleDescription::from_toml(&read(p, "vehicle description")?)
            .map_err(|e| Fail(2, format!("vehicle description {}: {e}", p.display())))?,
        None => VehicleDescription::girona500_arm5e(),
    };
    let log_path = (!a.no_log).then(|| {
        a.log.clone().unwrap_or_else(|| {
            let stem = a.m.mission.file_stem().unwrap_or_default();
            PathBuf::from(stem).with_extension("mcap")
        })
    });
    let log = match &log_path {
        Some(p) => Some(
            runner::log::McapLog::create(
                p,
                vehicle.vehicle.hull_half_extents,
                scenario.object.as_ref().map(|o| o.size),
                scenario.recovery,
                scenario.seabed_depth,
            )
            .map_err(|e| Fail(2, e.to_string()))?,
        ),
        None => None,
    };
    let mut config = RunConfig::new(scenario, vehicle);
    config.limit = a.limit;
    if a.realtime {
        config.timing = runner::Timing::RealTime;
    }
    // Ctrl-C stops the run at the next executive round: the report and the log still end
    // properly. A second Ctrl-C is the default action (the log is readable up to its last
    // flush).
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::Relaxed) {
                std::process::exit(130);
            }
        });
    }
    config.stop = Some(stop);

    let show = !a.quiet && !a.json;
    let bar = if show && std::io::stderr().is_terminal() {
        let bar = ProgressBar::with_draw_target(
            Some(a.limit as u64),
            ProgressDrawTarget::stderr_with_hz(10),
        );
        bar.set_style(
            ProgressStyle::with_template(if a.realtime {
                "{spinner} {pos:>5} s  {wide_msg}"
            } else {
                "{spinner} {pos:>5} s simulated  {wide_msg}"
            })
            .map_err(|e| Fail(2, e.to_string()))?,
        );
        bar.enable_steady_tick(Duration::from_millis(100));
        bar
    } else {
        ProgressBar::hidden()
    };
    let mut console = Console {
        bar,
        lines: show,
        next_draw: 0,
    };
    let domain = blackboard::Domain::isolated("run");
    let (report, stats) = match log {
        Some(log) => {
            let mut both = (console, log);
            let report = runner::run(&compiled.net, &catalog, &domain, &config, &mut both)
                .map_err(|e| Fail(2, e.to_string()))?;
            let (console, log) = both;
            console.bar.finish_and_clear();
            let stats = log.finish(&report).map_err(|e| Fail(2, e.to_string()))?;
            (report, Some(stats))
        }
        None => {
            let report = runner::run(&compiled.net, &catalog, &domain, &config, &mut console)
                .map_err(|e| Fail(2, e.to_string()))?;
            console.bar.finish_and_clear();
            (report, None)
        }
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| Fail(2, e.to_string()))?
        );
    } else if a.quiet {
        println!("{}", report.text().lines().next().unwrap_or_default());
    } else {
        println!("{}", report.text());
    }
    if let (Some(p), Some(s)) = (&log_path, stats)
        && !a.json
    {
        let size = std::fs::metadata(p).map_or(0, |m| m.len());
        eprintln!(
            "log {}: {} messages on {} channels, {:.1} kB (open it in Foxglove; `rauvi-cli inspect {}`)",
            p.display(),
            s.message_count,
            s.channel_count,
            size as f64 / 1e3,
            p.display()
        );
    }
    Ok(match report.outcome {
        RunOutcome::Ok if report.safety_measures.is_some() => 5,
        RunOutcome::Ok => 0,
        RunOutcome::Fail => 1,
        RunOutcome::Aborted => 3,
        RunOutcome::TimeLimit => 4,
        RunOutcome::Interrupted => 130,
    })
}
