//! Every built-in template and every operator (over abstract children, aborts racing
//! completions included) is verified exhaustively; pinned state counts guard the semantics.

use petri::operators::{Operator, verify_operator};
use petri::{PrimitiveKind, Property};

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
    use petri::explore::{ExploreOptions, explore, reference_counts};
    use petri::verify::InputMarking;
    let child = petri::template::abstract_child()
        .certify()
        .expect("certified");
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
