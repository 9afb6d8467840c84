//! `rauvi-cli`: compile, verify and run MCL missions. Thin glue over the library
//! crates; turns their typed errors into messages and exit codes (0 ok / proved, 1 a property
//! fails, 2 bad input or usage).

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use mcl::{Catalog, Compiled, Diagnostic};
use petri::{InputMarking, VerifyOptions};
use serde_json::json;

/// `println!` that a closed standard output (`rauvi-cli verify ... | head`) does not turn
/// into a panic: the write fails, the command goes on to its exit code.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `print!`, as [`say!`].
macro_rules! say_part {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

mod campaign;
mod hosts;
mod inspect;
mod pnml;
mod run;
mod survey;

#[derive(Parser)]
#[command(
    name = "rauvi-cli",
    version,
    about = "Mission executive for intervention AUVs: compile, verify and run MCL missions",
    long_about = None,
    after_help = epilogue("Examples:\n  rauvi-cli run missions/object_recovery.mcl\n  rauvi-cli verify missions/object_recovery.mcl --require-final Surface,AbortMission\n  rauvi-cli campaign missions/object_recovery.mcl --worlds 100\n  rauvi-cli compile missions/object_recovery.mcl --format dot -o mission.dot\n  rauvi-cli inspect object_recovery.mcap\n\nParameters come from MISSION's .params.toml next to it unless --params is given.", &Exit::ALL)
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct MissionArgs {
    /// The MCL mission file (`verify` also takes a PNML net, `NET.pnml`).
    mission: PathBuf,
    /// Binds a template parameter: NAME=VALUE (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// A TOML file of parameters (NAME = value); --param wins over it.
    #[arg(long = "params", value_name = "FILE")]
    params_file: Option<PathBuf>,
    /// An extra primitive catalog (TOML) merged over the built-in one (repeatable).
    #[arg(long = "catalog", value_name = "FILE")]
    catalogs: Vec<PathBuf>,
}

#[derive(Copy, Clone, ValueEnum)]
enum Format {
    /// Versioned JSON (docs/net-json.md).
    Json,
    /// PNML, ISO/IEC 15909-2 P/T net.
    Pnml,
    /// Graphviz DOT, one cluster per task and structure.
    Dot,
    /// Promela for spin (from rest + Begin).
    Promela,
}

#[derive(Subcommand)]
enum Command {
    /// Compile a mission into its Petri net.
    #[command(
        after_help = epilogue("Example:\n  rauvi-cli compile missions/object_recovery.mcl --format dot -o mission.dot", &MAKES)
    )]
    Compile {
        #[command(flatten)]
        m: MissionArgs,
        /// Output format.
        #[arg(long, value_enum, default_value = "json")]
        format: Format,
        /// Output file (standard output if absent).
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Prove a mission deadlock-free and properly terminating (by construction), and report
    /// what leaves each loop; --exhaustive also explores the whole state space. A `.pnml`
    /// file (any 1-safe P/T net) is explored exhaustively: states, edges, deadlocks with a
    /// shortest witness, 1-safeness, dead transitions.
    #[command(
        after_help = epilogue("Examples:\n  rauvi-cli verify missions/object_recovery.mcl\n  rauvi-cli verify missions/object_recovery.mcl --exhaustive --max-states 2000000\n  rauvi-cli verify net.pnml --json", &CHECKS)
    )]
    Verify {
        #[command(flatten)]
        m: MissionArgs,
        /// Explore the whole state space as a second opinion.
        #[arg(long)]
        exhaustive: bool,
        /// State bound of the exhaustive exploration (per input marking; a PNML net's
        /// exploration is always exhaustive).
        #[arg(long, default_value_t = 5_000_000)]
        max_states: usize,
        /// Explore the full reachability graph, without partial-order reduction (a second
        /// opinion on the reduced search; slower, same verdicts).
        #[arg(long)]
        no_reduction: bool,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Check that on every path to the mission's end, the last vehicle action or
        /// behaviour started is one of these (e.g. `Surface,AbortMission`): every ending is
        /// safe. A path that breaks it is printed as a counterexample (exit code 1).
        #[arg(long, value_delimiter = ',', value_name = "PRIMITIVE,...")]
        require_final: Vec<String>,
    },
    /// Turn the HMI's XML into a concrete mission from a template: an intervention (Fig. 4:
    /// target and grasp points in mosaic pixels, through a georeference of the mosaic) or a
    /// survey request (the area, altitude and overlap, in the mission frame).
    #[command(
        after_help = epilogue("Examples:\n  rauvi-cli instantiate --hmi missions/hmi/object_recovery.xml \\\n    --template missions/object_recovery.mcl --georef missions/hmi/mosaic_georef.toml \\\n    --params missions/object_recovery.params.toml -o mission.mcl\n  rauvi-cli instantiate --hmi missions/hmi/survey.xml --template missions/survey.mcl \\\n    --params missions/survey.params.toml -o survey.mcl\n\nAn intervention defines OBJECT_X, OBJECT_Y, OBJECT_CHARACTERISTICS and HAND_CHARACTERISTICS;\na survey NORTH_MIN, EAST_MIN, NORTH_MAX, EAST_MAX, SURVEY_ALTITUDE and OVERLAP (no georeference);\n--params and --param give the others (--param wins over both).", &MAKES)
    )]
    Instantiate {
        /// The HMI's XML file.
        #[arg(long, value_name = "FILE.xml")]
        hmi: PathBuf,
        /// The mission template (MCL with upper-case parameters).
        #[arg(long, value_name = "MISSION")]
        template: PathBuf,
        /// Georeference of the mosaic (TOML: origin_north, origin_east, metres_per_pixel,
        /// rotation_deg), for an intervention.
        #[arg(long, value_name = "FILE", conflicts_with_all = ["origin", "metres_per_pixel"])]
        georef: Option<PathBuf>,
        /// Mission-frame position of pixel (0, 0): NORTH,EAST in metres.
        #[arg(
            long,
            value_name = "NORTH,EAST",
            allow_hyphen_values = true,
            requires = "metres_per_pixel"
        )]
        origin: Option<String>,
        /// Pixel size in metres.
        #[arg(long = "metres-per-pixel", value_name = "M")]
        metres_per_pixel: Option<f64>,
        /// Clockwise angle from north to the image's up direction, degrees.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        rotation: f64,
        /// Binds a further template parameter: NAME=VALUE (repeatable).
        #[arg(long = "param", value_name = "NAME=VALUE")]
        params: Vec<String>,
        /// A TOML file of further parameters.
        #[arg(long = "params", value_name = "FILE")]
        params_file: Option<PathBuf>,
        /// Output file (standard output if absent).
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Run a mission against the built-in simulator (lockstep simulated time): the
    /// executive, the vehicle and arm architectures, the blackboard and the physics together.
    #[command(
        after_help = epilogue("Examples:\n  rauvi-cli run missions/object_recovery.mcl\n  rauvi-cli run missions/object_recovery.mcl --scenario missions/scenarios/water_leak.toml --seed 7\n  rauvi-cli run missions/object_recovery.mcl --realtime\n\nParameters come from --params FILE, or else from MISSION's .params.toml next to it, and --param.", &Exit::ALL)
    )]
    Run(run::RunArgs),
    /// Run a mission over many worlds drawn from ranges (seed, current, the object's offset
    /// and heading, seabed depth, sensor noise, faults), in parallel: success rate, outcomes
    /// by reason, duration, energy, the worst worlds and the command that reproduces each.
    #[command(
        after_help = epilogue("Examples:\n  rauvi-cli campaign missions/object_recovery.mcl --worlds 100 --seed 1\n  rauvi-cli campaign missions/object_recovery.mcl --worlds 50 --vary current=0.5 --vary offset=1:4\n  rauvi-cli campaign missions/object_recovery.mcl --worlds 20 --vary faults=0.5 --out camp/\n\nDefaults: seed always; current 0-0.3 m/s from any direction; object 0-3 m from where the mission\nexpects it, any heading; depth and noise as the scenario has them; no faults (docs/campaign.md).\nEach world that does not succeed gets DIR/world-K.toml (its scenario) and DIR/world-K.mcap.", &CHECKS)
    )]
    Campaign(campaign::CampaignArgs),
    /// Run one part of a distributed mission over iceoryx2: the architectures' computer, or
    /// the Mission Control System.
    #[command(
        after_help = epilogue("Example (two terminals):\n  rauvi-cli node architectures --domain demo_\n  rauvi-cli node mcs missions/object_recovery.mcl --domain demo_\n\nBoth run on wall-clock time. `node mcs` takes the options of `run`.", &Exit::ALL)
    )]
    Node {
        #[command(subcommand)]
        part: run::NodeCmd,
    },
    /// Summarise a run from its MCAP log: channels, message counts, the outcome.
    #[command(after_help = epilogue("Example:\n  rauvi-cli inspect object_recovery.mcap --lines", &CHECKS))]
    Inspect(inspect::InspectArgs),
    /// Write the seabed's ground-truth ortho-image (seabed.png) and its georeference
    /// (georef.toml) for a scenario: what the survey's mosaic is compared with.
    #[command(
        after_help = epilogue("Examples:\n  rauvi-cli seabed -o seabed\n  rauvi-cli seabed --scenario missions/scenarios/nominal.toml --area 6,-10,18,2 -o seabed", &MAKES)
    )]
    Seabed(survey::SeabedArgs),
    /// Build the survey's photo-mosaic from its log: mosaic.png, georef.toml (its pixels in
    /// the mission frame) and report.json (images, pairs tried and accepted, inliers,
    /// residuals, images placed by the navigation only and why).
    #[command(
        after_help = epilogue("Example:\n  rauvi-cli run missions/survey.mcl --log survey.mcap\n  rauvi-cli mosaic survey.mcap -o mosaic\n\nExit code 1: the log holds nothing a mosaic can be built from.", &CHECKS)
    )]
    Mosaic(survey::MosaicArgs),
    /// Find the target on a mosaic (the brightest box of about the given size: a stand-in
    /// for the operator's pick in the HMI) and write the intervention XML (Fig. 4).
    #[command(
        after_help = epilogue("Example:\n  rauvi-cli target mosaic --size 0.3,0.19 -o target.xml\n\nExit code 1: no region of that size.", &CHECKS)
    )]
    Target(survey::TargetArgs),
    /// Serve the operator's HMI: a web page (embedded in the binary) and its JSON API — the
    /// shipped missions, verification with diagnostics and the certificate, the survey's
    /// mosaic. Loopback only unless --listen says otherwise, and then with --token.
    #[command(
        after_help = epilogue("Examples:\n  rauvi-cli hmi --mosaic mosaic\n  rauvi-cli hmi --listen 0.0.0.0:8080 --token $(od -An -N16 -tx1 /dev/urandom | tr -d ' \\n')\n\nThen open http://127.0.0.1:8080/ (with ?token=… when there is one). docs/hmi.md has the API.", &MAKES)
    )]
    Hmi(HmiArgs),
    /// List the primitives of the catalog with their parameters, kinds and subsystems.
    #[command(after_help = epilogue("Example:\n  rauvi-cli catalog --catalog my_primitives.toml", &MAKES))]
    Catalog {
        /// An extra catalog (TOML) merged over the built-in one (repeatable).
        #[arg(long = "catalog", value_name = "FILE")]
        catalogs: Vec<PathBuf>,
        /// Print as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// A failure that ends the command with an exit code, its message already printed or given.
struct Fail(Exit, String);

/// How every command ends: its process exit code (each command's `--help` lists the ones it
/// uses).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Exit {
    /// Done: the mission ended ok, or is proved.
    Ok = 0,
    /// A property fails, or the mission failed (a campaign: below --min-success).
    Failed = 1,
    /// Bad input or usage.
    BadInput = 2,
    /// The operator aborted the mission.
    Aborted = 3,
    /// Still running at --limit.
    TimeLimit = 4,
    /// The mission ended ok through its safety measures (a catch block ran).
    SafetyMeasures = 5,
    /// Interrupted (Ctrl-C).
    Interrupted = 130,
}

