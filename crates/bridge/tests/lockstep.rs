//! The simulator and the architectures as periodic tasks of one lockstep run, speaking to an
//! executive over the AAL's iceoryx2 links, the vehicle publishing its navigation on the
//! blackboard and the arm aiming with it.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use aal::{ActionMsg, ArchitectureLink, ArgMsg, EventMsg, ExecutiveLink, Incoming};
use blackboard::{BoardReader, Domain, Freshness, ProducerBuilder};
use bridge::{SharedSim, SharedVehicleIo, SimDrivers, SimTask};
use mission::Verb;
use runtime::Lockstep;
use sim::{Scenario, Simulation, VehicleParams};
use vehicle::{
    ControlParams, Controller, Mode, NAV, Navigator, NavigatorParams, PrimitiveParams,
    VehicleArchitecture, VehicleTask,
};

/// The simulation of `scenario` (with the arm if asked) and the vehicle's task over it: its
/// AAL link, its navigation published on the blackboard of `domain`. The producer must live
/// as long as the task writes.
fn vehicle_task(
    domain: &Domain,
    scenario: Scenario,
    with_arm: bool,
) -> (
    SharedSim,
    VehicleTask<SharedVehicleIo>,
    blackboard::Producer,
) {
    let start = scenario.start;
    let p = VehicleParams::girona500();
    let alloc = bridge::allocator(&p);
    let arm = with_arm.then(sim::ArmParams::arm5e);
    let sim: SharedSim = Arc::new(Mutex::new(SimDrivers::new(
        Simulation::new(scenario, p, arm).expect("valid"),
    )));
    let vnode = domain.node("vehicle").expect("node");
    let link = ArchitectureLink::connect(
        vnode.clone(),
        "vehicle",
        &VehicleTask::<SharedVehicleIo>::primitives(),
    )
    .expect("link");
    let mut producer = ProducerBuilder::new(vnode, "vehicle")
        .entry(NAV)
        .create()
        .expect("blackboard");
    let nav_writer = producer.writer(NAV).expect("entry");
    let arch = VehicleArchitecture::new(
        Navigator::new(NavigatorParams::default(), Mode::Usbl, start, 0.1),
        Controller::new(ControlParams::default()),
        alloc,
        PrimitiveParams::default(),
    );
    let task = VehicleTask::new(
        arch,
        link,
        SharedVehicleIo(sim.clone()),
        100_000_000,
        Some(nav_writer),
    );
    (sim, task, producer)
}

/// Runs the lockstep in 50 ms slices, the executive polling in between (no wall-clock
/// waiting), until `task` reports or `limit_s` simulated seconds pass.
fn wait(exec: &mut ExecutiveLink, lockstep: &mut Lockstep, task: u32, limit_s: u64) -> EventMsg {
    let end = lockstep.now() + limit_s * 1_000_000_000;
    let mut inbox = Vec::new();
    while lockstep.now() < end {
        lockstep.run_until(lockstep.now() + 50_000_000);
        exec.poll(&mut inbox).expect("poll");
        for i in inbox.drain(..) {
            if let Incoming::Event { event, .. } = i
                && event.task == task
            {
                return event;
            }
        }
    }
    panic!("task {task} did not report in {limit_s} s");
}

fn action(task: u32, v: Verb, name: &str, args: &[ArgMsg]) -> ActionMsg {
    ActionMsg::new(task, v, name, args).expect("fits")
}

#[test]
fn the_vehicle_task_runs_an_action_from_the_executive_in_lockstep() {
    let domain = Domain::isolated("lockstep");
    let mut scenario = Scenario::default_scenario().expect("default");
    scenario.object = None;
    let (sim, task, _producer) = vehicle_task(&domain, scenario, false);

    let mut lockstep = Lockstep::new(0);
    lockstep.add(SimTask::new(sim.clone())).expect("sim task");
    lockstep.add(task).expect("vehicle task");

    let enode = domain.node("mcs").expect("node");
    let mut exec = ExecutiveLink::new(enode.clone(), &["vehicle"], None).expect("link");
    // The hello arrives with the task's first heartbeat.
    lockstep.run_until(200_000_000);
    let providers = exec.providers(Duration::from_secs(5)).expect("hello");
    assert!(
        providers[0]
            .primitives
            .iter()
            .any(|p| p == "AchieveAltitude")
    );

    let on = [ArgMsg::symbol("ON").expect("short")];
    exec.dispatch(0, action(1, Verb::Execute, "Vehicle", &on))
        .expect("dispatch");
    exec.dispatch(
        0,
        action(2, Verb::Enable, "AchieveAltitude", &[ArgMsg::number(3.0)]),
    )
    .expect("dispatch");
    let e = wait(&mut exec, &mut lockstep, 2, 200);
    assert_eq!(e.event.as_str(), "ok", "{e:?}");
    let (depth, seabed) = {
        let s = sim.lock().expect("sim");
        (
            s.sim.sim().vehicle().position[2],
            s.sim.scenario().seabed_depth,
        )
    };
    assert!(
        (seabed - depth - 3.0).abs() < 0.35,
        "altitude {}",
        seabed - depth
    );

    // The navigation on the blackboard, from another node: fresh, close to the truth.
    let reader = BoardReader::open(enode, "vehicle", NAV, 500_000_000).expect("reader");
    let r = reader.read(lockstep.now());
    assert_eq!(r.freshness(), Freshness::Fresh);
    assert!(
        (r.value().position[2] - depth).abs() < 0.1,
        "{:?} vs {depth}",
        r.value().position
    );
    assert_eq!(r.value().valid, 1);
    let report = lockstep.finish();
    assert!(
        report
            .tasks
            .iter()
            .any(|t| t.name == "vehicle" && t.steps > 10)
    );
}

