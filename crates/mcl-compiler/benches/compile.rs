//! Parse + compile + certify: the object-recovery mission, and generated missions of 10k and
//! 100k statements (linearity), with the heap bytes per net node measured by a counting
//! allocator. `cargo bench -p rauvi-mcl --bench compile`

use std::collections::BTreeMap;
use std::sync::atomic::Ordering;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mcl::{Catalog, compile_source};

mod counting;
use counting::LIVE;

/// A mission of about `statements` statements: repeated blocks using every structure.
fn generated(statements: usize) -> String {
    let block = "  try {\n    Vehicle(ON);\n    parallel { KeepAltitude(2) } or { Goto(1, 2); Lights(ON); SearchObject(\"x\") }\n    while (HeartBeat(5)) { Mode(USBL) }\n    if (LowBattery(20)) { Goto(0, 0) } else { Surface() }\n  } catch { parallel { Timeout(600) } or { WaterLeakage() } } do { AbortMission() }\n";
    let per_block = 13;
    let mut s = String::from("mission {\n");
    for _ in 0..statements.div_ceil(per_block) {
        s.push_str(block);
    }
    s.push_str("}\n");
    s
}

fn bench(c: &mut Criterion) {
    let cat = Catalog::builtin().expect("catalog");
    let none = BTreeMap::new();
    let src = include_str!("../../../missions/object_recovery.mcl");
    c.bench_function("object_recovery_parse_compile_certify", |b| {
        b.iter(|| compile_source(src, &cat, &none).map(|c| c.net.certificate().is_proved()))
    });

    let mut g = c.benchmark_group("generated_mission");
    g.sample_size(10);
    for n in [10_000usize, 100_000] {
        let text = generated(n);
        let before = LIVE.load(Ordering::Relaxed);
        let compiled = compile_source(&text, &cat, &none).expect("compiles");
        let bytes = LIVE.load(Ordering::Relaxed).saturating_sub(before);
        let net = &compiled.net.net();
        let nodes = net.place_count() + net.transition_count();
        eprintln!(
            "{n} statements ({} bytes of MCL): {} places, {} transitions, {} arcs; {:.1} MB live after compiling, {:.0} bytes per net node (place or transition), proved: {}",
            text.len(),
            net.place_count(),
            net.transition_count(),
            net.arc_count(),
            bytes as f64 / 1e6,
            bytes as f64 / nodes as f64,
            compiled.net.certificate().is_proved()
        );
        drop(compiled);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &text, |b, t| {
            b.iter(|| compile_source(t, &cat, &none).map(|c| c.net.certificate().is_proved()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
