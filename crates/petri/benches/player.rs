//! Player throughput (firings per second) on a long sequence of commands and on a wide
//! parallel-or, and event-to-action latency in-process.
//! `cargo bench -p rauvi-petri --bench player`

use std::borrow::Cow;
use std::time::Instant;

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mission::Input;
use petri::player::Player;
use petri::{CertifiedNet, NetBuilder, PrimitiveKind, Source};

fn long_sequence(n: usize) -> CertifiedNet {
    let cmd = PrimitiveKind::Command.certified().expect("builtin");
    let mut b = NetBuilder::with_capacity(n);
    let tasks = (0..n)
        .map(|_| b.task(cmd, "Lights", vec![], Source::label("Lights(ON)")))
        .collect();
    let root = b
        .sequence(Source::label("sequence"), tasks)
        .expect("builds");
    b.finish(root).expect("builds")
}

fn wide_or(n: usize) -> CertifiedNet {
    let act = PrimitiveKind::Action.certified().expect("builtin");
    let mut b = NetBuilder::with_capacity(n);
    let tasks = (0..n)
        .map(|_| b.task(act, "Goto", vec![], Source::label("Goto(1, 2)")))
        .collect();
    let root = b
        .parallel_or(Source::label("parallel-or"), tasks)
        .expect("builds");
    b.finish(root).expect("builds")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("player_firings");
    for n in [10_000usize, 100_000] {
        let net = long_sequence(n);
        let firings = {
            let mut p = Player::new(&net).expect("player").without_trace();
            p.start(0).expect("runs");
            p.stats().firings
        };
        g.throughput(Throughput::Elements(firings));
        // The player is built in the untimed setup: only firing is measured.
        g.bench_with_input(BenchmarkId::new("long_sequence", n), &n, |b, _| {
            b.iter_batched(
                || Player::new(&net).expect("player").without_trace(),
                |mut p| p.start(0).map(|a| a.len()),
                BatchSize::LargeInput,
            )
        });
    }
    for n in [1_000usize, 10_000] {
        let net = wide_or(n);
        let first = net.net().tasks().len() as u32 / 2;
        let play = |mut p: Player| {
            p.start(0).expect("runs");
            p.input(
                1,
                Input::Event {
                    task: mission::TaskId(first),
                    event: Cow::Borrowed("ok"),
                },
            )
            .expect("runs");
            p.stats().firings
        };
        g.throughput(Throughput::Elements(play(
            Player::new(&net).expect("player"),
        )));
        g.bench_with_input(BenchmarkId::new("wide_parallel_or", n), &n, |b, _| {
            b.iter_batched(
                || Player::new(&net).expect("player").without_trace(),
                play,
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();

    // Event-to-action latency: one event on a mission of 1,000 sequential actions, each event
    // finishing one action and enabling the next; percentiles of 100,000 such steps.
    let act = PrimitiveKind::Action.certified().expect("builtin");
    let mut b = NetBuilder::new();
    let tasks = (0..1000)
        .map(|_| b.task(act, "Goto", vec![], Source::label("Goto(1, 2)")))
        .collect();
    let root = b
        .sequence(Source::label("sequence"), tasks)
        .expect("builds");
    let net = b.finish(root).expect("builds");
    let mut lat = Vec::with_capacity(100_000);
    while lat.len() < 100_000 {
        let mut p = Player::new(&net).expect("player").without_trace();
        let mut next = p.start(0).expect("runs").first().map(|a| a.task);
        while let Some(task) = next {
            let t0 = Instant::now();
            let acts = p
                .input(
                    1,
                    Input::Event {
                        task,
                        event: Cow::Borrowed("ok"),
                    },
                )
                .expect("runs");
            lat.push(t0.elapsed().as_nanos() as u64);
            next = acts
                .iter()
                .find(|a| a.verb == mission::Verb::Enable)
                .map(|a| a.task);
        }
    }
    lat.sort_unstable();
    let q = |f: f64| lat[((lat.len() as f64 * f) as usize).min(lat.len() - 1)];
    eprintln!(
        "event-to-action latency in-process over {} events: p50 {} ns, p99 {} ns, max {} ns",
        lat.len(),
        q(0.5),
        q(0.99),
        lat[lat.len() - 1]
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