impl Exit {
    const ALL: [Exit; 7] = [
        Exit::Ok,
        Exit::Failed,
        Exit::BadInput,
        Exit::Aborted,
        Exit::TimeLimit,
        Exit::SafetyMeasures,
        Exit::Interrupted,
    ];

    /// What the code means, for `--help`.
    fn meaning(self) -> &'static str {
        match self {
            Exit::Ok => "done: the mission ended ok, it is proved, or the command did its work",
            Exit::Failed => {
                "a property fails, the mission failed, a campaign is below --min-success, or a log ends early"
            }
            Exit::BadInput => "bad input or usage",
            Exit::Aborted => "the operator aborted the mission",
            Exit::TimeLimit => "still running at --limit",
            Exit::SafetyMeasures => {
                "the mission ended ok through its safety measures (a catch block ran)"
            }
            Exit::Interrupted => "interrupted (Ctrl-C)",
        }
    }
}

/// A command's `--help` epilogue: `text`, then the exit codes it can end with, written from
/// [`Exit`] so that the list and the codes cannot disagree.
/// Arguments of `hmi`.
#[derive(clap::Args)]
struct HmiArgs {
    /// Address to listen on; anything but loopback needs --token.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "ADDR:PORT")]
    listen: std::net::SocketAddr,
    /// Access token every API request must carry (at least 16 characters).
    #[arg(long, value_name = "TOKEN")]
    token: Option<String>,
    /// A `rauvi-cli mosaic` directory the page may show.
    #[arg(long, value_name = "DIR")]
    mosaic: Option<PathBuf>,
    /// The directory the shipped missions are under (its `missions/`).
    #[arg(long, default_value = ".", value_name = "DIR")]
    root: PathBuf,
    /// Where runs started from the page write their MCAP logs (default: the system's
    /// temporary directory, rauvi-hmi-runs/).
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// Follow the mission that `node mcs` runs on the domain (this host's, or another
    /// host's through --zenoh-connect/--zenoh-listen) instead of running missions here:
    /// read-only unless --operator-token-file is given.
    #[arg(long)]
    attach: bool,
    /// The iceoryx2 domain (file prefix) to attach to; RAUVI_IOX2_PREFIX or `rauvi_` if
    /// absent.
    #[arg(long, value_name = "PREFIX", requires = "attach")]
    domain: Option<String>,
    #[command(flatten)]
    zenoh: hosts::ZenohArgs,
}

