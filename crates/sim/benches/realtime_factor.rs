//! Real-time factor of the headless simulator at 200, 500 and 1000 Hz physics, one core:
//! simulated seconds per wall-clock second, median of 5 runs of 60 simulated seconds.
//! The world is the default scenario's: the vehicle with its thrusters working, the arm and
//! its jaws moving, the object on the seabed, current, and every sensor (navigation, camera,
//! arm, safety) sampled at its rate.
//!
//! `cargo bench -p rauvi-sim --bench realtime_factor`

use std::time::Instant;

use sim::{ArmParams, Scenario, Simulation, VehicleParams};

fn run(rate: f64, seconds: f64) -> (f64, usize) {
    let mut scenario = Scenario::default_scenario().expect("default");
    scenario.physics_rate = rate;
    scenario.start = [10.0, -4.0, 8.0];
    let mut s = Simulation::new(
        scenario,
        VehicleParams::girona500(),
        Some(ArmParams::arm5e()),
    )
    .expect("sim");
    s.set_lights(true);
    let steps = (seconds * rate) as u64;
    let mut readings = 0;
    let t0 = Instant::now();
    for k in 0..steps {
        let t = k as f64 / rate;
        let sim = s.sim_mut();
        sim.set_thrusters(&[0.2, 0.25, (0.1 * t).sin() * 0.3, (0.1 * t).cos() * 0.3, 0.1])
            .expect("5");
        let w = 0.3 * (0.2 * t).sin();
        sim.set_arm_velocities(&[w, w, -w, 0.2]).expect("4");
        sim.set_jaw_velocity(0.03 * (0.5 * t).sin()).expect("jaws");
        readings += s.step().len();
    }
    std::hint::black_box(s.sim().vehicle());
    (seconds / t0.elapsed().as_secs_f64(), readings)
}

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    let (seconds, runs) = if quick { (1.0, 1) } else { (60.0, 5) };
    println!(
        "real-time factor, headless, one core, vehicle + arm + jaws + object + sensors, {seconds} simulated s per run, median of {runs}"
    );
    for rate in [200.0, 500.0, 1000.0] {
        let mut results: Vec<(f64, usize)> = (0..runs).map(|_| run(rate, seconds)).collect();
        results.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (median, readings) = results[results.len() / 2];
        println!(
            "{rate:>6.0} Hz: {median:>7.0}× real time ({:.2} µs per step, {readings} sensor readings)",
            1e6 / (median * rate)
        );
    }
}
