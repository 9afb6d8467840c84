//! The AAL over real iceoryx2 services: bindings against the catalog, actions and events in
//! one process and across processes, a killed architecture reported as dead.
//!
//! `harness = false`, with `blackboard::harness::main`: given a child role, the binary is
//! the architecture process of the cross-process test; otherwise it runs the tests in
//! `main`'s list.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Child;
use std::time::{Duration, Instant};

use aal::{ActionMsg, ArchitectureLink, EventMsg, ExecutiveLink, Fault, Incoming, Provider};
use blackboard::Domain;
use mcl::Catalog;
use mcs::{BindError, Route, bind, fault_events};
use mission::{Action, Arg, Input, TaskId, Verb};
use petri::player::Player;

fn mission() -> (petri::CertifiedNet, Catalog) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions");
    let src = std::fs::read_to_string(root.join("object_recovery.mcl")).expect("mission");
    let params = std::fs::read_to_string(root.join("object_recovery.params.toml")).expect("params");
    let params = mcl::params_from_toml(&params, "params").expect("params parse");
    let catalog = Catalog::builtin().expect("catalog");
    let compiled = mcl::compile_source(&src, &catalog, &params).expect("compiles");
    (compiled.net, catalog)
}

fn provider(name: &str, catalog: &Catalog, subsystem: mission::Subsystem) -> Provider {
    Provider {
        architecture: name.into(),
        primitives: catalog
            .primitives()
            .iter()
            .filter(|p| p.subsystem == subsystem)
            .map(|p| p.name.to_string())
            .collect(),
    }
}

fn a_mission_binds_when_every_primitive_is_provided_and_is_refused_with_the_full_list_otherwise() {
    use mission::Subsystem;
    let (net, catalog) = mission();
    let vehicle = provider("vehicle", &catalog, Subsystem::Vehicle);
    let arm = provider("arm", &catalog, Subsystem::Arm);
    let b = bind(net.net(), &catalog, &[vehicle.clone(), arm.clone()]).expect("binds");
    let mut seen = BTreeMap::new();
    for (i, t) in net.net().tasks().iter().enumerate() {
        let r = b.route(TaskId(i as u32));
        seen.insert(t.primitive.to_string(), r);
    }
    assert_eq!(seen["Goto"], Route::Architecture(0));
    assert_eq!(seen["Grasp"], Route::Architecture(1));
    assert_eq!(seen["Logs"], Route::Executive);
    assert_eq!(seen["Timeout"], Route::Executive, "{seen:?}");

    // Without the arm: refused, every arm primitive listed once, sorted, with its uses.
    let err = bind(net.net(), &catalog, std::slice::from_ref(&vehicle)).expect_err("no arm");
    let BindError::Missing { missing, providers } = &err else {
        panic!("{err}")
    };
    let names: Vec<&str> = missing.iter().map(|m| m.primitive.as_str()).collect();
    let mut sorted = names.clone();
    sorted.sort_unstable();
    assert_eq!(names, sorted);
    for p in [
        "Grasp",
        "ReachTarget",
        "ReshapeHand",
        "TakeObject",
        "Manipulator",
    ] {
        assert!(names.contains(&p), "{p} missing from {names:?}");
    }
    assert!(missing.iter().all(|m| m.subsystem == "arm" && m.uses >= 1));
    assert_eq!(
        providers,
        &vec![("vehicle".to_string(), vehicle.primitives.len())]
    );
    let text = err.to_string();
    assert!(
        text.contains("no architecture provides") && text.contains("Grasp (arm"),
        "{text}"
    );

    let err = bind(net.net(), &catalog, &[]).expect_err("nothing connected");
    assert!(err.to_string().contains("no architecture is connected"));

    let mut twice = arm.clone();
    twice.primitives.push("Goto".into());
    let err = bind(net.net(), &catalog, &[vehicle, twice]).expect_err("ambiguous");
    assert!(matches!(err, BindError::Ambiguous { ref primitive, .. } if primitive == "Goto"));
}

