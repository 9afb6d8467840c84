//! Sensors and faults: rates, noise against its σ, late USBL fixes, bottom lock, safety
//! models, each fault of the scenario, determinism from the seed.

use sim::{DEFAULT_SCENARIO, FaultKind, FaultSpec, Reading, Scenario, Simulation, VehicleParams};

fn scenario() -> Scenario {
    let mut s = Scenario::default_scenario().expect("default");
    s.start = [0.0, 0.0, 8.0];
    s.current = [0.0; 3];
    s
}

fn run(s: Scenario, seconds: f64, mut each: impl FnMut(&mut Simulation)) -> Vec<Reading> {
    let mut sim = Simulation::new(s, VehicleParams::girona500(), None).expect("valid");
    let steps = (seconds * sim.scenario().physics_rate) as usize;
    let mut out = Vec::new();
    for _ in 0..steps {
        each(&mut sim);
        out.extend_from_slice(sim.step());
    }
    out
}

/// The echo sounder's altitudes (the ones in range).
fn altitudes(r: &[Reading]) -> Vec<f64> {
    r.iter()
        .filter_map(|x| match x {
            Reading::Altimeter { altitude, .. } => *altitude,
            _ => None,
        })
        .collect()
}

fn count(r: &[Reading], f: impl Fn(&Reading) -> bool) -> usize {
    r.iter().filter(|x| f(x)).count()
}

#[test]
fn sensors_run_at_their_rates_and_are_reproducible_from_the_seed() {
    let a = run(scenario(), 10.0, |_| {});
    assert_eq!(count(&a, |r| matches!(r, Reading::Dvl { .. })), 50);
    assert_eq!(count(&a, |r| matches!(r, Reading::Depth { .. })), 100);
    assert_eq!(count(&a, |r| matches!(r, Reading::Ahrs { .. })), 500);
    assert_eq!(count(&a, |r| matches!(r, Reading::Altimeter { .. })), 50);
    assert_eq!(count(&a, |r| matches!(r, Reading::Safety { .. })), 10);
    let usbl = count(&a, |r| matches!(r, Reading::Usbl { .. }));
    assert!((4..=7).contains(&usbl), "{usbl} USBL fixes in 10 s");
    let b = run(scenario(), 10.0, |_| {});
    assert_eq!(a, b, "same seed, same readings");
    let mut other = scenario();
    other.seed = 2;
    assert_ne!(run(other, 10.0, |_| {}), a);
}

#[test]
fn depth_noise_has_its_sigma_and_no_bias() {
    let s = scenario();
    let sigma = s.sensors.depth_sigma;
    let r = run(s, 120.0, |_| {});
    let d: Vec<f64> = r
        .iter()
        .filter_map(|x| match x {
            Reading::Depth { depth, .. } => Some(depth - 8.0),
            _ => None,
        })
        .collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let std = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 3.0 * sigma / n.sqrt() + 0.005, "bias {mean}");
    assert!((std - sigma).abs() < 0.1 * sigma, "σ {std} vs {sigma}");
}

#[test]
fn usbl_fixes_arrive_late_and_are_worse_far_away() {
    let errors = |start: [f64; 3]| {
        let mut s = scenario();
        s.seabed_depth = 200.0;
        s.start = start;
        s.sensors.usbl_dropout = 0.0;
        let latency = s.sensors.usbl_latency;
        let c = s.sensors.sound_speed;
        let r = run(s, 300.0, |_| {});
        let range = (start[0].powi(2) + start[1].powi(2) + start[2].powi(2)).sqrt();
        let mut sq = 0.0;
        let mut n = 0.0;
        for x in &r {
            if let Reading::Usbl {
                stamp,
                arrival,
                position,
            } = x
            {
                let late = (arrival - stamp) as f64 * 1e-9;
                assert!((late - (2.0 * range / c + latency)).abs() < 1e-6, "{late}");
                sq += (0..3)
                    .map(|i| (position[i] - start[i]).powi(2))
                    .sum::<f64>();
                n += 1.0;
            }
        }
        assert!(n > 150.0);
        (sq / n).sqrt()
    };
    let near = errors([5.0, 0.0, 8.0]);
    let far = errors([100.0, 0.0, 20.0]);
    assert!(far > 5.0 * near, "near {near}, far {far}");
    // 0.1° at 102 m is 0.18 m per axis across the line of sight.
    assert!(far > 0.15 && far < 0.4, "{far}");
}

#[test]
fn the_dvl_needs_bottom_lock_and_the_altimeter_its_range() {
    let mut s = scenario();
    s.seabed_depth = 60.0;
    s.start = [0.0, 0.0, 5.0];
    let r = run(s, 5.0, |_| {});
    assert!(
        r.iter()
            .all(|x| !matches!(x, Reading::Dvl { valid: true, .. }))
    );
    // 55 m above the seabed is beyond the altimeter's 50 m range.
    assert!(
        r.iter()
            .filter(|x| matches!(x, Reading::Altimeter { .. }))
            .all(|x| matches!(x, Reading::Altimeter { altitude: None, .. }))
    );
    let r = run(scenario(), 5.0, |_| {});
    assert!(
        r.iter()
            .all(|x| !matches!(x, Reading::Dvl { valid: false, .. }))
    );
    let alt = altitudes(&r);
    assert!(alt.iter().all(|a| (a - 4.0).abs() < 0.1), "{alt:?}");
}