/// `rauvi-cli hmi`: serves the page until Ctrl-C.
fn hmi_serve(a: HmiArgs) -> Result<Exit, Fail> {
    let bad = |e: hmi::Error| Fail(Exit::BadInput, e.to_string());
    if let Some(w) = hmi::check_listen(a.listen, a.token.as_deref()).map_err(bad)? {
        eprintln!("{w}");
    }
    if let Some(m) = &a.mosaic
        && !m.join("mosaic.png").is_file()
    {
        return Err(Fail(
            Exit::BadInput,
            format!("--mosaic {}: no mosaic.png in it", m.display()),
        ));
    }
    if !a.attach && (a.zenoh.wanted() || a.zenoh.operator_token_file.is_some()) {
        return Err(Fail(
            Exit::BadInput,
            "--zenoh-* and --operator-token-file are for an HMI that attaches to a mission: add --attach".into(),
        ));
    }
    // Attached: the domain, its gateway (kept while the page is served), and whether the
    // operator's commands go.
    let mut gateway = None;
    let attach = if a.attach {
        let d = run::domain(a.domain.as_deref())?;
        let commands = a.zenoh.operator_token()?.is_some();
        gateway = a.zenoh.start(&d)?;
        eprintln!(
            "attached to the mission of domain {}{}, {}",
            d.prefix(),
            if gateway.is_some() {
                format!(", {}", a.zenoh.describe())
            } else {
                String::new()
            },
            if commands {
                "commands with the operator's token"
            } else {
                "read-only"
            }
        );
        Some(hmi::Attach {
            domain: d,
            commands,
        })
    } else {
        None
    };
    let config = hmi::Config {
        root: a.root,
        mosaic: a.mosaic,
        token: a.token,
        logs: a.logs,
        attach,
    };
    let runtime = tokio::runtime::Runtime::new().map_err(|e| {
        Fail(
            Exit::Failed,
            format!("cannot start the server's runtime: {e}"),
        )
    })?;
    eprintln!("the HMI is on http://{}/ (Ctrl-C stops it)", a.listen);
    runtime
        .block_on(hmi::serve(a.listen, config))
        .map_err(bad)?;
    if let Some(g) = gateway {
        let stats = g.stop().map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
        eprintln!("{}", hosts::notes(&stats).join("\n"));
    }
    Ok(Exit::Ok)
}

