//! Grasping for real: the jaws close on the object lying on the seabed, the attach rule holds
//! it, the arm lifts it, the wrist feels its weight; a slip drops it back and the contacts
//! are lost.

use rapier3d_f64::math::Vector;
use sim::{Arm, ArmParams, JawParams, ObjectParams, Sim, VehicleParams, WaterParams, WorldConfig};

const SEABED: f64 = 12.0;

/// An arm configuration whose tool axis points straight down (searched on the DH model).
fn tool_down(p: &ArmParams) -> Vec<f64> {
    let mut best = (f64::MAX, vec![0.0; 4]);
    let (l1, l2) = (p.joints[1].limits, p.joints[2].limits);
    for i in 0..=90 {
        for k in 0..=120 {
            let q = vec![
                0.0,
                l1[0] + (l1[1] - l1[0]) * i as f64 / 90.0,
                l2[0] + (l2[1] - l2[0]) * k as f64 / 120.0,
                0.0,
            ];
            let z = Arm::forward_kinematics(p, &q).rotation * Vector::Z;
            let err = (z - Vector::Z).length();
            if err < best.0 {
                best = (err, q);
            }
        }
    }
    assert!(best.0 < 0.05, "no tool-down configuration: {}", best.0);
    best.1
}

fn world() -> Sim {
    let mut arm = ArmParams::arm5e();
    arm.initial = tool_down(&arm);
    let jaws = JawParams {
        initial_opening: 0.2,
        ..JawParams::default()
    };
    let tool = Arm::forward_kinematics(&arm, &arm.initial);
    let ty = tool.rotation * Vector::Y;
    let object = ObjectParams {
        position: [0.0, 0.0],
        yaw: (-ty.x).atan2(ty.y),
        ..ObjectParams::default()
    };
    // The fingers' mid-length 2 cm above the object's centre.
    let mid = tool.translation + tool.rotation * Vector::new(0.0, 0.0, jaws.finger_length / 2.0);
    let centre = Vector::new(0.0, 0.0, SEABED - object.size[2] / 2.0 - 0.02);
    let vehicle = centre - mid;
    Sim::new(
        VehicleParams::girona500(),
        WaterParams::default(),
        &WorldConfig {
            seabed_depth: Some(SEABED),
            position: vehicle.to_array(),
            arm: Some(arm),
            jaws: Some(jaws),
            object: Some(object),
            ..WorldConfig::default()
        },
    )
    .expect("sim")
}

fn run(s: &mut Sim, seconds: f64, mut each: impl FnMut(&mut Sim)) {
    for _ in 0..(seconds / s.dt()) as usize {
        each(s);
        s.step();
    }
}

#[test]
fn the_jaws_grasp_lift_and_drop_the_object() {
    let mut s = world();
    let rest = s.object_pose().expect("object").translation;
    // Let the object settle on the seabed.
    run(&mut s, 0.5, |_| {});
    assert!(!s.holds_object());
    assert_eq!(s.jaw_contacts(), [false, false]);
    let opening = s.jaw_opening().expect("jaws");
    assert!((opening - 0.2).abs() < 0.005, "{opening}");

    // Close until contact and force: the hold forms.
    s.set_jaw_velocity(-0.05).expect("jaws");
    run(&mut s, 2.0, |_| {});
    assert_eq!(s.jaw_contacts(), [true, true]);
    assert!(s.holds_object(), "held after closing");
    let gap = s.jaw_opening().expect("jaws") - JawParams::default().finger_size[1];
    assert!(
        (gap - 0.15).abs() < 0.01,
        "the fingers stop on the object: gap {gap}"
    );

    // Lift it: the vehicle rises on its heave thrusters, the object with it.
    run(&mut s, 3.0, |s| {
        s.set_thrusters(&[0.0, 0.0, -0.4, -0.4, 0.0]).expect("5");
    });
    s.set_thrusters(&[0.0; 5]).expect("5");
    run(&mut s, 2.0, |_| {});
    let lifted = s.object_pose().expect("object").translation;
    assert!(rest.z - lifted.z > 0.3, "lifted {} m", rest.z - lifted.z);
    assert!(s.holds_object());
    // The wrist carries the object's weight in water (6 kg, 4.5 l: 14.7 N).
    let f = s.wrist_force();
    let wet = 6.0 * 9.81 - 1000.0 * 9.81 * 0.3 * 0.15 * 0.1;
    let fz = f[2].abs();
    assert!(
        (fz - wet).abs() < 0.25 * wet,
        "wrist force {f:?}, wet weight {wet}"
    );

    // A slip: it falls back to the seabed and the contacts are lost for real.
    assert!(s.slip_object());
    run(&mut s, 8.0, |_| {});
    assert!(!s.holds_object());
    assert_eq!(s.jaw_contacts(), [false, false]);
    let fallen = s.object_pose().expect("object").translation;
    assert!(
        (fallen.z - (SEABED - 0.05)).abs() < 0.03,
        "object at {fallen:?}"
    );
    assert!(!s.slip_object(), "nothing left to slip");
}

