//! Composition with certificate of generated missions (13 tasks per block, every operator):
//! 10k vs 100k tasks shows linearity; throughput is in tasks per second. `compose` times
//! building the certified net (the net is freed outside the timing, as a program that keeps
//! its mission does); `compose_and_free` times both, for comparison.
//! `cargo bench -p rauvi-petri --bench compose`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use petri::shapes::generated_mission;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("compose_with_certificate");
    g.sample_size(20);
    // 1M tasks shows the cost per task once the net is far larger than the caches.
    for tasks in [10_000usize, 100_000, 1_000_000] {
        let m = generated_mission(tasks).expect("builds");
        eprintln!(
            "{tasks} tasks: {} places, {} transitions, {} arcs, certificate proved: {}",
            m.net().place_count(),
            m.net().transition_count(),
            m.net().arc_count(),
            m.certificate().is_proved()
        );
        g.throughput(Throughput::Elements(m.certificate().tasks() as u64));
        g.sample_size(if tasks > 100_000 { 10 } else { 20 });
        g.bench_with_input(BenchmarkId::new("compose", tasks), &tasks, |b, &t| {
            b.iter_with_large_drop(|| generated_mission(t))
        });
        if tasks > 100_000 {
            continue;
        }
        g.bench_with_input(
            BenchmarkId::new("compose_and_free", tasks),
            &tasks,
            |b, &t| b.iter(|| generated_mission(t).map(|m| m.certificate().is_proved())),
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
