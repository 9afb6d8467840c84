//! `rauvi-cli run`: the mission against the built-in simulator, in lockstep simulated time.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use runner::{Observer, Record, RunConfig, RunOutcome, Sample, ScenarioFile};
use sim::{Scenario, VehicleDescription};

use crate::{Exit, Fail, MissionArgs, compile};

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
    /// The MCAP log (opens in Foxglove), written over if it exists; if absent, MISSION's
    /// name with `.mcap` in the current directory, or `-1.mcap`, `-2.mcap`, ... when that
    /// exists (an earlier run's log is never replaced).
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
            // On standard output, the progress bar (standard error) set aside meanwhile; a
            // closed standard output (`| head`) ends the lines, not the run.
            let text = format!("{:8.2} s  {line}\n", r.t as f64 * 1e-9);
            if self.bar.suspend(|| out(&text)).is_err() {
                self.lines = false;
            }
        }
    }
}

/// The executive's own bookkeeping primitives, left out of the progress line.
fn is_plumbing(call: &str) -> bool {
    ["True(", "False(", "Timeout(", "HeartBeat("]
        .iter()
        .any(|p| call.starts_with(p))
}

/// A positive, finite number of seconds given to `flag`.
pub(crate) fn seconds(flag: &str, s: f64) -> Result<Duration, Fail> {
    if s > 0.0 && s <= MAX_SECONDS {
        Ok(Duration::from_secs_f64(s))
    } else if s > MAX_SECONDS && s.is_finite() {
        Err(Fail(
            Exit::BadInput,
            format!(
                "{flag} {s}: at most {MAX_SECONDS:e} seconds (simulated time is counted in nanoseconds)"
            ),
        ))
    } else {
        Err(Fail(
            Exit::BadInput,
            format!("{flag} {s}: must be a positive number of seconds"),
        ))
    }
}

/// The longest duration a flag takes (s): about 31 years, well inside the nanosecond clock's
/// 584 years.
pub(crate) const MAX_SECONDS: f64 = 1e9;

/// Writes to standard output; an error (a closed pipe) is the caller's to ignore.
pub(crate) fn out(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    o.write_all(text.as_bytes())?;
    o.flush()
}

fn read(path: &Path, what: &str) -> Result<String, Fail> {
    std::fs::read_to_string(path).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot read {what} {}: {e}", path.display()),
        )
    })
}

/// The parameters file next to the mission (`object_recovery.mcl` →
/// `object_recovery.params.toml`), used when none is given.
pub(crate) fn default_params(mission: &Path) -> Option<PathBuf> {
    let p = mission.with_extension("params.toml");
    p.is_file().then_some(p)
}

/// Runs `rauvi-cli run`. Exit codes: 0 ok, 1 the mission failed, 3 aborted, 4 still
/// running at the limit, 5 ended ok through its safety measures (a catch block ran), 130
/// interrupted, 2 bad input.
pub fn run(a: RunArgs) -> Result<Exit, Fail> {
    run_as(a, Side::InProcess)
}

/// Where the architectures run.
enum Side {
    /// In this process, with the executive (lockstep or real time).
    InProcess,
    /// In another process on this domain (`rauvi-cli node architectures`); wait this long.
    Elsewhere(Box<blackboard::Domain>, Duration, Remote),
}

/// What an executive whose architectures may be on other hosts adds.
pub(crate) struct Remote {
    /// The gateway to the other hosts, if bridged.
    gateway: Option<gateway::Gateway>,
    /// The silence limit.
    silence: Option<Duration>,
}

/// The scenario file (or the built-in one), with the seed given.
pub(crate) fn scenario_file(path: Option<&Path>, seed: Option<u64>) -> Result<ScenarioFile, Fail> {
    let mut file = match path {
        Some(p) => ScenarioFile::parse(&read(p, "scenario")?, &p.display().to_string())
            .map_err(|e| Fail(Exit::BadInput, e.to_string()))?,
        None => ScenarioFile {
            scenario: Scenario::default_scenario()?,
            params: Default::default(),
        },
    };
    if let Some(seed) = seed {
        file.scenario.seed = seed;
    }
    Ok(file)
}

