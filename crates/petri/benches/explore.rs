//! Explorer throughput on N parallel-and branches of 3 action tasks (reachability, and up to
//! N = 5 also with internal edges recorded as the verifier explores), next to two baselines
//! measured in the same run: the reference depth-first search (`explore::reference_counts`) and, when it
//! is installed, spin's `pan` on our Promela export of the same net.
//! `cargo bench -p rauvi-petri --bench explore`

use std::path::PathBuf;
use std::process::Command;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use petri::InputMarking;
use petri::explore::{ExploreOptions, explore, reference_counts};
use petri::export::to_promela;
use petri::shapes::parallel_and_of_sequences;

fn pan_for(n: usize, dir: &std::path::Path) -> Option<PathBuf> {
    let net = parallel_and_of_sequences(n, 3).ok()?;
    let d = dir.join(format!("n{n}"));
    std::fs::create_dir_all(&d).ok()?;
    std::fs::write(
        d.join("model.pml"),
        to_promela(net.net(), &net.interface(), InputMarking::Begin),
    )
    .ok()?;
    let ok = |c: &mut Command| {
        c.current_dir(&d)
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    };
    (ok(Command::new("spin").args(["-a", "model.pml"]))
        && ok(Command::new("gcc").args([
            "-O2",
            "-DSAFETY",
            "-DNOREDUCE",
            "-DMEMLIM=16000",
            "-o",
            "pan",
            "pan.c",
        ])))
    .then(|| d.join("pan"))
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("explore_parallel_and_3_tasks");
    g.sample_size(10);
    let opts = ExploreOptions {
        max_states: 100_000_000,
        record_internal_edges: false,
        internal_only: false,
    };
    let spin_dir = std::env::temp_dir().join(format!("rauvi-bench-spin-{}", std::process::id()));
    for n in [3usize, 4, 5, 6] {
        let net = parallel_and_of_sequences(n, 3).expect("builds");
        let init = InputMarking::Begin.marking(net.net(), &net.interface());
        let states = explore(net.net(), &init, &opts).expect("explores").len();
        eprintln!(
            "N={n}: {} places, {states} states from rest + Begin",
            net.net().place_count()
        );
        g.throughput(Throughput::Elements(states as u64));
        g.bench_with_input(BenchmarkId::new("rauvi", n), &n, |b, _| {
            b.iter(|| explore(net.net(), &init, &opts).map(|s| s.len()))
        });
        if n <= 5 {
            // As the verifier explores: internal edges recorded, every successor looked up.
            let with_edges = ExploreOptions {
                record_internal_edges: true,
                ..opts.clone()
            };
            g.bench_with_input(BenchmarkId::new("rauvi_with_edges", n), &n, |b, _| {
                b.iter(|| explore(net.net(), &init, &with_edges).map(|s| s.len()))
            });
        }
        if n <= 5 {
            g.bench_with_input(BenchmarkId::new("reference_dfs", n), &n, |b, _| {
                b.iter(|| reference_counts(net.net(), &init, 100_000_000))
            });
        }
        if n <= 5
            && let Some(pan) = pan_for(n, &spin_dir)
        {
            g.bench_with_input(BenchmarkId::new("spin_pan", n), &n, |b, _| {
                b.iter(|| {
                    Command::new(&pan)
                        .arg("-m10000000")
                        .current_dir(pan.parent().expect("dir"))
                        .output()
                })
            });
        }
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&spin_dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
