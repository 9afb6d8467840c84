//! The actions of the round that ends a mission reach the architectures before the run
//! reports its end (issue #22: `Lights(ON)` as a mission's last step was dispatched, and the
//! run stopped the vehicle's task before it took it).

use blackboard::Domain;
use runner::{RunConfig, RunOutcome, Timing};
use sim::{Scenario, VehicleDescription};

/// A command waits for no event: the mission ends in the round that dispatches it.
const MISSION: &str = "mission { Vehicle(ON); Lights(ON) }";

fn run(timing: Timing) -> runner::Report {
    // (Real time is not tested here: there the vehicle's task usually takes the actions
    // before the run stops it even without the settling release, so a test could not fail.)
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let compiled = mcl::compile_source(MISSION, &catalog, &Default::default()).expect("compiles");
    let domain = Domain::isolated("finalact");
    let mut scenario = Scenario::default_scenario().expect("default");
    scenario.start = [0.0, 0.0, 5.0];
    let mut config = RunConfig::new(scenario, VehicleDescription::girona500_arm5e());
    config.timing = timing;
    runner::run(&compiled.net, &catalog, &domain, &config, &mut ()).expect("runs")
}

#[test]
fn the_last_rounds_actions_reach_the_vehicle_in_lockstep() {
    let report = run(Timing::Lockstep);
    assert_eq!(report.outcome, RunOutcome::Ok);
    assert!(
        report.world.final_state.lights,
        "the vehicle never took Lights(ON)"
    );
}
