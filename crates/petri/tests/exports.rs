//! Exports: JSON and PNML round-trip, DOT is well-formed, and spin's verdict on our Promela
//! agrees with our verifier's (invalid end states, assertion violations, state counts).

mod common;

use std::path::Path;
use std::process::Command;

use petri::InputMarking;
use petri::export::{from_json, from_pnml, to_dot, to_json, to_pnml, to_promela};
use petri::operators::{Operator, with_abstract_children};
use petri::raw::RawNet;
use petri::{Interface, Net};
use petri::{Marking, NetBuilder, PrimitiveKind, Property, Source, Trigger, VerifyOptions, verify};
use petri::{TemplateBuilder, abstract_child};

fn mission_like() -> petri::CertifiedNet {
    let k = |k: PrimitiveKind| k.certified().expect("builtin");
    let mut b = NetBuilder::new();
    let on = b.task(
        k(PrimitiveKind::Command),
        "Vehicle",
        vec![mission::Arg::Symbol("ON".into())],
        Source::label("Vehicle(ON)"),
    );
    let alt = b.task(
        k(PrimitiveKind::Behaviour),
        "KeepAltitude",
        vec![],
        Source::label("KeepAltitude(2)"),
    );
    let go = b.task(
        k(PrimitiveKind::Action),
        "Goto",
        vec![],
        Source::label("Goto(X, Y)"),
    );
    let por = b
        .parallel_or(Source::label("parallel-or"), vec![alt, go])
        .expect("builds");
    let body = b
        .sequence(Source::label("seq"), vec![on, por])
        .expect("builds");
    let t = b.task(
        k(PrimitiveKind::Timer),
        "Timeout",
        vec![],
        Source::label("Timeout(600)"),
    );
    let leak = b.task(
        k(PrimitiveKind::Condition),
        "WaterLeakage",
        vec![],
        Source::label("WaterLeakage()"),
    );
    let catch = b
        .parallel_or(Source::label("alarms"), vec![t, leak])
        .expect("builds");
    let abort = b.task(
        k(PrimitiveKind::Action),
        "AbortMission",
        vec![],
        Source::label("AbortMission()"),
    );
    let root = b
        .try_catch_do(Source::label("try"), body, catch, abort)
        .expect("builds");
    b.finish(root).expect("builds")
}

#[test]
fn json_round_trips_and_rejects_bad_input() {
    let m = mission_like();
    let text = to_json(m.net(), &m.interface());
    let (net, root) = from_json(&text).expect("reads back");
    assert_eq!(root, m.interface());
    assert_eq!(net, *m.net());
    assert!(verify(&net, &root, &VerifyOptions::default()).is_proved());
    // A wrong version and a dangling arc are refused with a reason.
    let bad_version = text.replacen("\"version\": 1", "\"version\": 7", 1);
    assert!(
        from_json(&bad_version)
            .expect_err("version")
            .to_string()
            .contains("version 7")
    );
    let dangling = text.replacen(
        "\"inputs\": [\n        0\n      ]",
        "\"inputs\": [\n        99999\n      ]",
        1,
    );
    assert_ne!(dangling, text, "the test edits an arc");
    assert!(
        from_json(&dangling)
            .expect_err("dangling")
            .to_string()
            .contains("99999")
    );
    assert!(from_json("{").is_err());
}

#[test]
fn pnml_round_trips_structure_and_marking() {
    let m = mission_like();
    let init = InputMarking::Begin.marking(m.net(), &m.interface());
    let doc = to_pnml(m.net(), "mission", &init);
    assert!(
        doc.contains("<page id=\"page\">"),
        "page is mandatory in the 2009 grammar"
    );
    assert!(doc.contains(petri::export::pnml::PTNET));
    let back = from_pnml(&doc).expect("reads back");
    assert_eq!(back.net.place_count(), m.net().place_count());
    assert_eq!(back.net.transition_count(), m.net().transition_count());
    assert_eq!(back.initial.words(), init.words());
    for (t, _) in m.net().transitions() {
        assert_eq!(back.net.pre(t), m.net().pre(t));
        assert_eq!(back.net.post(t), m.net().post(t));
    }
    assert_eq!(
        back.net.place(petri::PlaceId(0)).name.role,
        m.net().place_name(petri::PlaceId(0))
    );
}