fn epilogue(text: &str, codes: &[Exit]) -> String {
    let mut s = format!("{text}\n\nExit codes:");
    for &c in codes {
        s.push_str(&format!("\n  {:>3}  {}", c as u8, c.meaning()));
    }
    s
}

/// What commands that produce something end with (`compile`, `instantiate`, `catalog`, and
/// the parts of a distributed run other than `mcs`, which end 0 when stopped with Ctrl-C).
const MAKES: [Exit; 2] = [Exit::Ok, Exit::BadInput];

/// What commands that check something end with (`verify`, `campaign`, `inspect`).
const CHECKS: [Exit; 3] = [Exit::Ok, Exit::Failed, Exit::BadInput];

impl<E: std::fmt::Display> From<E> for Fail {
    fn from(e: E) -> Self {
        Fail(Exit::BadInput, e.to_string())
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => ExitCode::from(code as u8),
        Err(Fail(code, msg)) => {
            if !msg.is_empty() {
                eprintln!("error: {msg}");
            }
            ExitCode::from(code as u8)
        }
    }
}

pub(crate) fn load_catalog(extra: &[PathBuf]) -> Result<Catalog, Fail> {
    let mut c = Catalog::builtin()?;
    for path in extra {
        let text = std::fs::read_to_string(path).map_err(|e| {
            Fail(
                Exit::BadInput,
                format!("cannot read catalog {}: {e}", path.display()),
            )
        })?;
        c.merge_toml(&text, &path.display().to_string(), path.parent())?;
    }
    Ok(c)
}

