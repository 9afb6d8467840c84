//! The vision's cost per camera frame, against the cost of rendering that frame in the same
//! run (the baseline: the simulator's cost for the frames the detector looks at).
//!
//! `cargo bench -p rauvi-vision --bench find`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sim::{Scenario, Simulation, VehicleParams};
use vision::{Appearance, Options, find};

fn bench(c: &mut Criterion) {
    // The camera 1.2 m above the object's top, slightly off it: SearchObject's view.
    let mut s = Scenario::default_scenario().expect("default");
    let o = s.object.clone().expect("an object");
    let v = VehicleParams::girona500();
    let cam = v.camera.position;
    s.start = [
        o.position[0] - cam[0] + 0.2,
        o.position[1] - 0.3,
        s.seabed_depth - o.size[2] - 1.2 - cam[2],
    ];
    let mut sim = Simulation::new(s, v.clone(), None).expect("valid");
    sim.set_lights(true);
    let frame = sim.render(0).image().expect("an image");
    let f = 320.0 / (v.camera.hfov / 2.0).tan();
    let e = [f * 0.3 / 1.2, f * 0.19 / 1.2];
    let best = find(&frame, e, None, &Options::default());
    let c0 = best.first().expect("the object is in view");
    let a = Appearance::sample(&frame, c0.centroid, c0.axis, c0.size).expect("in view");

    let mut g = c.benchmark_group("frame");
    g.bench_function("render (baseline, tiles ready)", |b| {
        b.iter(|| black_box(sim.render(1)))
    });
    g.bench_function("find", |b| {
        b.iter(|| black_box(find(&frame, e, None, &Options::default())))
    });
    g.bench_function("find with appearance", |b| {
        b.iter(|| black_box(find(&frame, e, Some(&a), &Options::default())))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
