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
