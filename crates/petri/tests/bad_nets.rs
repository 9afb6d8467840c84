//! Known-bad nets, one per property: each is rejected for the right reason, and every
//! counterexample replays, with the player's firing rule, to the bad marking it reports.

use petri::TemplateBuilder;
use petri::raw::RawNet;
use petri::{Interface, LocalName, Net, Origin, OriginId, OriginKind, Trigger};
mod common;
use common::check_replays;
use mission::Verb;
use petri::{InputMarking, Report};
use petri::{NetBuilder, PrimitiveKind, Property, Source, VerifyOptions, verify};

/// A template that enables its primitive on Begin and ends Ok on the `ok` event, with no
/// abort handling yet: the common start of several broken nets below.
fn enabled_until_ok(name: &str) -> (TemplateBuilder, petri::Interface, petri::PlaceId) {
    let mut b = TemplateBuilder::new(name, true);
    let i = b.interface();
    let run = b.place("run");
    b.transition(
        "begin",
        Trigger::Internal,
        Some(Verb::Enable),
        &[i.begin],
        &[run],
    );
    b.transition("ok", b.event("ok"), Some(Verb::Disable), &[run], &[i.ok]);
    (b, i, run)
}

fn verify_template(b: TemplateBuilder) -> (Net, Interface, Report) {
    let t = b.finish();
    let r = verify(&t.net, &t.interface, &VerifyOptions::default());
    check_replays(&t.net, &t.interface, &r);
    (t.net, t.interface, r)
}

#[test]
fn token_into_begin_breaks_the_interface() {
    let mut b = TemplateBuilder::new("bad_interface", true);
    let i = b.interface();
    let run = b.place("run");
    b.transition("begin", Trigger::Internal, None, &[i.begin], &[run]);
    b.transition("again", Trigger::Internal, None, &[run], &[i.begin]);
    let (_, _, r) = verify_template(b);
    assert!(r.fails(Property::Interface), "{}", r.render_violations());
}

#[test]
fn second_token_breaks_one_safety() {
    let mut b = TemplateBuilder::new("bad_safe", true);
    let i = b.interface();
    let (x, y) = (b.place("x"), b.place("y"));
    b.transition("begin", Trigger::Internal, None, &[i.begin], &[x, y]);
    b.transition("dup", Trigger::Internal, None, &[x], &[y]);
    b.transition("end", Trigger::Internal, None, &[y], &[i.ok]);
    let (_, _, r) = verify_template(b);
    assert!(r.fails(Property::OneSafe), "{}", r.render_violations());
    let v = r
        .violations
        .iter()
        .find(|v| v.property == Property::OneSafe)
        .expect("one-safe violation");
    assert!(
        v.trace_names.last().expect("non-empty").contains("dup"),
        "{v}"
    );
}

#[test]
fn missing_transition_deadlocks() {
    let mut b = TemplateBuilder::new("bad_deadlock", true);
    let i = b.interface();
    let (run, never) = (b.place("run"), b.place("never"));
    b.transition(
        "begin",
        Trigger::Internal,
        Some(Verb::Enable),
        &[i.begin],
        &[run],
    );
    b.transition("ok", b.event("ok"), None, &[run, never], &[i.ok]);
    b.transition(
        "abort",
        Trigger::Internal,
        None,
        &[run, i.abort],
        &[i.aborted],
    );
    let (_, _, r) = verify_template(b);
    assert!(r.fails(Property::DeadlockFree), "{}", r.render_violations());
    let v = r
        .violations
        .iter()
        .find(|v| v.property == Property::DeadlockFree)
        .expect("deadlock");
    assert_eq!(v.input, Some(InputMarking::Begin));
    assert_eq!(v.trace.len(), 1, "shortest counterexample: just the begin");
}

#[test]
fn abort_reported_as_fail_is_improper_termination() {
    // The classic: the aborted task ends in Fail, so the parent cannot tell it from a real
    // failure and the Abort token's fate is ambiguous.
    let (mut b, i, run) = enabled_until_ok("abort_as_fail");
    b.transition(
        "abort",
        Trigger::Internal,
        Some(Verb::Disable),
        &[run, i.abort],
        &[i.fail],
    );
    let (_, _, r) = verify_template(b);
    assert!(
        r.fails(Property::ProperTermination),
        "{}",
        r.render_violations()
    );
    assert!(!r.fails(Property::DeadlockFree));
}

#[test]
fn ignoring_abort_does_not_terminate_after_abort() {
    let (b, _, _) = enabled_until_ok("deaf");
    let (_, _, r) = verify_template(b);
    assert!(
        r.fails(Property::TerminatesAfterAbort),
        "{}",
        r.render_violations()
    );
    // Under Begin alone the net is fine: the check needs the Abort to find it.
    assert!(
        r.violations
            .iter()
            .all(|v| v.input != Some(InputMarking::Begin))
    );
}

