//! `final_action::check_final_action`: on every path to a terminal marking, the last tracked
//! task started is an allowed one. Shown on small compositions both ways, and its
//! counterexample replays with `Marking::fire` to a terminal marking.

use mission::Verb;
use petri::InputMarking;
use petri::Task;
use petri::final_action::check_final_action;
use petri::{CertifiedNet, NetBuilder, PrimitiveKind, Source, TaskNet};

fn action(b: &mut NetBuilder, name: &'static str) -> TaskNet {
    let t = PrimitiveKind::Action.certified().expect("builtin");
    b.task(t, name, vec![], Source::label(name))
}

/// `if (Dive(); Work()) { Surface() } else { <els> }`
fn mission(els: &[&'static str]) -> CertifiedNet {
    let mut b = NetBuilder::new();
    let dive = action(&mut b, "Dive");
    let work = action(&mut b, "Work");
    let cond = b
        .sequence(Source::label("seq"), vec![dive, work])
        .expect("builds");
    let then = action(&mut b, "Surface");
    let els: Vec<TaskNet> = els.iter().map(|n| action(&mut b, n)).collect();
    let els = (!els.is_empty()).then(|| b.sequence(Source::label("else"), els).expect("builds"));
    let root = b
        .if_then_else(Source::label("if"), cond, then, els)
        .expect("builds");
    b.finish(root).expect("builds")
}

fn check(net: &CertifiedNet, allowed: &[&str]) -> petri::final_action::FinalActionReport {
    let init = InputMarking::Begin.marking(net.net(), &net.interface());
    let tracked = |_: &Task| true;
    let ok = |t: &Task| allowed.iter().any(|a| **a == *t.primitive);
    check_final_action(net.net(), &init, &tracked, &ok, 100_000).expect("explores")
}

#[test]
fn every_ending_surfaces_when_the_else_branch_surfaces_too() {
    let net = mission(&["Surface"]);
    let r = check(&net, &["Surface"]);
    assert!(r.holds(), "{r:?}");
    assert!(r.terminal_ok >= 2, "the ok and the fail endings: {r:?}");
}

#[test]
fn a_failure_path_that_does_not_surface_is_a_counterexample_that_replays() {
    // Without else: a failed Dive or Work ends the if ok with Dive or Work the last start.
    let net = mission(&[]);
    let r = check(&net, &["Surface"]);
    assert!(!r.holds());
    let v = r.violation.expect("a counterexample");
    let last = net.net().task(v.last).primitive.to_string();
    assert!(last == "Dive" || last == "Work", "{last}");
    // The trace is a firing sequence of the net, ending where nothing is enabled, and the
    // last tracked start on it is the one reported.
    let mut m = InputMarking::Begin.marking(net.net(), &net.interface());
    for &t in &v.trace {
        assert!(
            m.enables(net.net(), t),
            "{} not enabled",
            net.net().transition_name(t)
        );
        m.fire(net.net(), t).expect("a 1-safe firing");
    }
    assert_eq!(m, v.marking);
    assert!(
        net.net()
            .transitions()
            .all(|(t, _)| !m.enables(net.net(), t))
    );
    let last_start = v
        .trace
        .iter()
        .rev()
        .find_map(|&t| {
            net.net()
                .transition(t)
                .action
                .filter(|a| a.verb == Verb::Enable)
                .map(|a| a.task)
        })
        .expect("a start");
    assert_eq!(last_start, v.last);
    // An else branch that ends with another action: still a violation, naming it.
    let net = mission(&["Beacon"]);
    let r = check(&net, &["Surface"]);
    let v = r.violation.expect("a counterexample");
    assert_eq!(&*net.net().task(v.last).primitive, "Beacon");
    // Allowing it too makes it hold.
    assert!(check(&net, &["Surface", "Beacon"]).holds());
}

#[test]
fn a_path_that_starts_no_tracked_task_is_fine_and_the_bound_is_no_verdict() {
    let net = mission(&["Surface"]);
    let init = InputMarking::Begin.marking(net.net(), &net.interface());
    let none = |_: &Task| false;
    let r = check_final_action(net.net(), &init, &none, &none, 100_000).expect("explores");
    assert!(r.holds(), "nothing tracked: nothing can end wrong");
    let all = |_: &Task| true;
    let r = check_final_action(net.net(), &init, &all, &none, 3).expect("explores");
    assert!(r.truncated && !r.holds());
}
