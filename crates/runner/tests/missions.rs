//! The shipped mission end to end against the shipped scenarios (`missions/scenarios/`), in
//! lockstep: what each scenario says should happen, happens.

use std::collections::BTreeMap;
use std::path::Path;

use blackboard::Domain;
use runner::{Observer, Record, RecordKind, Report, RunConfig, RunOutcome, ScenarioFile, SpanEnd};
use sim::VehicleDescription;

const PARAMS: &str = include_str!("../../../missions/object_recovery.params.toml");

#[derive(Default)]
struct Lines {
    lines: Vec<String>,
    records: Vec<Record>,
}

impl Observer for Lines {
    fn record(&mut self, r: &Record) {
        if let Some(l) = r.line() {
            self.lines.push(format!("{:8.2} {l}", r.t as f64 * 1e-9));
        }
        if !matches!(
            r.kind,
            RecordKind::Fired { .. } | RecordKind::Marking { .. }
        ) {
            self.records.push(r.clone());
        }
    }
}

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Runs `mission` (a path from the repository's root) against `scenario`
/// (`missions/scenarios/NAME.toml`), with the shipped parameters, the scenario's, then
/// `params`.
fn run_with(mission: &str, scenario: &str, params: &[(&str, &str)]) -> (Report, Lines) {
    run_on(
        VehicleDescription::girona500_arm5e(),
        mission,
        scenario,
        params,
    )
}

/// [`run_with`] for the vehicle `description`.
fn run_on(
    description: VehicleDescription,
    mission: &str,
    scenario: &str,
    params: &[(&str, &str)],
) -> (Report, Lines) {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let path = root().join(format!("missions/scenarios/{scenario}.toml"));
    let text = std::fs::read_to_string(&path).expect("scenario file");
    let file = ScenarioFile::parse(&text, scenario).expect("scenario");
    let mut binds: BTreeMap<String, String> =
        mcl::params_from_toml(PARAMS, "params").expect("params");
    binds.extend(file.params);
    for (k, v) in params {
        binds.insert((*k).into(), (*v).into());
    }
    let src = std::fs::read_to_string(root().join(mission)).expect("mission");
    let compiled = mcl::compile_source(&src, &catalog, &binds).expect("compiles");
    let domain = Domain::isolated(scenario);
    let config = RunConfig::new(file.scenario, description);
    let mut lines = Lines::default();
    let report = runner::run(&compiled.net, &catalog, &domain, &config, &mut lines).expect("runs");
    for l in &lines.lines {
        println!("{l}");
    }
    println!("{}", report.text());
    (report, lines)
}

fn run(scenario: &str) -> (Report, Lines) {
    run_with("missions/object_recovery.mcl", scenario, &[])
}

fn ended_with(report: &Report, primitive: &str, event: &str) -> bool {
    report
        .spans_of(primitive)
        .any(|s| matches!(&s.ended, SpanEnd::Event { event: e, .. } if e == event))
}

/// The catch block's reaction: the alarm ended its monitor ok, every primitive running then
/// was disabled at that instant, AbortMission surfaced the vehicle; the report says so.
fn aborted_by(report: &Report, alarm: &str, alarm_ended: &SpanEnd) {
    // try-catch-do ends with its do block's outcome: AbortMission() ends ok.
    assert_eq!(report.outcome, RunOutcome::Ok);
    let a = report.spans_of(alarm).next().expect("the alarm ran");
    let m = report
        .safety_measures
        .as_ref()
        .expect("the safety measures ran");
    assert_eq!(m.trigger, a.call);
    assert!((m.at - a.end).abs() < 1e-9, "{m:?} {a:?}");
    assert_eq!(&a.ended, alarm_ended, "{a:?}");
    let t = a.end;
    for s in &report.timeline {
        let running_then = s.start < t && s.end >= t && s.ended != SpanEnd::Executed;
        if running_then && s.task != a.task {
            assert_eq!(s.ended, SpanEnd::Disabled, "{s:?} at the alarm {t}");
            assert!(s.end - t < 0.05, "{s:?} disabled {} s late", s.end - t);
        }
    }
    let abort = report
        .spans_of("AbortMission")
        .next()
        .expect("AbortMission ran");
    assert!(abort.start - t < 0.05, "{abort:?}");
    assert!(
        matches!(&abort.ended, SpanEnd::Event { event, .. } if event == "ok"),
        "{abort:?}"
    );
    assert!(
        report.world.final_state.vehicle[2] < 0.6,
        "surfaced: {:?}",
        report.world.final_state
    );
    // Nothing of the mission's own finalisation ran after the alarm.
    for s in &report.timeline {
        assert!(
            s.start <= t || s.call == abort.call,
            "{s:?} started after the alarm at {t}"
        );
    }
}

#[test]
fn nominal() {
    let (report, lines) = run("nominal");
    assert_eq!(report.outcome, RunOutcome::Ok);
    // The object held by the vehicle at the recovery point on the surface.
    let f = &report.world.final_state;
    assert!(f.object_held, "{f:?}");
    // At the surface: Goto holds the depth Surface() left (0.5 m) and sags a little under
    // the object's weight; within half the hull's height.
    assert!(f.vehicle[2] < 1.0, "not at the surface: {f:?}");
    assert!(f.from_recovery < 1.5, "not at the recovery point: {f:?}");
    let o = f.object.expect("object");
    assert!(
        (o[0] - f.vehicle[0]).hypot(o[1] - f.vehicle[1]) < 2.0,
        "the object is not with the vehicle: {f:?}"
    );
    // Every phase ran once and ended ok.
    for p in [
        "AchieveAltitude",
        "SearchObject",
        "ReachTarget",
        "Grasp",
        "TakeObject",
    ] {
        let spans: Vec<_> = report.spans_of(p).collect();
        assert_eq!(spans.len(), 1, "{p}: {spans:?}");
        assert!(ended_with(&report, p, "ok"), "{p}: {spans:?}");
    }
    // Surfaced before the return and again at the recovery point.
    let surfaces: Vec<_> = report.spans_of("Surface").collect();
    assert_eq!(surfaces.len(), 2, "{surfaces:?}");
    assert!(
        surfaces
            .iter()
            .all(|s| matches!(&s.ended, SpanEnd::Event { event, .. } if event == "ok")),
        "{surfaces:?}"
    );
    // The navigator starts from its GPS fix at the surface (σ 0.5 m per axis), not from the
    // truth: the largest error is that fix's, before the first USBL fixes correct it; over
    // the mission and at its end the error is the USBL's.
    let n = &report.world.navigation_error;
    assert!(n.max < 2.0, "{n:?}");
    assert!(n.mean < 0.05 && n.last < 0.05, "{n:?}");
    assert!(lines.lines.iter().any(|l| l.contains("mission ok")));
}

#[test]
fn the_vehicle_finds_and_takes_the_object_with_another_camera_in_its_description() {
    // A narrower camera mounted elsewhere: the simulator renders with it and the vehicle
    // architecture places detections and spaces its search with it (one description).
    let mut d = VehicleDescription::girona500_arm5e();
    d.vehicle.camera = sim::CameraParams {
        position: [0.4, 0.05, 0.45],
        resolution: [800.0, 600.0],
        hfov: 55f64.to_radians(),
        ..sim::CameraParams::default()
    };
    let (report, _) = run_on(d, "missions/object_recovery.mcl", "nominal", &[]);
    assert_eq!(report.outcome, RunOutcome::Ok);
    assert!(
        report.world.final_state.object_held,
        "{:?}",
        report.world.final_state
    );
    assert!(ended_with(&report, "SearchObject", "ok"));
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let (a, la) = run("nominal");
    let (b, lb) = run("nominal");
    assert_eq!(la.records, lb.records);
    assert_eq!(a.timeline, b.timeline);
    assert_eq!(a.world.final_state, b.world.final_state);
}

#[test]
fn a_water_leak_aborts_the_mission_and_surfaces() {
    let (report, lines) = run("water_leak");
    aborted_by(
        &report,
        "WaterLeakage",
        &SpanEnd::Event {
            event: "ok".into(),
            reason: String::new(),
        },
    );
    let leak = report.spans_of("WaterLeakage").next().expect("ran");
    // The leak is injected at 120 s of simulated time; the mission started 0.2 s in, and the
    // safety monitor samples at 1 Hz.
    assert!((leak.end - 120.0).abs() < 1.5, "{leak:?}");
    assert!(
        lines
            .lines
            .iter()
            .any(|l| l.contains("FAULT leak injected"))
    );
}

#[test]
fn a_low_battery_aborts_the_mission_and_surfaces() {
    let (report, _) = run("low_battery");
    aborted_by(
        &report,
        "LowBattery",
        &SpanEnd::Event {
            event: "ok".into(),
            reason: String::new(),
        },
    );
}

#[test]
fn the_mission_timeout_aborts_the_mission_and_surfaces() {
    let (report, _) = run("mission_timeout");
    aborted_by(&report, "Timeout", &SpanEnd::Expired);
    let t = report.spans_of("Timeout").next().expect("ran");
    assert!((t.end - t.start - 100.0).abs() < 0.05, "{t:?}");
}

#[test]
fn the_navigation_mode_follows_the_usbl_heartbeat() {
    let (report, lines) = run("usbl_intermittent");
    assert_eq!(report.outcome, RunOutcome::Ok);
    // Mode changes, in order, with their times.
    let modes: Vec<(f64, String)> = lines
        .records
        .iter()
        .filter_map(|r| match &r.kind {
            RecordKind::Action {
                verb: "execute",
                call,
                ..
            } if call.starts_with("Mode(") => Some((r.t as f64 * 1e-9, call.clone())),
            _ => None,
        })
        .collect();
    let dr = |from: f64, to: f64| {
        modes
            .iter()
            .any(|(t, c)| *t > from && *t < to && c == "Mode(DEAD_RECKONING)")
    };
    let usbl_after = |from: f64, to: f64| {
        modes
            .iter()
            .any(|(t, c)| *t > from && *t < to && c == "Mode(USBL)")
    };
    // Outages 15–35 s and 45–60 s; TIMEOUT = 5 s; fixes every 1.5 s.
    assert!(dr(15.0, 22.0), "{modes:?}");
    assert!(!usbl_after(22.0, 35.0), "{modes:?}");
    assert!(usbl_after(35.0, 40.0), "{modes:?}");
    assert!(dr(45.0, 52.0), "{modes:?}");
    assert!(!usbl_after(52.0, 60.0), "{modes:?}");
    assert!(usbl_after(60.0, 65.0), "{modes:?}");
    // Between the outages, fixes keep the mode USBL.
    assert!(!dr(40.0, 45.0), "{modes:?}");
}

#[test]
fn an_object_slipping_during_take_object_is_grasped_again() {
    let (report, _) = run("object_slip");
    let slip = report
        .world
        .faults
        .first()
        .expect("the slip was injected")
        .0;
    let takes: Vec<_> = report.spans_of("TakeObject").collect();
    // The slip came while the first TakeObject() lifted the object, which failed it; the
    // attempt failed, the object was placed again (a second SearchObject) and the next
    // attempt took it.
    assert!(
        takes[0].start < slip && slip <= takes[0].end,
        "{takes:?} slip at {slip}"
    );
    assert_eq!(
        takes[0].ended,
        SpanEnd::Event {
            event: "fail".into(),
            reason: "object lost".into()
        },
        "{takes:?}"
    );
    assert!(report.spans_of("SearchObject").count() >= 2);
    // Reached and grasped again, and taken in the end.
    assert!(takes.len() >= 2, "{takes:?}");
    assert!(
        matches!(&takes[takes.len() - 1].ended, SpanEnd::Event { event, .. } if event == "ok"),
        "{takes:?}"
    );
    assert!(report.spans_of("ReachTarget").count() >= 2);
    assert!(report.spans_of("Grasp").count() >= 2);
    assert_eq!(report.outcome, RunOutcome::Ok);
    assert!(report.world.final_state.object_held);
    assert!(report.world.final_state.vehicle[2] < 1.0);
}

#[test]
fn without_an_object_the_search_flies_its_pattern_and_the_mission_fails_surfaced() {
    let (report, _) = run("no_object");
    assert_eq!(report.outcome, RunOutcome::Fail);
    let s = report.spans_of("SearchObject").next().expect("searched");
    match &s.ended {
        SpanEnd::Event { event, reason } => {
            assert_eq!(event, "fail");
            assert!(
                reason.starts_with("no matching target within 3.5 m of")
                    && reason.ends_with("the search pattern is done"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(report.spans_of("ReachTarget").next().is_none());
    // The failure ends with the vehicle surfaced, through the mission's own Surface().
    assert!(report.safety_measures.is_none());
    assert!(ended_with(&report, "Surface", "ok"));
    assert!(
        report.world.final_state.vehicle[2] < 1.0,
        "{:?}",
        report.world.final_state
    );
}

#[test]
fn the_paper_loop_as_printed_takes_the_object_again_and_again() {
    // Fig. 5 with only its braces fixed: the grasp loop's condition is ok after a successful
    // TakeObject(), so the loop body ReachTarget() runs again (the mission timeout is
    // shortened here).
    let (report, _) = run_with(
        "missions/paper/fig5_brace_fixed.mcl",
        "nominal",
        &[("MISSION_TIMEOUT", "240.0")],
    );
    let takes = report
        .spans_of("TakeObject")
        .filter(|s| matches!(&s.ended, SpanEnd::Event { event, .. } if event == "ok"))
        .count();
    assert!(takes >= 1, "TakeObject() ok {takes} times");
    assert!(report.spans_of("ReachTarget").count() > takes);
    // The body's ReachTarget() opens the jaws on the taken object; the next Grasp() closes
    // on nothing, and the mission never brings the object back (it runs to the shortened
    // timeout, or leaves the loop and returns without it).
    assert!(
        !(report.outcome == RunOutcome::Ok
            && report.safety_measures.is_none()
            && report.world.final_state.object_held),
        "{}",
        report.text()
    );
}

#[test]
fn the_arm_aims_at_what_the_camera_sees() {
    // The object 0.16 m from where the mission says it is (more than the jaws' 3 cm of
    // clearance on each side): the arm refines its target with
    // the vehicle camera's detection on the blackboard and the mission ends ok. Without the
    // refinement (refine_radius 0) the jaws close on nothing.
    let text =
        std::fs::read_to_string(root().join("missions/scenarios/nominal.toml")).expect("scenario");
    let mut file = ScenarioFile::parse(&text, "nominal").expect("scenario");
    if let Some(o) = file.scenario.object.as_mut() {
        o.position = [12.12, -4.1];
    }
    let outcome = |refine: f64| {
        let catalog = mcl::Catalog::builtin().expect("catalog");
        let binds = mcl::params_from_toml(PARAMS, "params").expect("params");
        let src =
            std::fs::read_to_string(root().join("missions/object_recovery.mcl")).expect("mission");
        let compiled = mcl::compile_source(&src, &catalog, &binds).expect("compiles");
        let domain = Domain::isolated("refine");
        let mut config =
            RunConfig::new(file.scenario.clone(), VehicleDescription::girona500_arm5e());
        config.arm_primitives.refine_radius = refine;
        config.limit = 200.0;
        runner::run(&compiled.net, &catalog, &domain, &config, &mut ()).expect("runs")
    };
    let refined = outcome(0.5);
    assert_eq!(refined.outcome, RunOutcome::Ok, "{}", refined.text());
    assert!(refined.world.final_state.object_held);
    let blind = outcome(0.0);
    assert!(!blind.world.final_state.object_held, "{}", blind.text());
    assert!(
        blind.spans_of("Grasp").any(|s| matches!(&s.ended,
            SpanEnd::Event { event, reason } if event == "fail" && reason == "nothing between the jaws")),
        "{}",
        blind.text()
    );
}
