//! Times composition with certificate of generated missions once per size (for profiling;
//! the benchmark is `benches/compose.rs`).
//! `cargo run --release -p rauvi-petri --example compose_time`

use std::time::Instant;

fn main() {
    use std::mem::size_of;
    println!(
        "sizes: place {} transition {} origin {} task {} arg {}",
        size_of::<petri::Place>(),
        size_of::<petri::Transition>(),
        size_of::<petri::Origin>(),
        size_of::<petri::Task>(),
        size_of::<mission::Arg>()
    );
    for tasks in [10_000usize, 100_000, 100_000, 10_000] {
        let t0 = Instant::now();
        let m = petri::shapes::generated_mission(tasks).expect("builds");
        let dt = t0.elapsed();
        let t1 = Instant::now();
        drop(m);
        println!(
            "{tasks:>7} tasks: build {:>8.2} ms, drop {:>6.2} ms",
            dt.as_secs_f64() * 1e3,
            t1.elapsed().as_secs_f64() * 1e3
        );
    }
}
