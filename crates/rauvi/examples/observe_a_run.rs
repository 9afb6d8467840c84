//! Run a mission against the built-in simulator (Rapier physics, the vehicle and arm
//! architectures, the blackboard) with an own observer: it counts the actions the executive
//! dispatched and keeps the vehicle's deepest point. `cargo run -p rauvi --example
//! observe_a_run`

use rauvi::prelude::*;

#[derive(Default)]
struct Watch {
    actions: usize,
    deepest: f64,
}

impl Observer for Watch {
    fn sample(&mut self, s: &Sample) {
        self.deepest = self.deepest.max(s.truth.position[2]);
    }
    fn record(&mut self, r: &Record) {
        if matches!(r.kind, RecordKind::Action { .. }) {
            self.actions += 1;
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let catalog = Catalog::builtin()?;
    let src = "mission { Vehicle(ON); Goto(3.0, 0.0); Surface(); Vehicle(OFF) }";
    let net = compile_source(src, &catalog, &Default::default())
        .map_err(|d| rauvi::mcl::render(&d, "mission", src, false))?
        .net;
    let mut scenario = Scenario::default_scenario()?;
    scenario.start = [0.0, 0.0, 5.0];
    // Lockstep on simulated time (as fast as the machine goes); `Timing::RealTime` for the
    // wall clock.
    let config = RunConfig::new(scenario, VehicleDescription::girona500_arm5e());
    let domain = Domain::isolated("observe");
    let mut watch = Watch::default();
    let report = rauvi::runner::run(&net, &catalog, &domain, &config, &mut watch)?;
    println!("{}", report.text());
    println!(
        "{} actions dispatched, deepest {:.1} m, ended at {:.1} m",
        watch.actions, watch.deepest, report.world.final_state.vehicle[2]
    );
    assert_eq!(report.outcome, RunOutcome::Ok);
    Ok(())
}