fn with_fault(at: f64, kind: FaultKind) -> Scenario {
    let mut s = scenario();
    s.faults.push(FaultSpec { at, kind });
    s
}

#[test]
fn each_fault_acts_at_its_time() {
    // Leak at 2 s.
    let r = run(with_fault(2.0, FaultKind::Leak), 4.0, |_| {});
    for x in &r {
        if let Reading::Safety { stamp, leak, .. } = x {
            assert_eq!(*leak, *stamp >= 2_000_000_000, "at {stamp}");
        }
    }
    // USBL outage from 3 s for 4 s: no fix true in the window.
    let mut s = with_fault(3.0, FaultKind::UsblOutage { duration: 4.0 });
    s.sensors.usbl_dropout = 0.0;
    let r = run(s, 12.0, |_| {});
    let stamps: Vec<u64> = r
        .iter()
        .filter_map(|x| match x {
            Reading::Usbl { stamp, .. } => Some(*stamp),
            _ => None,
        })
        .collect();
    assert!(
        stamps
            .iter()
            .all(|&t| !(3_000_000_000..7_000_000_000).contains(&t)),
        "{stamps:?}"
    );
    assert!(stamps.iter().any(|&t| t >= 7_000_000_000));
    // DVL loss from 1 s for 2 s.
    let r = run(
        with_fault(1.0, FaultKind::DvlLoss { duration: 2.0 }),
        4.0,
        |_| {},
    );
    for x in &r {
        if let Reading::Dvl { stamp, valid, .. } = x {
            let lost = (1_000_000_000..3_000_000_000).contains(stamp);
            assert_eq!(*valid, !lost, "at {stamp}");
        }
    }
    // A thruster failure: full command, no thrust.
    let mut sim = Simulation::new(
        with_fault(
            0.5,
            FaultKind::ThrusterFailure {
                thruster: "surge_port".into(),
            },
        ),
        VehicleParams::girona500(),
        None,
    )
    .expect("valid");
    sim.sim_mut()
        .set_thrusters(&[1.0, 1.0, 0.0, 0.0, 0.0])
        .expect("5");
    for _ in 0..1000 {
        sim.step();
    }
    let t = sim.sim().thrusters();
    assert!(
        t[0].thrust.abs() < 1e-3 && t[1].thrust > 100.0,
        "{} {}",
        t[0].thrust,
        t[1].thrust
    );
    assert_eq!(sim.applied_faults().len(), 1);
    // Stronger current at 1 s pushes the idle vehicle.
    let mut sim = Simulation::new(
        with_fault(
            1.0,
            FaultKind::Current {
                velocity: [0.3, 0.0, 0.0],
            },
        ),
        VehicleParams::girona500(),
        None,
    )
    .expect("valid");
    for _ in 0..(20 * 500) {
        sim.step();
    }
    assert!(sim.sim().vehicle().position[0] > 2.0);
}

#[test]
fn the_battery_drains_with_thrust_and_faster_with_the_drain_fault() {
    let drained = |s: Scenario, thrust: f64| {
        let mut sim = Simulation::new(s, VehicleParams::girona500(), None).expect("valid");
        sim.sim_mut()
            .set_thrusters(&[thrust, thrust, 0.0, 0.0, 0.0])
            .expect("5");
        for _ in 0..(60 * 500) {
            sim.step();
        }
        1.0 - sim.battery()
    };
    let idle = drained(scenario(), 0.0);
    let full = drained(scenario(), 1.0);
    let fault = drained(
        with_fault(0.0, FaultKind::BatteryDrain { factor: 10.0 }),
        0.0,
    );
    // Hotel load only: 150 W for 60 s of 2200 Wh.
    assert!((idle - 150.0 / 60.0 / 2200.0).abs() < 1e-6, "{idle}");
    assert!(full > 4.0 * idle, "{full} vs {idle}");
    assert!((fault - 10.0 * idle).abs() < 1e-6, "{fault}");
}

#[test]
fn scenarios_are_checked_with_the_field_named() {
    assert!(Scenario::from_toml(DEFAULT_SCENARIO).is_ok());
    let bad = DEFAULT_SCENARIO.replace("seabed_depth = 12.0", "seabed_depth = -1.0");
    assert!(
        Scenario::from_toml(&bad)
            .expect_err("depth")
            .to_string()
            .contains("seabed_depth")
    );
    let bad = format!("{DEFAULT_SCENARIO}\n[[faults]]\nat = 1.0\nkind = \"meteor\"\n");
    assert!(Scenario::from_toml(&bad).is_err());
    let typo = format!(
        "{DEFAULT_SCENARIO}\n[[faults]]\nat = 1.0\nkind = \"usbl_outage\"\nduraton = 3.0\n"
    );
    let err = Scenario::from_toml(&typo).expect_err("typo").to_string();
    assert!(
        err.starts_with("scenario:") && err.contains("duraton"),
        "{err}"
    );
    let bad = format!(
        "{DEFAULT_SCENARIO}\n[[faults]]\nat = 1.0\nkind = \"battery_drain\"\nfactor = 0.5\n"
    );
    let err = Scenario::from_toml(&bad).expect_err("factor").to_string();
    assert!(err.contains("faults[0]"), "{err}");
    let err = Simulation::new(
        with_fault(
            1.0,
            FaultKind::ThrusterFailure {
                thruster: "warp".into(),
            },
        ),
        VehicleParams::girona500(),
        None,
    )
    .expect_err("no such thruster");
    assert!(err.to_string().contains("warp"), "{err}");
}

