//! Prints state counts, time and memory of the benchmark shape: N parallel-and branches of
//! sequences of 3 action tasks, explored as the benchmark does (reachability only) and, up to
//! N = 5, as the verifier does (internal edges recorded, for the liveness checks).
//! `cargo run --release -p rauvi-petri --example state_counts -- 5`

use petri::InputMarking;
use petri::explore::{ExploreOptions, explore};
use petri::shapes::parallel_and_of_sequences;

fn main() {
    let max_n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    for n in 1..=max_n {
        let net = parallel_and_of_sequences(n, 3).expect("builds");
        for input in [InputMarking::Begin, InputMarking::BeginAbort] {
            if n >= 6 && input == InputMarking::BeginAbort {
                continue;
            }
            let init = input.marking(net.net(), &net.interface());
            for record in [false, true] {
                if record && n >= 6 {
                    continue;
                }
                let opts = ExploreOptions {
                    max_states: 200_000_000,
                    record_internal_edges: record,
                    internal_only: false,
                };
                let ss = explore(net.net(), &init, &opts).expect("explores");
                println!(
                    "N={n} {:<22} {:<14} places {:>4} states {:>10} edges {:>11} lookups {:>11} time {:>8.3} s  {:>6.2} M states/s  {:>5.1} B/state",
                    input.to_string(),
                    if record {
                        "edges recorded"
                    } else {
                        "reachability"
                    },
                    net.net().place_count(),
                    ss.len(),
                    ss.edge_count,
                    ss.lookups,
                    ss.elapsed.as_secs_f64(),
                    ss.len() as f64 / ss.elapsed.as_secs_f64() / 1e6,
                    ss.memory_bytes() as f64 / ss.len() as f64
                );
            }
        }
    }
}
