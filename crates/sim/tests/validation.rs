//! The simulator against independent figures: neutral buoyancy, top speed from the
//! parameters, the roll decay of the linearised restoring model, surfacing, determinism.

use sim::{Buoyancy, Sim, VehicleParams, WaterParams, WorldConfig};

fn sim(params: VehicleParams, config: WorldConfig) -> Sim {
    Sim::new(params, WaterParams::default(), &config).expect("valid")
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn a_neutral_vehicle_without_thrust_stays_put_for_a_minute() {
    let mut s = sim(VehicleParams::girona500(), WorldConfig::default());
    let start = s.vehicle().position;
    s.run_for(60.0);
    let v = s.vehicle();
    let drift = dist(start, v.position);
    assert!(drift < 0.03, "drifted {drift} m");
    assert!(v.rpy.iter().all(|a| a.abs() < 1e-3), "{:?}", v.rpy);
}

#[test]
fn a_heavy_vehicle_sinks_and_the_check_above_can_fail() {
    // The UWSim sphere (r = 0.286 m) is 0.1 N lighter than the weight: it sinks.
    let mut p = VehicleParams::girona500();
    p.buoyancy = Buoyancy::Volume(4.0 / 3.0 * std::f64::consts::PI * 0.286_f64.powi(3));
    let mut s = sim(p, WorldConfig::default());
    let start = s.vehicle().position;
    s.run_for(60.0);
    assert!(s.vehicle().position[2] - start[2] > 0.3);
}

#[test]
fn top_speed_with_both_surge_thrusters_matches_the_damping_balance() {
    let p = VehicleParams::girona500();
    let thrust: f64 = p.thrusters[..2].iter().map(|t| t.max_thrust()).sum();
    let expected = (thrust / p.quadratic_damping[0]).sqrt();
    let mut s = sim(p, WorldConfig::default());
    s.set_thrusters(&[1.0, 1.0, 0.0, 0.0, 0.0])
        .expect("5 thrusters");
    s.run_for(60.0);
    let u = s.vehicle().body_velocity[0];
    assert!(
        (u - expected).abs() < 0.02 * expected,
        "u = {u}, √(T/X_uu) = {expected}"
    );
    assert!((expected - 1.4416).abs() < 1e-3, "{expected}");
}

/// Roll free decay against `I φ̈ + K_p φ̇ + W·BG φ = 0`. With the Girona 500 figures the
/// motion is overdamped (ζ = 3.3): no period, two real roots; the slow one dominates.
#[test]
fn roll_free_decay_follows_the_linearised_restoring_model() {
    let p = VehicleParams::girona500();
    let w = WaterParams::default();
    let i = p.inertia[0] + p.added_mass[3];
    let k = p.mass * w.gravity * (-p.centre_of_buoyancy[2]);
    let c = p.linear_damping[3];
    let disc = c * c - 4.0 * i * k;
    assert!(disc > 0.0, "overdamped with these figures");
    let s1 = (-c + disc.sqrt()) / (2.0 * i);
    let s2 = (-c - disc.sqrt()) / (2.0 * i);
    let phi0 = 0.05;
    // φ(0) = φ0, φ̇(0) = 0.
    let a1 = phi0 * s2 / (s2 - s1);
    let a2 = -phi0 * s1 / (s2 - s1);
    let linear = |t: f64| a1 * (s1 * t).exp() + a2 * (s2 * t).exp();

    let mut s = sim(p, WorldConfig::default());
    s.set_vehicle([0.0, 0.0, 10.0], [phi0, 0.0, 0.0], [0.0; 3], [0.0; 3]);
    let mut worst: f64 = 0.0;
    for step in 1..=5000 {
        s.step();
        let t = step as f64 * s.dt();
        let roll = s.vehicle().rpy[0];
        worst = worst.max((roll - linear(t)).abs());
    }
    assert!(worst < 0.02 * phi0, "worst deviation {worst} rad");
    // The decay rate of the slow mode, from the simulated roll between 4 and 8 s.
    let mut s = sim(VehicleParams::girona500(), WorldConfig::default());
    s.set_vehicle([0.0, 0.0, 10.0], [phi0, 0.0, 0.0], [0.0; 3], [0.0; 3]);
    s.run_for(4.0);
    let r4 = s.vehicle().rpy[0];
    s.run_for(4.0);
    let r8 = s.vehicle().rpy[0];
    let rate = (r8 / r4).ln() / 4.0;
    assert!((rate - s1).abs() < 0.03 * s1.abs(), "rate {rate} vs {s1}");
}

#[test]
fn a_buoyant_vehicle_surfaces_and_floats_without_blowing_up() {
    let mut p = VehicleParams::girona500();
    p.buoyancy = Buoyancy::Net(20.0);
    let cb = p.centre_of_buoyancy[2];
    let mut s = sim(
        p,
        WorldConfig {
            position: [0.0, 0.0, 5.0],
            ..WorldConfig::default()
        },
    );
    s.run_for(120.0);
    let v = s.vehicle();
    assert!(v.position.iter().all(|x| x.is_finite()));
    // Floating: partly out of the water, at rest.
    assert!(v.submerged > 0.5 && v.submerged < 1.0, "{v:?}");
    // The buoyancy sphere (r = 0.3 m, at the centre of buoyancy) floats at the surface.
    let depth_cb = v.position[2] + cb;
    assert!(depth_cb < 0.3 && depth_cb > -0.3, "{v:?}");
    assert!(v.world_velocity.iter().all(|x| x.abs() < 0.01), "{v:?}");
}

#[test]
fn two_runs_are_identical_bit_for_bit() {
    let run = || {
        let mut s = sim(
            VehicleParams::girona500(),
            WorldConfig {
                current: [0.1, -0.05, 0.0],
                seabed_depth: Some(12.0),
                ..WorldConfig::default()
            },
        );
        let mut trace = Vec::new();
        for k in 0..5000u32 {
            let t = f64::from(k) * s.dt();
            s.set_thrusters(&[(t * 0.7).sin(), (t * 0.3).cos(), 0.5, -0.2, (t * 1.1).sin()])
                .expect("5");
            s.step();
            trace.push(s.vehicle());
        }
        trace
    };
    let a = run();
    let b = run();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.position.map(f64::to_bits), y.position.map(f64::to_bits));
        assert_eq!(
            x.quaternion.map(f64::to_bits),
            y.quaternion.map(f64::to_bits)
        );
    }
}