#[test]
fn the_echo_sounder_sees_obstacles_and_the_world_is_solid() {
    let mut s = scenario(); // vehicle at 8 m, seabed at 12 m
    s.obstacles = vec![sim::Obstacle {
        position: [0.0, 0.0, 11.0],
        size: [2.0, 2.0, 2.0],
        yaw: 0.3,
    }];
    let r = run(s.clone(), 2.0, |_| {});
    let alt = altitudes(&r);
    assert!(
        !alt.is_empty() && alt.iter().all(|a| (a - 2.0).abs() < 0.1),
        "{alt:?}"
    );
    // Sinking onto it: the vehicle rests on the obstacle, not in it.
    let mut sim = Simulation::new(s, VehicleParams::girona500(), None).expect("valid");
    sim.sim_mut()
        .set_thrusters(&[0.0, 0.0, 1.0, 1.0, 0.0])
        .expect("5");
    for _ in 0..(10 * 500) {
        sim.step();
    }
    let z = sim.sim().vehicle().position[2];
    assert!(
        z < 10.0 - 0.45 && z > 10.0 - 0.6,
        "hull bottom on the obstacle top: {z}"
    );
    let mut bad = scenario();
    bad.obstacles = vec![sim::Obstacle {
        position: [0.0, 0.0, 11.0],
        size: [0.0, 1.0, 1.0],
        yaw: 0.0,
    }];
    let err = Simulation::new(bad, VehicleParams::girona500(), None).expect_err("size 0");
    assert!(err.to_string().contains("obstacles[0]"), "{err}");
}

#[test]
fn the_whole_world_is_deterministic() {
    let go = || {
        let mut s = Scenario::default_scenario().expect("default");
        s.start = [11.0, -4.0, 10.0];
        s.faults.push(FaultSpec {
            at: 1.0,
            kind: FaultKind::Current {
                velocity: [0.2, 0.1, 0.0],
            },
        });
        let mut sim = Simulation::new(s, VehicleParams::girona500(), Some(sim::ArmParams::arm5e()))
            .expect("valid");
        sim.set_lights(true);
        let mut out = Vec::new();
        for k in 0..2000u32 {
            let t = f64::from(k) * 0.002;
            let w = 0.3 * (t * 0.7).sin();
            sim.sim_mut()
                .set_arm_velocities(&[w, w, -w, 0.1])
                .expect("4");
            sim.sim_mut().set_jaw_velocity(-0.02).expect("jaws");
            sim.sim_mut()
                .set_thrusters(&[0.3, 0.2, (t * 0.5).sin(), 0.1, 0.0])
                .expect("5");
            out.extend_from_slice(sim.step());
            let v = sim.sim().vehicle();
            out.push(Reading::Depth {
                stamp: u64::MAX,
                depth: v.position[0] + v.position[1] * 1e3 + v.quaternion[1],
            });
        }
        out
    };
    let (a, b) = (go(), go());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(format!("{x:?}"), format!("{y:?}"));
    }
}

#[test]
fn gps_fixes_come_only_at_the_surface_with_their_noise() {
    let fixes = |depth: f64| {
        let mut s = Scenario::default_scenario().expect("default");
        s.start = [3.0, -2.0, depth];
        s.current = [0.0; 3];
        let mut sim = Simulation::new(s, VehicleParams::girona500(), None).expect("valid");
        let mut out = Vec::new();
        // 20 s of 1 Hz fixes, the vehicle floating where it is.
        for _ in 0..10_000 {
            let truth = sim.sim().vehicle().position;
            for r in sim.step().to_vec() {
                if let sim::Reading::Gps { position, .. } = r {
                    out.push((position, truth));
                }
            }
        }
        out
    };
    let surface = fixes(0.3);
    assert!(
        (19..=21).contains(&surface.len()),
        "{} fixes",
        surface.len()
    );
    let sigma = sim::SensorParams::default().gps_sigma;
    let errs: Vec<f64> = surface
        .iter()
        .flat_map(|(f, t)| [f[0] - t[0], f[1] - t[1]])
        .collect();
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    assert!(
        rms > 0.5 * sigma && rms < 1.6 * sigma,
        "rms {rms} for σ {sigma}"
    );
    assert!(fixes(5.0).is_empty(), "a fix under 5 m of water");
}
