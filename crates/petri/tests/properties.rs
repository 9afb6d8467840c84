//! Property tests: random block-structured compositions (depth up to 6) built only through
//! the operators; exhaustive exploration must confirm everything the certificate claims.

mod common;

use petri::{NetBuilder, PrimitiveKind, Property, Source, TaskNet, VerifyOptions, verify};
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Tree {
    Leaf(PrimitiveKind),
    Seq(Vec<Tree>),
    Try(Box<Tree>, Box<Tree>, Box<Tree>),
    Or(Vec<Tree>),
    And(Vec<Tree>),
    If(Box<Tree>, Box<Tree>, Option<Box<Tree>>),
    While(Box<Tree>, Box<Tree>),
}

fn leaf() -> impl Strategy<Value = Tree> {
    prop::sample::select(PrimitiveKind::ALL.to_vec()).prop_map(Tree::Leaf)
}

fn tree() -> impl Strategy<Value = Tree> {
    leaf().prop_recursive(6, 24, 3, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Tree::Seq),
            (inner.clone(), inner.clone(), inner.clone()).prop_map(|(a, b, c)| Tree::Try(
                a.into(),
                b.into(),
                c.into()
            )),
            prop::collection::vec(inner.clone(), 1..4).prop_map(Tree::Or),
            prop::collection::vec(inner.clone(), 1..3).prop_map(Tree::And),
            (
                inner.clone(),
                inner.clone(),
                prop::option::of(inner.clone())
            )
                .prop_map(|(a, b, c)| Tree::If(a.into(), b.into(), c.map(Box::new))),
            (inner.clone(), inner).prop_map(|(a, b)| Tree::While(a.into(), b.into())),
        ]
    })
}

fn build(b: &mut NetBuilder, t: &Tree) -> TaskNet {
    let src = |s: &'static str| Source::label(s);
    let r = match t {
        Tree::Leaf(k) => {
            return b.task(
                k.certified().expect("builtin"),
                k.name(),
                vec![],
                src(k.name()),
            );
        }
        Tree::Seq(v) => {
            let kids = v.iter().map(|c| build(b, c)).collect();
            b.sequence(src("seq"), kids)
        }
        Tree::Try(x, y, z) => {
            let (x, y, z) = (build(b, x), build(b, y), build(b, z));
            b.try_catch_do(src("try"), x, y, z)
        }
        Tree::Or(v) => {
            let kids = v.iter().map(|c| build(b, c)).collect();
            b.parallel_or(src("or"), kids)
        }
        Tree::And(v) => {
            let kids = v.iter().map(|c| build(b, c)).collect();
            b.parallel_and(src("and"), kids)
        }
        Tree::If(c, t, e) => {
            let (c, t) = (build(b, c), build(b, t));
            let e = e.as_ref().map(|e| build(b, e));
            b.if_then_else(src("if"), c, t, e)
        }
        Tree::While(c, body) => {
            let (c, body) = (build(b, c), build(b, body));
            b.while_do(src("while"), c, body)
        }
    };
    r.expect("same builder")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn certificate_is_confirmed_by_exhaustive_exploration(t in tree()) {
        let mut b = NetBuilder::new();
        let root = build(&mut b, &t);
        let net = b.finish(root).expect("same builder");
        let r = verify(&net.net, &net.interface, &VerifyOptions { max_states: 400_000 });
        prop_assume!(r.inconclusive.is_none());
        if std::env::var("PROP_STATS").is_ok() { eprintln!("states {} places {} proved {}", r.states(), net.net.place_count(), net.certificate.is_proved()); }
        common::check_replays(&net.net, &net.interface, &r);
        // Every property holds by construction, except where an eventless loop was composed:
        // then the player may spin, and (when no block inside the loop can take an Abort)
        // the Abort cannot be obeyed either.
        let livelock = r.fails(Property::LivelockFree);
        for v in &r.violations {
            let allowed = livelock && matches!(v.property, Property::LivelockFree | Property::TerminatesAfterAbort);
            prop_assert!(allowed, "{}", v);
        }
        // The certificate is sound: when it says proved, there is no livelock. (It may also
        // refuse an eventless loop that can never be reached.)
        if net.certificate.is_proved() {
            prop_assert!(!livelock, "{}", r.render_violations());
        }
        if livelock {
            prop_assert!(!net.certificate.is_proved());
        }
        // The fast explorer agrees with the reference search on both input markings.
        for input in [petri::verify::InputMarking::Begin, petri::verify::InputMarking::BeginAbort] {
            let init = input.marking(&net.net, &net.interface);
            if let Some(want) = petri::explore::reference_counts(&net.net, &init, 50_000) {
                let ss = petri::explore::explore(&net.net, &init, &petri::explore::ExploreOptions::default()).expect("explores");
                let got = petri::explore::GraphCounts { states: ss.len(), edges: ss.edge_count, dead: ss.dead.len() };
                prop_assert_eq!(got, want);
            }
        }
        // The certificate's facts agree with the exploration's.
        let facts = petri::verify::instant_facts(&net.net, &net.interface);
        if net.certificate.is_proved() {
            prop_assert_eq!(facts, net.facts);
        }
    }
}