fn actions_carry_the_resolved_arguments_and_refuse_unbound_ones() {
    let (net, _) = mission();
    let (id, task) = net
        .net()
        .tasks()
        .iter()
        .enumerate()
        .find(|(_, t)| &*t.primitive == "Goto")
        .expect("a Goto");
    let action = Action {
        task: TaskId(id as u32),
        verb: Verb::Enable,
    };
    let msg = mcs::action_message(net.net(), &action, 42).expect("fits");
    assert_eq!(msg.primitive.as_str(), "Goto");
    assert_eq!(msg.kind(), Ok(Verb::Enable));
    assert_eq!(msg.stamp, 42);
    let args: Vec<Arg> = msg.args().collect();
    assert_eq!(args, task.args);
    // The long characterization string of ReshapeHand fits too.
    let (rid, rtask) = net
        .net()
        .tasks()
        .iter()
        .enumerate()
        .find(|(_, t)| &*t.primitive == "ReshapeHand")
        .expect("ReshapeHand");
    let msg = mcs::action_message(
        net.net(),
        &Action {
            task: TaskId(rid as u32),
            verb: Verb::Enable,
        },
        0,
    )
    .expect("fits");
    assert_eq!(msg.args().collect::<Vec<_>>(), rtask.args);

    // Unbound parameters never reach an architecture.
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions/object_recovery.mcl"),
    )
    .expect("mission");
    let catalog = Catalog::builtin().expect("catalog");
    let unbound = mcl::compile_source(&src, &catalog, &BTreeMap::new()).expect("compiles");
    let (gid, _) = unbound
        .net
        .net()
        .tasks()
        .iter()
        .enumerate()
        .find(|(_, t)| &*t.primitive == "Goto")
        .expect("Goto");
    let err = mcs::action_message(
        unbound.net.net(),
        &Action {
            task: TaskId(gid as u32),
            verb: Verb::Enable,
        },
        0,
    )
    .expect_err("unbound");
    assert!(err.to_string().contains("unbound parameter"), "{err}");
    assert!(aal::Name::new(&"x".repeat(33)).is_err());
}

fn wait_incoming(
    link: &mut ExecutiveLink,
    what: &str,
    pred: impl Fn(&Incoming) -> bool,
) -> Incoming {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut out = Vec::new();
    loop {
        link.wait(Duration::from_millis(20), &mut out)
            .expect("wait");
        if let Some(i) = out.iter().position(&pred) {
            return out.swap_remove(i);
        }
        out.clear();
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
    }
}

fn actions_and_events_flow_in_one_process_and_silence_is_a_fault() {
    let domain = Domain::isolated("aal1");
    let arch_node = domain.node("vehicle").expect("node");
    let mut arch =
        ArchitectureLink::connect(arch_node, "vehicle", &["Goto", "Surface"]).expect("arch");
    let exec_node = domain.node("mcs").expect("node");
    let mut exec = ExecutiveLink::new(exec_node, &["vehicle"], Some(Duration::from_millis(200)))
        .expect("exec");
    // A late executive gets the hello as history when the architecture next heartbeats.
    arch.heartbeat().expect("heartbeat");
    let providers = exec.providers(Duration::from_secs(5)).expect("hello");
    assert_eq!(providers[0].primitives, vec!["Goto", "Surface"]);

    let mut action = ActionMsg::default();
    action.task = 7;
    action.verb = aal::verb::ENABLE;
    action.primitive = aal::Name::new("Goto").expect("name");
    exec.dispatch(0, action).expect("dispatch");
    assert!(arch.wait(Duration::from_secs(5)).expect("wait"), "woken");
    let got = arch.try_recv().expect("recv").expect("an action");
    assert_eq!((got.task, got.kind(), got.seq), (7, Ok(Verb::Enable), 1));
    assert_eq!(got.primitive.as_str(), "Goto");
    assert!(arch.try_recv().expect("recv").is_none());

    arch.send(EventMsg::new(TaskId(7), "fail", "unreachable: depth 3000 m", 9).expect("event"))
        .expect("send");
    let Incoming::Event { from, event } = wait_incoming(&mut exec, "the event", |i| {
        matches!(i, Incoming::Event { .. })
    }) else {
        unreachable!()
    };
    assert_eq!(from, 0);
    assert_eq!(event.reason.as_str(), "unreachable: depth 3000 m");
    assert_eq!(
        event.to_input(),
        Input::Event {
            task: TaskId(7),
            event: "fail".into()
        }
    );
    // Heartbeats keep it alive (each poll comes right after a heartbeat, so a slow machine
    // cannot make this silent); then silence is reported once.
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(50));
        arch.heartbeat().expect("heartbeat");
        let mut out = Vec::new();
        exec.poll(&mut out).expect("poll");
        assert!(
            out.iter().all(|i| !matches!(i, Incoming::Fault(_))),
            "{out:?}"
        );
    }
    let fault = wait_incoming(&mut exec, "silence", |i| matches!(i, Incoming::Fault(_)));
    assert!(
        matches!(fault, Incoming::Fault(Fault::Silent { ref architecture, for_ms }) if architecture == "vehicle" && for_ms >= 200),
        "{fault:?}"
    );
    // Silent until heard again (the executive sends it nothing meanwhile).
    assert!(exec.is_silent(0) && !exec.is_dead(0));
    arch.heartbeat().expect("heartbeat");
    let mut out = Vec::new();
    exec.poll(&mut out).expect("poll");
    assert!(!exec.is_silent(0), "heard again");
}