pub(crate) fn bindings(
    params_file: Option<&Path>,
    params: &[String],
) -> Result<BTreeMap<String, String>, Fail> {
    let mut out = BTreeMap::new();
    if let Some(path) = params_file {
        let text = std::fs::read_to_string(path).map_err(|e| {
            Fail(
                Exit::BadInput,
                format!("cannot read parameters {}: {e}", path.display()),
            )
        })?;
        out = mcl::params_from_toml(&text, &path.display().to_string())
            .map_err(|e| Fail(Exit::BadInput, e))?;
    }
    for p in params {
        let Some((k, v)) = p.split_once('=') else {
            return Err(Fail(
                Exit::BadInput,
                format!("--param `{p}`: expected NAME=VALUE"),
            ));
        };
        let k = k.trim();
        if !mcl::is_param_name(k) {
            return Err(Fail(
                Exit::BadInput,
                format!(
                    "--param `{p}`: `{k}` is not a parameter name (upper case, digits and `_`)"
                ),
            ));
        }
        out.insert(k.to_string(), v.to_string());
    }
    Ok(out)
}

/// Reads and compiles a mission; prints diagnostics (warnings too) to standard error.
fn compile(m: &MissionArgs) -> Result<(String, Compiled), Fail> {
    let catalog = load_catalog(&m.catalogs)?;
    let binds = bindings(m.params_file.as_deref(), &m.params)?;
    let src = std::fs::read_to_string(&m.mission).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot read {}: {e}", m.mission.display()),
        )
    })?;
    let file = m.mission.display().to_string();
    let color = std::io::stderr().is_terminal();
    match mcl::compile_source(&src, &catalog, &binds) {
        Ok(c) => {
            if !c.warnings.is_empty() {
                eprint!("{}", mcl::render(&c.warnings, &file, &src, color));
            }
            Ok((src, c))
        }
        Err(diags) => {
            eprint!("{}", mcl::render(&diags, &file, &src, color));
            // The library says what is wrong; the flags that fix it are the command line's.
            let has = |code: &str| diags.iter().any(|d| d.code == code);
            if has("E0202") {
                eprintln!("hint: --catalog FILE adds primitives; `rauvi-cli catalog` lists them");
            }
            if has("E0207") {
                eprintln!("hint: bind parameters with --param NAME=VALUE or --params FILE");
            }
            let n = diags.iter().filter(|d| d.is_error()).count();
            Err(Fail(
                Exit::BadInput,
                format!(
                    "could not compile {file}: {n} error{}",
                    if n == 1 { "" } else { "s" }
                ),
            ))
        }
    }
}

fn write_out(path: Option<&Path>, text: &str) -> Result<(), Fail> {
    match path {
        Some(p) => std::fs::write(p, text)
            .map_err(|e| Fail(Exit::BadInput, format!("cannot write {}: {e}", p.display()))),
        None => {
            say_part!("{text}");
            Ok(())
        }
    }
}

