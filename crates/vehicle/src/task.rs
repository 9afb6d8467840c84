//! The vehicle architecture as a periodic task: actions in and events out over the AAL's
//! iceoryx2 link, the navigation estimate out on the blackboard.

use aal::ArchitectureLink;
use blackboard::BoardWriter;
pub use blackboard::schema::{NAV, NavRecord, TARGET, TargetRecord};
use mission::Nanos;
use runtime::{Periodic, Release, Step};

use crate::PRIMITIVES;
use crate::architecture::VehicleArchitecture;
use crate::io::VehicleIo;
use crate::navigator::{Mode, NavState};

impl From<&NavState> for NavRecord {
    fn from(n: &NavState) -> Self {
        Self {
            position: n.position,
            velocity: n.velocity,
            rpy: n.rpy,
            position_sigma: n.position_sigma,
            altitude: n.altitude.unwrap_or(f64::NAN),
            usbl: u32::from(n.mode == Mode::Usbl),
            valid: u32::from(n.valid),
        }
    }
}

/// The vehicle architecture's periodic task.
pub struct VehicleTask<Io: VehicleIo + Send> {
    arch: VehicleArchitecture,
    link: ArchitectureLink,
    io: Io,
    period: Nanos,
    nav: Option<BoardWriter<NavRecord>>,
    target: Option<BoardWriter<TargetRecord>>,
    /// Transport errors seen (the task goes on; the executive sees silence).
    pub errors: u64,
}

impl<Io: VehicleIo + Send> VehicleTask<Io> {
    /// The task: `arch` behind `link`, driving `io` every `period` ns, publishing its
    /// navigation on `nav` if given.
    pub fn new(
        arch: VehicleArchitecture,
        link: ArchitectureLink,
        io: Io,
        period: Nanos,
        nav: Option<BoardWriter<NavRecord>>,
    ) -> Self {
        Self {
            arch,
            link,
            io,
            period,
            nav,
            target: None,
            errors: 0,
        }
    }

    /// Also publishes the camera's detections, placed on the seabed, on `target`.
    pub fn with_target(mut self, target: BoardWriter<TargetRecord>) -> Self {
        self.target = Some(target);
        self
    }

    /// The primitives it announces (the names of [`PRIMITIVES`]).
    pub fn primitives() -> Vec<&'static str> {
        PRIMITIVES.iter().map(|s| s.name).collect()
    }

    /// The architecture (tests, logs).
    pub fn architecture(&self) -> &VehicleArchitecture {
        &self.arch
    }
}

impl<Io: VehicleIo + Send> Periodic for VehicleTask<Io> {
    fn name(&self) -> &str {
        "vehicle"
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
        self.arch
            .set_executive_silence(self.link.executive_silence());
        events.extend(self.arch.step(now, &mut self.io));
        self.errors += self.link.finish_cycle(events);
        if let (Some(w), Some(n)) = (&mut self.nav, self.arch.navigation()) {
            w.publish(now, NavRecord::from(&n));
        }
        if let (Some(w), Some(d)) = (&mut self.target, self.arch.target()) {
            w.publish(
                d.stamp,
                TargetRecord {
                    position: d.position,
                    orientation: d.orientation,
                    size: d.size,
                },
            );
        }
        Step::Continue
    }
}