fn action(task: u32, verb: u8) -> ActionMsg {
    let mut a = ActionMsg::default();
    a.task = task;
    a.verb = verb;
    a.primitive = aal::Name::new("Goto").expect("name");
    a
}

/// A round's actions are published as they are sent and the architecture is woken once, by
/// the flush; and an executive with nothing to do blocks (its wait returns only for
/// supervision), it does not spin.
fn a_round_wakes_the_architecture_once_and_an_idle_executive_blocks() {
    let domain = Domain::isolated("aal3");
    let arch_node = domain.node("vehicle").expect("node");
    let mut arch = ArchitectureLink::connect(arch_node, "vehicle", &["Goto"]).expect("arch");
    let exec_node = domain.node("mcs").expect("node");
    let mut exec = ExecutiveLink::new(exec_node, &["vehicle"], None).expect("exec");
    arch.heartbeat().expect("heartbeat");
    exec.providers(Duration::from_secs(5)).expect("hello");

    exec.send(0, action(1, aal::verb::DISABLE)).expect("send");
    exec.send(0, action(2, aal::verb::ENABLE)).expect("send");
    // Published but not yet woken for: the wait times out, the actions are there.
    assert!(
        !arch.wait(Duration::from_millis(200)).expect("wait"),
        "no wake-up before the flush"
    );
    let (got, errors) = arch.drain();
    assert_eq!(errors, 0);
    assert_eq!(got.iter().map(|a| a.task).collect::<Vec<_>>(), [1, 2]);
    exec.send(0, action(3, aal::verb::ENABLE)).expect("send");
    exec.flush().expect("flush");
    assert!(
        arch.wait(Duration::from_secs(5)).expect("wait"),
        "woken by the flush"
    );
    assert_eq!(arch.try_recv().expect("recv").map(|a| a.task), Some(3));
    // Flushed once, woken once.
    assert!(
        !arch.wait(Duration::from_millis(100)).expect("wait"),
        "a second wake-up"
    );

    // Idle for half a second, the architecture heartbeating now and then: the executive's
    // wait returns for the supervision tick (every 50 ms) and the heartbeats it reads there,
    // a few times, not in a loop.
    let start = Instant::now();
    let mut returns = 0;
    let mut out = Vec::new();
    while start.elapsed() < Duration::from_millis(500) {
        exec.wait(Duration::from_secs(1), &mut out).expect("wait");
        returns += 1;
        if returns % 3 == 0 {
            arch.heartbeat().expect("heartbeat");
        }
    }
    assert!(out.is_empty(), "{out:?}");
    // About ten (one per tick); a wait that spun would return thousands of times, one whose
    // timeout is cut to the kernel's timer granularity some sixty.
    assert!(
        returns <= 20,
        "the executive's wait returned {returns} times in 0.5 s with nothing to do"
    );
}

/// An architecture that connected before the executive and never heartbeats: the executive
/// asks for its hello and gets it (it used to wait for a heartbeat, then fail after its
/// timeout with "no hello"); the mission's actions then flow.
fn an_architecture_that_started_first_is_found_without_a_heartbeat() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let domain = Domain::isolated("aal4");
    let node = domain.node("vehicle").expect("node");
    let mut arch = ArchitectureLink::connect(node, "vehicle", &["Goto"]).expect("arch");
    let stop = Arc::new(AtomicBool::new(false));
    let st = Arc::clone(&stop);
    let answering = std::thread::spawn(move || {
        let mut answered = 0;
        while !st.load(Ordering::SeqCst) {
            arch.wait(Duration::from_millis(500)).expect("wait");
            while let Some(a) = arch.try_recv().expect("recv") {
                if a.kind() == Ok(Verb::Enable) {
                    arch.send(EventMsg::new(TaskId(a.task), "ok", "", 0).expect("event"))
                        .expect("send");
                    answered += 1;
                }
            }
        }
        answered
    });
    let mut exec =
        ExecutiveLink::new(domain.node("mcs").expect("node"), &["vehicle"], None).expect("exec");
    let providers = exec
        .providers(Duration::from_secs(5))
        .expect("the hello, asked for");
    assert_eq!(providers[0].primitives, vec!["Goto"]);
    exec.dispatch(0, action(5, aal::verb::ENABLE))
        .expect("dispatch");
    let got = wait_incoming(&mut exec, "the answer", |i| {
        matches!(i, Incoming::Event { .. })
    });
    assert!(matches!(got, Incoming::Event { event, .. } if event.task == 5));
    stop.store(true, Ordering::SeqCst);
    assert_eq!(answering.join().expect("the architecture"), 1);
}

