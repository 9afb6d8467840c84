//! The drive loop: the executive stepped (lockstep) or event-driven (wall clock) round by
//! round, each round's notices, trace, marking, faults, readings, images and samples told to
//! the observer, until the mission ends, the limit, or a stop; then the last round's actions
//! given the time to reach the architectures.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use aal::ExecutiveLink;
use blackboard::BoardReader;
use mcl::Catalog;
use mcs::{Executive, FaultPolicy, Notice};
use mission::{Input, Nanos, TaskId, Verb};
use petri::CertifiedNet;
use petri::Net;
use petri::player::{Outcome, TraceEntry};
use runtime::Lockstep;
use vehicle::NavRecord;

use crate::report;
use crate::{
    ImageSample, Observer, Record, RecordKind, RunConfig, RunError, RunOutcome, Sample, call,
};

/// What the run loop tells the observer each round.
struct Rounds<'a> {
    net: &'a Net,
    state: report::Builder,
    seen: usize,
    faults_seen: usize,
    next_sample: Nanos,
    sample_period: Nanos,
    /// The camera, for the images' samples.
    camera: Option<camera::Camera>,
    /// Images waiting for the navigation record after their stamp.
    frames: Vec<sim::Frame>,
    /// The last two navigation records (stamp, record), older first.
    navs: Vec<(Nanos, NavRecord)>,
}

/// The record between `a` and `b` at `t` (positions and velocities linear, angles along
/// the shorter way).
fn interpolate(a: &(Nanos, NavRecord), b: &(Nanos, NavRecord), t: Nanos) -> NavRecord {
    let span = b.0.saturating_sub(a.0);
    if span == 0 {
        return b.1;
    }
    let f = (t.saturating_sub(a.0) as f64 / span as f64).clamp(0.0, 1.0);
    let lerp = |x: f64, y: f64| x + f * (y - x);
    let angle = |x: f64, y: f64| {
        let d =
            (y - x + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        x + f * d
    };
    let mut r = b.1;
    for k in 0..3 {
        r.position[k] = lerp(a.1.position[k], b.1.position[k]);
        r.velocity[k] = lerp(a.1.velocity[k], b.1.velocity[k]);
        r.rpy[k] = angle(a.1.rpy[k], b.1.rpy[k]);
        r.position_sigma[k] = lerp(a.1.position_sigma[k], b.1.position_sigma[k]);
    }
    r.altitude = lerp(a.1.altitude, b.1.altitude);
    r
}

impl Rounds<'_> {
    /// The images whose navigation is known (a record at or after their stamp), or all of
    /// them at the end, to the observer.
    fn images(
        &mut self,
        view: &dyn WorldView,
        nav_reader: &BoardReader<NavRecord>,
        camera: camera::Camera,
        now: Nanos,
        finished: bool,
        observer: &mut dyn Observer,
    ) {
        self.frames.extend(view.take_frames());
        let read = nav_reader.read(now);
        if let Some(n) = read.fresh() {
            let stamp = read.header().stamp;
            if self.navs.last().is_none_or(|(t, _)| *t < stamp) {
                self.navs.push((stamp, *n));
                if self.navs.len() > 2 {
                    self.navs.remove(0);
                }
            }
        }
        let newest = self.navs.last().map(|(t, _)| *t);
        let mut kept = Vec::new();
        for frame in std::mem::take(&mut self.frames) {
            let known = newest.is_some_and(|t| t >= frame.stamp);
            if !known && !finished {
                kept.push(frame);
                continue;
            }
            let nav = match self.navs.as_slice() {
                [a, b] if a.0 <= frame.stamp => Some(interpolate(a, b, frame.stamp)),
                [.., b] if finished || b.0 == frame.stamp => Some(b.1),
                // The record before the image is older than the last two.
                [a, ..] => Some(a.1),
                [] => None,
            };
            observer.image(&ImageSample { frame, nav, camera });
        }
        self.frames = kept;
    }

    fn observe(
        &mut self,
        exec: &mut Executive<'_>,
        view: &dyn WorldView,
        nav_reader: Option<&BoardReader<NavRecord>>,
        now: Nanos,
        finished: bool,
        observer: &mut dyn Observer,
    ) {
        let net = self.net;
        // The faults injected since the last round first: they happened before what the
        // executive did about them (a leak, then the monitor that saw it).
        let faults = view.faults();
        for (at, fault) in faults.iter().skip(self.faults_seen) {
            observer.record(&Record {
                t: *at,
                kind: RecordKind::Fault {
                    fault: fault.clone(),
                },
            });
        }
        self.faults_seen = self.faults_seen.max(faults.len());
        // The executive's notices and trace since the last round, as records (the notices
        // first: they carry the reasons of the events in the trace).
        for notice in exec.take_notices() {
            if let Some(r) = self.state.notice(now, notice) {
                observer.record(&r);
            }
        }
        let trace = exec.player().trace();
        let mut fired = false;
        for entry in &trace[self.seen..] {
            fired |= matches!(entry, TraceEntry::Fired { .. });
            for r in self.state.trace(net, entry) {
                observer.record(&r);
            }
        }
        self.seen = trace.len();
        if fired {
            let marked: Vec<petri::PlaceId> = exec.player().marking().iter().collect();
            let places = marked.iter().map(|&p| net.place_name(p)).collect();
            let ids = marked.iter().map(|p| p.index() as u32).collect();
            observer.record(&Record {
                t: now,
                kind: RecordKind::Marking { places, ids },
            });
        }
        for r in view.take_readings() {
            observer.reading(&r);
        }
        if let (Some(reader), Some(camera)) = (nav_reader, self.camera) {
            self.images(view, reader, camera, now, finished, observer);
        }
        if now >= self.next_sample || finished {
            let active = exec
                .player()
                .active_tasks()
                .into_iter()
                .map(|t| call(net, t))
                .collect();
            let nav = nav_reader.and_then(|r| fresh_nav(r, now));
            if let Some(s) = view.sample(now, nav, active) {
                self.state.sample(&s);
                observer.sample(&s);
            }
            self.next_sample = now + self.sample_period;
        }
    }
}

