//! Composition with certificate of generated missions (13 tasks per block, every operator):
//! 10k vs 100k tasks shows linearity; throughput is in tasks per second.
//! `cargo bench -p rauvi-petri --bench compose`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use petri::shapes::generated_mission;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("compose_with_certificate");
    g.sample_size(20);
    for tasks in [10_000usize, 100_000] {
        let m = generated_mission(tasks).expect("builds");
        eprintln!(
            "{tasks} tasks: {} places, {} transitions, {} arcs, certificate proved: {}",
            m.net.place_count(),
            m.net.transition_count(),
            m.net.arc_count(),
            m.certificate.is_proved()
        );
        g.throughput(Throughput::Elements(m.certificate.tasks as u64));
        g.bench_with_input(BenchmarkId::from_parameter(tasks), &tasks, |b, &t| {
            b.iter(|| generated_mission(t).map(|m| m.certificate.is_proved()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