#[test]
fn output_before_rest_is_unclean() {
    let mut b = TemplateBuilder::new("early_ok", true);
    let i = b.interface();
    let tail = b.place("tail");
    b.transition("begin", Trigger::Internal, None, &[i.begin], &[i.ok, tail]);
    b.transition("tail", Trigger::Internal, None, &[tail], &[]);
    let (_, _, r) = verify_template(b);
    assert!(r.fails(Property::CleanOutput), "{}", r.render_violations());
}

#[test]
fn leftover_token_is_improper_termination() {
    let mut b = TemplateBuilder::new("leftover", true);
    let i = b.interface();
    let junk = b.place("junk");
    b.transition("begin", Trigger::Internal, None, &[i.begin], &[i.ok, junk]);
    let (_, _, r) = verify_template(b);
    assert!(
        r.fails(Property::ProperTermination),
        "{}",
        r.render_violations()
    );
}

/// A parent that aborts its child and, when the child had already ended ok, begins it again
/// with the child's Abort still pending: the re-entry bug of the abort race.
#[test]
fn restart_with_pending_abort_is_a_stale_abort() {
    let mut net = RawNet::new();
    let root = net.add_origin(Origin {
        label: "parent".into(),
        kind: OriginKind::Structure,
        span: None,
        parent: None,
    });
    let child = net.add_origin(Origin {
        label: "child".into(),
        kind: OriginKind::Task,
        span: None,
        parent: Some(root),
    });
    let iface = five(&mut net, root);
    let c = five(&mut net, child);
    net.record_interface(root, iface);
    net.record_interface(child, c);
    let run = net.add_place(child, LocalName::new("run"));
    let t = |net: &mut RawNet,
             o: OriginId,
             n: &'static str,
             pre: &[petri::PlaceId],
             post: &[petri::PlaceId]| {
        net.add_transition(o, LocalName::new(n), Trigger::Internal, None, pre, post);
    };
    t(&mut net, child, "begin", &[c.begin], &[run]);
    t(&mut net, child, "ok", &[run], &[c.ok]);
    t(&mut net, child, "abort", &[run, c.abort], &[c.aborted]);
    let (s1, s2, s3) = (
        net.add_place(root, LocalName::new("s1")),
        net.add_place(root, LocalName::new("s2")),
        net.add_place(root, LocalName::new("s3")),
    );
    t(&mut net, root, "start", &[iface.begin], &[c.begin, s1]);
    t(&mut net, root, "kick", &[s1], &[c.abort, s2]);
    t(&mut net, root, "acked", &[c.aborted, s2], &[iface.ok]);
    t(&mut net, root, "restart", &[c.ok, s2], &[c.begin, s3]);
    t(&mut net, root, "again_acked", &[c.aborted, s3], &[iface.ok]);
    t(
        &mut net,
        root,
        "again_ok",
        &[c.ok, s3, c.abort],
        &[iface.ok],
    );
    let r = verify(&net, &iface, &VerifyOptions::default());
    check_replays(&net, &iface, &r);
    assert!(r.fails(Property::NoStaleAbort), "{}", r.render_violations());
    let v = r
        .violations
        .iter()
        .find(|v| v.property == Property::NoStaleAbort)
        .expect("stale abort");
    assert!(
        v.trace_names.last().expect("non-empty").contains("restart"),
        "{v}"
    );
}

fn five(net: &mut RawNet, o: OriginId) -> Interface {
    Interface {
        begin: net.add_place(o, LocalName::new("begin")),
        abort: net.add_place(o, LocalName::new("abort")),
        ok: net.add_place(o, LocalName::new("ok")),
        fail: net.add_place(o, LocalName::new("fail")),
        aborted: net.add_place(o, LocalName::new("aborted")),
    }
}

/// `while (True()) { Lights(ON) }`: a loop that never waits for an event.
fn eventless_loop() -> petri::CertifiedNet {
    let cmd = PrimitiveKind::Command.certified().expect("certified");
    let tru = PrimitiveKind::ConstantOk.certified().expect("certified");
    let mut b = NetBuilder::new();
    let c = b.task(tru, "True", vec![], Source::label("True()"));
    let body = b.task(cmd, "Lights", vec![], Source::label("Lights(ON)"));
    let w = b
        .while_do(Source::label("while"), c, body)
        .expect("same builder");
    b.finish(w).expect("same builder")
}

#[test]
fn eventless_loop_is_a_livelock_for_both_checks() {
    let net = eventless_loop();
    assert!(
        !net.certificate().is_proved(),
        "the certificate sees the eventless loop"
    );
    let r = verify(net.net(), &net.interface(), &VerifyOptions::default());
    check_replays(net.net(), &net.interface(), &r);
    assert!(r.fails(Property::LivelockFree), "{}", r.render_violations());
    let v = r
        .violations
        .iter()
        .find(|v| v.property == Property::LivelockFree)
        .expect("livelock");
    assert!(v.cycle_names.iter().any(|n| n.contains("True().ok")), "{v}");
    assert!(
        v.cycle_names
            .iter()
            .any(|n| n.contains("Lights(ON).execute")),
        "{v}"
    );
}