#[test]
fn bad_descriptions_are_refused_with_the_field() {
    let mut p = VehicleParams::girona500();
    p.mass = -1.0;
    let err = Sim::new(p, WaterParams::default(), &WorldConfig::default()).expect_err("mass");
    assert!(err.to_string().contains("`mass`"), "{err}");
    let mut p = VehicleParams::girona500();
    p.thrusters[2].direction = [0.0, 0.0, 2.0];
    let err = Sim::new(p, WaterParams::default(), &WorldConfig::default()).expect_err("dir");
    assert!(err.to_string().contains("heave_bow"), "{err}");
    let err = Sim::new(
        VehicleParams::girona500(),
        WaterParams::default(),
        &WorldConfig {
            rate_hz: f64::NAN,
            ..WorldConfig::default()
        },
    )
    .expect_err("rate");
    assert!(err.to_string().contains("rate_hz"), "{err}");
    let mut s = sim(VehicleParams::girona500(), WorldConfig::default());
    assert!(s.set_thrusters(&[1.0]).is_err());
    let err = VehicleParams::from_toml("mass = 3").expect_err("incomplete");
    assert!(err.to_string().contains("missing field"), "{err}");
}

#[test]
fn the_shipped_vehicle_file_is_the_built_in_default() {
    use sim::{GIRONA500_TOML, VehicleDescription};
    let d = VehicleDescription::from_toml(GIRONA500_TOML).expect("valid");
    let built_in = VehicleDescription::girona500_arm5e();
    assert_eq!(d.vehicle, built_in.vehicle);
    assert_eq!(d.jaws, built_in.jaws);
    // Angles are written in radians to 16 digits: equal to the degrees converted in code.
    let (a, b) = (d.arm.expect("arm"), built_in.arm.expect("arm"));
    assert_eq!(a.joints.len(), b.joints.len());
    for (x, y) in a.joints.iter().zip(&b.joints) {
        assert_eq!(x.name, y.name);
        for (u, v) in [
            (x.a, y.a),
            (x.alpha, y.alpha),
            (x.d, y.d),
            (x.theta_offset, y.theta_offset),
            (x.limits[0], y.limits[0]),
            (x.limits[1], y.limits[1]),
        ] {
            assert!((u - v).abs() < 1e-12, "{}: {u} vs {v}", x.name);
        }
    }
    let broken = GIRONA500_TOML.replace("mass = 98.0", "mass = -98.0");
    let err = VehicleDescription::from_toml(&broken).expect_err("negative mass");
    assert!(err.to_string().contains("`mass`"), "{err}");
    let typo = GIRONA500_TOML.replace("inertia =", "inertai =");
    let err = VehicleDescription::from_toml(&typo)
        .expect_err("typo")
        .to_string();
    assert!(err.contains("inertai"), "{err}");
    let limits = GIRONA500_TOML.replace(
        "limits = [0.0, 1.5707963267948966]",
        "limits = [1.5707963267948966, 0.0]",
    );
    let err = VehicleDescription::from_toml(&limits)
        .expect_err("limits")
        .to_string();
    assert!(err.contains("shoulder"), "{err}");
    // The camera: a field of view of 0 or 180° and an empty image are refused, by field.
    for (from, to, field) in [
        ("hfov = 1.2217304763960306", "hfov = 0.0", "camera.hfov"),
        ("hfov = 1.2217304763960306", "hfov = 3.2", "camera.hfov"),
        (
            "resolution = [640.0, 480.0]",
            "resolution = [640.0, 0.0]",
            "camera.resolution",
        ),
    ] {
        let bad = GIRONA500_TOML.replace(from, to);
        assert_ne!(bad, GIRONA500_TOML, "{from}");
        let err = VehicleDescription::from_toml(&bad)
            .expect_err("bad camera")
            .to_string();
        assert!(err.contains(field), "{err}");
    }
}

#[test]
fn the_simulation_of_a_description_builds_its_jaws() {
    use sim::{Scenario, Simulation, VehicleDescription};
    let mut d = VehicleDescription::girona500_arm5e();
    let mut jaws = d.jaws.clone().expect("jaws");
    jaws.initial_opening = 0.12;
    d.jaws = Some(jaws);
    let s = Simulation::of(Scenario::default_scenario().expect("default"), &d).expect("valid");
    let opening = s.sim().jaw_opening().expect("jaws");
    assert!((opening - 0.12).abs() < 0.005, "opening {opening}");
    // The built-in jaws open 0.2 m: the description's are the ones built.
    let built_in = Simulation::of(
        Scenario::default_scenario().expect("default"),
        &VehicleDescription::girona500_arm5e(),
    )
    .expect("valid");
    let o = built_in.sim().jaw_opening().expect("jaws");
    assert!((o - 0.2).abs() < 0.005, "opening {o}");
}
