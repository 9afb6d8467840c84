//! The explorer's search modes: without recorded edges it does not generate successors that
//! another path reaches, and its table keeps markings without state indices. These tests check
//! that this loses nothing, on the benchmark's shape and on nets built to defeat a careless
//! version of it.

mod common;

use petri::InputMarking;
use petri::Trigger;
use petri::explore::{ExploreOptions, StateSpace, explore, reference_counts};
use petri::shapes::parallel_and_of_sequences;
use petri::{Marking, TemplateBuilder};

fn without_edges() -> ExploreOptions {
    ExploreOptions {
        record_internal_edges: false,
        ..ExploreOptions::default()
    }
}

/// `net` explored from `init` without and with recorded edges, with (states, edges, dead
/// states) of each.
fn both_modes(
    net: &petri::Net,
    init: &Marking,
) -> impl Iterator<Item = (ExploreOptions, StateSpace, (usize, u64, usize))> {
    [without_edges(), ExploreOptions::default()]
        .into_iter()
        .map(move |opts| {
            let ss = explore(net, init, &opts).expect("explores");
            let counts = (ss.len(), ss.edge_count, ss.dead.len());
            (opts, ss, counts)
        })
}

#[test]
fn the_benchmark_shape_is_explored_whole_without_edges() {
    // N = 4 has 31,909 states: past the first review of the triggers (at 4,096).
    for n in [2, 3, 4] {
        let net = parallel_and_of_sequences(n, 3).expect("builds");
        for input in [InputMarking::Begin, InputMarking::BeginAbort] {
            let init = input.marking(net.net(), &net.interface());
            let ss = explore(net.net(), &init, &without_edges()).expect("explores");
            let want = reference_counts(net.net(), &init, 1_000_000).expect("reference");
            assert_eq!(
                (ss.len(), ss.edge_count, ss.dead.len()),
                (want.states, want.edges, want.dead),
                "N={n} from {input}"
            );
            // The skip does happen: fewer lookups than firings (all of them with edges).
            let with_edges =
                explore(net.net(), &init, &ExploreOptions::default()).expect("explores");
            assert_eq!(
                with_edges.lookups, with_edges.edge_count,
                "N={n} from {input}"
            );
            assert!(
                ss.lookups < ss.edge_count,
                "N={n} from {input}: {} lookups for {} edges",
                ss.lookups,
                ss.edge_count
            );
            common::assert_search_modes_agree(net.net(), &init);
        }
    }
}

/// `u` consumes `x`, which `t` produces: `t` is enabled but unsafe in `p = {x, a, b}`, so
/// `p·u·t = {x, y}` has no path through `p·t`. A skip that checked only enabling and
/// independence would lose that marking.
#[test]
fn a_successor_whose_commuted_path_is_unsafe_is_still_found() {
    let mut b = TemplateBuilder::new("commute_trap", true);
    let i = b.interface();
    let (x, a, bb, y) = (b.place("x"), b.place("a"), b.place("b"), b.place("y"));
    b.transition("start", Trigger::Internal, None, &[i.begin], &[x, a, bb]);
    // Transitions are numbered in order: t < u, as the skip requires.
    b.transition("t", Trigger::Internal, None, &[a], &[x]);
    b.transition("u", Trigger::Internal, None, &[x, bb], &[y]);
    let tpl = b.finish();
    let init = InputMarking::Begin.marking(&tpl.net, &tpl.interface);
    let ss = explore(&tpl.net, &init, &without_edges()).expect("explores");
    let mut xy = Marking::empty(tpl.net.place_count());
    xy.insert(x);
    xy.insert(y);
    assert!(
        (0..ss.len() as u32).any(|s| ss.marking(s) == xy),
        "{{x, y}} is reachable by start, u, t"
    );
    assert!(ss.unsafe_firing.is_some(), "t from {{x, a, b}} is unsafe");
    common::assert_search_modes_agree(&tpl.net, &init);
}

/// N = 5 reaches 645,583 markings: the table passes 4 MiB, moves into its reserved mapping
/// and doubles in place there. Both modes find what the reference search finds.
#[test]
fn a_table_that_grows_in_place_loses_nothing() {
    let net = parallel_and_of_sequences(5, 3).expect("builds");
    let init = InputMarking::Begin.marking(net.net(), &net.interface());
    let want = reference_counts(net.net(), &init, 1_000_000).expect("reference");
    assert_eq!(
        (want.states, want.edges, want.dead),
        (645_583, 4_796_233, 2)
    );
    for (opts, ss, counts) in both_modes(net.net(), &init) {
        assert_eq!(
            counts,
            (want.states, want.edges, want.dead),
            "edges recorded: {}",
            opts.record_internal_edges
        );
        // Every stored marking is distinct (a broken move would duplicate or drop some).
        let distinct: std::collections::HashSet<&[u64]> =
            (0..ss.len() as u32).map(|s| ss.state_words(s)).collect();
        assert_eq!(distinct.len(), ss.len());
    }
}

/// Without recorded edges the table keeps markings without state indices and takes the
/// empty marking for a free entry; the empty marking is then a flag of its own. Here two
/// conflicting transitions both empty the net.
#[test]
fn the_empty_marking_is_a_state_like_any_other() {
    let mut b = TemplateBuilder::new("drain", false);
    let a = b.place("a");
    b.transition("ta", Trigger::Internal, None, &[a], &[]);
    b.transition("tb", Trigger::Internal, None, &[a], &[]);
    let tpl = b.finish();
    let mut init = Marking::empty(tpl.net.place_count());
    init.insert(a);
    for (opts, ss, counts) in both_modes(&tpl.net, &init) {
        assert_eq!(counts, (2, 2, 1));
        assert_eq!(
            ss.marking(ss.dead[0]),
            Marking::empty(tpl.net.place_count())
        );
        let from_empty =
            explore(&tpl.net, &Marking::empty(tpl.net.place_count()), &opts).expect("explores");
        assert_eq!((from_empty.len(), from_empty.dead.len()), (1, 1));
    }
    common::assert_search_modes_agree(&tpl.net, &init);
}

/// Candidates are gathered from each marked place's list in chunks of four: a place that
/// is the trigger of nine transitions needs three, the last one partly used.
#[test]
fn a_place_with_more_candidates_than_a_chunk_loses_none() {
    let mut b = TemplateBuilder::new("fan", false);
    let x = b.place("x");
    for k in 0..9 {
        let y = b.place(format!("y{k}"));
        b.transition(format!("t{k}"), Trigger::Internal, None, &[x], &[y]);
    }
    let tpl = b.finish();
    let mut init = Marking::empty(tpl.net.place_count());
    init.insert(x);
    for (_, _, counts) in both_modes(&tpl.net, &init) {
        assert_eq!(counts, (10, 9, 9));
    }
}
