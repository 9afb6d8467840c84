//! The executive loop over real iceoryx2 services: a mission runs to its end, the operator
//! aborts it through its own structure, a crashed architecture fails its primitives, and a
//! mission that needs what nobody provides never starts.
//!
//! `harness = false`, with `blackboard::harness::main`: given a child role, the binary is
//! the vehicle process of the crash test; otherwise it runs the tests in `main`'s list.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use aal::{ActionMsg, ArchitectureLink, EventMsg, ExecutiveLink, Fault, OperatorLink};
use blackboard::Domain;
use mcl::Catalog;
use mcs::{ExecError, Executive, FaultPolicy, Notice};
use mission::{Command as OpCommand, TaskId, Verb};
use petri::CertifiedNet;
use petri::player::Outcome;
use runtime::{Clock, Monotonic, SECOND};

const MISSION: &str = "mission {
  try { Goto(1.0, 2.0); Surface() }
  catch { WaterLeakage() }
  do { Surface() }
}";

fn compile(src: &str) -> CertifiedNet {
    let catalog = Catalog::builtin().expect("catalog");
    mcl::compile_source(src, &catalog, &BTreeMap::new())
        .expect("compiles")
        .net
}

type Seen = Arc<Mutex<Vec<ActionMsg>>>;

/// An architecture on its own thread: answers `ok` to the enables `answer` accepts.
fn architecture(
    domain: &Domain,
    name: &'static str,
    primitives: &'static [&'static str],
    answer: fn(&ActionMsg) -> bool,
) -> (Seen, Arc<AtomicBool>, std::thread::JoinHandle<()>) {
    let seen: Seen = Arc::default();
    let stop = Arc::new(AtomicBool::new(false));
    let node = domain.node(name).expect("node");
    let (s, st) = (Arc::clone(&seen), Arc::clone(&stop));
    let handle = std::thread::spawn(move || {
        let mut link = ArchitectureLink::connect(node, name, primitives).expect("link");
        while !st.load(Ordering::SeqCst) {
            link.wait(Duration::from_millis(5)).expect("wait");
            while let Some(a) = link.try_recv().expect("recv") {
                s.lock().expect("seen").push(a);
                if a.kind() == Ok(Verb::Enable) && answer(&a) {
                    link.send(EventMsg::new(TaskId(a.task), "ok", "", 0).expect("event"))
                        .expect("send");
                }
            }
            link.heartbeat().expect("heartbeat");
        }
    });
    (seen, stop, handle)
}

fn executive<'n>(domain: &Domain, net: &'n CertifiedNet) -> Result<Executive<'n>, ExecError> {
    let node = domain.node("mcs").expect("node");
    let link = ExecutiveLink::new(node, &["vehicle"], None).expect("link");
    Executive::new(
        net,
        &Catalog::builtin().expect("catalog"),
        link,
        Duration::from_secs(20),
        FaultPolicy::default(),
    )
}

fn names(seen: &Seen) -> Vec<(String, Verb)> {
    seen.lock()
        .expect("seen")
        .iter()
        .map(|a| {
            (
                a.primitive.as_str().to_owned(),
                a.kind().expect("a known verb"),
            )
        })
        .collect()
}

fn a_mission_runs_to_ok_event_driven() {
    let domain = Domain::isolated("exec1");
    let net = compile(MISSION);
    let (seen, stop, h) = architecture(
        &domain,
        "vehicle",
        &["Goto", "Surface", "WaterLeakage"],
        |a| a.primitive.as_str() != "WaterLeakage",
    );
    let mut exec = executive(&domain, &net).expect("binds");
    let clock = Monotonic;
    exec.start(clock.now()).expect("start");
    let outcome = exec
        .run(&clock, Some(clock.now() + 20 * SECOND))
        .expect("runs");
    stop.store(true, Ordering::SeqCst);
    h.join().expect("architecture");
    assert_eq!(outcome, Some(Outcome::Ok));
    let got = names(&seen);
    // Goto then Surface, each enabled then disabled; the alarm monitor enabled at the start
    // and disabled at the end.
    let enables: Vec<&str> = got
        .iter()
        .filter(|(_, v)| *v == Verb::Enable)
        .map(|(n, _)| n.as_str())
        .collect();
    assert_eq!(enables.iter().filter(|n| **n == "WaterLeakage").count(), 1);
    let body: Vec<&str> = enables
        .iter()
        .copied()
        .filter(|n| *n != "WaterLeakage")
        .collect();
    assert_eq!(body, vec!["Goto", "Surface"]);
    assert!(got.contains(&("WaterLeakage".into(), Verb::Disable)));
    // The Goto carried its arguments.
    let goto = seen
        .lock()
        .expect("seen")
        .iter()
        .find(|a| a.primitive.as_str() == "Goto")
        .copied()
        .expect("goto");
    assert_eq!(
        (goto.number(0, f64::NAN), goto.number(1, f64::NAN)),
        (1.0, 2.0)
    );
}