/// `Lights(ON); ...; while (True()) { Lights(ON) }` with `before` commands first: a net as
/// wide as wanted, with the livelock at its end.
fn eventless_loop_after(before: usize) -> petri::CertifiedNet {
    let cmd = PrimitiveKind::Command.certified().expect("certified");
    let tru = PrimitiveKind::ConstantOk.certified().expect("certified");
    let mut b = NetBuilder::new();
    let mut blocks: Vec<_> = (0..before)
        .map(|i| b.task(cmd, "Lights", vec![], Source::label(format!("Lights{i}"))))
        .collect();
    let c = b.task(tru, "True", vec![], Source::label("True()"));
    let body = b.task(cmd, "Lights", vec![], Source::label("Lights(ON)"));
    let w = b
        .while_do(Source::label("while"), c, body)
        .expect("same builder");
    blocks.push(w);
    let root = b
        .sequence(Source::label("seq"), blocks)
        .expect("same builder");
    b.finish(root).expect("same builder")
}

/// The explorer stores a marking of 3 words as 4 (and 5 to 7 as 8): the marking a
/// counterexample reports must still equal the one its trace replays to, whatever the width.
/// (Seen in CI: a random net of 3 words whose livelock marking compared unequal.)
#[test]
fn a_livelock_in_a_net_of_any_width_replays_to_its_marking() {
    let mut widths = std::collections::BTreeSet::new();
    for before in [0, 40, 80, 120, 160, 200, 240, 280] {
        let net = eventless_loop_after(before);
        widths.insert(net.net().place_count().div_ceil(64));
        for reduction in [true, false] {
            let opts = VerifyOptions {
                reduction,
                ..VerifyOptions::default()
            };
            let r = verify(net.net(), &net.interface(), &opts);
            assert!(r.fails(Property::LivelockFree), "{}", r.render_violations());
            check_replays(net.net(), &net.interface(), &r);
        }
    }
    assert!(
        widths.contains(&3) && widths.contains(&5),
        "the nets cover the padded widths: {widths:?}"
    );
}

#[test]
fn markings_of_different_widths_marking_the_same_places_are_equal() {
    use std::hash::BuildHasher;
    let three = petri::Marking::from_words(&[2048, 0, 0]);
    let four = petri::Marking::from_words(&[2048, 0, 0, 0]);
    assert_eq!(three, four);
    let h = std::collections::hash_map::RandomState::new();
    assert_eq!(h.hash_one(&three), h.hash_one(&four));
    assert_ne!(three, petri::Marking::from_words(&[2048, 0, 0, 1]));
    assert_ne!(three, petri::Marking::from_words(&[2048, 1]));
    assert_eq!(petri::Marking::empty(200), petri::Marking::default());
}

#[test]
fn a_loop_that_waits_for_an_event_is_not_a_livelock() {
    let cond = PrimitiveKind::Condition.certified().expect("certified");
    let cmd = PrimitiveKind::Command.certified().expect("certified");
    let mut b = NetBuilder::new();
    let c = b.task(cond, "HeartBeat", vec![], Source::label("HeartBeat(T)"));
    let body = b.task(cmd, "Mode", vec![], Source::label("Mode(USBL)"));
    let w = b
        .while_do(Source::label("while"), c, body)
        .expect("same builder");
    let net = b.finish(w).expect("same builder");
    assert!(net.certificate().is_proved());
    let r = verify(net.net(), &net.interface(), &VerifyOptions::default());
    assert!(r.is_proved(), "{}", r.render_violations());
}

#[test]
fn a_user_template_that_fails_cannot_be_certified() {
    let (b, _, _) = enabled_until_ok("deaf");
    let err = b.finish().certify().expect_err("must be refused");
    let msg = err.to_string();
    assert!(msg.contains("terminates after abort"), "{msg}");
    assert!(msg.contains("counterexample"), "{msg}");
}

#[test]
fn state_bound_is_reported_as_inconclusive() {
    let act = PrimitiveKind::Action.certified().expect("certified");
    let mut b = NetBuilder::new();
    let kids = (0..4)
        .map(|k| b.task(act, "Goto", vec![], Source::label(format!("Goto{k}"))))
        .collect();
    let p = b
        .parallel_and(Source::label("and"), kids)
        .expect("same builder");
    let net = b.finish(p).expect("same builder");
    let r = verify(net.net(), &net.interface(), &VerifyOptions::bounded(100));
    assert!(!r.is_proved());
    let why = r.inconclusive.as_deref().expect("inconclusive");
    assert!(why.contains("state bound of 100"), "{why}");
}

/// A certified net whose certificate has a finding is not played.
#[test]
fn the_player_refuses_an_unproved_net() {
    let net = eventless_loop();
    assert!(!net.is_proved());
    match petri::player::Player::new(&net) {
        Err(e @ petri::player::PlayerError::NotProved(1)) => {
            assert!(e.to_string().contains("not proved"), "{e}")
        }
        Err(e) => panic!("wrong refusal: {e}"),
        Ok(_) => panic!("an unproved net was accepted by the player"),
    }
}
