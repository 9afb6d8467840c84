//! The architectures never see the simulator's truth, not even where the vehicle starts: the
//! navigator learns its position from the simulated GPS fix at the surface.

use blackboard::Domain;
use runner::{RunConfig, RunOutcome};
use sim::{Scenario, VehicleDescription};

const MISSION: &str = "mission {
  Vehicle(ON);
  Goto(3.0, 0.0);
  Vehicle(OFF)
}";

fn run(gps: bool) -> runner::Report {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let compiled = mcl::compile_source(MISSION, &catalog, &Default::default()).expect("compiles");
    let domain = Domain::isolated(if gps { "gps" } else { "nogps" });
    let mut scenario = Scenario::default_scenario().expect("default");
    scenario.current = [0.0; 3];
    // No USBL fix ever: the GPS fix at the surface is the only absolute position.
    scenario.sensors.usbl_dropout = 1.0;
    if !gps {
        scenario.sensors.gps_rate = 0.0;
    }
    let config = RunConfig::new(scenario, VehicleDescription::girona500_arm5e());
    let report = runner::run(&compiled.net, &catalog, &domain, &config, &mut ()).expect("runs");
    println!("{}", report.text());
    report
}

#[test]
fn the_start_position_comes_from_the_gps_fix_not_from_the_truth() {
    // With its GPS fix the vehicle knows where it is and goes.
    let with = run(true);
    assert_eq!(with.outcome, RunOutcome::Ok);
    // Without one it does not pretend to: Goto waits for a fix, then fails.
    let without = run(false);
    assert_eq!(without.outcome, RunOutcome::Fail);
    let goto = without.spans_of("Goto").next().expect("Goto ran");
    assert!(
        matches!(&goto.ended, runner::SpanEnd::Event { reason, .. } if reason.contains("no position fix")),
        "{goto:?}"
    );
}