fn the_operator_aborts_through_the_mission_and_every_primitive_is_disabled() {
    let domain = Domain::isolated("exec2");
    let net = compile(MISSION);
    // Goto never ends on its own.
    let (seen, stop, h) = architecture(
        &domain,
        "vehicle",
        &["Goto", "Surface", "WaterLeakage"],
        |_| false,
    );
    let mut exec = executive(&domain, &net).expect("binds");
    let operator = OperatorLink::connect(domain.node("operator").expect("node"), "test-operator")
        .expect("operator");
    let clock = Monotonic;
    exec.start(clock.now()).expect("start");
    // Let it run a moment, then abort.
    assert_eq!(
        exec.run(&clock, Some(clock.now() + SECOND / 10))
            .expect("runs"),
        None
    );
    operator.send(OpCommand::Abort).expect("abort");
    let outcome = exec
        .run(&clock, Some(clock.now() + 20 * SECOND))
        .expect("runs");
    assert_eq!(outcome, Some(Outcome::Aborted));
    // The executive reports the command, and the architecture saw both disables.
    let notices = exec.take_notices();
    assert!(notices.iter().any(|n| matches!(n, Notice::Operator { command: OpCommand::Abort, who } if who == "test-operator")), "{notices:?}");
    std::thread::sleep(Duration::from_millis(50));
    stop.store(true, Ordering::SeqCst);
    h.join().expect("architecture");
    let got = names(&seen);
    for p in ["Goto", "WaterLeakage"] {
        assert!(got.contains(&(p.into(), Verb::Enable)), "{got:?}");
        assert!(
            got.contains(&(p.into(), Verb::Disable)),
            "{p} not disabled: {got:?}"
        );
    }
    assert!(exec.player().active_tasks().is_empty());
}

fn a_mission_needing_a_missing_primitive_or_an_unbound_parameter_never_starts() {
    let domain = Domain::isolated("exec3");
    let net = compile("mission { Goto(1.0, 2.0); Grasp() }");
    let (seen, stop, h) = architecture(&domain, "vehicle", &["Goto"], |_| true);
    let err = executive(&domain, &net).err().expect("refused");
    assert!(err.to_string().contains("Grasp (arm"), "{err}");
    let net = compile("mission { Goto(X, 2.0) }");
    let err = executive(&domain, &net).err().expect("refused");
    assert!(
        matches!(&err, ExecError::Unbound(p) if p == &vec!["X".to_string()]),
        "{err}"
    );
    stop.store(true, Ordering::SeqCst);
    h.join().expect("architecture");
    assert!(seen.lock().expect("seen").is_empty(), "no action was sent");
}

/// A vehicle process that starts its primitives and never ends them (it will be killed).
fn child_vehicle() {
    let domain = Domain::from_env().expect("domain");
    let node = domain.node("vehicle").expect("node");
    let link = ArchitectureLink::connect(node, "vehicle", &["Goto", "Surface", "WaterLeakage"])
        .expect("link");
    let end = Instant::now() + Duration::from_secs(60);
    while Instant::now() < end {
        link.wait(Duration::from_millis(10)).expect("wait");
        while link.try_recv().expect("recv").is_some() {}
        link.heartbeat().expect("heartbeat");
    }
}

fn a_crashed_architecture_fails_its_running_primitives_and_the_operator_is_told() {
    let domain = Domain::isolated("exec4");
    let net = compile(MISSION);
    let mut child = domain
        .child("vehicle")
        .and_then(|mut c| c.spawn())
        .expect("spawn");
    let mut exec = executive(&domain, &net).expect("binds");
    let clock = Monotonic;
    exec.start(clock.now()).expect("start");
    assert_eq!(
        exec.run(&clock, Some(clock.now() + SECOND / 5))
            .expect("runs"),
        None
    );
    child.kill().expect("kill");
    child.wait().expect("reap");
    let outcome = exec
        .run(&clock, Some(clock.now() + 20 * SECOND))
        .expect("runs");
    // Goto failed, so the try block fails; nothing is left running.
    assert_eq!(outcome, Some(Outcome::Fail));
    let notices = exec.take_notices();
    assert!(
        notices.iter().any(|n| matches!(n, Notice::Fault { fault: Fault::Dead { architecture }, failed } if architecture == "vehicle" && *failed >= 1)),
        "{notices:?}"
    );
    assert!(exec.player().active_tasks().is_empty());
}

fn main() {
    blackboard::harness::main(
        &[("vehicle", child_vehicle)],
        &[
            (
                "a_mission_runs_to_ok_event_driven",
                a_mission_runs_to_ok_event_driven,
            ),
            (
                "the_operator_aborts_through_the_mission_and_every_primitive_is_disabled",
                the_operator_aborts_through_the_mission_and_every_primitive_is_disabled,
            ),
            (
                "a_mission_needing_a_missing_primitive_or_an_unbound_parameter_never_starts",
                a_mission_needing_a_missing_primitive_or_an_unbound_parameter_never_starts,
            ),
            (
                "a_crashed_architecture_fails_its_running_primitives_and_the_operator_is_told",
                a_crashed_architecture_fails_its_running_primitives_and_the_operator_is_told,
            ),
        ],
    )
}