fn run(cli: Cli) -> Result<Exit, Fail> {
    match cli.command {
        Command::Compile {
            mut m,
            format,
            output,
        } => {
            default_params(&mut m);
            let (_, c) = compile(&m)?;
            let net = &c.net;
            let text = match format {
                Format::Json => petri::export::to_json(net.net(), &net.interface()),
                Format::Pnml => {
                    let init = InputMarking::Begin.marking(net.net(), &net.interface());
                    petri::export::to_pnml(net.net(), &m.mission.display().to_string(), &init)
                }
                Format::Dot => petri::export::to_dot(net.net()),
                Format::Promela => {
                    petri::export::to_promela(net.net(), &net.interface(), InputMarking::Begin)
                }
            };
            write_out(output.as_deref(), &text)?;
            eprintln!(
                "compiled {}: {} places, {} transitions, {} tasks, {} structures{}",
                m.mission.display(),
                net.net().place_count(),
                net.net().transition_count(),
                net.certificate().tasks(),
                net.certificate().structures(),
                unbound_note(&c)
            );
            Ok(Exit::Ok)
        }
        Command::Verify {
            mut m,
            exhaustive,
            max_states,
            no_reduction,
            json,
            require_final,
        } => {
            let search = VerifyOptions {
                max_states,
                reduction: !no_reduction,
            };
            if m.mission
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("pnml"))
            {
                return pnml::verify(&m.mission, &search, json);
            }
            default_params(&mut m);
            verify(&m, exhaustive, &search, json, &require_final)
        }
        Command::Instantiate {
            hmi,
            template,
            georef,
            origin,
            metres_per_pixel,
            rotation,
            params,
            params_file,
            output,
        } => {
            let xml = std::fs::read_to_string(&hmi).map_err(|e| {
                Fail(
                    Exit::BadInput,
                    format!("cannot read {}: {e}", hmi.display()),
                )
            })?;
            let file_name = hmi.display().to_string();
            // Precedence: the parameters file, then the HMI, then --param.
            let mut values = bindings(params_file.as_deref(), &[])?;
            let kind = if mcl::hmi::is_survey(&xml) {
                let survey = mcl::hmi::parse_survey(&file_name, &xml)?;
                values.extend(mcl::hmi::survey_bindings(&survey));
                "survey".to_string()
            } else {
                let g = match (georef, origin, metres_per_pixel) {
                    (Some(path), _, _) => survey::read_georef(&path)?,
                    (None, Some(o), Some(m)) => {
                        let (n, e) = o.split_once(',').ok_or_else(|| Fail(Exit::BadInput, format!("--origin `{o}`: expected NORTH,EAST")))?;
                        let p = |v: &str| v.trim().parse::<f64>().map_err(|_| Fail(Exit::BadInput, format!("--origin `{o}`: `{v}` is not a number")));
                        mcl::hmi::Georef { origin_north: p(n)?, origin_east: p(e)?, metres_per_pixel: m, rotation_deg: rotation }
                    }
                    _ => return Err(Fail(Exit::BadInput, "a georeference is needed: --georef FILE, or --origin NORTH,EAST --metres-per-pixel M [--rotation DEG]".into())),
                };
                g.validate()?;
                let intervention = mcl::hmi::parse_intervention(&file_name, &xml)?;
                values.extend(mcl::hmi::bindings(&intervention, &g));
                intervention.kind
            };
            values.extend(bindings(None, &params)?);
            let src = std::fs::read_to_string(&template).map_err(|e| {
                Fail(
                    Exit::BadInput,
                    format!("cannot read {}: {e}", template.display()),
                )
            })?;
            let catalog = load_catalog(&[])?;
            let file = template.display().to_string();
            let color = std::io::stderr().is_terminal();
            let header = format!(
                "Instantiated by rauvi-cli from {} ({}) with template {}.",
                hmi.display(),
                kind,
                template.display()
            );
            let done = mcl::hmi::instantiate(&src, &header, &values, &catalog).map_err(|e| match e {
                mcl::hmi::InstantiateError::Template(d) => {
                    eprint!("{}", mcl::render(&d, &file, &src, color));
                    Fail(Exit::BadInput, format!("the template {file} does not compile"))
                }
                mcl::hmi::InstantiateError::Result { source, diagnostics } => {
                    eprint!("{}", mcl::render(&diagnostics, "instantiated mission", &source, color));
                    Fail(
                        Exit::BadInput,
                        "the instantiated mission does not compile (a bound value has the wrong type?)"
                            .into(),
                    )
                }
            })?;
            let (out, check, used) = (done.source, done.compiled, done.bound);
            write_out(output.as_deref(), &out)?;
            let left = check.unbound();
            eprintln!(
                "instantiated {} from {}: bound {}{}",
                template.display(),
                hmi.display(),
                used.join(", "),
                if left.is_empty() {
                    String::new()
                } else {
                    format!("; still unbound: {}", left.join(", "))
                }
            );
            Ok(Exit::Ok)
        }
        Command::Run(args) => run::run(args),
        Command::Campaign(args) => campaign::campaign(args),
        Command::Node { part } => run::node(part),
        Command::Inspect(args) => inspect::inspect(&args),
        Command::Seabed(args) => survey::seabed(args),
        Command::Mosaic(args) => survey::mosaic(args),
        Command::Target(args) => survey::target(args),
        Command::Hmi(args) => hmi_serve(args),
        Command::Catalog { catalogs, json } => {
            let c = load_catalog(&catalogs)?;
            if json {
                let v: Vec<_> = c
                    .primitives()
                    .iter()
                    .map(|p| json!({"name": &*p.name, "kind": p.kind.name(), "subsystem": p.subsystem, "doc": p.doc, "params": p.params}))
                    .collect();
                say!("{}", serde_json::to_string_pretty(&v)?);
            } else {
                for p in c.primitives() {
                    say!(
                        "{:<48} {:<10} {:<9} {}",
                        p.signature(),
                        p.kind.name(),
                        format!("{:?}", p.subsystem).to_lowercase(),
                        p.doc
                    );
                }
            }
            Ok(Exit::Ok)
        }
    }
}

