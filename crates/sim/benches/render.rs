//! The camera's rendering cost: one 640 × 480 image at the survey's altitude (2.5 m), lights
//! on, the seabed's tiles already generated (the steady state of a survey) and, as the
//! other end, with the tiles generated for it (the first look at a patch of seabed).

use criterion::{Criterion, criterion_group, criterion_main};
use sim::{Scenario, Simulation, VehicleDescription};

fn world() -> Simulation {
    let s = Scenario::default_scenario().expect("scenario");
    let mut w = Simulation::of(s, &VehicleDescription::girona500_arm5e()).expect("world");
    w.set_lights(true);
    w.sim_mut()
        .set_vehicle([12.0, -4.0, 9.5], [0.02, -0.01, 0.4], [0.0; 3], [0.0; 3]);
    w
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("render_640x480");
    let mut w = world();
    let _ = w.render(0);
    g.bench_function("tiles_ready", |b| b.iter(|| w.render(1)));
    g.sample_size(20);
    g.bench_function("tiles_generated", |b| {
        b.iter_batched(world, |mut w| w.render(0), criterion::BatchSize::LargeInput)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
