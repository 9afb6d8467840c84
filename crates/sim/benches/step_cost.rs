//! Step cost of the simulator in a few configurations: what each part of the world adds to a
//! physics step (vehicle, seabed, arm, jaws, object), 20,000 steps each, release build.
//! `cargo bench -p rauvi-sim --bench step_cost`

use std::time::Instant;

use sim::{ArmParams, JawParams, ObjectParams, Sim, VehicleParams, WaterParams, WorldConfig};

fn cost(name: &str, config: WorldConfig, move_arm: bool) {
    let mut s = Sim::new(VehicleParams::girona500(), WaterParams::default(), &config).expect("sim");
    let n = 20_000;
    let t0 = Instant::now();
    for k in 0..n {
        if move_arm {
            let w = 0.3 * (k as f64 * 0.001).sin();
            s.set_arm_velocities(&[w, w, -w, 0.2]).expect("4");
        }
        s.step();
    }
    println!(
        "{name:<48} {:>7.2} µs/step",
        t0.elapsed().as_secs_f64() * 1e6 / n as f64
    );
}

fn main() {
    cost("vehicle", WorldConfig::default(), false);
    cost(
        "vehicle + seabed",
        WorldConfig {
            seabed_depth: Some(30.0),
            ..WorldConfig::default()
        },
        false,
    );
    cost(
        "vehicle + arm (still)",
        WorldConfig {
            arm: Some(ArmParams::arm5e()),
            ..WorldConfig::default()
        },
        false,
    );
    for iterations in [1, 2, 4] {
        cost(
            &format!("vehicle + arm (moving), {iterations} solver it."),
            WorldConfig {
                arm: Some(ArmParams::arm5e()),
                solver_iterations: iterations,
                ..WorldConfig::default()
            },
            true,
        );
    }
    let full = WorldConfig {
        arm: Some(ArmParams::arm5e()),
        jaws: Some(JawParams::default()),
        seabed_depth: Some(12.0),
        ..WorldConfig::default()
    };
    cost("vehicle + arm + jaws + seabed (moving)", full.clone(), true);
    cost(
        "vehicle + arm + jaws + seabed + object (moving)",
        WorldConfig {
            object: Some(ObjectParams::default()),
            ..full
        },
        true,
    );
}