/// How the executive's time goes.
pub(crate) enum Driver {
    /// Simulated time: the executive steps the lockstep scheduler.
    Lockstep(Lockstep),
    /// Wall-clock time (the tasks run on their own threads, here or in another process).
    Wall(Arc<runtime::Elapsed>),
}

pub(crate) type Driven = (
    RunOutcome,
    Nanos,
    report::Builder,
    petri::player::PlayerStats,
);

/// What the drive loop needs of a run's configuration.
pub(crate) struct Drive {
    pub(crate) limit: f64,
    pub(crate) sample_period: Nanos,
    pub(crate) executive_period: Nanos,
    /// How long the architectures need to take the last round's actions (their longest
    /// period).
    pub(crate) settle: Nanos,
    pub(crate) hello_timeout: Duration,
    pub(crate) stop: Option<Arc<AtomicBool>>,
    /// The camera, for the images' samples (none without a simulated world).
    pub(crate) camera: Option<camera::Camera>,
}

impl RunConfig {
    pub(crate) fn drive(&self) -> Drive {
        Drive {
            limit: self.limit,
            sample_period: self.sample_period,
            executive_period: self.executive_period,
            settle: self.vehicle_period.max(self.arm_period),
            hello_timeout: self.hello_timeout,
            stop: self.stop.clone(),
            camera: Some(sim::camera_of(&self.vehicle.vehicle.camera)),
        }
    }
}

/// The executive's loop over the scheduled tasks.
#[allow(clippy::too_many_arguments)]
pub(crate) fn drive(
    net: &CertifiedNet,
    catalog: &Catalog,
    config: &Drive,
    view: &dyn WorldView,
    nav_reader: Option<&BoardReader<NavRecord>>,
    elink: ExecutiveLink,
    driver: &mut Driver,
    observer: &mut dyn Observer,
) -> Result<Driven, RunError> {
    let now_of = |d: &Driver| match d {
        Driver::Lockstep(l) => l.now(),
        Driver::Wall(clock) => runtime::Clock::now(&**clock),
    };
    let mut exec = Executive::new(
        net,
        catalog,
        elink,
        config.hello_timeout,
        FaultPolicy::default(),
    )?;
    let t0 = now_of(driver);
    observer.mission(net, t0);
    let mut rounds = Rounds {
        net: net.net(),
        state: report::Builder::new(t0),
        seen: 0,
        faults_seen: 0,
        next_sample: t0,
        sample_period: config.sample_period,
        camera: config.camera,
        frames: Vec::new(),
        navs: Vec::new(),
    };
    exec.start(t0)?;
    // Saturating: a limit beyond the clock's range is no limit, never an overflow.
    let limit = t0.saturating_add((config.limit.max(0.0) * 1e9) as Nanos);
    let outcome = loop {
        let (now, finished) = match driver {
            Driver::Lockstep(l) => {
                let now = l.now();
                (now, exec.step(now)?)
            }
            Driver::Wall(clock) => {
                // Event-driven for one executive period, then observed.
                let until = runtime::Clock::now(&**clock) + config.executive_period;
                let f = exec.run(&**clock, Some(until))?;
                (runtime::Clock::now(&**clock), f)
            }
        };
        rounds.observe(
            &mut exec,
            view,
            nav_reader,
            now,
            finished.is_some(),
            observer,
        );
        if let Some(o) = finished {
            break match o {
                Outcome::Ok => RunOutcome::Ok,
                Outcome::Fail => RunOutcome::Fail,
                Outcome::Aborted => RunOutcome::Aborted,
            };
        }
        if now >= limit {
            break RunOutcome::TimeLimit;
        }
        if config
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            break RunOutcome::Interrupted;
        }
        if let Driver::Lockstep(l) = driver {
            l.run_until(now + config.executive_period);
        }
    };
    let end = now_of(driver);
    if matches!(
        outcome,
        RunOutcome::Ok | RunOutcome::Fail | RunOutcome::Aborted
    ) {
        // The round that ended the mission dispatched its last actions (`disable Surface`,
        // `Vehicle(OFF)`): published and woken for, they are taken by each architecture at
        // its next release, which must come before the tasks stop.
        let settle = config.settle;
        match driver {
            Driver::Lockstep(l) => {
                l.run_until(end + settle);
            }
            Driver::Wall(_) => std::thread::sleep(std::time::Duration::from_nanos(settle)),
        }
    }
    observer.record(&Record {
        t: end,
        kind: RecordKind::End { outcome },
    });
    let stats = exec.player().stats().clone();
    Ok((outcome, end, rounds.state, stats))
}