/// The manipulation phase of Fig. 5 with both architectures as tasks, driven through the AAL
/// by actions from an executive link, the arm aiming with the vehicle's navigation read from
/// the blackboard.
#[test]
fn both_architectures_take_the_object_through_the_aal_in_lockstep() {
    use arm::{ArmArchitecture, ArmModel, ArmPrimitiveParams, ArmTask};
    use bridge::SharedArmIo;

    let domain = Domain::isolated("lockstep2");
    let mut scenario = Scenario::default_scenario().expect("default");
    scenario.current = [0.05, 0.0, 0.0];
    let object = scenario.object.clone().expect("object");
    let altitude = ArmPrimitiveParams::default().grasp_height + 0.06 + 1.18;
    scenario.start = [
        object.position[0] - 0.85,
        object.position[1],
        scenario.seabed_depth - altitude,
    ];
    let (sim, vtask, _producer) = vehicle_task(&domain, scenario, true);
    let anode = domain.node("arm").expect("node");
    let alink =
        ArchitectureLink::connect(anode.clone(), "arm", &ArmTask::<SharedArmIo>::primitives())
            .expect("link");
    let nav = BoardReader::open(anode, "vehicle", NAV, 300_000_000).expect("nav reader");
    let atask = ArmTask::new(
        ArmArchitecture::new(ArmModel::arm5e(), ArmPrimitiveParams::default()),
        alink,
        SharedArmIo(sim.clone()),
        nav,
        50_000_000,
    );
    let mut lockstep = Lockstep::new(0);
    lockstep.add(SimTask::new(sim.clone())).expect("sim");
    lockstep.add(vtask).expect("vehicle");
    lockstep.add(atask).expect("arm");

    let enode = domain.node("mcs").expect("node");
    let mut exec = ExecutiveLink::new(enode, &["vehicle", "arm"], None).expect("link");
    lockstep.run_until(200_000_000);
    exec.providers(Duration::from_secs(5)).expect("hellos");

    let on = [ArgMsg::symbol("ON").expect("short")];
    let vehicle_actions: [(u32, Verb, &str, Vec<ArgMsg>); 3] = [
        (1, Verb::Execute, "Vehicle", on.to_vec()),
        (2, Verb::Enable, "StationKeeping", vec![]),
        (
            3,
            Verb::Enable,
            "KeepAltitude",
            vec![ArgMsg::number(altitude)],
        ),
    ];
    for (task, v, name, args) in vehicle_actions {
        exec.dispatch(0, action(task, v, name, &args))
            .expect("dispatch");
    }
    exec.dispatch(1, action(4, Verb::Execute, "Manipulator", &on))
        .expect("dispatch");
    lockstep.run_until(lockstep.now() + 2_000_000_000);
    let steps: [(u32, &str, Vec<ArgMsg>, u64); 4] = [
        (
            5,
            "ReshapeHand",
            vec![ArgMsg::text("length=0.19;orientation=-15.2551").expect("short")],
            20,
        ),
        (
            6,
            "ReachTarget",
            vec![
                ArgMsg::number(object.position[0]),
                ArgMsg::number(object.position[1]),
            ],
            40,
        ),
        (7, "Grasp", vec![], 20),
        (8, "TakeObject", vec![], 40),
    ];
    for (task, name, args, limit) in steps {
        exec.dispatch(1, action(task, Verb::Enable, name, &args))
            .expect("dispatch");
        let e = wait(&mut exec, &mut lockstep, task, limit);
        assert_eq!(e.event.as_str(), "ok", "{name}: {e:?}");
        exec.dispatch(1, action(task, Verb::Disable, name, &[]))
            .expect("dispatch");
    }
    let s = sim.lock().expect("sim");
    assert!(s.sim.sim().holds_object());
    let z = s.sim.sim().object_pose().expect("object").translation.z;
    assert!(z < s.sim.scenario().seabed_depth - 0.13, "lifted: {z}");
}

/// The arm architecture's model comes from the description the simulator builds its arm
/// from: the built-in ARM 5E gives the kinematics' own table, and a longer forearm moves the
/// simulated tool and the model's forward kinematics alike.
#[test]
fn the_arm_model_follows_the_vehicle_description() {
    let builtin = bridge::arm_model(&sim::ArmParams::arm5e()).expect("a translated mount");
    assert_eq!(builtin, arm::ArmModel::arm5e(), "the two DH tables agree");
    for stretch in [0.0, 0.12] {
        let mut params = sim::ArmParams::arm5e();
        params.joints[1].a += stretch;
        let model = bridge::arm_model(&params).expect("a translated mount");
        let mut scenario = Scenario::default_scenario().expect("scenario");
        scenario.object = None;
        let s = Simulation::new(scenario, VehicleParams::girona500(), Some(params)).expect("valid");
        let world = s.sim();
        let q = world.arm_angles();
        let tool = world.tool_pose().expect("an arm");
        let body = world.vehicle_pose().inverse() * tool.translation;
        let (fk, _) = model.forward(&q);
        let d =
            ((fk[0] - body.x).powi(2) + (fk[1] - body.y).powi(2) + (fk[2] - body.z).powi(2)).sqrt();
        assert!(
            d < 1e-3,
            "stretch {stretch}: model {fk:?}, simulator {body:?}"
        );
    }
    let mut rotated = sim::ArmParams::arm5e();
    rotated.mount_rpy[2] = 0.1;
    assert!(
        bridge::arm_model(&rotated).is_none(),
        "a rotated mount is refused"
    );
}
