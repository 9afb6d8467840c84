//! Real-time factor of the headless simulator (vehicle with thrusters moving, seabed, one
//! core), at 200, 500 and 1000 Hz physics: simulated seconds per wall-clock second, median
//! of 5 runs of 60 simulated seconds each.
//!
//! `cargo bench -p rauvi-sim --bench realtime_factor`
//!
//! Today the world holds the vehicle, the 4-DOF arm (moving) and the seabed; the jaws, the
//! object and the sensors come with their parts of issue #5, and this bench grows with them.

use std::time::Instant;

use sim::{ArmParams, Sim, VehicleParams, WaterParams, WorldConfig};

fn run(rate: f64, seconds: f64) -> f64 {
    let mut s = Sim::new(
        VehicleParams::girona500(),
        WaterParams::default(),
        &WorldConfig {
            rate_hz: rate,
            seabed_depth: Some(30.0),
            current: [0.1, 0.05, 0.0],
            arm: Some(ArmParams::arm5e()),
            ..WorldConfig::default()
        },
    )
    .expect("sim");
    let steps = (seconds * rate) as u64;
    let t0 = Instant::now();
    for k in 0..steps {
        let t = k as f64 / rate;
        s.set_thrusters(&[0.5, 0.6, (0.1 * t).sin(), (0.1 * t).cos(), 0.1])
            .expect("5");
        let w = 0.3 * (0.2 * t).sin();
        s.set_arm_velocities(&[w, w, -w, 0.2]).expect("4");
        s.step();
    }
    std::hint::black_box(s.vehicle());
    seconds / t0.elapsed().as_secs_f64()
}

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    let (seconds, runs) = if quick { (1.0, 1) } else { (60.0, 5) };
    println!(
        "real-time factor, headless, one core, {seconds} simulated s per run, median of {runs}"
    );
    for rate in [200.0, 500.0, 1000.0] {
        let mut rtf: Vec<f64> = (0..runs).map(|_| run(rate, seconds)).collect();
        rtf.sort_by(f64::total_cmp);
        let median = rtf[rtf.len() / 2];
        println!(
            "{rate:>6.0} Hz: {median:>8.0}× real time ({:.2} µs per step)",
            1e6 / (median * rate)
        );
    }
}