/// Where the observer's ground truth comes from: the simulation in this process, or the
/// simulator's `TRUTH` record on the blackboard (a distributed run).
pub(crate) trait WorldView {
    /// The world at `t`, with the estimate and the running primitives; `None` before the
    /// first truth.
    fn sample(&self, t: Nanos, nav: Option<NavRecord>, active: Vec<String>) -> Option<Sample>;
    /// The faults injected so far: (when, which).
    fn faults(&self) -> Vec<(Nanos, String)>;
    /// The sensor readings since the last call, if the world keeps them.
    fn take_readings(&self) -> Vec<sim::Reading> {
        Vec::new()
    }
    /// The camera's images since the last call, if the world keeps them.
    fn take_frames(&self) -> Vec<sim::Frame> {
        Vec::new()
    }
}

/// The navigation record on the blackboard, if fresh.
pub(crate) fn fresh_nav(reader: &BoardReader<NavRecord>, t: Nanos) -> Option<NavRecord> {
    reader.read(t).fresh().copied()
}

/// How an input or a verb reads in a record.
pub(crate) fn verb_name(v: Verb) -> &'static str {
    match v {
        Verb::Enable => "enable",
        Verb::Disable => "disable",
        Verb::Execute => "execute",
    }
}

pub(crate) fn event_of(input: &Input) -> Option<(TaskId, &str)> {
    match input {
        Input::Event { task, event } => Some((*task, event)),
        Input::Operator { .. } => None,
    }
}

pub(crate) fn notice_text(notice: &Notice) -> Option<String> {
    match notice {
        Notice::Fault { fault, failed } => Some(format!("{fault} ({failed} primitives failed)")),
        Notice::Operator { command, who } => Some(format!("operator {who}: {command:?}")),
        // The trace has these as actions already.
        Notice::Command { .. } | Notice::Event { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_images_navigation_is_interpolated_between_the_records_around_it() {
        let rec = |n: f64, yaw: f64| NavRecord {
            position: [n, 2.0 * n, 9.0],
            rpy: [0.0, 0.0, yaw],
            altitude: 2.0 + n,
            ..NavRecord::default()
        };
        let pi = std::f64::consts::PI;
        let a = (1_000, rec(0.0, pi - 0.1));
        let b = (1_100, rec(1.0, -pi + 0.1));
        // A quarter of the way: positions a quarter along, the heading across ±π the short
        // way (0.05 rad past π - 0.1, not through zero).
        let r = interpolate(&a, &b, 1_025);
        assert!((r.position[0] - 0.25).abs() < 1e-12 && (r.position[1] - 0.5).abs() < 1e-12);
        assert!((r.altitude - 2.25).abs() < 1e-12);
        assert!((r.rpy[2] - (pi - 0.05)).abs() < 1e-12, "{}", r.rpy[2]);
        // At either end, that record; outside them, clamped.
        assert_eq!(interpolate(&a, &b, 1_000).position, a.1.position);
        assert_eq!(interpolate(&a, &b, 1_200).position, b.1.position);
    }
}
