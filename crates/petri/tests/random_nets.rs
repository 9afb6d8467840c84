//! The partial-order reduced verifier against the full search on arbitrary small nets that
//! keep the interface discipline (Begin and Abort only taken, Ok, Fail and Aborted only
//! given) but are otherwise random: any arcs among a few inner places, rest tokens, internal
//! and event transitions, an inner block with its own interface now and then (so that the
//! no-stale-abort check has pairs). Most are broken in several ways at once; whatever the
//! full search finds, the reduced one must find too (and nothing else), with counterexamples
//! that replay.

mod common;

use std::borrow::Cow;
use std::sync::Arc;

use petri::raw::RawNet;
use petri::{Interface, LocalName, Origin, OriginKind, PlaceId, Task, Trigger};
use proptest::prelude::*;

/// A transition as drawn: inputs and outputs as indices (inner places first, then Begin,
/// Abort for inputs / Ok, Fail, Aborted for outputs), and whether it waits for an event.
type Drawn = (Vec<usize>, Vec<usize>, bool);

fn net_of(
    inner: usize,
    rest: &[bool],
    transitions: &[Drawn],
    sub: bool,
) -> (petri::Net, Interface) {
    let mut n = RawNet::new();
    let o = n.add_origin(Origin {
        label: "random".into(),
        kind: OriginKind::Structure,
        span: None,
        parent: None,
    });
    let task = n.add_task(Task {
        primitive: Arc::from("T"),
        template: Arc::from("action"),
        args: Vec::new(),
        origin: o,
    });
    let places: Vec<PlaceId> = (0..inner)
        .map(|k| n.add_place(o, LocalName::indexed("p", k)))
        .collect();
    for (k, &r) in rest.iter().enumerate().take(inner) {
        if r {
            n.add_rest_token(places[k]);
        }
    }
    let iface_places: Vec<PlaceId> = ["begin", "abort", "ok", "fail", "aborted"]
        .iter()
        .map(|r| n.add_place(o, LocalName::new(*r)))
        .collect();
    let iface = Interface {
        begin: iface_places[0],
        abort: iface_places[1],
        ok: iface_places[2],
        fail: iface_places[3],
        aborted: iface_places[4],
    };
    n.record_interface(o, iface);
    if sub && inner >= 2 {
        // Places 0 and 1 are an inner block's Begin and Abort, given by the glue.
        let so = n.add_origin(Origin {
            label: "inner".into(),
            kind: OriginKind::Structure,
            span: None,
            parent: Some(o),
        });
        n.set_parent(so, o);
        n.record_interface(
            so,
            Interface {
                begin: places[0],
                abort: places[1],
                ok: places[inner - 1],
                fail: places[inner - 1],
                aborted: places[inner - 1],
            },
        );
    }
    for (k, (pre, post, event)) in transitions.iter().enumerate() {
        let pick = |ix: &[usize], extra: [PlaceId; 3], n_extra: usize| {
            let mut v: Vec<PlaceId> = ix
                .iter()
                .map(|&i| {
                    let i = i % (inner + n_extra);
                    if i < inner {
                        places[i]
                    } else {
                        extra[i - inner]
                    }
                })
                .collect();
            v.sort();
            v.dedup();
            v
        };
        let pre = pick(pre, [iface.begin, iface.abort, iface.begin], 2);
        let post = pick(post, [iface.ok, iface.fail, iface.aborted], 3);
        let trigger = match event {
            true => Trigger::Event {
                task,
                event: Cow::Borrowed("ok"),
            },
            false => Trigger::Internal,
        };
        n.add_transition(o, LocalName::indexed("t", k), trigger, None, &pre, &post);
    }
    (n.into_net(), iface)
}

fn transition() -> impl Strategy<Value = Drawn> {
    (
        prop::collection::vec(0usize..16, 1..3),
        prop::collection::vec(0usize..16, 0..3),
        any::<bool>(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn the_reduced_verifier_agrees_with_the_full_search_on_random_nets(
        inner in 2usize..8,
        rest in prop::collection::vec(any::<bool>(), 8),
        transitions in prop::collection::vec(transition(), 2..10),
        sub in any::<bool>(),
    ) {
        let (net, iface) = net_of(inner, &rest, &transitions, sub);
        common::assert_reduction_agrees(&net, &iface, 200_000);
    }
}
