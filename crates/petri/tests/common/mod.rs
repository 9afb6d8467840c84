//! Helpers shared by the integration tests.
#![allow(dead_code)]

use petri::{Interface, Net};
use petri::{NetBuilder, PrimitiveKind, Property, Source, TaskNet};
use petri::{Report, replay};
use proptest::prelude::*;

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

/// A block-structured composition: what the MCL compiler can build.
#[derive(Clone, Debug)]
pub enum Tree {
    Leaf(PrimitiveKind),
    Seq(Vec<Tree>),
    Try(Box<Tree>, Box<Tree>, Box<Tree>),
    Or(Vec<Tree>),
    And(Vec<Tree>),
    If(Box<Tree>, Box<Tree>, Option<Box<Tree>>),
    While(Box<Tree>, Box<Tree>),
}

pub fn leaf() -> impl Strategy<Value = Tree> {
    prop::sample::select(PrimitiveKind::ALL.to_vec()).prop_map(Tree::Leaf)
}

pub fn tree() -> impl Strategy<Value = Tree> {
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

pub fn build(b: &mut NetBuilder, t: &Tree) -> TaskNet {
    let src = |s: &'static str| Source::label(s);
    let r = match t {
        Tree::Leaf(k) => {
            // Timers need a duration for the player.
            let args = if *k == PrimitiveKind::Timer {
                vec![mission::Arg::Number(1.0)]
            } else {
                vec![]
            };
            return b.task(
                k.certified().expect("builtin"),
                k.name(),
                args,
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

/// Explores `net` from `init` with every combination of options that changes how the
/// explorer searches (edges recorded or not: without them it does not generate successors
/// that commute, and keeps no state indices; internal transitions only or all) and checks that each finds the same
/// markings at the same breadth-first depth, the same number of edges, the same dead
/// markings and the same verdict on 1-safety.
pub fn assert_search_modes_agree(net: &Net, init: &petri::Marking) {
    use petri::explore::{ExploreOptions, StateSpace, explore};
    use std::collections::{BTreeMap, BTreeSet};
    type Seen = (BTreeMap<Vec<u64>, usize>, BTreeSet<Vec<u64>>, u64, bool);
    let seen = |ss: &StateSpace| -> Seen {
        let depth = (0..ss.len() as u32)
            .map(|s| (ss.state_words(s).to_vec(), ss.trace_to(s).len()))
            .collect();
        let dead = ss
            .dead
            .iter()
            .map(|&s| ss.state_words(s).to_vec())
            .collect();
        (depth, dead, ss.edge_count, ss.unsafe_firing.is_some())
    };
    for internal_only in [false, true] {
        let with = |record: bool| {
            let ss = explore(
                net,
                init,
                &ExploreOptions {
                    max_states: 200_000,
                    record_internal_edges: record,
                    internal_only,
                },
            )
            .expect("explores");
            assert!(!ss.truncated, "the comparison needs whole state spaces");
            seen(&ss)
        };
        let (full, skipping) = (with(true), with(false));
        assert_eq!(full.0.len(), skipping.0.len(), "state counts");
        assert_eq!(full, skipping, "internal only: {internal_only}");
        assert_compact_agrees(net, init, internal_only, &full);
    }
}

/// The compact search (keys by one-token components, no parent pointers) finds what the
/// full explorer found (`want`): the same markings at the same depths, edges, dead markings
/// and 1-safety verdict; its rebuilt traces (to every dead marking, to the unsafe firing, to
/// a sample of the others) replay with `Marking::fire` and are shortest.
#[allow(clippy::type_complexity)]
fn assert_compact_agrees(
    net: &Net,
    init: &petri::Marking,
    internal_only: bool,
    want: &(
        std::collections::BTreeMap<Vec<u64>, usize>,
        std::collections::BTreeSet<Vec<u64>>,
        u64,
        bool,
    ),
) {
    use petri::explore::{ExploreError, ExploreOptions, explore_compact};
    let opts = ExploreOptions {
        max_states: 200_000,
        record_internal_edges: false,
        internal_only,
    };
    let cs = match explore_compact(net, init, &opts) {
        Ok(cs) => cs,
        Err(ExploreError::TooWide) => return,
        Err(e) => panic!("compact search: {e}"),
    };
    let words = |m: &petri::Marking| {
        let mut w = m.words().to_vec();
        w.resize(want.0.keys().next().map_or(1, Vec::len), 0);
        w
    };
    assert_eq!(cs.len(), want.0.len(), "compact: state count");
    assert_eq!(cs.edge_count, want.2, "compact: edges");
    assert_eq!(cs.unsafe_firing.is_some(), want.3, "compact: 1-safety");
    let dead: std::collections::BTreeSet<Vec<u64>> =
        cs.dead.iter().map(|&s| words(&cs.marking(s))).collect();
    assert_eq!(dead, want.1, "compact: dead markings");
    let replays = |s: u32| {
        let trace = cs.trace_to(s);
        assert_eq!(
            trace.len(),
            cs.depth(s),
            "compact: trace of {s} is not shortest"
        );
        let mut m = init.clone();
        for t in &trace {
            m.fire(net, *t).expect("a rebuilt trace fires");
        }
        assert_eq!(m, cs.marking(s), "compact: trace of {s}");
    };
    let step = (cs.len() / 200).max(1);
    for s in 0..cs.len() as u32 {
        let m = words(&cs.marking(s));
        assert_eq!(want.0.get(&m), Some(&cs.depth(s)), "compact: depth of {s}");
        if (s as usize).is_multiple_of(step) {
            replays(s);
        }
    }
    for &s in &cs.dead {
        replays(s);
    }
    if let Some(u) = cs.unsafe_firing {
        replays(u.state);
        let mut m = cs.marking(u.state);
        assert!(m.enables(net, u.transition));
        assert!(
            m.fire(net, u.transition).is_err(),
            "compact: the unsafe firing is safe"
        );
    }
}

/// Verifies `net` with and without partial-order reduction and checks that both find the
/// same properties failed under the same input markings, that each counterexample of the
/// reduced search replays, and (where the reduction was used) that it explored no more
/// markings than the full search. Returns the reduced report.
pub fn assert_reduction_agrees(net: &Net, iface: &Interface, max_states: usize) -> Report {
    use petri::VerifyOptions;
    use std::collections::BTreeSet;
    let with = |reduction: bool| {
        petri::verify(
            net,
            iface,
            &VerifyOptions {
                max_states,
                reduction,
            },
        )
    };
    let (reduced, full) = (with(true), with(false));
    let failed = |r: &Report| -> BTreeSet<String> {
        r.violations
            .iter()
            .map(|v| format!("{} {:?}", v.property, v.input))
            .collect()
    };
    if reduced.inconclusive.is_none() && full.inconclusive.is_none() {
        assert_eq!(
            failed(&reduced),
            failed(&full),
            "reduced:\n{}\nfull:\n{}",
            reduced.render_violations(),
            full.render_violations()
        );
        for (r, f) in reduced.runs.iter().zip(&full.runs) {
            assert!(!f.reduced);
            assert!(r.states <= f.states, "{} > {}", r.states, f.states);
            assert_eq!(r.reduced, reduced.notes.is_empty());
        }
    }
    check_replays(net, iface, &reduced);
    reduced
}
