//! Property tests: random syntax trees pretty-print and parse back to the same tree; any
//! input (random bytes, mutated missions) parses without panicking.

use mcl::ast::{ArgExpr, Block, Call, Mission, ParKind, Stmt};
use petri::Span;
use proptest::prelude::*;

const S: Span = Span { start: 0, end: 0 };

fn call() -> BoxedStrategy<Stmt> {
    let arg = prop_oneof![
        (-1e6f64..1e6).prop_map(|x| ArgExpr::Number(x, S)),
        "[A-Z][A-Z0-9_]{0,8}".prop_map(|s| ArgExpr::Ident(s, S)),
        "[ -~]{0,8}".prop_map(|s| ArgExpr::Str(s, S)),
    ];
    ("[A-Z][a-zA-Z0-9]{0,8}", prop::collection::vec(arg, 0..3))
        .prop_map(|(name, args)| {
            Stmt::Call(Call {
                name,
                name_span: S,
                args,
                span: S,
            })
        })
        .boxed()
}

fn block(inner: BoxedStrategy<Stmt>) -> BoxedStrategy<Block> {
    prop::collection::vec(inner, 0..4)
        .prop_map(|stmts| Block { stmts, span: S })
        .boxed()
}

fn stmt() -> BoxedStrategy<Stmt> {
    call()
        .prop_recursive(5, 40, 4, |inner: BoxedStrategy<Stmt>| {
            prop_oneof![
                (
                    block(inner.clone()),
                    block(inner.clone()),
                    block(inner.clone())
                )
                    .prop_map(|(body, catch, handler)| Stmt::Try {
                        body,
                        catch,
                        handler,
                        span: S
                    }),
                // One branch is written `parallel { A }`, which is `or` (both mean: A's outcome).
                (
                    prop::bool::ANY,
                    prop::collection::vec(block(inner.clone()), 1..4)
                )
                    .prop_map(|(or, branches)| Stmt::Parallel {
                        kind: if or || branches.len() == 1 {
                            ParKind::Or
                        } else {
                            ParKind::And
                        },
                        branches,
                        span: S
                    }),
                (
                    block(inner.clone()),
                    block(inner.clone()),
                    prop::option::of(block(inner.clone()))
                )
                    .prop_map(|(cond, then, els)| Stmt::If {
                        cond,
                        then,
                        els,
                        span: S
                    }),
                (block(inner.clone()), block(inner)).prop_map(|(cond, body)| Stmt::While {
                    cond,
                    body,
                    span: S
                }),
            ]
        })
        .boxed()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn print_then_parse_gives_the_same_tree(body in block(stmt())) {
        let m = Mission { body, span: S };
        let text = m.to_string();
        let parsed = mcl::parse(&text);
        let errors: Vec<_> = parsed.diagnostics.iter().filter(|d| d.is_error()).collect();
        prop_assert!(errors.is_empty(), "{text}\n{errors:?}");
        let back = parsed.mission.expect("a mission");
        prop_assert_eq!(back.without_spans(), m);
        // And printing is a fixpoint.
        prop_assert_eq!(back.to_string(), text);
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let cat = mcl::Catalog::builtin().expect("catalog");
        let _ = mcl::compile_source(&text, &cat, &Default::default());
    }

    #[test]
    fn mutated_missions_never_panic(cut in 0usize..2000, len in 0usize..40, insert in "[{}();,a-zA-Z \n]{0,6}") {
        let src = include_str!("../../../missions/object_recovery.mcl");
        let cut = cut.min(src.len());
        let end = (cut + len).min(src.len());
        if src.is_char_boundary(cut) && src.is_char_boundary(end) {
            let text = format!("{}{}{}", &src[..cut], insert, &src[end..]);
            let cat = mcl::Catalog::builtin().expect("catalog");
            let r = mcl::compile_source(&text, &cat, &Default::default());
            if let Err(d) = r {
                prop_assert!(!d.is_empty());
                let _ = mcl::render(&d, "m.mcl", &text, false);
            }
        }
    }
}