#[test]
fn pnml_accepts_the_jarp_dialect_and_refuses_weights() {
    let jarp = r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<pnml>
  <net id="n1" type="P/T net">
    <place id="p1"><name><value>start &amp; go</value></name><initialMarking><value>1</value></initialMarking></place>
    <place id="p2"><name><value>end</value></name></place>
    <transition id="t1"><name><value>go</value></name></transition>
    <arc id="a1" source="p1" target="t1"><inscription><value>1</value></inscription></arc>
    <arc id="a2" source="t1" target="p2"/>
  </net>
</pnml>"#;
    let n = from_pnml(jarp).expect("JARP dialect");
    assert_eq!(n.net.place_count(), 2);
    assert_eq!(n.net.place(petri::PlaceId(0)).name.role, "start & go");
    assert!(n.initial.contains(petri::PlaceId(0)));
    assert_eq!(n.net.pre(petri::TransitionId(0)), &[petri::PlaceId(0)]);
    let weighted = jarp.replace(
        "<inscription><value>1</value>",
        "<inscription><value>3</value>",
    );
    assert!(
        from_pnml(&weighted)
            .expect_err("weight")
            .to_string()
            .contains("weight 3")
    );
    let dangling = jarp.replace("target=\"p2\"", "target=\"p9\"");
    assert!(
        from_pnml(&dangling)
            .expect_err("dangling")
            .to_string()
            .contains("p9")
    );
    assert!(
        from_pnml("<pnml><net><place id='x'></net></pnml>").is_err(),
        "malformed XML is an error"
    );
}

#[test]
fn dot_has_a_cluster_per_task_and_structure() {
    let m = mission_like();
    let dot = to_dot(m.net());
    assert!(dot.starts_with("digraph net {"));
    assert_eq!(
        dot.matches("subgraph cluster_").count(),
        m.net().origins().len()
    );
    assert!(dot.contains("label=\"Goto(X, Y)\""));
    assert_eq!(dot.matches('{').count(), dot.matches('}').count());
    if let Ok(out) = Command::new("dot")
        .arg("-Tsvg")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
    {
        use std::io::Write;
        let mut child = out;
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(dot.as_bytes())
            .expect("write");
        assert!(
            child.wait().expect("dot runs").success(),
            "graphviz accepts the DOT"
        );
    }
}

// ---- spin ----------------------------------------------------------------------------

struct Spin {
    errors: u64,
    invalid_end: bool,
    assertion: bool,
    states: u64,
}

