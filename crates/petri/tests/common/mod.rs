//! Helpers shared by the integration tests.
#![allow(dead_code)]

use petri::Property;
use petri::net::{Interface, Net};
use petri::verify::{Report, replay};

/// Replays every counterexample of `r` with the player's firing rule and checks that it
/// reaches the bad marking it reports.
pub fn check_replays(net: &Net, iface: &Interface, r: &Report) {
    for v in &r.violations {
        let Some(input) = v.input else { continue };
        let init = input.marking(net, iface);
        if v.property == Property::OneSafe {
            let (last, prefix) = v
                .trace
                .split_last()
                .expect("unsafe trace ends with the unsafe firing");
            let m = replay(net, &init, prefix).expect("prefix replays");
            assert_eq!(m, v.marking, "one-safe counterexample reaches its marking");
            let mut m2 = m.clone();
            assert!(
                m2.fire(net, *last).is_err(),
                "the last firing really is unsafe"
            );
        } else {
            let m = replay(net, &init, &v.trace)
                .unwrap_or_else(|e| panic!("{}: trace does not replay: {e:?}", v.property));
            if v.property == Property::NoStaleAbort {
                continue; // its trace ends with the offending firing
            }
            assert_eq!(
                m, v.marking,
                "{}: counterexample reaches the reported marking",
                v.property
            );
        }
    }
}