/// The scenario (or the built-in one) and the mission compiled with the scenario's
/// `[mission.params]` under the command line's parameters, refused unless every parameter
/// is bound and it is proved: what `run` and `campaign` start from.
pub(crate) fn runnable(
    m: &mut MissionArgs,
    scenario: Option<&Path>,
    seed: Option<u64>,
) -> Result<(ScenarioFile, mcl::Compiled), Fail> {
    let file = scenario_file(scenario, seed)?;
    let given: Vec<String> = std::mem::take(&mut m.params);
    m.params = file
        .params
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .chain(given)
        .collect();
    let (_, compiled) = compile(m)?;
    let unbound = compiled.unbound();
    if !unbound.is_empty() {
        return Err(Fail(
            Exit::BadInput,
            format!(
                "{} cannot run: unbound parameters {} (bind them with --param NAME=VALUE or --params FILE)",
                m.mission.display(),
                unbound.join(", ")
            ),
        ));
    }
    if !compiled.net.certificate().is_proved() {
        return Err(Fail(
            Exit::Failed,
            format!(
                "{} is not proved correct by construction; run `rauvi-cli verify` to see why",
                m.mission.display()
            ),
        ));
    }
    Ok((file, compiled))
}

/// The vehicle description file (or the built-in one).
pub(crate) fn vehicle_file(path: Option<&Path>) -> Result<VehicleDescription, Fail> {
    match path {
        Some(p) => VehicleDescription::from_toml(&read(p, "vehicle description")?).map_err(|e| {
            Fail(
                Exit::BadInput,
                format!("vehicle description {}: {e}", p.display()),
            )
        }),
        None => Ok(VehicleDescription::girona500_arm5e()),
    }
}

