//! A writer and a reader in separate processes: the reader sees the writer killed
//! (SIGKILL, no cleanup) and follows a restarted writer (around iceoryx2#2008).
//!
//! The writer is this test binary run again by `Domain::child` as role `writer`; the binary
//! is `harness = false` with `blackboard::harness::main`, so the writer is not a test.

use std::process::Child;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use blackboard::{
    BoardReader, Domain, Error, Freshness, Key, ProducerBuilder, WriterState, ZeroCopySend,
};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
struct Counter {
    count: u64,
    pid: u32,
    _pad: u32,
}

const COUNTER: Key<Counter> = Key::new(7, "counter");

fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The writer process: publishes a counter every millisecond until killed (or 60 s).
fn child_writer() {
    let domain = Domain::from_env().expect("iceoryx2 setup");
    let node = domain.node("writer").expect("iceoryx2 setup");
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut producer = loop {
        match ProducerBuilder::new(node.clone(), "probe")
            .entry(COUNTER)
            .create()
        {
            Ok(p) => break p,
            Err(Error::WriterAlive { .. }) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(10));
            }
            Err(e) => panic!("writer: {e}"),
        }
    };
    eprintln!(
        "writer {} took generation {}",
        std::process::id(),
        producer.generation()
    );
    let mut w = producer.writer(COUNTER).expect("iceoryx2 setup");
    let end = Instant::now() + Duration::from_secs(60);
    let mut count = 0;
    while Instant::now() < end {
        count += 1;
        w.publish(
            wall_ns(),
            Counter {
                count,
                pid: std::process::id(),
                _pad: 0,
            },
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn spawn_writer(domain: &Domain) -> Child {
    domain
        .child("writer")
        .and_then(|mut c| c.spawn())
        .expect("spawn the writer")
}

fn wait_for<T>(what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

struct KillOnDrop(Child);
impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn reader_detects_a_killed_writer_and_follows_its_restart() {
    let domain = Domain::isolated("xproc");
    let node = domain.node("reader").expect("iceoryx2 setup");
    let max_age = 300_000_000; // 300 ms: generous, a loaded machine can stall the writer

    let mut first = KillOnDrop(spawn_writer(&domain));
    let mut reader = wait_for("the first writer", || {
        BoardReader::open(node.clone(), "probe", COUNTER, max_age).ok()
    });
    let before = wait_for("values from the first writer", || {
        let r = reader.read(wall_ns());
        (r.header().seq > 20).then_some(r)
    });
    assert_eq!(before.value().pid, first.0.id());
    assert_eq!(before.freshness(), Freshness::Fresh);
    assert_eq!(
        reader.check_writer().expect("iceoryx2 setup"),
        WriterState::Alive
    );

    // SIGKILL: the writer has no chance to clean up.
    first.0.kill().expect("iceoryx2 setup");
    first.0.wait().expect("iceoryx2 setup");
    let frozen = reader.read(wall_ns());
    std::thread::sleep(Duration::from_millis(400));
    let later = reader.read(wall_ns());
    assert_eq!(later.header(), frozen.header(), "nothing writes any more");
    assert_eq!(later.freshness(), Freshness::Stale);
    wait_for("the reader to see the writer gone", || {
        (reader.check_writer().expect("iceoryx2 setup") == WriterState::Gone).then_some(())
    });
    assert_eq!(reader.read(wall_ns()).writer(), WriterState::Gone);

    let second = KillOnDrop(spawn_writer(&domain));
    let state = wait_for("the reader to follow the new writer", || {
        let s = reader.check_writer().expect("iceoryx2 setup");
        (s != WriterState::Gone).then_some(s)
    });
    eprintln!(
        "reader now on generation {} ({state:?})",
        reader.generation()
    );
    let after = wait_for("values from the second writer", || {
        let r = reader.read(wall_ns());
        (r.value().pid == second.0.id() && r.header().seq > 5).then_some(r)
    });
    assert_ne!(after.header().incarnation, before.header().incarnation);
    assert_eq!(after.writer(), WriterState::Alive);
    let r = wait_for("the count to go on", || {
        let r = reader.read(wall_ns());
        (r.header().seq > after.header().seq).then_some(r)
    });
    assert_eq!(r.freshness(), Freshness::Fresh);
}

fn a_reader_started_after_the_writer_died_sees_it_gone() {
    let domain = Domain::isolated("late");
    let node = domain.node("reader").expect("iceoryx2 setup");
    // A reader holds the service so that it outlives the writer.
    let mut writer = KillOnDrop(spawn_writer(&domain));
    let holder = wait_for("the writer", || {
        BoardReader::open(node.clone(), "probe", COUNTER, 1).ok()
    });
    wait_for("a value", || {
        (holder.read(0).header().seq > 0).then_some(())
    });
    writer.0.kill().expect("iceoryx2 setup");
    writer.0.wait().expect("iceoryx2 setup");
    let late = domain.node("late").expect("iceoryx2 setup");
    let reader = BoardReader::open(late, "probe", COUNTER, 1).expect("iceoryx2 setup");
    let r = reader.read(wall_ns());
    assert_eq!(r.writer(), WriterState::Gone);
    assert_eq!(r.freshness(), Freshness::Stale);
    assert!(r.value().count > 0, "the last value is still there");
}

fn main() {
    blackboard::harness::main(
        &[("writer", child_writer)],
        &[
            (
                "reader_detects_a_killed_writer_and_follows_its_restart",
                reader_detects_a_killed_writer_and_follows_its_restart,
            ),
            (
                "a_reader_started_after_the_writer_died_sees_it_gone",
                a_reader_started_after_the_writer_died_sees_it_gone,
            ),
        ],
    )
}
