//! Prints state counts, time and memory of the benchmark shape: N parallel-and branches of
//! sequences of 3 action tasks. `cargo run --release -p rauvi-petri --example state_counts`

use petri::explore::{ExploreOptions, explore};
use petri::verify::InputMarking;
use petri::{NetBuilder, PrimitiveKind, Source};

fn main() {
    let act = PrimitiveKind::Action.certified().expect("builtin");
    let max_n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    for n in 1..=max_n {
        let mut b = NetBuilder::new();
        let branches = (0..n)
            .map(|k| {
                let tasks = (0..3)
                    .map(|j| b.task(act, "Goto", vec![], Source::label(format!("Goto{k}_{j}"))))
                    .collect();
                b.sequence(Source::label("seq"), tasks)
                    .expect("same builder")
            })
            .collect();
        let root = b
            .parallel_and(Source::label("and"), branches)
            .expect("same builder");
        let net = b.finish(root).expect("same builder");
        for input in [InputMarking::Begin, InputMarking::BeginAbort] {
            if n == 6 && input == InputMarking::BeginAbort {
                continue;
            }
            let init = input.marking(&net.net, &net.interface);
            let opts = ExploreOptions {
                max_states: 200_000_000,
                record_internal_edges: false,
                internal_only: false,
            };
            let ss = explore(&net.net, &init, &opts).expect("explores");
            println!(
                "N={n} {input:<20} places {:>4} states {:>10} edges {:>11} time {:>8.3} s  {:>6.2} M states/s  {:>5.1} B/state (store, parents, table)",
                net.net.place_count(),
                ss.len(),
                ss.edge_count,
                ss.elapsed.as_secs_f64(),
                ss.len() as f64 / ss.elapsed.as_secs_f64() / 1e6,
                ss.memory_bytes() as f64 / ss.len() as f64
            );
        }
    }
}
