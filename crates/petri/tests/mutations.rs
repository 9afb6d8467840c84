//! Mutation tests: every single-arc mutant (an arc removed, or redirected to another place)
//! of correct task nets goes to the verifier. Most must be rejected, each with a
//! counterexample that replays to the bad marking, and the verifier with partial-order
//! reduction must reach the verdicts of the full search. The fraction caught is printed.

mod common;

use petri::InputMarking;
use petri::abstract_child;
use petri::operators::{Operator, with_abstract_children};
use petri::raw::RawNet;
use petri::{Interface, PrimitiveKind, VerifyOptions, verify};
use petri::{Net, PlaceId, TransitionId};

/// All single-arc mutants of a net: each input or output arc removed, and each redirected
/// to every other place (a deterministic sample of them for large nets).
fn mutants(net: &Net) -> Vec<(String, Net)> {
    let mut out = Vec::new();
    let np = net.place_count() as u32;
    for (t, _) in net.transitions() {
        let pre = net.pre(t).to_vec();
        let post = net.post(t).to_vec();
        for side in 0..2 {
            let arcs = if side == 0 { &pre } else { &post };
            for k in 0..arcs.len() {
                let mut removed = arcs.clone();
                removed.remove(k);
                if !(side == 0 && removed.is_empty()) {
                    out.push((
                        format!("t{} drop {} arc {k}", t.0, ["in", "out"][side]),
                        with(net, t, side, &removed, &pre, &post),
                    ));
                }
                // Redirect to a few other places chosen by a fixed stride.
                let stride = (np / 7).max(1);
                let mut q = (arcs[k].0 + 1) % np;
                for _ in 0..7.min(np - 1) {
                    if !arcs.contains(&PlaceId(q)) {
                        let mut red = arcs.clone();
                        red[k] = PlaceId(q);
                        out.push((
                            format!("t{} redirect {} arc {k} to p{q}", t.0, ["in", "out"][side]),
                            with(net, t, side, &red, &pre, &post),
                        ));
                    }
                    q = (q + stride) % np;
                }
            }
        }
    }
    out
}

fn with(
    net: &Net,
    t: TransitionId,
    side: usize,
    arcs: &[PlaceId],
    pre: &[PlaceId],
    post: &[PlaceId],
) -> Net {
    let mut m = RawNet::from(net.clone());
    if side == 0 {
        m.replace_arcs(t, arcs, post);
    } else {
        m.replace_arcs(t, pre, arcs);
    }
    m.into_net()
}

fn run(name: &str, net: &Net, iface: &Interface) -> (usize, usize) {
    assert!(
        verify(net, iface, &VerifyOptions::default()).is_proved(),
        "{name} is correct to begin with"
    );
    let ms = mutants(net);
    let mut caught = 0;
    for (what, m) in &ms {
        let r = common::assert_reduction_agrees(m, iface, 5_000_000);
        for input in [InputMarking::Begin, InputMarking::BeginAbort] {
            common::assert_search_modes_agree(m, &input.marking(m, iface));
        }
        if !r.is_proved() {
            caught += 1;
            common::check_replays(m, iface, &r);
        } else {
            let _ = what;
        }
    }
    eprintln!(
        "{name:<28} mutants {:>5}  caught {:>5}  ({:.1} %)",
        ms.len(),
        caught,
        100.0 * caught as f64 / ms.len() as f64
    );
    (ms.len(), caught)
}

#[test]
fn most_mutants_are_caught_with_valid_counterexamples() {
    let mut total = (0, 0);
    let mut add = |(a, b): (usize, usize)| {
        total.0 += a;
        total.1 += b;
    };
    for k in PrimitiveKind::ALL {
        let t = k.template();
        add(run(k.name(), &t.net, &t.interface));
    }
    let child = abstract_child().certify().expect("certified");
    for op in Operator::ALL {
        let n = if matches!(
            op,
            Operator::ParallelOr | Operator::ParallelAnd | Operator::Sequence
        ) {
            2
        } else {
            3
        };
        let net = with_abstract_children(op, n, &child).expect("builds");
        add(run(op.name(), net.net(), &net.interface()));
    }
    let frac = total.1 as f64 / total.0 as f64;
    eprintln!(
        "all                          mutants {:>5}  caught {:>5}  ({:.1} %)",
        total.0,
        total.1,
        100.0 * frac
    );
    assert!(
        frac > 0.8,
        "the verifier caught only {:.1} % of the mutants",
        100.0 * frac
    );
}