/// A test architecture: `Goto` beyond 100 m is refused, any other ends at the next step.
struct Tester {
    running: Vec<TaskId>,
    disabled: Vec<TaskId>,
}

impl aal::Architecture for Tester {
    fn name(&self) -> &str {
        "vehicle"
    }
    fn primitives(&self) -> Vec<String> {
        vec!["Goto".into()]
    }
    fn request(&mut self, _now: u64, request: aal::Request) -> Result<(), String> {
        match request {
            aal::Request::Enable { task, args, .. } => {
                if matches!(args.first(), Some(Arg::Number(x)) if *x > 100.0) {
                    return Err("unreachable: beyond 100 m".into());
                }
                self.running.push(task);
            }
            aal::Request::Disable { task, .. } => self.disabled.push(task),
            aal::Request::Command { .. } => return Err("no commands here".into()),
        }
        Ok(())
    }
    fn step(&mut self, _now: u64, ended: &mut Vec<(TaskId, aal::Ended)>) {
        ended.extend(self.running.drain(..).map(|t| (t, aal::Ended::Ok)));
    }
}

/// The driver decodes actions into requests, answers the architecture's outcomes, and says
/// why it refuses what the architecture does not speak.
fn the_driver_answers_for_its_architecture_and_refuses_what_it_does_not_speak() {
    let domain = Domain::isolated("aal5");
    let mut driver = aal::Driver::connect(
        domain.node("vehicle").expect("node"),
        Tester {
            running: Vec::new(),
            disabled: Vec::new(),
        },
    )
    .expect("driver");
    let mut exec =
        ExecutiveLink::new(domain.node("mcs").expect("node"), &["vehicle"], None).expect("exec");
    driver.cycle(0).expect("cycle");
    let providers = exec.providers(Duration::from_secs(5)).expect("hello");
    assert_eq!(providers[0].primitives, vec!["Goto"]);
    let goto = |task, x: f64| {
        ActionMsg::new(
            task,
            Verb::Enable,
            "Goto",
            &[aal::ArgMsg::number(x), aal::ArgMsg::number(0.0)],
        )
        .expect("action")
    };
    exec.send(0, goto(1, 10.0)).expect("send");
    exec.send(0, goto(2, 500.0)).expect("send");
    exec.send(
        0,
        ActionMsg::new(3, Verb::Enable, "Sonar", &[]).expect("action"),
    )
    .expect("send");
    let mut odd = goto(4, 1.0);
    odd.verb = 9;
    exec.send(0, odd).expect("send");
    exec.send(
        0,
        ActionMsg::new(5, Verb::Execute, "Goto", &[]).expect("action"),
    )
    .expect("send");
    exec.send(
        0,
        ActionMsg::new(1, Verb::Disable, "Goto", &[]).expect("action"),
    )
    .expect("send");
    exec.flush().expect("flush");
    assert_eq!(driver.cycle(1).expect("cycle"), 6);
    let mut got = BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    while got.len() < 5 && Instant::now() < deadline {
        let mut out = Vec::new();
        exec.wait(Duration::from_millis(20), &mut out)
            .expect("wait");
        for i in out {
            if let Incoming::Event { event, .. } = i {
                got.insert(
                    event.task,
                    (
                        event.event.as_str().to_owned(),
                        event.reason.as_str().to_owned(),
                    ),
                );
            }
        }
    }
    let reason = |t: u32| got[&t].1.clone();
    assert_eq!(got[&1], ("ok".to_owned(), String::new()));
    assert_eq!(
        (got[&2].0.as_str(), reason(2)),
        ("fail", "unreachable: beyond 100 m".into())
    );
    assert_eq!(
        reason(3),
        "`Sonar` is not a primitive of the vehicle architecture"
    );
    assert_eq!(reason(4), "unknown verb code 9");
    assert_eq!(reason(5), "no commands here");
    assert_eq!(driver.architecture().disabled, vec![TaskId(1)]);
    assert_eq!(driver.errors(), 0);
}

