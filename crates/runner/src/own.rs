//! A mission run against an integrator's own architectures (issue #22, item 4): the same
//! drive loop as the built-in simulator's runs — the executive, the records, the marking,
//! the report, an MCAP log through [`crate::log::McapLog`] as an observer — for any set of
//! [`aal::Architecture`]s, each on a thread of its own behind its AAL link (`aal::spawn`), on
//! the wall clock. The simulator-backed vehicle and arm go through the same loop in
//! [`crate::run`] (as periodic tasks, in lockstep or on deadlines, with the simulation as the
//! loop's view of the world); what only a simulated world can say (the truth, the distance, the final
//! state, the faults) is the [`Report`]'s `world` part, here `()`.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use aal::{Architecture, ExecutiveLink};
use blackboard::Domain;
use mcl::Catalog;
use mission::Nanos;
use petri::CertifiedNet;

use crate::report::{self, Report};
use crate::{Driver, Observer, RunError, Sample, WorldView, drive};

/// A set of own architectures, each boxed (they may differ in type).
pub type Architectures = Vec<Box<dyn Architecture + Send>>;

/// How a mission runs against own architectures.
#[derive(Clone, Debug)]
pub struct MissionConfig {
    /// Wall-clock limit (s): a mission still running then is reported as such.
    pub limit: f64,
    /// How often the run is observed (records, marking) between the executive's events
    /// (ns).
    pub executive_period: Nanos,
    /// How often each architecture steps and heartbeats at least (it is also woken by every
    /// action).
    pub architecture_period: Duration,
    /// How long the executive waits for the architectures' hellos.
    pub hello_timeout: Duration,
    /// Set from elsewhere (a Ctrl-C handler) to stop the run: it ends as
    /// [`crate::RunOutcome::Interrupted`], with its report.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for MissionConfig {
    /// A 10 ms executive and architectures, 5 s for the hellos, one hour at most.
    fn default() -> Self {
        Self {
            limit: 3600.0,
            executive_period: 10_000_000,
            architecture_period: Duration::from_millis(10),
            hello_timeout: Duration::from_secs(5),
            stop: None,
        }
    }
}

/// No simulated world: no truth to sample, no faults.
struct NoWorld;

impl WorldView for NoWorld {
    fn sample(&self, _: Nanos, _: Option<crate::NavRecord>, _: Vec<String>) -> Option<Sample> {
        None
    }
    fn faults(&self) -> Vec<(Nanos, String)> {
        Vec::new()
    }
}

/// Runs `net` against `architectures` (each on its own thread in this process, linked in
/// `domain` by its name), telling `observer` every record; the report, and the architectures
/// back (to look at what they did).
///
/// ```
/// use aal::{Architecture, Ended, Request};
/// use mission::TaskId;
/// use runner::own::{MissionConfig, run_architectures};
///
/// /// A vehicle that does every primitive by its next step.
/// #[derive(Default)]
/// struct Quick(Vec<TaskId>);
/// impl Architecture for Quick {
///     fn name(&self) -> &str { "vehicle" }
///     fn primitives(&self) -> Vec<String> { vec!["Vehicle".into(), "Goto".into()] }
///     fn request(&mut self, _now: u64, r: Request) -> Result<(), String> {
///         if let Request::Enable { task, .. } = r { self.0.push(task) }
///         Ok(())
///     }
///     fn step(&mut self, _now: u64, ended: &mut Vec<(TaskId, Ended)>) {
///         ended.extend(self.0.drain(..).map(|t| (t, Ended::Ok)));
///     }
/// }
///
/// let catalog = mcl::Catalog::builtin()?;
/// let src = "mission { Vehicle(ON); Goto(1, 2); Vehicle(OFF) }";
/// let net = mcl::compile_source(src, &catalog, &Default::default())
///     .map_err(|d| mcl::render(&d, "doc", src, false))?
///     .net;
/// let domain = blackboard::Domain::isolated("own-doc");
/// let (report, _vehicle) = run_architectures(
///     &net, &catalog, &domain, vec![Box::new(Quick::default())],
///     &MissionConfig::default(), &mut (),
/// )?;
/// assert_eq!(report.outcome, runner::RunOutcome::Ok);
/// assert_eq!(report.spans_of("Goto").count(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run_architectures(
    net: &CertifiedNet,
    catalog: &Catalog,
    domain: &Domain,
    architectures: Architectures,
    config: &MissionConfig,
    observer: &mut dyn Observer,
) -> Result<(Report<()>, Architectures), RunError> {
    let wall = Instant::now();
    let clock = runtime::Elapsed::new();
    let names: Vec<String> = architectures.iter().map(|a| a.name().to_owned()).collect();
    let mut running = Vec::new();
    for a in architectures {
        let node = domain.node(&format!("arch-{}", a.name()))?;
        running.push(aal::spawn(node, a, clock, config.architecture_period)?);
    }
    let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let result = ExecutiveLink::new(domain.node("mcs")?, &name_refs, None)
        .map_err(RunError::from)
        .and_then(|elink| {
            let settle = Duration::as_nanos(&config.architecture_period) as Nanos;
            let d = crate::Drive {
                limit: config.limit,
                // Nothing to sample without a world; the loop asks every 100 ms.
                sample_period: 100_000_000,
                executive_period: config.executive_period,
                settle,
                hello_timeout: config.hello_timeout,
                stop: config.stop.clone(),
                camera: None,
            };
            let mut driver = Driver::Wall(Arc::new(clock));
            drive(
                net,
                catalog,
                &d,
                &NoWorld,
                None,
                elink,
                &mut driver,
                observer,
            )
        });
    // The architectures stop whatever happened.
    let mut back = Vec::new();
    let mut stopped = Ok(());
    for r in running {
        match r.stop() {
            Ok(a) => back.push(a),
            Err(e) => stopped = Err(e),
        }
    }
    let (outcome, end, state, stats) = result?;
    stopped?;
    Ok((
        state.finish(
            report::Finish {
                outcome,
                end,
                wall: wall.elapsed(),
                player: stats,
                tasks: Vec::new(),
                notes: Vec::new(),
                realtime: true,
            },
            (),
        ),
        back,
    ))
}
