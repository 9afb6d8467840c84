//! The shipped mission end to end against the shipped scenarios, in lockstep.

use std::collections::BTreeMap;

use blackboard::Domain;
use runner::{Observer, Record, RunConfig, RunOutcome};
use sim::{Scenario, VehicleDescription};

const MISSION: &str = include_str!("../../../missions/object_recovery.mcl");
const PARAMS: &str = include_str!("../../../missions/object_recovery.params.toml");

struct Lines(Vec<String>);

impl Observer for Lines {
    fn record(&mut self, r: &Record) {
        if let Some(l) = r.line() {
            self.0.push(format!("{:8.2} {l}", r.t as f64 * 1e-9));
        }
    }
}

fn run(scenario: Scenario, params: &[(&str, &str)]) -> (runner::Report, Vec<String>) {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let mut binds: BTreeMap<String, String> =
        mcl::compile::params_from_toml(PARAMS, "params").expect("params");
    for (k, v) in params {
        binds.insert((*k).into(), (*v).into());
    }
    let compiled = mcl::compile_source(MISSION, &catalog, &binds).expect("compiles");
    let domain = Domain::isolated("mission");
    let config = RunConfig::new(scenario, VehicleDescription::girona500_arm5e());
    let mut lines = Lines(Vec::new());
    let report = runner::run(&compiled.net, &catalog, &domain, &config, &mut lines).expect("runs");
    (report, lines.0)
}

#[test]
fn nominal() {
    let scenario = Scenario::default_scenario().expect("default");
    let (report, lines) = run(scenario, &[]);
    for l in &lines {
        println!("{l}");
    }
    println!("{}", report.text());
    assert_eq!(report.outcome, RunOutcome::Ok);
    // The object held by the vehicle at the recovery point on the surface.
    let f = &report.final_state;
    assert!(f.object_held, "{f:?}");
    assert!(f.vehicle[2] < 0.6, "not at the surface: {f:?}");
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
        "Surface",
    ] {
        let spans: Vec<_> = report.spans_of(p).collect();
        assert_eq!(spans.len(), 1, "{p}: {spans:?}");
        assert!(
            matches!(&spans[0].ended, runner::SpanEnd::Event { event, .. } if event == "ok"),
            "{p}: {spans:?}"
        );
    }
    assert!(
        report.navigation_error.max < 0.5,
        "{:?}",
        report.navigation_error
    );
    assert!(lines.iter().any(|l| l.contains("mission ok")));
}