fn unbound_note(c: &Compiled) -> String {
    let u = c.unbound();
    if u.is_empty() {
        String::new()
    } else {
        format!("; unbound parameters (cannot run yet): {}", u.join(", "))
    }
}

/// MISSION's parameters file next to it (`object_recovery.params.toml`), when none is given:
/// what `run` does, so that `compile` and `verify` see the same mission.
fn default_params(m: &mut MissionArgs) {
    if m.params_file.is_none() {
        m.params_file = run::default_params(&m.mission);
    }
}

/// `--require-final`: the check, and its lines for the report.
struct FinalCheck {
    report: petri::final_action::FinalActionReport,
    allowed: Vec<String>,
    text: String,
}

fn final_check(
    m: &MissionArgs,
    net: &petri::CertifiedNet,
    allowed: &[String],
    max_states: usize,
) -> Result<FinalCheck, Fail> {
    let catalog = load_catalog(&m.catalogs)?;
    let moves = |name: &str| {
        catalog.get(name).is_some_and(|p| {
            p.subsystem == mission::Subsystem::Vehicle
                && matches!(p.kind.name().as_str(), "action" | "behaviour")
        })
    };
    for a in allowed {
        if !moves(a) {
            return Err(Fail(
                Exit::BadInput,
                format!("--require-final {a}: not a vehicle action or behaviour of the catalog"),
            ));
        }
    }
    let init = InputMarking::Begin.marking(net.net(), &net.interface());
    let report = petri::final_action::check_final_action(
        net.net(),
        &init,
        &|t| moves(&t.primitive),
        &|t| allowed.iter().any(|a| **a == *t.primitive),
        max_states,
    )?;
    let names = allowed.join(" or ");
    let mut text = String::new();
    use std::fmt::Write as _;
    match &report.violation {
        None if report.truncated => {
            let _ = writeln!(
                text,
                "  require-final {names}: inconclusive ({} states, the bound; raise --max-states)",
                report.states
            );
        }
        None => {
            let _ = writeln!(
                text,
                "  require-final: every path from rest + Begin ends with {names} as the last vehicle action started ({} terminal markings, {} states of the product)",
                report.terminal_ok, report.states
            );
        }
        Some(v) => {
            let call = |t: mission::TaskId| {
                let task = net.net().task(t);
                let args: Vec<String> = task.args.iter().map(ToString::to_string).collect();
                format!("{}({})", task.primitive, args.join(", "))
            };
            let _ = writeln!(
                text,
                "  require-final fails: a path ends with {} as the last vehicle action started, not {names}",
                call(v.last)
            );
            let _ = writeln!(
                text,
                "  counterexample ({} firings; the actions and events on it):",
                v.trace.len()
            );
            for &t in &v.trace {
                let tr = net.net().transition(t);
                let verb = |a: &mission::Action| {
                    let v = format!("{:?}", a.verb).to_lowercase();
                    format!("{v} {}", call(a.task))
                };
                let what = match (&tr.action, &tr.trigger) {
                    (Some(a), petri::Trigger::Event { task, event }) => {
                        format!("{event} from {}, {}", call(*task), verb(a))
                    }
                    (None, petri::Trigger::Event { task, event }) => {
                        format!("{event} from {}", call(*task))
                    }
                    (Some(a), _) => verb(a),
                    _ => continue,
                };
                let _ = writeln!(text, "    {what}   [{}]", net.net().transition_name(t));
            }
            let marked: Vec<String> = v.marking.iter().map(|p| net.net().place_name(p)).collect();
            let _ = writeln!(text, "  ends in: {}", marked.join(", "));
        }
    }
    Ok(FinalCheck {
        report,
        allowed: allowed.to_vec(),
        text,
    })
}

