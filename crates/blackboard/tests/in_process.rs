//! One process, real iceoryx2 shared memory.

use blackboard::{
    BoardReader, Domain, Error, Freshness, Key, ProducerBuilder, WriterState, ZeroCopySend,
};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
struct Nav {
    position: [f64; 3],
    velocity: [f64; 3],
    mode: u32,
    _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
struct Battery {
    charge: f64,
}

const NAV: Key<Nav> = Key::new(1, "nav");
const BATTERY: Key<Battery> = Key::new(2, "battery");
const MS: u64 = 1_000_000;

fn nav(x: f64) -> Nav {
    Nav {
        position: [x, 2.0, 3.0],
        velocity: [0.1, 0.0, 0.0],
        mode: 1,
        _pad: 0,
    }
}

#[test]
fn values_flow_with_stamps_sequence_numbers_and_freshness() {
    let domain = Domain::isolated("flow");
    let node = domain.node("vehicle").expect("iceoryx2 setup");
    let mut producer = ProducerBuilder::new(node.clone(), "vehicle")
        .entry(NAV)
        .entry(BATTERY)
        .create()
        .expect("iceoryx2 setup");
    let mut nav_w = producer.writer(NAV).expect("iceoryx2 setup");
    let mut bat_w = producer.writer(BATTERY).expect("iceoryx2 setup");
    let reader_node = domain.node("mcs").expect("iceoryx2 setup");
    let nav_r =
        BoardReader::open(reader_node.clone(), "vehicle", NAV, 100 * MS).expect("iceoryx2 setup");
    let bat_r =
        BoardReader::open(reader_node, "vehicle", BATTERY, 100 * MS).expect("iceoryx2 setup");

    let first = nav_r.read(0);
    assert_eq!(first.freshness(), Freshness::NeverWritten);
    assert_eq!(first.header().seq, 0);
    assert_eq!(first.writer(), WriterState::Alive);

    assert_eq!(nav_w.publish(10 * MS, nav(1.0)), 1);
    assert!(nav_r.changed_since(&first));
    let r = nav_r.read(50 * MS);
    assert_eq!(*r.value(), nav(1.0));
    assert_eq!(r.header().seq, 1);
    assert_eq!(r.header().stamp, 10 * MS);
    assert_eq!(r.header().incarnation, producer.incarnation());
    assert_eq!(r.age(), 40 * MS);
    assert_eq!(r.freshness(), Freshness::Fresh);
    assert!(!nav_r.changed_since(&r));
    assert_eq!(nav_r.read(111 * MS).freshness(), Freshness::Stale);
    // A stamp in the reader's future is age 0, not an underflow.
    assert_eq!(nav_r.read(0).age(), 0);

    for i in 2..=100 {
        nav_w.publish(i * MS, nav(i as f64));
    }
    let r = nav_r.read(100 * MS);
    assert_eq!(r.header().seq, 100);
    assert_eq!(r.value().position[0], 100.0);
    // Entries are independent.
    assert_eq!(bat_r.read(0).freshness(), Freshness::NeverWritten);
    bat_w.publish(5, Battery { charge: 0.9 });
    assert_eq!(bat_r.read(5).value().charge, 0.9);
}

#[test]
fn a_second_writer_is_refused_while_the_first_lives() {
    let domain = Domain::isolated("second");
    let node = domain.node("a").expect("iceoryx2 setup");
    let _first = ProducerBuilder::new(node, "arm")
        .entry(NAV)
        .create()
        .expect("iceoryx2 setup");
    let other = domain.node("b").expect("iceoryx2 setup");
    let err = ProducerBuilder::new(other, "arm")
        .entry(NAV)
        .create()
        .expect_err("must be refused");
    assert!(
        matches!(err, Error::WriterAlive { generation: 0, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("already has a live writer"));
}

#[test]
fn a_dropped_writer_is_gone_and_a_new_one_is_followed() {
    let domain = Domain::isolated("drop");
    let reader_node = domain.node("mcs").expect("iceoryx2 setup");
    let writer_node = domain.node("vehicle").expect("iceoryx2 setup");
    let mut producer = ProducerBuilder::new(writer_node.clone(), "vehicle")
        .entry(NAV)
        .create()
        .expect("iceoryx2 setup");
    let mut w = producer.writer(NAV).expect("iceoryx2 setup");
    let mut r = BoardReader::open(reader_node, "vehicle", NAV, 100 * MS).expect("iceoryx2 setup");
    w.publish(1, nav(1.0));
    let first_incarnation = producer.incarnation();
    drop(w);
    drop(producer);
    assert_eq!(r.check_writer().expect("iceoryx2 setup"), WriterState::Gone);
    // The last value stays readable, and says who wrote it.
    let last = r.read(2);
    assert_eq!(*last.value(), nav(1.0));
    assert_eq!(last.writer(), WriterState::Gone);

    let mut producer = ProducerBuilder::new(writer_node, "vehicle")
        .entry(NAV)
        .create()
        .expect("iceoryx2 setup");
    assert_ne!(producer.incarnation(), first_incarnation);
    let mut w = producer.writer(NAV).expect("iceoryx2 setup");
    w.publish(3, nav(3.0));
    let state = r.check_writer().expect("iceoryx2 setup");
    assert!(
        matches!(state, WriterState::Alive | WriterState::Restarted { .. }),
        "{state:?}"
    );
    let now = r.read(3);
    assert_eq!(*now.value(), nav(3.0));
    assert_eq!(now.header().seq, 1, "a new writer counts from 1");
    assert_eq!(now.header().incarnation, producer.incarnation());
}

#[test]
fn readers_that_disagree_on_the_layout_get_a_clear_error() {
    let domain = Domain::isolated("layout");
    let node = domain.node("vehicle").expect("iceoryx2 setup");
    let _producer = ProducerBuilder::new(node.clone(), "vehicle")
        .entry(NAV)
        .create()
        .expect("iceoryx2 setup");
    let wrong_type: Key<Battery> = Key::new(1, "nav-as-battery");
    let err =
        BoardReader::open(node.clone(), "vehicle", wrong_type, MS).expect_err("must be refused");
    assert!(matches!(err, Error::NoEntry { id: 1, .. }), "{err}");
    let err = BoardReader::open(node.clone(), "vehicle", BATTERY, MS).expect_err("must be refused");
    assert!(err.to_string().contains("no entry `battery`"), "{err}");
    let err = BoardReader::open(node, "nobody", NAV, MS).expect_err("must be refused");
    assert!(matches!(err, Error::NoProducer(_)), "{err}");
}

#[test]
fn bad_names_and_layouts_are_refused() {
    assert!(matches!(
        Domain::with_prefix("has space"),
        Err(Error::Prefix(_))
    ));
    assert!(matches!(Domain::with_prefix(""), Err(Error::Prefix(_))));
    let domain = Domain::isolated("names");
    let node = domain.node("n").expect("iceoryx2 setup");
    let err = ProducerBuilder::new(node.clone(), "a/b")
        .entry(NAV)
        .create()
        .expect_err("must be refused");
    assert!(matches!(err, Error::ProducerName(_)), "{err}");
    let twice: Key<Battery> = Key::new(1, "twice");
    let err = ProducerBuilder::new(node.clone(), "dup")
        .entry(NAV)
        .entry(twice)
        .create()
        .expect_err("must be refused");
    assert!(matches!(err, Error::DuplicateKey { id: 1, .. }), "{err}");
    let mut producer = ProducerBuilder::new(node, "ok")
        .entry(NAV)
        .create()
        .expect("iceoryx2 setup");
    let _w = producer.writer(NAV).expect("iceoryx2 setup");
    assert!(producer.writer(NAV).is_err(), "one writer per entry");
    assert!(producer.writer(BATTERY).is_err(), "no such entry");
}

#[test]
fn isolated_domains_do_not_see_each_other_and_clean_up() {
    let a = Domain::isolated("iso");
    let b = Domain::isolated("iso");
    let na = a.node("x").expect("iceoryx2 setup");
    let _p = ProducerBuilder::new(na, "vehicle")
        .entry(NAV)
        .create()
        .expect("iceoryx2 setup");
    let nb = b.node("y").expect("iceoryx2 setup");
    assert!(matches!(
        BoardReader::open(nb, "vehicle", NAV, MS),
        Err(Error::NoProducer(_))
    ));
    let prefix = a.prefix().to_owned();
    drop(_p);
    drop(a);
    let left: Vec<_> = std::fs::read_dir("/dev/shm")
        .expect("iceoryx2 setup")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .collect();
    assert!(left.is_empty(), "left in /dev/shm: {left:?}");
}

#[test]
fn iceoryx2_errors_are_kept_as_the_source() {
    let domain = Domain::isolated("source");
    // A node name iceoryx2 refuses: our error says what was done, its source is iceoryx2's.
    let err = domain.node(&"n".repeat(4096)).expect_err("must be refused");
    assert!(
        matches!(
            err,
            Error::Iox {
                what: "node name",
                ..
            }
        ),
        "{err}"
    );
    let source = std::error::Error::source(&err).expect("iceoryx2's error is the source");
    assert!(
        err.to_string().ends_with(&source.to_string()),
        "{err} / {source}"
    );
}
