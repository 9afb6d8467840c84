//! The simulated arm against its DH table (an independent nalgebra chain), its joint motors
//! against their targets and limits, the speed limit and the dead band.

use nalgebra::{Matrix4, Vector4};
use sim::{ArmParams, Sim, VehicleParams, WaterParams, WorldConfig};

fn dh(a: f64, alpha: f64, d: f64, theta: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// The tool position in the vehicle frame from the DH table, nalgebra only.
fn tool_in_body(p: &ArmParams, q: &[f64]) -> [f64; 3] {
    let m = p.mount_position;
    assert_eq!(
        p.mount_rpy, [0.0; 3],
        "this helper assumes an unrotated mount"
    );
    let mut t = Matrix4::new_translation(&nalgebra::Vector3::new(m[0], m[1], m[2]));
    for (j, &qi) in p.joints.iter().zip(q) {
        t *= dh(j.a, j.alpha, j.d, qi + j.theta_offset);
    }
    let o = t * Vector4::new(0.0, 0.0, 0.0, 1.0);
    [o.x, o.y, o.z]
}

fn tool_in_body_sim(s: &Sim) -> [f64; 3] {
    let tool = s.tool_pose().expect("arm");
    let local = s.vehicle_pose().inverse() * tool;
    local.translation.to_array()
}

fn sim_with_arm() -> Sim {
    Sim::new(
        VehicleParams::girona500(),
        WaterParams::default(),
        &WorldConfig {
            arm: Some(ArmParams::arm5e()),
            ..WorldConfig::default()
        },
    )
    .expect("sim")
}

/// Drives the joints to `targets` with a proportional velocity loop for `seconds`.
fn drive(s: &mut Sim, targets: &[f64], seconds: f64) {
    let n = (seconds / s.dt()) as usize;
    for _ in 0..n {
        let q = s.arm_angles();
        let v: Vec<f64> = q
            .iter()
            .zip(targets)
            .map(|(q, t)| {
                let e = t - q;
                if e.abs() < 0.002 { 0.0 } else { 2.0 * e }
            })
            .collect();
        s.set_arm_velocities(&v).expect("4 joints");
        s.step();
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn the_simulated_arm_matches_its_dh_table() {
    let p = ArmParams::arm5e();
    let mut s = sim_with_arm();
    let q0 = s.arm_angles();
    for (a, b) in q0.iter().zip(&p.initial) {
        assert!((a - b).abs() < 1e-9, "initial angles {q0:?}");
    }
    assert!(dist(tool_in_body_sim(&s), tool_in_body(&p, &q0)) < 1e-9);
    // Reach is about a metre.
    let reach = dist(tool_in_body(&p, &q0), p.mount_position);
    assert!(reach > 0.5 && reach < 1.1, "{reach}");
    for target in [
        [-0.5, 0.6, 0.8, 1.0],
        [0.3, 1.2, 1.5, -2.0],
        [-1.2, 0.2, 0.3, 0.5],
    ] {
        drive(&mut s, &target, 8.0);
        let q = s.arm_angles();
        for (qi, ti) in q.iter().zip(&target) {
            assert!((qi - ti).abs() < 0.01, "{q:?} did not reach {target:?}");
        }
        let fk = tool_in_body(&p, &q);
        let simulated = tool_in_body_sim(&s);
        assert!(
            dist(fk, simulated) < 1e-3,
            "at {q:?}: DH {fk:?} vs simulated {simulated:?}"
        );
    }
}

#[test]
fn joint_motors_reach_their_targets_and_stop_at_the_limits() {
    let p = ArmParams::arm5e();
    let mut s = sim_with_arm();
    let inside = [-0.8, 1.0, 1.2, 2.5];
    drive(&mut s, &inside, 12.0);
    for (q, t) in s.arm_angles().iter().zip(&inside) {
        assert!((q - t).abs() < 0.01, "{q} vs {t}");
    }
    // Beyond the limits: each joint stops at its limit.
    let beyond = [2.0, -1.0, 3.0, 4.0];
    drive(&mut s, &beyond, 15.0);
    let q = s.arm_angles();
    let expect = [
        p.joints[0].limits[1],
        p.joints[1].limits[0],
        p.joints[2].limits[1],
        p.joints[3].limits[1],
    ];
    for (i, (q, e)) in q.iter().zip(&expect).enumerate() {
        assert!((q - e).abs() < 0.02, "joint {i}: {q} vs limit {e}");
    }
    assert!(s.vehicle().position.iter().all(|x| x.is_finite()));
}

#[test]
fn commands_respect_the_speed_limit_and_the_dead_band() {
    let mut s = sim_with_arm();
    s.set_arm_velocities(&[5.0, -0.01, 0.0, f64::NAN])
        .expect("4");
    let c = s.arm().expect("arm").commands().to_vec();
    assert_eq!(c, vec![0.5, -0.06, 0.0, 0.0]);
    assert!(s.set_arm_velocities(&[0.1]).is_err());
    // A joint moving at its speed limit covers speed × time.
    let q0 = s.arm_angles()[0];
    s.set_arm_velocities(&[-0.5, 0.0, 0.0, 0.0]).expect("4");
    for _ in 0..500 {
        s.step();
    }
    let moved = q0 - s.arm_angles()[0];
    assert!((moved - 0.5).abs() < 0.05, "moved {moved} rad in 1 s");
    let mut bad = ArmParams::arm5e();
    bad.initial[1] = 3.0;
    let err = Sim::new(
        VehicleParams::girona500(),
        WaterParams::default(),
        &WorldConfig {
            arm: Some(bad),
            ..WorldConfig::default()
        },
    )
    .expect_err("outside limits");
    assert!(err.to_string().contains("arm.initial[1]"), "{err}");
}