/// The architecture process: announces `Goto`, answers every enable with `ok`.
fn child_architecture() {
    let domain = Domain::from_env().expect("domain");
    let node = domain.node("vehicle").expect("node");
    let mut link = ArchitectureLink::connect(node, "vehicle", &["Goto"]).expect("link");
    let end = Instant::now() + Duration::from_secs(60);
    while Instant::now() < end {
        link.wait(Duration::from_millis(10)).expect("wait");
        while let Some(a) = link.try_recv().expect("recv") {
            if a.kind() == Ok(Verb::Enable) {
                link.send(EventMsg::new(TaskId(a.task), "ok", "", a.stamp).expect("event"))
                    .expect("send");
            }
        }
        link.heartbeat().expect("heartbeat");
    }
}

fn spawn_child(domain: &Domain) -> Child {
    domain
        .child("vehicle")
        .and_then(|mut c| c.spawn())
        .expect("spawn")
}

fn a_killed_architecture_process_is_reported_dead_and_fails_its_running_primitives() {
    let domain = Domain::isolated("aal2");
    let mut child = spawn_child(&domain);
    let node = domain.node("mcs").expect("node");
    let mut exec = ExecutiveLink::new(node, &["vehicle"], None).expect("exec");
    let providers = exec
        .providers(Duration::from_secs(20))
        .expect("hello from the child");
    assert_eq!(providers[0].primitives, vec!["Goto"]);

    // A round trip across processes.
    let mut action = ActionMsg::default();
    action.task = 3;
    action.verb = aal::verb::ENABLE;
    exec.dispatch(0, action).expect("dispatch");
    let ev = wait_incoming(&mut exec, "the echo", |i| {
        matches!(i, Incoming::Event { .. })
    });
    assert!(
        matches!(ev, Incoming::Event { event, .. } if event.task == 3 && event.event.as_str() == "ok")
    );

    child.kill().expect("kill");
    child.wait().expect("reap");
    let fault = wait_incoming(&mut exec, "the dead fault", |i| {
        matches!(i, Incoming::Fault(_))
    });
    assert_eq!(
        fault,
        Incoming::Fault(Fault::Dead {
            architecture: "vehicle".into()
        })
    );
    assert!(exec.is_dead(0));
    let err = exec.dispatch(0, ActionMsg::default()).expect_err("dead");
    assert!(err.to_string().contains("is dead"), "{err}");

    // What the executive does with it: the running vehicle primitives end as failed.
    let (net, catalog) = mission();
    let b = bind(
        net.net(),
        &catalog,
        &[
            provider("vehicle", &catalog, mission::Subsystem::Vehicle),
            provider("arm", &catalog, mission::Subsystem::Arm),
        ],
    )
    .expect("binds");
    let mut player = Player::new(&net).expect("player");
    player.start(0).expect("start");
    let active = player.active_tasks();
    let inputs = fault_events(net.net(), &b, 0, &active);
    assert!(!inputs.is_empty());
    for i in &inputs {
        let Input::Event { task, .. } = i else {
            unreachable!()
        };
        assert_eq!(b.route(*task), Route::Architecture(0));
    }
}

fn main() {
    blackboard::harness::main(
        &[("vehicle", child_architecture)],
        &[
            ("a_mission_binds_when_every_primitive_is_provided_and_is_refused_with_the_full_list_otherwise", a_mission_binds_when_every_primitive_is_provided_and_is_refused_with_the_full_list_otherwise),
            ("actions_carry_the_resolved_arguments_and_refuse_unbound_ones", actions_carry_the_resolved_arguments_and_refuse_unbound_ones),
            ("actions_and_events_flow_in_one_process_and_silence_is_a_fault", actions_and_events_flow_in_one_process_and_silence_is_a_fault),
            ("a_killed_architecture_process_is_reported_dead_and_fails_its_running_primitives", a_killed_architecture_process_is_reported_dead_and_fails_its_running_primitives),
            ("a_round_wakes_the_architecture_once_and_an_idle_executive_blocks", a_round_wakes_the_architecture_once_and_an_idle_executive_blocks),
            ("an_architecture_that_started_first_is_found_without_a_heartbeat", an_architecture_that_started_first_is_found_without_a_heartbeat),
            ("the_driver_answers_for_its_architecture_and_refuses_what_it_does_not_speak", the_driver_answers_for_its_architecture_and_refuses_what_it_does_not_speak),
        ],
    )
}
