//! The mosaic of a 20 m × 20 m survey (about 200 images of 640 × 480, rendered once by the
//! simulator, the navigation drifting): end to end on one thread, against the placement by
//! the navigation alone (the baseline) in the same run; pairs per second are printed.

use criterion::{Criterion, criterion_group, criterion_main};

#[path = "../tests/common/mod.rs"]
mod common;

fn bench(c: &mut Criterion) {
    let pattern = common::Pattern {
        area: [0.0, -10.0, 20.0, 10.0],
        altitude: 3.0,
        track_spacing: 2.0,
        image_spacing: 1.0,
    };
    let survey = common::survey(pattern, 1, 2.0, true);
    let options = mosaic::Options::default();
    let nav_only = mosaic::Options {
        navigation_only: true,
        ..mosaic::Options::default()
    };
    let once = mosaic::build(&survey, &options, &mut |_, _, _| {}).expect("mosaic");
    let r = &once.report;
    let q = r.quality.clone().unwrap_or_default();
    eprintln!(
        "{} images, {} key; {} of {} pairs accepted, {:.0} pairs/s; stages {:?} s; registration {:.2} px (navigation alone {:.2} px)",
        r.images,
        r.key_images.len(),
        r.pairs_accepted,
        r.pairs_tried,
        r.pairs_per_second,
        r.seconds,
        q.registration_rms_px,
        q.navigation_rms_px
    );
    let mut g = c.benchmark_group("mosaic_20x20m");
    g.sample_size(10);
    g.bench_function("registered", |b| {
        b.iter(|| mosaic::build(&survey, &options, &mut |_, _, _| {}).expect("mosaic"))
    });
    g.bench_function("navigation_only", |b| {
        b.iter(|| mosaic::build(&survey, &nav_only, &mut |_, _, _| {}).expect("mosaic"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
