//! Update + read of a 256-byte state through `blackboard`, side by side with a raw iceoryx2
//! blackboard entry of the same 256 bytes in the same run (the baseline). Each iteration
//! writes the whole state and reads it back the way a controller does: the copy out of shared
//! memory, then one field (and, for rauvi, the freshness verdict).
//!
//! `cargo bench -p rauvi-blackboard --bench blackboard`

use std::hint::black_box;

use blackboard::{BoardReader, Domain, Key, ProducerBuilder, ZeroCopySend};
use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, criterion_group, criterion_main};
use iceoryx2::prelude::*;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
struct State256 {
    data: [f64; 32],
}

const STATE: Key<State256> = Key::new(1, "state");

/// A raw iceoryx2 blackboard entry of `V` on service variant `S`: each iteration changes the
/// value (`touch`), writes it, reads it back and uses one field (`field`).
fn raw<S, V>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    domain: &Domain,
    name: &str,
    touch: impl Fn(&mut V),
    field: impl Fn(&V) -> f64,
) where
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
    group.bench_function(name, |b| {
        b.iter(|| {
            touch(&mut v);
            w.update_with_copy(black_box(v));
            black_box(field(&r.get()))
        })
    });
}

fn bench(c: &mut Criterion) {
    assert_eq!(std::mem::size_of::<State256>(), 256);
    let domain = Domain::isolated("bench");
    let mut group = c.benchmark_group("update_and_read_256B");

    // Baseline: raw iceoryx2, non-thread-safe ipc service, one entry of 256 bytes.
    raw::<ipc::Service, State256>(
        &mut group,
        &domain,
        "raw_iceoryx2_ipc",
        |v| v.data[0] += 1.0,
        |v| v.data[0],
    );
    // The same raw entry holding what rauvi stores: header + 256 bytes.
    raw::<ipc::Service, blackboard::Stamped<State256>>(
        &mut group,
        &domain,
        "raw_iceoryx2_ipc_header_plus_256B",
        |v| {
            v.value.data[0] += 1.0;
            v.header.seq += 1;
        },
        |v| v.value.data[0],
    );
    // Baseline with the thread-safe service variant rauvi uses.
    raw::<ipc_threadsafe::Service, State256>(
        &mut group,
        &domain,
        "raw_iceoryx2_ipc_threadsafe",
        |v| v.data[0] += 1.0,
        |v| v.data[0],
    );
    // rauvi's blackboard: header (stamp, seq, incarnation) + freshness on read.
    {
        let node = domain.node("bench").expect("iceoryx2 setup");
        let mut producer = ProducerBuilder::new(node.clone(), "bench")
            .entry(STATE)
            .create()
            .expect("iceoryx2 setup");
        let mut w = producer.writer(STATE).expect("iceoryx2 setup");
        let r = BoardReader::open(node, "bench", STATE, u64::MAX).expect("iceoryx2 setup");
        let mut v = State256::default();
        let mut t = 0;
        group.bench_function("rauvi_blackboard", |b| {
            b.iter(|| {
                t += 1;
                v.data[0] += 1.0;
                w.publish(t, black_box(v));
                {
                    let read = r.read(t);
                    black_box((read.value().data[0], read.freshness()))
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
