//! The nominal object-recovery mission end to end (release build, one process, lockstep):
//! wall time and real-time factor with and without the MCAP log, median of 5 runs each,
//! interleaved in the same process; then the log's size and the writer's throughput.
//!
//! `cargo bench -p rauvi-runner --bench mission`

use std::path::PathBuf;
use std::time::Instant;

use blackboard::Domain;
use runner::{Observer, Report, RunConfig, Sample, log::McapLog};
use sim::{Scenario, VehicleDescription};

const MISSION: &str = include_str!("../../../missions/object_recovery.mcl");
const PARAMS: &str = include_str!("../../../missions/object_recovery.params.toml");

fn once(log: Option<&PathBuf>) -> (f64, Report) {
    let catalog = mcl::Catalog::builtin().expect("catalog");
    let binds = mcl::params_from_toml(PARAMS, "params").expect("params");
    let t0 = Instant::now();
    let compiled = mcl::compile_source(MISSION, &catalog, &binds).expect("compiles");
    let scenario = Scenario::default_scenario().expect("scenario");
    let vehicle = VehicleDescription::girona500_arm5e();
    let domain = Domain::isolated("bench");
    let report = match log {
        Some(p) => {
            let mut l = McapLog::create(
                p,
                vehicle.vehicle.hull_half_extents,
                scenario.object.as_ref().map(|o| o.size),
                scenario.recovery,
                scenario.seabed_depth,
            )
            .expect("log");
            let config = RunConfig::new(scenario, vehicle);
            let r = runner::run(&compiled.net, &catalog, &domain, &config, &mut l).expect("run");
            l.finish(&r).expect("finish");
            r
        }
        None => {
            let config = RunConfig::new(scenario, vehicle);
            runner::run(&compiled.net, &catalog, &domain, &config, &mut ()).expect("run")
        }
    };
    (t0.elapsed().as_secs_f64(), report)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Samples like a run's, as fast as the log takes them.
struct Feed;

impl Feed {
    fn sample(t: u64, truth: &sim::VehicleTruth) -> Sample {
        Sample {
            t,
            truth: *truth,
            nav: None,
            joints: vec![0.1, 0.2, 0.3, 0.4],
            opening: Some(0.2),
            tool: Some(([1.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0])),
            object: None,
            battery: 0.9,
            lights: true,
            thrusters: vec![0.1; 5],
            active: vec!["Goto(12, -4)".into(), "KeepAltitude(1.25)".into()],
        }
    }
}

fn main() {
    let dir = std::env::temp_dir().join(format!("rauvi-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let log = dir.join("mission.mcap");
    let (mut with, mut without) = (Vec::new(), Vec::new());
    let mut report = None;
    for _ in 0..5 {
        let (w, r) = once(None);
        without.push(w);
        let (w, r2) = once(Some(&log));
        with.push(w);
        assert_eq!(
            r.timeline, r2.timeline,
            "logging changes nothing in the run"
        );
        report = Some(r2);
    }
    let report = report.expect("ran");
    let (w0, w1) = (median(without), median(with));
    let size = std::fs::metadata(&log).map_or(0, |m| m.len());
    println!(
        "nominal mission: {:.1} s simulated, outcome {}",
        report.duration, report.outcome
    );
    println!(
        "  without log: {w0:.2} s wall, real-time factor {:.0}x",
        report.duration / w0
    );
    println!(
        "  with log:    {w1:.2} s wall, real-time factor {:.0}x ({:.2}x the time without)",
        report.duration / w1,
        w1 / w0
    );
    println!(
        "  log: {:.2} MB, {:.1} kB per simulated second",
        size as f64 / 1e6,
        size as f64 / 1e3 / report.duration
    );

    // The writer alone: 10 Hz samples for 3000 simulated seconds, as fast as it goes.
    let truth = sim::Sim::new(
        sim::VehicleParams::girona500(),
        sim::WaterParams::default(),
        &sim::WorldConfig::default(),
    )
    .expect("sim")
    .vehicle();
    let path = dir.join("throughput.mcap");
    let t0 = Instant::now();
    let mut l = McapLog::create(
        &path,
        [0.75, 0.5, 0.5],
        Some([0.3, 0.19, 0.1]),
        [0.0; 2],
        12.0,
    )
    .expect("log");
    let n = 30_000u64;
    for k in 0..n {
        l.sample(&Feed::sample(k * 100_000_000, &truth));
    }
    let stats = l.finish(&report).expect("finish");
    let dt = t0.elapsed().as_secs_f64();
    let size = std::fs::metadata(&path).map_or(0, |m| m.len());
    println!(
        "logging path (JSON encoding + writer thread): {} messages ({} samples) in {dt:.2} s = {:.0} k messages/s, {:.1} MB/s written ({:.1} MB file)",
        stats.message_count,
        n,
        stats.message_count as f64 / dt / 1e3,
        size as f64 / dt / 1e6,
        size as f64 / 1e6
    );
    let _ = std::fs::remove_dir_all(&dir);
}