fn spin_available() -> bool {
    Command::new("spin")
        .arg("-V")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn run_spin(dir: &Path, name: &str, model: &str) -> Spin {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).expect("dir");
    std::fs::write(d.join("model.pml"), model).expect("write model");
    let ok = |c: &mut Command, what: &str| {
        let o = c
            .current_dir(&d)
            .output()
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(
            o.status.success(),
            "{what} failed: {}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    ok(Command::new("spin").args(["-a", "model.pml"]), "spin -a");
    ok(
        Command::new("gcc").args(["-O0", "-DSAFETY", "-DVECTORSZ=4096", "-o", "pan", "pan.c"]),
        "gcc pan.c",
    );
    let out = Command::new("./pan")
        .args(["-m1000000"])
        .current_dir(&d)
        .output()
        .expect("pan runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let num = |key: &str| -> u64 {
        text.lines()
            .find_map(|l| {
                let at = l.find(key)?;
                // `errors: N` has the number after the key, `N states, stored` before it.
                let after = l[at + key.len()..]
                    .split_whitespace()
                    .next()
                    .and_then(|w| w.parse().ok());
                after.or_else(|| {
                    l[..at]
                        .split_whitespace()
                        .last()
                        .and_then(|w| w.parse().ok())
                })
            })
            .unwrap_or_else(|| panic!("no `{key}` in pan output:\n{text}"))
    };
    Spin {
        errors: num("errors:"),
        invalid_end: text.contains("invalid end state ("),
        assertion: text.contains("assertion violated"),
        // (the header lists "assertion violations +", which is not a violation)
        states: num("states, stored"),
    }
}

fn compare(dir: &Path, name: &str, net: &Net, iface: &Interface) -> (usize, usize) {
    // The full search: its state counts are compared with spin's (run without reduction).
    let full = VerifyOptions {
        reduction: false,
        ..VerifyOptions::default()
    };
    let r = verify(net, iface, &full);
    let mut compared = (0, 0);
    for input in [InputMarking::Begin, InputMarking::BeginAbort] {
        let s = run_spin(
            dir,
            &format!("{name}_{input:?}"),
            &to_promela(net, iface, input),
        );
        let ours_unsafe = r
            .violations
            .iter()
            .any(|v| v.property == Property::OneSafe && v.input == Some(input));
        let ours_dead = r.violations.iter().any(|v| {
            v.input == Some(input)
                && matches!(
                    v.property,
                    Property::DeadlockFree | Property::ProperTermination
                )
                && !v.detail.contains("no Abort was given")
        });
        if ours_unsafe {
            assert!(
                s.assertion,
                "{name} from {input}: we say unsafe, spin finds no assertion violation"
            );
            continue;
        }
        assert!(
            !s.assertion,
            "{name} from {input}: spin finds a 1-safety violation we did not"
        );
        // Dead markings that are not proper finals are spin's invalid end states.
        let bad_dead = ours_dead
            || r.violations.iter().any(|v| {
                v.input == Some(input)
                    && v.property == Property::CleanOutput
                    && is_dead_unclean(net, v)
            });
        assert_eq!(
            s.invalid_end,
            bad_dead,
            "{name} from {input}: spin invalid end state = {}, ours = {bad_dead}\n{}",
            s.invalid_end,
            r.render_violations()
        );
        if s.errors == 0 {
            // One spin state per marking, plus the state before the initial d_step, and two
            // per final marking (after `break`, and the terminated process).
            let run = r.runs.iter().find(|x| x.input == input).expect("run");
            assert_eq!(
                s.states as usize,
                run.states + 1 + 2 * run.dead,
                "{name} from {input}: state counts"
            );
            compared.0 += 1;
        }
        compared.1 += 1;
    }
    compared
}

fn is_dead_unclean(net: &Net, v: &petri::Violation) -> bool {
    net.transitions().all(|(t, _)| !v.marking.enables(net, t))
}

#[test]
fn spin_agrees_with_the_verifier() {
    if !spin_available() {
        // Skipping is asked for, never assumed: a test that passes without testing is
        // a green lie (CI never sets it; `.ci/run` installs spin).
        if std::env::var_os("RAUVI_SKIP_SPIN").is_some_and(|v| v == "1") {
            eprintln!("SKIPPED: RAUVI_SKIP_SPIN=1 and spin is not installed");
            return;
        }
        panic!(
            "spin is not installed (apt-get install -y spin, as .ci/run does), so the agreement test cannot run; RAUVI_SKIP_SPIN=1 skips it"
        );
    }
    let dir = std::env::temp_dir().join(format!("rauvi-spin-{}", std::process::id()));
    let child = abstract_child().certify().expect("certified");
    let mut cases: Vec<(String, Net, Interface)> = Vec::new();
    for op in Operator::ALL {
        let n = 3;
        let net = with_abstract_children(op, n, &child).expect("builds");
        cases.push((op.name().to_string(), net.net().clone(), net.interface()));
    }
    let m = mission_like();
    cases.push(("mission_like".into(), m.net().clone(), m.interface()));
    // Random block-structured compositions (deterministic seed), small enough for spin.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut taken = 0;
    while taken < 12 {
        let t = proptest::strategy::ValueTree::current(
            &proptest::strategy::Strategy::new_tree(&common::tree(), &mut runner).expect("tree"),
        );
        let mut b = NetBuilder::new();
        let root = common::build(&mut b, &t);
        let net = b.finish(root).expect("builds");
        let r = verify(net.net(), &net.interface(), &VerifyOptions::bounded(20_000));
        if r.inconclusive.is_some() || r.states() < 20 {
            continue;
        }
        taken += 1;
        cases.push((format!("random{taken}"), net.net().clone(), net.interface()));
    }
    // Hand-broken nets: a deadlock, an unsafe one, and an improper ending.
    let mut b = TemplateBuilder::new("deadlock", true);
    let i = b.interface();
    let (run, never) = (b.place("run"), b.place("never"));
    b.transition("begin", Trigger::Internal, None, &[i.begin], &[run]);
    b.transition("ok", Trigger::Internal, None, &[run, never], &[i.ok]);
    let t = b.finish();
    cases.push(("deadlock".into(), t.net, t.interface));
    let mut b = TemplateBuilder::new("unsafe", true);
    let i = b.interface();
    let (x, y) = (b.place("x"), b.place("y"));
    b.transition("begin", Trigger::Internal, None, &[i.begin], &[x, y]);
    b.transition("dup", Trigger::Internal, None, &[x], &[y]);
    b.transition("end", Trigger::Internal, None, &[y], &[i.ok]);
    let t = b.finish();
    cases.push(("unsafe".into(), t.net, t.interface));
    let mut b = TemplateBuilder::new("leftover", true);
    let i = b.interface();
    let junk = b.place("junk");
    b.transition("begin", Trigger::Internal, None, &[i.begin], &[i.ok, junk]);
    let t = b.finish();
    cases.push(("leftover".into(), t.net, t.interface));
    // Mutants of a correct operator net, deterministic sample.
    let base = with_abstract_children(Operator::WhileDo, 2, &child).expect("builds");
    for (k, (tid, _)) in base
        .net()
        .transitions()
        .enumerate()
        .filter(|(k, _)| k % 3 == 0)
    {
        let mut m = RawNet::from(base.net().clone());
        let mut post = m.post(tid).to_vec();
        post.pop();
        let pre = m.pre(tid).to_vec();
        m.replace_arcs(tid, &pre, &post);
        cases.push((format!("while_mutant{k}"), m.into_net(), base.interface()));
    }
    let mut total = (0, 0);
    for (name, net, iface) in &cases {
        let (a, b) = compare(&dir, name, net, iface);
        total.0 += a;
        total.1 += b;
    }
    eprintln!(
        "spin agreed on {} runs; state counts compared on {}",
        total.1, total.0
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = Marking::default();
}

/// An imported net becomes a certified one only through exhaustive verification: the JSON of
/// a proved mission imports with an `Exhaustive` certificate and plays; a mutant of it (one
/// output arc dropped), a net that fails its interface check and a malformed one are refused.
#[test]
fn imported_nets_are_certified_only_when_they_verify() {
    use petri::{CertifiedNet, ImportError, Method};
    let m = mission_like();
    let (net, iface) = from_json(&to_json(m.net(), &m.interface())).expect("round trip");
    let imported =
        CertifiedNet::import(net.clone(), iface, &VerifyOptions::default()).expect("verifies");
    assert!(imported.is_proved());
    match imported.certificate().method() {
        Method::Exhaustive { states } => assert!(states > 10, "{states} states"),
        other => panic!("{other:?}"),
    }
    assert_eq!(imported.certificate().tasks(), m.certificate().tasks());
    assert_eq!(imported.facts(), m.facts());
    // The player does not refuse it as unproved (this net's Timeout has no duration, which
    // is what the player then asks for).
    assert!(matches!(
        petri::player::Player::new(&imported).err(),
        Some(petri::player::PlayerError::TimerArgument(..))
    ));

    // One output arc dropped from the transition that starts the mission.
    let mut broken = RawNet::from(net.clone());
    let (first, _) = net
        .transitions()
        .find(|(t, _)| net.pre(*t) == [iface.begin])
        .expect("a transition takes Begin alone");
    let mut post = net.post(first).to_vec();
    post.pop();
    broken.replace_arcs(first, &[iface.begin], &post);
    match CertifiedNet::import(broken.into_net(), iface, &VerifyOptions::default()) {
        Err(ImportError::NotProved(r)) => assert!(!r.violations.is_empty(), "a violation"),
        Err(e) => panic!("wrong refusal: {e}"),
        Ok(_) => panic!("a mutant was certified"),
    }
    // The bound reached gives no certificate either.
    let tight = VerifyOptions::bounded(3);
    assert!(matches!(
        CertifiedNet::import(net.clone(), iface, &tight),
        Err(ImportError::NotProved(r)) if r.inconclusive.is_some()
    ));
    // An interface that names places the net does not have.
    let mut bad = iface;
    bad.ok = petri::PlaceId(u32::MAX);
    let e = CertifiedNet::import(net, bad, &VerifyOptions::default()).expect_err("refused");
    assert!(
        matches!(e, ImportError::Malformed(_) | ImportError::NotProved(_)),
        "{e}"
    );
}
