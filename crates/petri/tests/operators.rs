//! Every built-in template and every operator (over abstract children, aborts racing
//! completions included) is verified exhaustively; pinned state counts guard the semantics.

mod common;

use petri::operators::{Operator, verify_operator};
use petri::{PrimitiveKind, Property};

/// The partial-order reduced search reaches the full search's verdict on every template and
/// every operator shape (over abstract children), and explores fewer markings on the
/// shapes with parallel branches.
#[test]
fn the_reduced_search_agrees_on_every_template_and_operator() {
    for k in PrimitiveKind::ALL {
        let t = k.template();
        let r = common::assert_reduction_agrees(&t.net, &t.interface, 1_000_000);
        assert!(r.is_proved(), "{}: {}", k.name(), r.render_violations());
    }
    let child = petri::abstract_child().certify().expect("certified");
    let mut fewer = 0;
    for op in Operator::ALL {
        for n in op.verified_arities() {
            let net = petri::operators::with_abstract_children(op, n, &child).expect("builds");
            let r = common::assert_reduction_agrees(net.net(), &net.interface(), 1_000_000);
            assert!(
                r.is_proved(),
                "{} n={n}: {}",
                op.name(),
                r.render_violations()
            );
            let full = petri::verify(
                net.net(),
                &net.interface(),
                &petri::VerifyOptions {
                    reduction: false,
                    ..Default::default()
                },
            );
            eprintln!(
                "operator {:<13} n={n} states reduced {:?} full {:?}",
                op.name(),
                r.runs.iter().map(|r| r.states).collect::<Vec<_>>(),
                full.runs.iter().map(|r| r.states).collect::<Vec<_>>()
            );
            fewer += usize::from(r.states() < full.states());
        }
    }
    assert!(fewer > 0, "the reduction never saved a marking");
}

#[test]
fn every_builtin_template_is_certified() {
    for k in PrimitiveKind::ALL {
        let c = k
            .certified()
            .unwrap_or_else(|e| panic!("{}: {e}", k.name()));
        let r = c.report();
        assert!(r.is_proved(), "{}: {}", k.name(), r.render_violations());
        eprintln!(
            "template {:<13} states {:?}",
            k.name(),
            r.runs.iter().map(|r| r.states).collect::<Vec<_>>()
        );
    }
}

#[test]
fn every_operator_is_verified_over_abstract_children() {
    for op in Operator::ALL {
        for n in op.verified_arities() {
            let r = verify_operator(op, n).expect("builds");
            assert!(
                r.is_proved(),
                "{} n={n}:\n{}",
                op.name(),
                r.render_violations()
            );
            eprintln!(
                "operator {:<13} n={n} states {:?} edges {:?}",
                op.name(),
                r.runs.iter().map(|r| r.states).collect::<Vec<_>>(),
                r.runs.iter().map(|r| r.edges).collect::<Vec<_>>()
            );
            assert!(!r.fails(Property::DeadlockFree));
        }
    }
}

/// Exact state counts of small reference models (rest + Begin, rest + Begin + Abort): a change
/// of semantics shows here first. Both the explorer and the depth-first reference agree.
#[test]
fn pinned_state_counts_of_reference_models() {
    use petri::InputMarking;
    use petri::explore::{ExploreOptions, explore, reference_counts};
    let child = petri::abstract_child().certify().expect("certified");
    let cases: [(Operator, usize, [usize; 2]); 8] = [
        (Operator::Sequence, 3, [8, 9]),
        (Operator::TryCatchDo, 3, [38, 80]),
        (Operator::ParallelOr, 2, [41, 78]),
        (Operator::ParallelOrWide, 2, [57, 158]),
        (Operator::ParallelAnd, 2, [49, 171]),
        (Operator::IfThenElse, 3, [8, 9]),
        (Operator::IfThen, 2, [6, 7]),
        (Operator::WhileDo, 2, [7, 8]),
    ];
    for (op, n, want) in cases {
        let net = petri::operators::with_abstract_children(op, n, &child).expect("builds");
        for (k, input) in [InputMarking::Begin, InputMarking::BeginAbort]
            .into_iter()
            .enumerate()
        {
            let init = input.marking(net.net(), &net.interface());
            let ss = explore(net.net(), &init, &ExploreOptions::default()).expect("explores");
            assert_eq!(ss.len(), want[k], "{} n={n} from {input}", op.name());
            let r = reference_counts(net.net(), &init, 1_000_000).expect("reference");
            assert_eq!(
                (r.states, r.edges, r.dead),
                (ss.len(), ss.edge_count, ss.dead.len()),
                "{} n={n} from {input}",
                op.name()
            );
        }
    }
}
