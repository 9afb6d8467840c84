//! Update + read of a 256-byte state through `blackboard`, side by side with a raw iceoryx2
//! blackboard entry of the same 256 bytes in the same run (the baseline). Each iteration
//! writes the whole state and reads it back the way a controller does: the copy out of shared
//! memory, then one field (and, for rauvi, the freshness verdict). At the end it prints the
//! ratio of rauvi over each baseline measured interleaved in this run: the figure to quote.
//!
//! `cargo bench -p rauvi-blackboard --bench blackboard`

use std::hint::black_box;

use blackboard::{BoardReader, Domain, Freshness, Key, ProducerBuilder, ZeroCopySend};
use criterion::{Criterion, criterion_group, criterion_main};
use iceoryx2::prelude::*;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
struct State256 {
    data: [f64; 32],
}

const STATE: Key<State256> = Key::new(1, "state");

/// A raw iceoryx2 blackboard entry of `V` on service variant `S`: one step changes the value
/// (`touch`), writes it, reads it back and uses one field (`field`).
fn raw<S, V>(
    domain: &Domain,
    name: &str,
    touch: impl Fn(&mut V),
    field: impl Fn(&V) -> f64,
) -> impl FnMut() -> f64
where
    S: iceoryx2::service::Service,
    V: Copy + Default + ZeroCopySend + std::fmt::Debug + 'static,
{
    let node = NodeBuilder::new()
        .config(domain.config())
        .create::<S>()
        .expect("iceoryx2 setup");
    let service = format!("rauvi/bench/{name}");
    let board = node
        .service_builder(&service.as_str().try_into().expect("iceoryx2 setup"))
        .blackboard_creator::<u64>()
        .add::<V>(1, V::default())
        .create()
        .expect("iceoryx2 setup");
    let writer = board.writer_builder().create().expect("iceoryx2 setup");
    let w = writer.entry::<V>(&1).expect("iceoryx2 setup");
    let reader = board.reader_builder().create().expect("iceoryx2 setup");
    let r = reader.entry::<V>(&1).expect("iceoryx2 setup");
    let mut v = V::default();
    move || {
        // The service, node, writer and reader live as long as the step.
        let _ = (&node, &board, &writer, &reader);
        touch(&mut v);
        w.update_with_copy(black_box(v));
        black_box(field(&r.get()))
    }
}

/// The cost of `b` over `a`, measured interleaved: rounds of `a` then `b` (then `b` then
/// `a`, so neither always goes first), each timing the same number of steps; the median of
/// the per-round ratios, with its quartiles. A shared machine's speed drifts between
/// criterion's separate measurement windows by more than the difference measured; within a
/// round both see the same machine.
fn ratio(a: &mut dyn FnMut() -> f64, b: &mut dyn FnMut() -> f64) -> (f64, f64, f64) {
    const STEPS: u32 = 20_000;
    let time = |f: &mut dyn FnMut() -> f64| {
        let t = std::time::Instant::now();
        for _ in 0..STEPS {
            black_box(f());
        }
        t.elapsed().as_secs_f64()
    };
    for _ in 0..5 {
        time(a);
        time(b);
    }
    let mut ratios: Vec<f64> = (0..41)
        .map(|k| {
            if k % 2 == 0 {
                let ta = time(a);
                time(b) / ta
            } else {
                let tb = time(b);
                tb / time(a)
            }
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let n = ratios.len();
    (ratios[n / 4], ratios[n / 2], ratios[3 * n / 4])
}

fn bench(c: &mut Criterion) {
    assert_eq!(std::mem::size_of::<State256>(), 256);
    let domain = Domain::isolated("bench");
    let mut group = c.benchmark_group("update_and_read_256B");

    // Baseline: raw iceoryx2, non-thread-safe ipc service, one entry of 256 bytes.
    let mut raw_ipc = raw::<ipc::Service, State256>(
        &domain,
        "raw_iceoryx2_ipc",
        |v| v.data[0] += 1.0,
        |v| v.data[0],
    );
    // The same raw entry holding what rauvi stores: header + 256 bytes.
    let mut raw_header = raw::<ipc::Service, blackboard::Stamped<State256>>(
        &domain,
        "raw_iceoryx2_ipc_header_plus_256B",
        |v| {
            v.value.data[0] += 1.0;
            v.header.seq += 1;
        },
        |v| v.value.data[0],
    );
    // Baseline with the thread-safe service variant rauvi uses.
    let mut raw_threadsafe = raw::<ipc_threadsafe::Service, State256>(
        &domain,
        "raw_iceoryx2_ipc_threadsafe",
        |v| v.data[0] += 1.0,
        |v| v.data[0],
    );
    // rauvi's blackboard: header (stamp, seq, incarnation) + freshness on read.
    let node = domain.node("bench").expect("iceoryx2 setup");
    let mut producer = ProducerBuilder::new(node.clone(), "bench")
        .entry(STATE)
        .create()
        .expect("iceoryx2 setup");
    let mut w = producer.writer(STATE).expect("iceoryx2 setup");
    let r = BoardReader::open(node, "bench", STATE, u64::MAX).expect("iceoryx2 setup");
    let mut v = State256::default();
    let mut t = 0;
    let mut rauvi = move || {
        t += 1;
        v.data[0] += 1.0;
        w.publish(t, black_box(v));
        let read = r.read(t);
        black_box(read.value().data[0] + f64::from(u8::from(read.freshness() == Freshness::Fresh)))
    };

    for (name, step) in [
        ("raw_iceoryx2_ipc", &mut raw_ipc as &mut dyn FnMut() -> f64),
        ("raw_iceoryx2_ipc_header_plus_256B", &mut raw_header),
        ("raw_iceoryx2_ipc_threadsafe", &mut raw_threadsafe),
        ("rauvi_blackboard", &mut rauvi),
    ] {
        group.bench_function(name, |b| b.iter(&mut *step));
    }
    group.finish();

    // The figure to quote: the ratio measured in this run, interleaved.
    println!(
        "\nrauvi_blackboard over each baseline, this run (median of 41 interleaved rounds [quartiles]):"
    );
    for (name, base) in [
        ("raw_iceoryx2_ipc", &mut raw_ipc as &mut dyn FnMut() -> f64),
        ("raw_iceoryx2_ipc_header_plus_256B", &mut raw_header),
        ("raw_iceoryx2_ipc_threadsafe", &mut raw_threadsafe),
    ] {
        let (q1, m, q3) = ratio(base, &mut rauvi);
        println!("  / {name:<34} {m:.2}x [{q1:.2}-{q3:.2}]");
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
