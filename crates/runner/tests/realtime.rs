//! A short mission on wall-clock deadlines: the same parts as in lockstep, a thread per task,
//! the executive waiting for events; the report carries each task's lateness.

use blackboard::Domain;
use runner::{RunConfig, RunOutcome, SpanEnd, Timing};
use sim::{Scenario, VehicleDescription};

const MISSION: &str = "mission {
  Vehicle(ON);
  Manipulator(ON);
  parallel { StationKeeping() } or { Timeout(3) };
  Vehicle(OFF)
}";

#[test]
fn a_mission_runs_on_wall_clock_deadlines() {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let compiled = mcl::compile_source(MISSION, &catalog, &Default::default()).expect("compiles");
    let domain = Domain::isolated("realtime");
    let mut scenario = Scenario::default_scenario().expect("default");
    scenario.start = [0.0, 0.0, 5.0];
    let mut config = RunConfig::new(scenario, VehicleDescription::girona500_arm5e());
    config.timing = Timing::RealTime;
    let report = runner::run(&compiled.net, &catalog, &domain, &config, &mut ()).expect("runs");
    println!("{}", report.text());
    assert_eq!(report.outcome, RunOutcome::Ok);
    assert!(report.realtime);
    let timer = report.spans_of("Timeout").next().expect("the timer ran");
    assert_eq!(timer.ended, SpanEnd::Expired);
    // Wall-clock time: the 3 s timer took at least 3 s of it.
    assert!(report.wall >= 3.0, "{} s", report.wall);
    assert!(report.duration >= 3.0, "{} s", report.duration);
    let names: Vec<&str> = report.tasks.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["sim", "vehicle", "arm"]);
    for t in &report.tasks {
        // The releases from the scheduler's start (a few ms after the clock's zero) to the
        // mission's end were run or skipped.
        let releases = report.end_ns as f64 / t.period as f64;
        assert!(
            (t.steps + t.skipped) as f64 >= 0.95 * releases,
            "{}: {} steps + {} skipped of {releases}",
            t.name,
            t.steps,
            t.skipped
        );
        assert!(t.lateness.p50 <= t.lateness.p99 && t.lateness.p99 <= t.lateness.max);
    }
}