fn verify(
    m: &MissionArgs,
    exhaustive: bool,
    search: &VerifyOptions,
    json_out: bool,
    require_final: &[String],
) -> Result<Exit, Fail> {
    let (_, c) = compile(m)?;
    let net = &c.net;
    let report = exhaustive.then(|| petri::verify(net.net(), &net.interface(), search));
    let finals = if require_final.is_empty() {
        None
    } else {
        Some(final_check(m, net, require_final, search.max_states)?)
    };
    // The certificate is the proof; the exhaustive run is a second opinion that can only
    // refute it (a violation) or be inconclusive (state bound).
    let failed = !net.certificate().is_proved()
        || report.as_ref().is_some_and(|r| !r.violations.is_empty())
        || finals
            .as_ref()
            .is_some_and(|f| f.report.violation.is_some());
    let inconclusive = report
        .as_ref()
        .and_then(|r| r.inconclusive.clone())
        .or_else(|| {
            finals
                .as_ref()
                .filter(|f| f.report.truncated)
                .map(|_| "require-final: the state bound was reached".to_owned())
        });
    let proved = !failed && finals.as_ref().is_none_or(|f| f.report.holds());
    if json_out {
        let v = json!({
            "mission": m.mission.display().to_string(),
            "places": net.net().place_count(),
            "transitions": net.net().transition_count(),
            "arcs": net.net().arc_count(),
            "primitives": c.primitives,
            "parameters": c.params,
            "certificate": net.certificate(),
            "proved_by_construction": net.certificate().is_proved(),
            "loops": c.loops,
            "warnings": c.warnings.iter().filter(|d| !d.is_error()).collect::<Vec<&Diagnostic>>(),
            "exhaustive": report,
            "exhaustive_inconclusive": inconclusive,
            "require_final": finals.as_ref().map(|f| json!({
                "allowed": f.allowed,
                "holds": f.report.holds(),
                "states": f.report.states,
                "terminal_markings": f.report.terminal_ok,
                "truncated": f.report.truncated,
                "violation": f.report.violation.as_ref().map(|v| json!({
                    "last": net.net().task(v.last).primitive.to_string(),
                    "trace": v.trace.iter().map(|&t| net.net().transition_name(t)).collect::<Vec<_>>(),
                    "marking": v.marking.iter().map(|p| net.net().place_name(p)).collect::<Vec<_>>(),
                })),
            })),
            "proved": proved,
        });
        say!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        say!("mission {}", m.mission.display());
        say!(
            "  net: {} places, {} transitions, {} arcs",
            net.net().place_count(),
            net.net().transition_count(),
            net.net().arc_count()
        );
        let prims: Vec<String> = c
            .primitives
            .iter()
            .map(|(n, k)| {
                if *k > 1 {
                    format!("{n} ×{k}")
                } else {
                    n.clone()
                }
            })
            .collect();
        say!(
            "  primitives ({}): {}",
            c.primitives.len(),
            prims.join(", ")
        );
        let (bound, unbound): (Vec<_>, Vec<_>) =
            c.params.iter().partition(|(_, u)| u.bound.is_some());
        if !bound.is_empty() {
            let b: Vec<String> = bound
                .iter()
                .map(|(n, u)| format!("{n}={}", u.bound.as_deref().unwrap_or("")))
                .collect();
            say!("  parameters bound: {}", b.join(", "));
        }
        if !unbound.is_empty() {
            let u: Vec<String> = unbound
                .iter()
                .map(|(n, u)| format!("{n} ({})", u.expected))
                .collect();
            say!(
                "  parameters unbound (verifies, cannot run): {}",
                u.join(", ")
            );
        }
        let cert = &net.certificate();
        say!(
            "  certificate: {} tasks from certified templates ({}), {} structures from verified operators",
            cert.tasks(),
            cert.templates().join(", "),
            cert.structures()
        );
        if cert.is_proved() {
            say!(
                "  proved by construction: 1-safe, deadlock-free, properly terminating (rest + exactly one of Ok/Fail), terminates after abort, no stale abort, livelock-free"
            );
        }
        for l in &c.loops {
            say_part!("  {}", l.to_string().replace("\n  ", "\n    "));
        }
        if let Some(r) = &report {
            for run in &r.runs {
                say!(
                    "  exhaustive from {}{}: {} states, {} edges, {} final, {:.3} s{}",
                    run.input,
                    if run.reduced {
                        " (partial-order reduced)"
                    } else {
                        ""
                    },
                    run.states,
                    run.edges,
                    run.dead,
                    run.elapsed.as_secs_f64(),
                    if run.truncated {
                        " (state bound reached)"
                    } else {
                        ""
                    }
                );
            }
            for n in &r.notes {
                say!("  note: {n}");
            }
            if r.is_proved() {
                say!("  exhaustive verdict: every property holds");
            } else {
                say_part!("{}", r.render_violations());
            }
            if r.inconclusive.is_some() {
                say!("  hint: --max-states N raises the state bound");
            }
        }
        if let Some(f) = &finals {
            say_part!("{}", f.text);
        }
        say!(
            "{}",
            if proved {
                "PROVED"
            } else if failed {
                "FAILED"
            } else {
                "NOT PROVED (inconclusive)"
            }
        );
    }
    Ok(if proved { Exit::Ok } else { Exit::Failed })
}