/// Ctrl-C (and SIGTERM) set the flag; a second one exits at once with 130.
fn stop_on_signal() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let _ = ctrlc::set_handler(move || {
        if s.swap(true, Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    stop
}

fn run_as(mut a: RunArgs, side: Side) -> Result<Exit, Fail> {
    seconds("--limit", a.limit)?;
    if a.m.params_file.is_none()
        && let Some(p) = default_params(&a.m.mission)
    {
        if !a.quiet && !a.json {
            eprintln!("parameters from {}", p.display());
        }
        a.m.params_file = Some(p);
    }
    let (file, compiled) = runnable(&mut a.m, a.scenario.as_deref(), a.seed)?;
    let scenario = file.scenario;
    let catalog = crate::load_catalog(&a.m.catalogs)?;
    let vehicle = vehicle_file(a.vehicle.as_deref())?;
    // An explicit --log is written over; the default name never replaces an earlier run's
    // log: `object_recovery.mcap`, then `object_recovery-1.mcap`, ...
    let log_path = (!a.no_log).then(|| {
        a.log.clone().unwrap_or_else(|| {
            let stem =
                a.m.mission
                    .file_stem()
                    .unwrap_or_default()
                    .to_string_lossy();
            let name = |k: u32| {
                PathBuf::from(if k == 0 {
                    format!("{stem}.mcap")
                } else {
                    format!("{stem}-{k}.mcap")
                })
            };
            (0..10_000)
                .map(name)
                .find(|p| !p.exists())
                .unwrap_or_else(|| name(0))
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
            .map_err(|e| Fail(Exit::BadInput, e.to_string()))?,
        ),
        None => None,
    };
    let mut config = RunConfig::new(scenario, vehicle);
    config.limit = a.limit;
    let realtime = a.realtime || matches!(side, Side::Elsewhere(..));
    if realtime {
        config.timing = runner::Timing::RealTime;
    }
    if let Side::Elsewhere(_, wait, remote) = &side {
        config.hello_timeout = *wait;
        config.silence = remote.silence;
    }
    // Ctrl-C stops the run at the next executive round: the report and the log still end
    // properly. A second Ctrl-C exits at once (the log is readable up to its last flush).
    config.stop = Some(stop_on_signal());

    let show = !a.quiet && !a.json;
    let bar = if show && std::io::stderr().is_terminal() {
        let bar = ProgressBar::with_draw_target(
            Some(a.limit as u64),
            ProgressDrawTarget::stderr_with_hz(10),
        );
        bar.set_style(
            ProgressStyle::with_template(if realtime {
                "{spinner} {pos:>5} s  {wide_msg}"
            } else {
                "{spinner} {pos:>5} s simulated  {wide_msg}"
            })
            .map_err(|e| Fail(Exit::BadInput, e.to_string()))?,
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
    let go = |observer: &mut dyn Observer| match &side {
        Side::InProcess => {
            let domain = blackboard::Domain::isolated("run");
            runner::run(&compiled.net, &catalog, &domain, &config, observer)
        }
        Side::Elsewhere(domain, _, _) => {
            // The mission's live view, for an HMI attached from this host or another.
            // Without it (its services refused) the mission runs all the same, and says so.
            let s = &config.scenario;
            let (mut view, mut notes) = match runner::view::ViewPublisher::open(
                domain,
                serde_json::json!({
                    "mission": a.m.mission.display().to_string(),
                    "limit": config.limit,
                    "start": s.start,
                    "recovery": s.recovery,
                    "object": s.object.as_ref().map(|o| serde_json::json!({"position": o.position, "yaw": o.yaw, "size": o.size})),
                }),
            ) {
                Ok(v) => (Some(v), Vec::new()),
                Err(e) => (
                    None,
                    vec![format!("the mission's view is not published: {e}")],
                ),
            };
            let mut report = runner::run_executive(
                &compiled.net,
                &catalog,
                domain,
                &config,
                &mut (observer, &mut view),
            )?;
            notes.extend(view.iter().flat_map(|v| v.errors().iter().cloned()));
            report.notes.extend(notes);
            Ok(report)
        }
    };
    // A bridged executive's report says what the link measured (the hosts' clocks).
    let noted = |mut report: runner::Report| {
        if let Side::Elsewhere(domain, _, Remote { gateway, .. }) = &side {
            // This node's gateway, or the one another node of the host runs.
            let stats = match gateway {
                Some(g) => Some(g.stats()),
                None => gateway::link(domain),
            };
            if let Some(stats) = stats {
                report.notes.extend(crate::hosts::notes(&stats));
            }
        }
        report
    };
    let (report, stats) = match log {
        Some(log) => {
            let mut both = (console, log);
            let report = go(&mut both).map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
            let report = noted(report);
            let (console, log) = both;
            console.bar.finish_and_clear();
            let stats = log
                .finish(&report)
                .map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
            (report, Some(stats))
        }
        None => {
            let report = go(&mut console).map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
            console.bar.finish_and_clear();
            (noted(report), None)
        }
    };
    let text = if a.json {
        serde_json::to_string_pretty(&report).map_err(|e| Fail(Exit::BadInput, e.to_string()))?
            + "\n"
    } else if a.quiet {
        format!("{}\n", report.text().lines().next().unwrap_or_default())
    } else {
        format!("\n{}", report.text())
    };
    // The exit code still says how the mission ended if nobody reads the report.
    let _ = out(&text);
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
        RunOutcome::Ok if report.safety_measures.is_some() => Exit::SafetyMeasures,
        RunOutcome::Ok => Exit::Ok,
        RunOutcome::Fail => Exit::Failed,
        RunOutcome::Aborted => Exit::Aborted,
        RunOutcome::TimeLimit => Exit::TimeLimit,
        RunOutcome::Interrupted => Exit::Interrupted,
    })
}

/// The world of a node: scenario, vehicle, seed, and the domain it shares.
#[derive(clap::Args)]
pub struct WorldArgs {
    /// The scenario (TOML); the built-in nominal scenario if absent.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// The vehicle description (TOML); the built-in Girona 500 with the ARM 5E if absent.
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Seed of the sensors' noise (overrides the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// The iceoryx2 domain (file prefix) the parts share; RAUVI_IOX2_PREFIX or `rauvi_` if
    /// absent.
    #[arg(long, value_name = "PREFIX")]
    domain: Option<String>,
    /// How long a vehicle or arm node waits for the simulator (s).
    #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
    wait: f64,
    #[command(flatten)]
    zenoh: crate::hosts::ZenohArgs,
}

/// `rauvi-cli node`: one part of a distributed run.
#[derive(clap::Subcommand)]
pub enum NodeCmd {
    /// The architectures' computer in one process: the simulator, the vehicle and the arm
    /// architectures on wall-clock deadlines, until Ctrl-C.
    #[command(
        after_help = crate::epilogue("Example (two terminals):\n  rauvi-cli node architectures --domain demo_\n  rauvi-cli node mcs missions/object_recovery.mcl --domain demo_", &crate::MAKES)
    )]
    Architectures(WorldArgs),
    /// The simulator alone: physics, sensors, faults; readings and commands over iceoryx2.
    #[command(
        after_help = crate::epilogue("Example (four terminals, one part each):\n  rauvi-cli node sim --domain demo_ --scenario missions/scenarios/water_leak.toml\n  rauvi-cli node vehicle --domain demo_\n  rauvi-cli node arm --domain demo_\n  rauvi-cli node mcs missions/object_recovery.mcl --domain demo_", &crate::MAKES)
    )]
    Sim(WorldArgs),
    /// The vehicle architecture alone, its drivers over iceoryx2 to `node sim`.
    #[command(
        after_help = crate::epilogue("Example:\n  rauvi-cli node vehicle --domain demo_   (with `node sim --domain demo_` running)", &crate::MAKES)
    )]
    Vehicle(WorldArgs),
    /// The arm architecture alone, its drivers over iceoryx2 to `node sim`.
    #[command(
        after_help = crate::epilogue("Example:\n  rauvi-cli node arm --domain demo_   (with `node sim --domain demo_` running)", &crate::MAKES)
    )]
    Arm(WorldArgs),
    /// The Mission Control System: runs MISSION against the architectures of the same
    /// domain (`node architectures`, or `node sim`, `node vehicle` and `node arm`), on
    /// wall-clock time.
    #[command(
        after_help = crate::epilogue("Example:\n  rauvi-cli node mcs missions/object_recovery.mcl --domain demo_ --wait 60\n\nNo architectures within --wait is bad input (2).", &crate::Exit::ALL)
    )]
    Mcs {
        #[command(flatten)]
        run: RunArgs,
        /// The iceoryx2 domain (file prefix) the parts share.
        #[arg(long, value_name = "PREFIX")]
        domain: Option<String>,
        /// How long to wait for the architectures (s).
        #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
        wait: f64,
        /// An architecture not heard from for this long (s) is silent: its running
        /// primitives fail as if it had died. Default: 1 s when the domain is bridged over
        /// Zenoh (by this node or another), otherwise only a dead process is a fault.
        #[arg(long, value_name = "SECONDS")]
        silence: Option<f64>,
        #[command(flatten)]
        zenoh: crate::hosts::ZenohArgs,
    },
    /// Only the Zenoh gateway of this host's domain, until Ctrl-C (the other nodes of the
    /// host run unbridged beside it).
    #[command(
        after_help = crate::epilogue("Example:\n  rauvi-cli node gateway --domain demo_ --zenoh-connect tcp/192.168.1.10:7447", &crate::MAKES)
    )]
    Gateway {
        /// The iceoryx2 domain (file prefix) to bridge.
        #[arg(long, value_name = "PREFIX")]
        domain: Option<String>,
        #[command(flatten)]
        zenoh: crate::hosts::ZenohArgs,
    },
}

