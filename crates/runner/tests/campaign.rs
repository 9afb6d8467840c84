//! A small campaign end to end: worlds drawn and run in parallel, the figures, the failed
//! worlds' scenarios and logs (the run made again, checked deterministic), and the scenario
//! file reproducing its world. The long campaigns are `rauvi-cli campaign` (docs/campaign.md).

use std::collections::BTreeMap;
use std::path::Path;

use runner::campaign::{CampaignConfig, Ranges, run_campaign, world_files};
use runner::{RunOutcome, ScenarioFile};
use sim::{Scenario, VehicleDescription};

const PARAMS: &str = include_str!("../../../missions/object_recovery.params.toml");

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn mission() -> (mcl::Catalog, mcl::Compiled) {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let binds: BTreeMap<String, String> = mcl::params_from_toml(PARAMS, "params").expect("params");
    let src = std::fs::read_to_string(root().join("missions/object_recovery.mcl")).expect("read");
    let compiled = mcl::compile_source(&src, &catalog, &binds).expect("compiles");
    (catalog, compiled)
}

#[test]
fn a_campaign_runs_its_worlds_and_keeps_what_reproduces_a_failure() {
    let (catalog, compiled) = mission();
    let dir = std::env::temp_dir().join(format!("rauvi_campaign_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    // Two worlds in the default ranges (current up to 0.3 m/s, the object up to 3 m off,
    // any heading): the intervention succeeds in both.
    let base = Scenario::default_scenario().expect("default scenario");
    let config = CampaignConfig {
        base: base.clone(),
        vehicle: VehicleDescription::girona500_arm5e(),
        ranges: Ranges::default(),
        seed: 11,
        worlds: 2,
        jobs: 2,
        limit: 3600.0,
        out: Some(dir.clone()),
        logs: true,
        success: runner::campaign::Success::Auto,
    };
    let report = run_campaign(&compiled.net, &catalog, &config, &|_| {}).expect("runs");
    let s = report.summary(5);
    assert_eq!(s.worlds, 2);
    for r in &report.results {
        assert!(r.success, "{:?}: {}", r.world.summary(), r.reason);
        assert!(
            r.surfaced && r.object_held && r.from_recovery < 1.0,
            "{r:?}"
        );
        assert!(r.energy_wh > 0.0);
    }
    assert_eq!(s.successes, 2);
    assert_eq!(s.outcomes, vec![("ok".to_owned(), 2)]);
    // No files for worlds that succeeded.
    assert!(!world_files(&dir, 0).0.exists());

    // Without the object every world fails, surfaced, with the search's reason; its
    // scenario and log are kept, the run made again for the log ended the same.
    let mut empty = base;
    empty.object = None;
    let mut ranges = Ranges::default();
    ranges.vary("offset=off").expect("valid");
    ranges.vary("yaw=off").expect("valid");
    let config = CampaignConfig {
        base: empty,
        ranges,
        worlds: 1,
        ..config
    };
    let report = run_campaign(&compiled.net, &catalog, &config, &|_| {}).expect("runs");
    let r = &report.results[0];
    assert!(!r.success);
    assert_eq!(r.outcome, RunOutcome::Fail);
    assert!(r.surfaced, "{r:?}");
    assert!(
        r.reason
            .starts_with("SearchObject: no matching target within 3.5 m"),
        "{}",
        r.reason
    );
    let s = report.summary(5);
    assert_eq!((s.successes, s.failures_surfaced), (0, 1));
    assert_eq!(s.worst, vec![0]);
    let (scenario, log) = world_files(&dir, 0);
    let text = std::fs::read_to_string(&scenario).expect("the failed world's scenario");
    let again = ScenarioFile::parse(&text, "world-0000").expect("a scenario file");
    assert_eq!(again.scenario, r.world.scenario, "the file is the world");
    let bytes = std::fs::read(&log).expect("the failed world's log");
    assert!(bytes.starts_with(b"\x89MCAP"), "an MCAP file");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_success_rule_follows_the_mission_unless_told() {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    // A mission that takes nothing: by the automatic rule its success is the surface.
    let src = "mission { Vehicle(ON); AchieveAltitude(2); Lights(ON); Lights(OFF); Surface(); Vehicle(OFF) }";
    let net = mcl::compile_source(src, &catalog, &Default::default())
        .expect("compiles")
        .net;
    let (_, recovery) = mission();
    use runner::campaign::Success;
    assert_eq!(Success::Auto.for_net(net.net()), Success::Surfaced);
    assert_eq!(Success::Auto.for_net(recovery.net.net()), Success::Held);
    assert_eq!(Success::Held.for_net(net.net()), Success::Held);
    let config = CampaignConfig {
        base: Scenario::default_scenario().expect("default scenario"),
        vehicle: VehicleDescription::girona500_arm5e(),
        ranges: Ranges::default(),
        seed: 3,
        worlds: 2,
        jobs: 2,
        limit: 600.0,
        out: None,
        logs: false,
        success: Success::Auto,
    };
    let auto = run_campaign(&net, &catalog, &config, &|_| {}).expect("runs");
    assert_eq!(auto.success, Success::Surfaced);
    for r in &auto.results {
        assert!(r.success && r.surfaced && !r.object_held, "{r:?}");
    }
    // Told to want the object, the same worlds do not succeed, and say why.
    let held = run_campaign(
        &net,
        &catalog,
        &CampaignConfig {
            success: Success::Held,
            ..config
        },
        &|_| {},
    )
    .expect("runs");
    for r in &held.results {
        assert!(!r.success, "{r:?}");
        assert_eq!(r.reason, "ok without the object");
    }
}