#[test]
fn opening_the_jaws_lets_go() {
    let mut s = world();
    s.set_jaw_velocity(-0.05).expect("jaws");
    run(&mut s, 2.0, |_| {});
    assert!(s.holds_object());
    s.set_jaw_velocity(0.05).expect("jaws");
    run(&mut s, 1.0, |_| {});
    assert!(!s.holds_object());
    assert_eq!(s.jaw_contacts(), [false, false]);
}

#[test]
fn closing_on_nothing_holds_nothing() {
    let mut s = world();
    // Raise the arm first so that the object is out of the jaws.
    run(&mut s, 3.0, |s| {
        s.set_arm_velocities(&[0.0, -0.2, 0.0, 0.0]).expect("4");
    });
    s.set_arm_velocities(&[0.0; 4]).expect("4");
    s.set_jaw_velocity(-0.05).expect("jaws");
    run(&mut s, 5.0, |_| {});
    assert!(!s.holds_object());
    let closed = s.jaw_opening().expect("jaws");
    assert!(
        (closed - JawParams::default().min_opening).abs() < 0.01,
        "{closed}"
    );
}

/// The scenario's slip fault waits for the object to be held, then drops it; the arm's
/// sensors show the contact and then its loss.
#[test]
fn a_scenario_slip_waits_for_the_hold_and_the_arm_sensors_see_it() {
    use sim::{FaultKind, FaultSpec, Reading, Scenario, Simulation};
    let template = world();
    let start = template.vehicle().position;
    let object = template.object_params().expect("object").clone();
    let mut arm = ArmParams::arm5e();
    arm.initial = tool_down(&arm);
    let mut scenario = Scenario::default_scenario().expect("default");
    scenario.seabed_depth = SEABED;
    scenario.start = start;
    scenario.current = [0.0; 3];
    scenario.object = Some(object);
    scenario.faults = vec![FaultSpec {
        at: 0.0,
        kind: FaultKind::ObjectSlip { lifted: 0.0 },
    }];
    let mut s = Simulation::new(scenario, VehicleParams::girona500(), Some(arm)).expect("valid");
    s.sim_mut().set_jaw_velocity(-0.05).expect("jaws");
    let mut contact_seen = false;
    let mut held_at = None;
    for _ in 0..1500 {
        let readings = s.step().to_vec();
        for r in readings {
            if let Reading::Arm { contact, .. } = r {
                contact_seen |= contact == [true, true];
            }
        }
        if held_at.is_none() && !s.applied_faults().is_empty() {
            held_at = Some(s.time_ns());
            assert!(!s.sim().holds_object(), "the slip let go at once");
        }
    }
    assert!(contact_seen, "the arm's sensors saw both fingers touch");
    let (t, kind) = s.applied_faults()[0].clone();
    assert_eq!(kind, FaultKind::ObjectSlip { lifted: 0.0 });
    assert!(t > 500_000_000, "the slip waited for the hold (at {t} ns)");
    assert_eq!(s.applied_faults().len(), 1, "once");
    // The jaws are still closing on it where it lies: after the slip they hold it again.
    assert!(s.sim().holds_object());
}