pub(crate) fn domain(prefix: Option<&str>) -> Result<blackboard::Domain, Fail> {
    match prefix {
        Some(p) => blackboard::Domain::with_prefix(p),
        None => blackboard::Domain::from_env(),
    }
    .map_err(|e| Fail(Exit::BadInput, e.to_string()))
}

/// Runs `rauvi-cli node`.
pub fn node(cmd: NodeCmd) -> Result<Exit, Fail> {
    let (w, part) = match cmd {
        NodeCmd::Mcs {
            run,
            domain: prefix,
            wait,
            silence,
            zenoh,
        } => {
            let wait = seconds("--wait", wait)?;
            let d = domain(prefix.as_deref())?;
            let gateway = zenoh.start(&d)?;
            // Bridged by this node or by another of the host: a lost link is a silence.
            let silence = match silence {
                Some(s) => Some(seconds("--silence", s)?),
                None => {
                    (gateway.is_some() || gateway::bridged(&d)).then_some(Duration::from_secs(1))
                }
            };
            return run_as(
                run,
                Side::Elsewhere(Box::new(d), wait, Remote { gateway, silence }),
            );
        }
        NodeCmd::Gateway {
            domain: prefix,
            zenoh,
        } => {
            if !zenoh.wanted() {
                return Err(Fail(
                    Exit::BadInput,
                    "node gateway needs --zenoh-listen or --zenoh-connect".into(),
                ));
            }
            let d = domain(prefix.as_deref())?;
            let stop = stop_on_signal();
            let g = zenoh.start(&d)?;
            let _ = out(&format!(
                "gateway up on domain {} ({}; Ctrl-C stops)\n",
                d.prefix(),
                zenoh.describe()
            ));
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(20));
            }
            let stats = g
                .map(|g| g.stop())
                .transpose()
                .map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
            if let Some(stats) = stats {
                let _ = out(&(crate::hosts::notes(&stats).join("\n") + "\n"));
            }
            return Ok(Exit::Ok);
        }
        NodeCmd::Architectures(w) => (w, runner::Part::Architectures),
        NodeCmd::Sim(w) => (w, runner::Part::Sim),
        NodeCmd::Vehicle(w) => (w, runner::Part::Vehicle),
        NodeCmd::Arm(w) => (w, runner::Part::Arm),
    };
    let wait = seconds("--wait", w.wait)?;
    let d = domain(w.domain.as_deref())?;
    let file = scenario_file(w.scenario.as_deref(), w.seed)?;
    let mut config = RunConfig::new(file.scenario, vehicle_file(w.vehicle.as_deref())?);
    config.hello_timeout = wait;
    let stop = stop_on_signal();
    let prefix = d.prefix().to_owned();
    // The gateway first: a vehicle or arm node on another host waits for the simulator's
    // truth, which only the gateway brings.
    let gateway = w.zenoh.start(&d)?;
    let link = if gateway.is_some() {
        format!(", {}", w.zenoh.describe())
    } else {
        String::new()
    };
    let what = match part {
        runner::Part::Architectures => {
            "architectures (sim 500 Hz, arm 20 Hz, vehicle 10 Hz, truth 10 Hz)"
        }
        runner::Part::Sim => "sim (500 Hz, truth 10 Hz)",
        runner::Part::Vehicle => "vehicle (10 Hz)",
        runner::Part::Arm => "arm (20 Hz)",
    };
    let up = || {
        let _ = out(&format!(
            "{what} up on domain {prefix}{link} (Ctrl-C stops)\n"
        ));
    };
    let report = runner::run_part(part, &d, &config, &stop, up)
        .map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
    let mut text = String::new();
    for t in &report.tasks {
        text += &format!(
            "task {:<8} {:>8} steps; lateness p50 {:.1} µs p99 {:.1} µs max {:.1} µs; {} overruns, {} skipped\n",
            t.name,
            t.steps,
            t.lateness.p50 as f64 * 1e-3,
            t.lateness.p99 as f64 * 1e-3,
            t.lateness.max as f64 * 1e-3,
            t.overruns,
            t.skipped
        );
    }
    for n in &report.notes {
        text += &format!("note: {n}\n");
    }
    if let Some(g) = gateway {
        let stats = g.stop().map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
        for n in crate::hosts::notes(&stats) {
            text += &format!("note: {n}\n");
        }
    }
    let _ = out(&text);
    Ok(Exit::Ok)
}
