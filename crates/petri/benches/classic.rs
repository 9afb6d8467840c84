//! The explorer on classic nets (`petri::classic`): states/s and bytes per stored state,
//! with internal edges recorded (as the verifier explores) and without, next to the
//! reference depth-first search measured in the same run (`explore::reference_counts`).
//! Each figure is the median of three runs. Then the compact search (`explore_compact`:
//! keys by one-token components, no parent pointers) on the same net, and the partial-order
//! reduced search
//! (`reduce::explore_reduced`, deadlocks and 1-safety preserved): markings, time, the ratio
//! of the full search's markings and time to its, and its bytes per marking.
//!
//! `cargo bench -p rauvi-petri --bench classic`

use std::time::{Duration, Instant};

use petri::classic::{ClassicNet, independent_rings, mutex, philosophers, token_ring};
use petri::explore::{ExploreOptions, explore, explore_compact, reference_counts};
use petri::reduce::{ReduceOptions, explore_reduced};

/// Runs `search` three times: the last result and the median time.
fn median_of_three<T>(mut search: impl FnMut() -> T) -> (T, Duration) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..3 {
        let t = Instant::now();
        last = Some(search());
        times.push(t.elapsed());
    }
    times.sort();
    (last.expect("three runs"), times[1])
}

fn measure(name: &str, c: &ClassicNet, reference: bool) {
    let mut line = format!("{name:<24}");
    let mut full_no_edges = (0, Duration::ZERO);
    for edges in [true, false] {
        let opts = ExploreOptions {
            max_states: 50_000_000,
            record_internal_edges: edges,
            internal_only: false,
        };
        let (s, t) = median_of_three(|| explore(&c.net, &c.initial, &opts).expect("explores"));
        if !edges {
            full_no_edges = (s.len(), t);
        }
        line += &format!(
            "  {}: {:>9} states {:>6.1} M states/s {:>5.1} B/state",
            if edges { "with edges" } else { "no edges" },
            s.len(),
            s.len() as f64 / t.as_secs_f64() / 1e6,
            s.memory_bytes() as f64 / s.len() as f64
        );
        if !edges && reference {
            let t0 = Instant::now();
            let r = reference_counts(&c.net, &c.initial, 50_000_000).expect("reference");
            let rt = t0.elapsed();
            assert_eq!(r.states, s.len(), "{name}: the reference disagrees");
            line += &format!(
                "  reference {:.1} M states/s ({:.1}× slower)",
                r.states as f64 / rt.as_secs_f64() / 1e6,
                rt.as_secs_f64() / t.as_secs_f64()
            );
        }
    }
    let opts = ExploreOptions {
        max_states: 50_000_000,
        record_internal_edges: false,
        internal_only: false,
    };
    let (cs, t) = median_of_three(|| explore_compact(&c.net, &c.initial, &opts));
    match cs {
        Ok(cs) => {
            assert_eq!(
                cs.len(),
                full_no_edges.0,
                "{name}: the compact search disagrees"
            );
            line += &format!(
                "  compact ({} bits a key): {:>6.1} M states/s {:>5.1} B/state (no edges / compact: {:.2}x the time)",
                cs.key_bits(),
                cs.len() as f64 / t.as_secs_f64() / 1e6,
                cs.memory_bytes() as f64 / cs.len() as f64,
                full_no_edges.1.as_secs_f64() / t.as_secs_f64()
            );
        }
        Err(e) => line += &format!("  compact: {e}"),
    }
    let opts = ReduceOptions {
        max_states: 50_000_000,
        goals: Default::default(),
    };
    let (r, t) = median_of_three(|| explore_reduced(&c.net, &c.initial, &opts).expect("explores"));
    let r = r.space;
    line += &format!(
        "  reduced: {:>9} states in {:.1} ms (full without edges / reduced: {:.0}× the states, {:.2}× the time) {:>5.1} B/state",
        r.len(),
        t.as_secs_f64() * 1e3,
        full_no_edges.0 as f64 / r.len() as f64,
        full_no_edges.1.as_secs_f64() / t.as_secs_f64(),
        r.memory_bytes() as f64 / r.len() as f64
    );
    println!("{line}");
}

fn main() {
    // `cargo test --benches` runs this without `--bench`: small sizes there.
    let full = std::env::args().any(|a| a == "--bench");
    let (phil, rings, ring, mtx) = if full {
        (16, (8, 6), 1_000, 500)
    } else {
        (5, (3, 3), 1_000, 100)
    };
    measure(&format!("philosophers({phil})"), &philosophers(phil), true);
    measure(
        &format!("independent_rings({}, {})", rings.0, rings.1),
        &independent_rings(rings.0, rings.1),
        true,
    );
    measure(&format!("token_ring({ring})"), &token_ring(ring), false);
    measure(&format!("mutex({mtx})"), &mutex(mtx), false);
}
