//! How a run is set up: its configuration, its errors, the timing, a scenario file with
//! its mission parameters.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use arm::ArmPrimitiveParams;
use mcs::ExecError;
use mission::Nanos;
use sim::{Scenario, VehicleDescription};
use vehicle::PrimitiveParams;

/// How a run is set up.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// The world, its sensors and its faults.
    pub scenario: Scenario,
    /// The vehicle (and arm) description.
    pub vehicle: VehicleDescription,
    /// Simulated-time limit (s): a mission still running then is reported as such.
    pub limit: f64,
    /// How often the observer gets a [`crate::Sample`] (ns of simulated time).
    pub sample_period: Nanos,
    /// The executive's period in lockstep (ns): events are handled and timers expire at
    /// this resolution.
    pub executive_period: Nanos,
    /// The vehicle architecture's control period (ns).
    pub vehicle_period: Nanos,
    /// The arm architecture's control period (ns).
    pub arm_period: Nanos,
    /// The vehicle's primitive parameters.
    pub vehicle_primitives: PrimitiveParams,
    /// The arm's primitive parameters.
    pub arm_primitives: ArmPrimitiveParams,
    /// Lockstep simulated time (the default) or wall-clock deadlines.
    pub timing: Timing,
    /// How long the executive waits for the architectures' hellos (wall clock).
    pub hello_timeout: Duration,
    /// For the executive of a distributed run ([`crate::run_executive`]): an architecture
    /// heard from neither an event nor a heartbeat for this long (wall clock) is silent, and
    /// its running primitives fail as if it had died (`None`: only a dead process is a
    /// fault). Across hosts, a lost link is seen this way.
    pub silence: Option<Duration>,
    /// Set from elsewhere (a Ctrl-C handler) to stop the run: it ends as
    /// [`crate::RunOutcome::Interrupted`], with its report.
    pub stop: Option<Arc<AtomicBool>>,
}

impl RunConfig {
    /// The defaults around `scenario` and `vehicle`: 10 Hz vehicle control, 20 Hz arm
    /// control, a 10 ms executive, samples at 10 Hz, one simulated hour at most.
    pub fn new(scenario: Scenario, vehicle: VehicleDescription) -> Self {
        Self {
            scenario,
            vehicle,
            limit: 3600.0,
            sample_period: 100_000_000,
            executive_period: 10_000_000,
            vehicle_period: 100_000_000,
            arm_period: 50_000_000,
            vehicle_primitives: PrimitiveParams::default(),
            arm_primitives: ArmPrimitiveParams::default(),
            stop: None,
            timing: Timing::Lockstep,
            hello_timeout: Duration::from_secs(5),
            silence: None,
        }
    }
}

/// Why a run could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario or the vehicle description is invalid.
    #[error("the simulation cannot be built: {0}")]
    Sim(#[from] sim::Error),
    /// The mission needs what the architectures do not provide, has unbound parameters, or
    /// the executive failed.
    #[error(transparent)]
    Executive(#[from] ExecError),
    /// The AAL could not be set up.
    #[error(transparent)]
    Aal(#[from] aal::Error),
    /// The blackboard could not be set up.
    #[error(transparent)]
    Blackboard(#[from] blackboard::Error),
    /// A task could not be scheduled.
    #[error(transparent)]
    Runtime(#[from] runtime::Error),
    /// The vehicle has no arm but the run needs one.
    #[error("the vehicle description has no arm")]
    NoArm,
    /// The arm's mount is rotated, which the arm architecture's model does not represent.
    #[error(
        "the vehicle description's arm mount is rotated (mount_rpy); the arm architecture models a translated mount only"
    )]
    ArmMount,
    /// The simulator's wire (sensor readings, actuator commands) failed.
    #[error("the simulator's wire: {0}")]
    Transport(String),
    /// No ground truth from the simulator (a distributed run whose simulator node is not
    /// there).
    #[error("no ground truth from the simulator: {0}")]
    NoTruth(String),
}

/// How a run schedules its tasks.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum Timing {
    /// Simulated time, as fast as the CPU allows, deterministic.
    #[default]
    Lockstep,
    /// Wall-clock deadlines (`runtime::RealTime`: a thread per task, SCHED_FIFO and
    /// mlockall when granted); the executive waits for events on the AAL. The report has
    /// each task's lateness.
    RealTime,
}

/// A scenario file: the simulator's [`Scenario`] and, in an optional `[mission.params]`
/// table, mission parameters the scenario needs (a shorter `MISSION_TIMEOUT`, the object
/// where the scenario puts it). They bind over a parameters file, under `--param`.
#[derive(Clone, Debug)]
pub struct ScenarioFile {
    /// The world.
    pub scenario: Scenario,
    /// Parameters it binds.
    pub params: std::collections::BTreeMap<String, String>,
}

/// Why a scenario file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Not TOML, or a bad `[mission]` table.
    #[error("scenario {origin}: {why}")]
    File {
        /// The file.
        origin: String,
        /// Why.
        why: String,
    },
    /// The simulator refused it.
    #[error("scenario {origin}{}: {source}", if *.rewritten { " (without its [mission] table)" } else { "" })]
    Sim {
        /// The file.
        origin: String,
        /// The positions in the error refer to the file without `[mission]`.
        rewritten: bool,
        /// Why.
        source: sim::Error,
    },
}

impl ScenarioFile {
    /// Reads a scenario file; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let file = |why: String| ScenarioError::File {
            origin: origin.to_owned(),
            why,
        };
        let mut table: toml::Table = text.parse().map_err(|e| file(format!("{e}")))?;
        let Some(mission) = table.remove("mission") else {
            let scenario = Scenario::from_toml(text).map_err(|source| ScenarioError::Sim {
                origin: origin.to_owned(),
                rewritten: false,
                source,
            })?;
            return Ok(Self {
                scenario,
                params: Default::default(),
            });
        };
        let toml::Value::Table(mut mission) = mission else {
            return Err(file("`mission` must be a table".into()));
        };
        let params = match mission.remove("params") {
            None => toml::Table::new(),
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(file("`mission.params` must be a table".into())),
        };
        if let Some(k) = mission.keys().next() {
            return Err(file(format!(
                "unknown key `mission.{k}` (the [mission] table holds `params`)"
            )));
        }
        let params =
            mcl::params_from_table(params, &format!("{origin} [mission.params]")).map_err(file)?;
        let rest = toml::to_string(&table).map_err(|e| file(e.to_string()))?;
        let scenario = Scenario::from_toml(&rest).map_err(|source| ScenarioError::Sim {
            origin: origin.to_owned(),
            rewritten: true,
            source,
        })?;
        Ok(Self { scenario, params })
    }
}
