//! The arm architecture as a periodic task: actions in and events out over the AAL's
//! iceoryx2 link; the vehicle's pose from the vehicle's navigation on the blackboard.

use aal::ArchitectureLink;
use blackboard::BoardReader;
use blackboard::schema::{NavRecord, TargetRecord};
use mission::Nanos;
use runtime::{Periodic, Release, Step};

use crate::PRIMITIVES;
use crate::architecture::ArmArchitecture;
use crate::io::{ArmIo, Seen, VehiclePose};

/// The arm architecture's periodic task.
pub struct ArmTask<Io: ArmIo + Send> {
    arch: ArmArchitecture,
    link: ArchitectureLink,
    io: Io,
    nav: BoardReader<NavRecord>,
    target: Option<BoardReader<TargetRecord>>,
    period: Nanos,
    /// Transport errors seen (the task goes on; the executive sees silence).
    pub errors: u64,
}

impl<Io: ArmIo + Send> ArmTask<Io> {
    /// The task: `arch` behind `link`, driving `io` every `period` ns, reading the vehicle's
    /// navigation from `nav`.
    pub fn new(
        arch: ArmArchitecture,
        link: ArchitectureLink,
        io: Io,
        nav: BoardReader<NavRecord>,
        period: Nanos,
    ) -> Self {
        Self {
            arch,
            link,
            io,
            nav,
            target: None,
            period,
            errors: 0,
        }
    }

    /// Also refines `ReachTarget`'s target with the vehicle camera's detections from
    /// `target` (fresh ones only: the reader's age limit).
    pub fn with_target(mut self, target: BoardReader<TargetRecord>) -> Self {
        self.target = Some(target);
        self
    }

    /// The primitives it announces.
    pub fn primitives() -> Vec<&'static str> {
        PRIMITIVES.iter().map(|s| s.name).collect()
    }
}

impl<Io: ArmIo + Send> Periodic for ArmTask<Io> {
    fn name(&self) -> &str {
        "arm"
    }

    fn period(&self) -> Nanos {
        self.period
    }

    fn step(&mut self, release: &Release) -> Step {
        let now = release.at;
        let (actions, errors) = self.link.drain();
        self.errors += errors;
        let mut events = Vec::new();
        for action in actions {
            events.extend(self.arch.handle(now, &action, &mut self.io));
        }
        // A stale or never-written estimate is no pose: the reach primitives then fail with
        // their reason rather than aim with an old one.
        let seen = self
            .target
            .as_ref()
            .and_then(|t| t.read(now).fresh().copied())
            .map(|v| Seen {
                position: v.position,
                orientation: v.orientation,
            });
        let r = self.nav.read(now);
        let pose = r.fresh().filter(|n| n.valid == 1).map(|n| VehiclePose {
            position: n.position,
            rpy: n.rpy,
            altitude: (!n.altitude.is_nan()).then_some(n.altitude),
            target: seen,
        });
        events.extend(self.arch.step(now, &mut self.io, pose.as_ref()));
        self.errors += self.link.finish_cycle(events);
        Step::Continue
    }
}
