//! One mission run: the executive (the Petri-net player behind the AAL), the vehicle and arm
//! architectures as periodic tasks, the vehicle's navigation on the iceoryx2 blackboard, and
//! the simulator, together in lockstep simulated time.
//!
//! [`run`] builds everything from a verified net and a scenario, runs the mission to its end
//! (or to a simulated time limit), tells an [`Observer`] what happens (samples of the world
//! and the estimate, mission records), and returns a [`Report`]. The observer is where the
//! command line's progress bar and the MCAP logger plug in; the run itself never blocks on
//! them beyond the call. [`own::run_architectures`] runs a mission the same way against an
//! own set of architectures.
//!
//! By file: `config.rs` (the configuration, errors, scenario files), `record.rs` (samples,
//! records, the observer), `simulated.rs` (the built-in set: simulator, vehicle, arm),
//! `drive.rs` (the drive loop), `report.rs`, `log.rs` (MCAP), `own.rs`, `distributed.rs`,
//! `campaign.rs`.

#![deny(unsafe_code)]

pub mod campaign;
mod config;
mod distributed;
mod drive;
pub mod log;
pub mod own;
mod record;
mod report;
mod simulated;
pub mod survey_loop;
pub mod view;

pub use distributed::{ArchitecturesReport, Part, TruthTask, run_executive, run_part};

use std::sync::Arc;
use std::time::Instant;

use blackboard::Domain;
use mcl::Catalog;
use petri::CertifiedNet;
use runtime::Lockstep;
use vehicle::{NAV, NavRecord};

pub use report::{Report, RunOutcome, Span, SpanEnd, World, WorldText};

pub use config::{RunConfig, RunError, ScenarioError, ScenarioFile, Timing};
pub(crate) use drive::{
    Drive, Driver, WorldView, drive, event_of, fresh_nav, notice_text, verb_name,
};
pub use record::{ImageSample, ObjectState, Observer, Record, RecordKind, Sample, call};
pub(crate) use simulated::{
    Scheduled, arm_task, build, executive_side, lock, simulation, vehicle_task,
};

/// Runs `net` against the simulator of `config` on the iceoryx2 services of `domain`, in
/// lockstep simulated time or, with [`Timing::RealTime`], on wall-clock deadlines. The
/// mission must bind: every primitive provided by the vehicle or the arm architecture (or
/// the executive), every parameter bound.
///
/// ```
/// use blackboard::Domain;
/// use runner::{RunConfig, RunOutcome};
/// use sim::{Scenario, VehicleDescription};
///
/// let catalog = mcl::Catalog::builtin()?;
/// let mission = "mission { Vehicle(ON); Lights(ON); Surface(); Vehicle(OFF) }";
/// let net = mcl::compile_source(mission, &catalog, &Default::default())
///     .map_err(|d| mcl::render(&d, "mission", mission, false))?
///     .net;
/// let mut scenario = Scenario::default_scenario()?;
/// scenario.start = [0.0, 0.0, 3.0]; // 3 m deep
/// let config = RunConfig::new(scenario, VehicleDescription::girona500_arm5e());
/// let report = runner::run(&net, &catalog, &Domain::isolated("doc"), &config, &mut ())?;
/// assert_eq!(report.outcome, RunOutcome::Ok);
/// assert!(report.world.final_state.lights && report.world.final_state.vehicle[2] < 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn run(
    net: &CertifiedNet,
    catalog: &Catalog,
    domain: &Domain,
    config: &RunConfig,
    observer: &mut dyn Observer,
) -> Result<Report, RunError> {
    let wall = Instant::now();
    let mut parts = build(domain, config)?;
    if observer.wants_readings() {
        lock(&parts.shared).tap();
    }
    let (nav_reader, elink) = executive_side(domain, None)?;
    let tasks = std::mem::take(&mut parts.tasks);
    let (mut driver, scheduled) = match config.timing {
        Timing::Lockstep => {
            let mut lockstep = Lockstep::new(0);
            for t in tasks {
                lockstep.add_boxed(t)?;
            }
            // The hellos come with the tasks' first heartbeats.
            lockstep.run_until(config.executive_period.max(config.vehicle_period) * 2);
            (Driver::Lockstep(lockstep), None)
        }
        Timing::RealTime => {
            let clock = Arc::new(runtime::Elapsed::new());
            let scheduled = Scheduled::start(clock.clone(), tasks)?;
            (Driver::Wall(clock), Some(scheduled))
        }
    };
    let result = drive(
        net,
        catalog,
        &config.drive(),
        &parts.shared,
        Some(&nav_reader),
        elink,
        &mut driver,
        observer,
    );
    // The tasks stop whatever happened.
    let tasks = match (driver, scheduled) {
        (_, Some(s)) => s.stop(),
        (Driver::Lockstep(l), None) => Ok((l.finish().tasks, Vec::new())),
        (Driver::Wall(_), None) => Ok((Vec::new(), Vec::new())),
    };
    let (outcome, end, state, stats) = result?;
    let (tasks, notes) = tasks?;
    let final_sample = parts
        .shared
        .sample(end, fresh_nav(&nav_reader, end), Vec::new())
        .ok_or_else(|| RunError::NoTruth("the simulation gave none".into()))?;
    let world = state.world(
        &final_sample,
        config.scenario.recovery,
        parts.shared.faults(),
    );
    drop(parts);
    Ok(state.finish(
        report::Finish {
            outcome,
            end,
            wall: wall.elapsed(),
            player: stats,
            tasks,
            notes,
            realtime: config.timing == Timing::RealTime,
        },
        world,
    ))
}
