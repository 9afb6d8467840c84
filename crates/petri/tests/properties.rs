//! Property tests: random block-structured compositions (depth up to 6) built only through
//! the operators; exhaustive exploration must confirm everything the certificate claims.

mod common;

use common::{build, tree};
use petri::{NetBuilder, Property, VerifyOptions, verify};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn certificate_is_confirmed_by_exhaustive_exploration(t in tree()) {
        let mut b = NetBuilder::new();
        let root = build(&mut b, &t);
        let net = b.finish(root).expect("same builder");
        let r = verify(net.net(), &net.interface(), &VerifyOptions::bounded(400_000));
        // The reduced search (the default) reaches the full search's verdicts.
        common::assert_reduction_agrees(net.net(), &net.interface(), 400_000);
        prop_assume!(r.inconclusive.is_none());
        if std::env::var("PROP_STATS").is_ok() { eprintln!("states {} places {} proved {}", r.states(), net.net().place_count(), net.certificate().is_proved()); }
        common::check_replays(net.net(), &net.interface(), &r);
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
        if net.certificate().is_proved() {
            prop_assert!(!livelock, "{}", r.render_violations());
        }
        if livelock {
            prop_assert!(!net.certificate().is_proved());
        }
        // The fast explorer agrees with the reference search on both input markings.
        for input in [petri::InputMarking::Begin, petri::InputMarking::BeginAbort] {
            let init = input.marking(net.net(), &net.interface());
            if let Some(want) = petri::explore::reference_counts(net.net(), &init, 50_000) {
                let ss = petri::explore::explore(net.net(), &init, &petri::explore::ExploreOptions::default()).expect("explores");
                let got = petri::explore::GraphCounts { states: ss.len(), edges: ss.edge_count, dead: ss.dead.len() };
                prop_assert_eq!(got, want);
                common::assert_search_modes_agree(net.net(), &init);
            }
        }
        // The certificate's facts agree with the exploration's.
        let facts = petri::instant_facts(net.net(), &net.interface());
        if net.certificate().is_proved() {
            prop_assert_eq!(facts, net.facts());
        }
    }
}
