//! The explorer on classic nets of known size (issue #18, item 6): the counts follow from
//! the model (a token ring has `n` states, `n` independent rings of `k` stations `k^n`, a
//! mutex of `n` processes `n + 1`), and for the dining philosophers they equal the reference
//! search's; the one deadlock of the philosophers is found with a witness that replays.

use petri::classic::{ClassicNet, independent_rings, mutex, philosophers, token_ring};
use petri::explore::{ExploreOptions, explore, reference_counts};

fn explored(c: &ClassicNet) -> petri::explore::StateSpace {
    let space = explore(&c.net, &c.initial, &ExploreOptions::default()).expect("explores");
    assert!(!space.truncated && space.unsafe_firing.is_none());
    space
}

#[test]
fn rings_and_mutexes_have_the_counts_of_their_models() {
    for n in [1, 2, 7, 100] {
        let s = explored(&token_ring(n));
        assert_eq!(
            (s.len(), s.dead.len(), s.edge_count),
            (n, 0, n as u64),
            "ring {n}"
        );
    }
    for (n, k) in [(2, 3), (3, 4), (5, 3), (4, 5)] {
        let s = explored(&independent_rings(n, k));
        // Every state enables one transition per ring.
        let states = k.pow(n as u32);
        assert_eq!((s.len(), s.dead.len()), (states, 0), "{n} rings of {k}");
        assert_eq!(s.edge_count, (states * n) as u64);
    }
    for n in [1, 2, 10, 64] {
        let s = explored(&mutex(n));
        // All idle enables every enter; each busy state enables its leave.
        assert_eq!(
            (s.len(), s.dead.len(), s.edge_count),
            (n + 1, 0, 2 * n as u64),
            "mutex {n}"
        );
    }
}

#[test]
fn the_philosophers_have_one_deadlock_and_the_reference_searchs_counts() {
    for n in [2, 3, 5, 8] {
        let c = philosophers(n);
        let s = explored(&c);
        let r = reference_counts(&c.net, &c.initial, 10_000_000).expect("reference");
        assert_eq!(
            (s.len(), s.edge_count, s.dead.len()),
            (r.states, r.edges, r.dead),
            "n = {n}"
        );
        assert_eq!(s.dead.len(), 1);
        // The witness replays to the deadlock: every philosopher holds the left fork.
        let mut m = c.initial.clone();
        let trace = s.trace_to(s.dead[0]);
        assert_eq!(trace.len(), n);
        for t in trace {
            m.fire(&c.net, t).expect("enabled");
        }
        assert_eq!(m, s.marking(s.dead[0]));
        let holding = (0..c.net.place_count() as u32)
            .filter(|&p| m.contains(petri::PlaceId(p)))
            .map(|p| c.net.place(petri::PlaceId(p)).name.role.to_string())
            .collect::<Vec<_>>();
        assert_eq!(
            holding,
            (0..n).map(|i| format!("left{i}")).collect::<Vec<_>>()
        );
    }
}

/// The partial-order reduced search on the classic nets: the same deadlocks (the
/// philosophers' one, with a witness that replays), 1-safety, and far fewer markings where
/// the net is made of independent parts (`n` rings of `k` stations: `k^n` markings in full,
/// a few per station reduced).
#[test]
fn the_reduced_search_keeps_the_deadlocks_and_skips_the_interleavings() {
    use petri::reduce::{ReduceOptions, explore_reduced};
    let reduced = |c: &ClassicNet| {
        let opts = ReduceOptions {
            max_states: 10_000_000,
            goals: Default::default(),
        };
        let r = explore_reduced(&c.net, &c.initial, &opts).expect("explores");
        assert!(!r.space.truncated && r.space.unsafe_firing.is_none());
        r.space
    };
    for n in [2, 3, 5, 8] {
        let c = philosophers(n);
        let (full, red) = (explored(&c), reduced(&c));
        assert_eq!(red.dead.len(), 1, "n = {n}");
        assert_eq!(red.marking(red.dead[0]), full.marking(full.dead[0]));
        let mut m = c.initial.clone();
        for t in red.trace_to(red.dead[0]) {
            m.fire(&c.net, t).expect("enabled");
        }
        assert_eq!(m, red.marking(red.dead[0]));
        assert!(
            red.len() <= full.len(),
            "n = {n}: {} vs {}",
            red.len(),
            full.len()
        );
        eprintln!(
            "philosophers({n}): {} markings reduced, {} in full",
            red.len(),
            full.len()
        );
    }
    for (n, k) in [(2, 3), (3, 4), (5, 3), (6, 6)] {
        let red = reduced(&independent_rings(n, k));
        // Cycles everywhere: the proviso expands some markings fully, but no interleaving
        // of the rings is needed.
        assert!(red.dead.is_empty());
        assert!(
            red.len() <= n * k * k,
            "{n} rings of {k}: {} markings of {}",
            red.len(),
            k.pow(n as u32)
        );
    }
    for n in [1, 7, 100] {
        assert_eq!(reduced(&token_ring(n)).len(), n);
    }
    for n in [1, 2, 10, 64] {
        let red = reduced(&mutex(n));
        assert!(red.dead.is_empty());
        assert_eq!(red.len(), n + 1, "every process can enter: they conflict");
    }
}

/// The compact search on the classic nets: the models' counts, the philosophers' deadlock
/// with a witness that replays, and keys far narrower than a bit per place where the net is
/// made of one-token components (a ring's stations, each philosopher's states): under 16
/// bytes a stored state.
#[test]
fn the_compact_search_counts_alike_in_fewer_bytes() {
    use petri::explore::explore_compact;
    let opts = ExploreOptions::default();
    for (n, k) in [(3, 4), (6, 6)] {
        let c = independent_rings(n, k);
        let s = explore_compact(&c.net, &c.initial, &opts).expect("explores");
        assert_eq!((s.len(), s.dead.len()), (k.pow(n as u32), 0));
        assert_eq!(s.edge_count, (k.pow(n as u32) * n) as u64);
        // One component per ring: ⌈log₂(k + 1)⌉ bits each.
        let per_ring = u32::BITS - (k as u32).leading_zeros();
        assert_eq!(s.key_bits(), n as u32 * per_ring, "{n} rings of {k}");
    }
    let big = independent_rings(6, 6);
    let s = explore_compact(&big.net, &big.initial, &opts).expect("explores");
    let per_state = s.memory_bytes() as f64 / s.len() as f64;
    assert!(per_state <= 16.0, "{per_state:.1} B/state");
    for n in [2, 3, 5, 8] {
        let c = philosophers(n);
        let s = explore_compact(&c.net, &c.initial, &opts).expect("explores");
        let r = reference_counts(&c.net, &c.initial, 10_000_000).expect("reference");
        assert_eq!(
            (s.len(), s.edge_count, s.dead.len()),
            (r.states, r.edges, r.dead)
        );
        let trace = s.trace_to(s.dead[0]);
        assert_eq!(trace.len(), n, "the witness is shortest");
        let mut m = c.initial.clone();
        for t in trace {
            m.fire(&c.net, t).expect("enabled");
        }
        assert_eq!(m, s.marking(s.dead[0]));
        assert!(s.key_bits() < c.net.place_count() as u32, "n = {n}");
    }
    for n in [1, 2, 100] {
        let c = token_ring(n);
        let s = explore_compact(&c.net, &c.initial, &opts).expect("explores");
        assert_eq!((s.len(), s.dead.len()), (n, 0));
    }
}
