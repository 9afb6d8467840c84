//! Two "hosts" in one process: two iceoryx2 domains (separate prefixes), joined only by two
//! gateways over loopback. The AAL (hello, actions, events, heartbeats, operator commands
//! with and without the operator's token), the mission's view, the blackboard and the link's
//! loss and return.

use std::time::{Duration, Instant};

use aal::{ActionMsg, ArchitectureLink, EventMsg, ExecutiveLink, Fault, Incoming, OperatorLink};
use blackboard::schema::{NAV, NavRecord, SIM, TRUTH, TruthRecord, VEHICLE};
use blackboard::{BoardReader, Domain, Freshness, ProducerBuilder};
use gateway::{Gateway, GatewayConfig};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

fn listening(port: u16) -> GatewayConfig {
    GatewayConfig {
        listen: vec![format!("tcp/127.0.0.1:{port}")],
        ..GatewayConfig::default()
    }
}

fn connecting(port: u16) -> GatewayConfig {
    GatewayConfig {
        connect: vec![format!("tcp/127.0.0.1:{port}")],
        ..GatewayConfig::default()
    }
}

const TOKEN: &str = "0123456789abcdef-operator";

fn with_token(config: GatewayConfig, token: &str) -> GatewayConfig {
    GatewayConfig {
        operator_token: Some(gateway::AccessToken::new(token).expect("a long enough token")),
        ..config
    }
}

fn start(domain: &Domain, config: &GatewayConfig) -> Gateway {
    match Gateway::start(domain, config) {
        Ok(g) => g,
        Err(e) => panic!("gateway: {e}"),
    }
}

/// Polls `f` until it gives `Some`, at most `within`.
fn eventually<T>(within: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let deadline = Instant::now() + within;
    loop {
        if let Some(x) = f() {
            return Some(x);
        }
        if Instant::now() >= deadline {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn events_of(elink: &mut ExecutiveLink, within: Duration) -> Vec<Incoming> {
    let mut all = Vec::new();
    let deadline = Instant::now() + within;
    while Instant::now() < deadline {
        let mut out = Vec::new();
        let _ = elink.wait(Duration::from_millis(20), &mut out);
        all.extend(out);
    }
    all
}

#[test]
fn an_executive_drives_an_architecture_on_another_host_and_reads_its_blackboard() {
    let a = Domain::isolated("gwa");
    let b = Domain::isolated("gwb");
    let port = free_port();
    let ga = start(&a, &with_token(listening(port), TOKEN));
    let gb = start(&b, &with_token(connecting(port), TOKEN));
    assert!(ga.wait_for_peer(Duration::from_secs(10)), "the peers meet");
    assert!(gb.wait_for_peer(Duration::from_secs(10)));

    // The vehicle on A, its navigation on A's blackboard; the executive on B.
    let mut arch =
        ArchitectureLink::connect(a.node("vehicle").expect("node"), "vehicle", &["Goto"])
            .expect("architecture link");
    let mut producer = ProducerBuilder::new(a.node("nav").expect("node"), VEHICLE)
        .entry(NAV)
        .entry(blackboard::schema::TARGET)
        .create()
        .expect("producer");
    let mut nav = producer.writer(NAV).expect("writer");
    let mut elink = ExecutiveLink::new(
        b.node("mcs").expect("node"),
        &["vehicle"],
        Some(Duration::from_millis(400)),
    )
    .expect("executive link");
    // The hello crosses (asked for by the executive, answered by A's gateway).
    let providers = {
        let mut got = None;
        for _ in 0..100 {
            let _ = arch.heartbeat();
            if let Ok(p) = elink.providers(Duration::from_millis(50)) {
                got = Some(p);
                break;
            }
        }
        got.expect("the vehicle's hello reaches the executive on the other host")
    };
    assert_eq!(providers[0].architecture, "vehicle");
    assert_eq!(providers[0].primitives, ["Goto"]);

    // An action crosses, with its arguments; the vehicle's answer comes back and wakes the
    // executive.
    let mut action = ActionMsg::default();
    action.task = 7;
    action.primitive = aal::Name::new("Goto").expect("name");
    elink.dispatch(0, action).expect("dispatch");
    let got = eventually(Duration::from_secs(5), || {
        let _ = arch.wait(Duration::from_millis(20));
        arch.try_recv().ok().flatten()
    })
    .expect("the action reaches the vehicle");
    assert_eq!(got.task, 7);
    assert_eq!(got.primitive.as_str(), "Goto");
    arch.send(EventMsg::outcome(
        mission::TaskId(7),
        mission::TaskOutcome::Ok,
        "",
        123,
    ))
    .expect("event");
    let incoming = events_of(&mut elink, Duration::from_millis(500));
    assert!(
        incoming
            .iter()
            .any(|i| matches!(i, Incoming::Event { from: 0, event } if event.task == 7)),
        "{incoming:?}"
    );

    // The blackboard: a record written on A is read on B with its header.
    let stamp = nav.publish(
        5_000_000,
        NavRecord {
            position: [1.0, 2.0, 3.0],
            valid: 1,
            ..NavRecord::default()
        },
    );
    let reader = eventually(Duration::from_secs(5), || {
        BoardReader::open(b.node("arm").expect("node"), VEHICLE, NAV, 1_000_000_000).ok()
    })
    .expect("the vehicle's blackboard appears on B");
    let read = eventually(Duration::from_secs(5), || {
        let r = reader.read(5_100_000);
        (r.header().seq == stamp).then_some(r)
    })
    .expect("the record crosses");
    assert_eq!(read.value().position, [1.0, 2.0, 3.0]);
    assert_eq!(read.header().stamp, 5_000_000);
    assert_eq!(read.header().incarnation, producer.incarnation());
    assert_eq!(read.freshness(), Freshness::Fresh);

    // An operator on A reaches the executive on B (both hosts have the operator's token).
    let op = OperatorLink::connect(a.node("hmi").expect("node"), "operator").expect("operator");
    op.send(petri_command()).expect("command");
    let incoming = events_of(&mut elink, Duration::from_millis(500));
    assert!(
        incoming
            .iter()
            .any(|i| matches!(i, Incoming::Operator { who, .. } if who == "operator")),
        "{incoming:?}"
    );

    // Heartbeats keep the vehicle heard across the link: no silence in a second.
    let deadline = Instant::now() + Duration::from_secs(1);
    let mut faults = Vec::new();
    while Instant::now() < deadline {
        let _ = arch.heartbeat();
        let mut out = Vec::new();
        let _ = elink.wait(Duration::from_millis(50), &mut out);
        faults.extend(out.into_iter().filter(|i| matches!(i, Incoming::Fault(_))));
    }
    assert!(faults.is_empty(), "{faults:?}");

    // The link is lost (A's gateway stops): the executive hears silence within its limit;
    // records written meanwhile are lost, the reader sees the last one go stale.
    drop(ga);
    let t = Instant::now();
    let mut silent = false;
    while t.elapsed() < Duration::from_secs(3) && !silent {
        let _ = arch.heartbeat();
        let mut out = Vec::new();
        let _ = elink.wait(Duration::from_millis(50), &mut out);
        silent = out.iter().any(|i| {
            matches!(i, Incoming::Fault(Fault::Silent { architecture, .. }) if architecture == "vehicle")
        });
    }
    assert!(silent, "the vehicle is silent once the link is gone");
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    for k in 0..5u64 {
        nav.publish(6_000_000 + k, NavRecord::default());
    }
    let lost = nav.seq();

    // It comes back: heartbeats are heard again, and the blackboard resumes with the latest
    // record (the snapshot to a peer that reconnects), nothing written twice or out of order.
    let ga = start(&a, &listening(port));
    assert!(
        ga.wait_for_peer(Duration::from_secs(10)),
        "the link returns"
    );
    let heard = eventually(Duration::from_secs(5), || {
        let _ = arch.heartbeat();
        let mut out = Vec::new();
        let _ = elink.wait(Duration::from_millis(50), &mut out);
        (!elink.is_silent(0)).then_some(())
    });
    assert!(heard.is_some(), "the vehicle is heard again");
    let resumed = eventually(Duration::from_secs(5), || {
        (reader.read(0).header().seq == lost).then_some(())
    });
    assert!(
        resumed.is_some(),
        "the latest record after the loss arrives"
    );
    let mut seqs = vec![reader.read(0).header().seq];
    for k in 0..20u64 {
        nav.publish(7_000_000 + k, NavRecord::default());
        std::thread::sleep(Duration::from_millis(3));
        seqs.push(reader.read(0).header().seq);
    }
    let last = nav.seq();
    eventually(Duration::from_secs(5), || {
        (reader.read(0).header().seq == last).then_some(())
    })
    .expect("the stream goes on");
    seqs.push(reader.read(0).header().seq);
    assert!(
        seqs.windows(2).all(|w| w[0] <= w[1]),
        "no record out of order: {seqs:?}"
    );
    let stats = gb.stop().expect("stops");
    assert_eq!(stats.malformed, 0, "{stats:?}");
    drop(ga);
}

fn petri_command() -> mission::Command {
    mission::Command::Pause
}

#[test]
fn the_truth_crosses_with_its_epoch_on_the_readers_clock_and_the_clocks_are_compared() {
    let a = Domain::isolated("gwta");
    let b = Domain::isolated("gwtb");
    let port = free_port();
    let ga = start(&a, &listening(port));
    let gb = start(&b, &connecting(port));
    assert!(gb.wait_for_peer(Duration::from_secs(10)));
    let mut producer = ProducerBuilder::new(a.node("truth").expect("node"), SIM)
        .entry(TRUTH)
        .create()
        .expect("producer");
    let mut truth = producer.writer(TRUTH).expect("writer");
    let reader = eventually(Duration::from_secs(5), || {
        truth.publish(
            1,
            TruthRecord {
                epoch: 42_000_000_000,
                ..TruthRecord::default()
            },
        );
        BoardReader::open(b.node("obs").expect("node"), SIM, TRUTH, u64::MAX).ok()
    })
    .expect("the truth's blackboard appears on B");
    let r = eventually(Duration::from_secs(5), || {
        truth.publish(
            2,
            TruthRecord {
                epoch: 42_000_000_000,
                ..TruthRecord::default()
            },
        );
        let r = reader.read(0);
        (r.header().seq > 0).then_some(r)
    })
    .expect("a truth record crosses");
    // One machine: the two clocks are one, the offset measured is within the round trip.
    let stats = gb.stats();
    let clock = stats.clocks.first().expect("a clock measured");
    assert!(
        clock.offset.unsigned_abs() <= clock.rtt,
        "offset {} ns, round trip {} ns",
        clock.offset,
        clock.rtt
    );
    let epoch = r.value().epoch as i64;
    assert!(
        (epoch - (42_000_000_000 - clock.offset)).abs() <= clock.rtt as i64 + 1,
        "{epoch}"
    );
    assert_eq!(stats.peers, [ga.zid().to_owned()]);
}

#[test]
fn what_a_peer_sends_for_a_producer_that_lives_here_is_refused_and_garbage_is_counted() {
    let a = Domain::isolated("gwca");
    let b = Domain::isolated("gwcb");
    let port = free_port();
    let ga = start(&a, &listening(port));
    let gb = start(&b, &connecting(port));
    assert!(gb.wait_for_peer(Duration::from_secs(10)));
    // A navigation producer on both hosts: each keeps its own, neither is overwritten.
    let mut pa = ProducerBuilder::new(a.node("nav").expect("node"), VEHICLE)
        .entry(NAV)
        .entry(blackboard::schema::TARGET)
        .create()
        .expect("producer");
    let mut pb = ProducerBuilder::new(b.node("nav").expect("node"), VEHICLE)
        .entry(NAV)
        .entry(blackboard::schema::TARGET)
        .create()
        .expect("producer");
    let (mut wa, mut wb) = (pa.writer(NAV).expect("w"), pb.writer(NAV).expect("w"));
    let rb = BoardReader::open(b.node("r").expect("node"), VEHICLE, NAV, u64::MAX).expect("r");
    for k in 0..50u64 {
        wa.publish(
            k,
            NavRecord {
                altitude: 1.0,
                ..NavRecord::default()
            },
        );
        if k == 0 {
            wb.publish(
                k,
                NavRecord {
                    altitude: 2.0,
                    ..NavRecord::default()
                },
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(rb.read(0).value().altitude, 2.0, "B's own record stays");
    assert!(
        eventually(Duration::from_secs(2), || (gb.stats().refused > 0)
            .then_some(()))
        .is_some()
    );

    // Garbage on a carried key, from a plain Zenoh peer: counted, named, nothing published.
    let z = {
        let mut c = zenoh::Config::default();
        let _ = c.insert_json5("mode", "\"peer\"");
        let _ = c.insert_json5("listen/endpoints", "[]");
        let _ = c.insert_json5("scouting/multicast/enabled", "false");
        let _ = c.insert_json5("connect/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]"));
        use zenoh::Wait;
        zenoh::open(c).wait().expect("a plain peer")
    };
    use zenoh::Wait;
    let before = gb.stats().malformed + ga.stats().malformed;
    for _ in 0..20 {
        let _ = z.put("rauvi/aal/vehicle/actions", vec![0xffu8; 7]).wait();
        let _ = z.put("rauvi/bb/vehicle/nav", vec![1u8, 2, 3]).wait();
        std::thread::sleep(Duration::from_millis(20));
    }
    let counted = eventually(Duration::from_secs(3), || {
        let n = gb.stats().malformed + ga.stats().malformed;
        (n > before).then_some(n)
    });
    assert!(counted.is_some(), "{:?}", ga.stats());
    let stats = ga.stats();
    assert!(
        stats.errors.iter().any(|e| e.contains("malformed")),
        "{:?}",
        stats.errors
    );
    let _ = z.close().wait();
}

/// The commands an executive on `b` hears within `within` after an operator on `a` sent one.
fn operators_heard(a: &Domain, elink: &mut ExecutiveLink, within: Duration) -> usize {
    let op = OperatorLink::connect(a.node("op").expect("node"), "surface").expect("operator");
    let mut heard = 0;
    let deadline = Instant::now() + within;
    let mut sent = false;
    while Instant::now() < deadline {
        if !sent {
            sent = op.send(petri_command()).is_ok();
        }
        let mut out = Vec::new();
        let _ = elink.wait(Duration::from_millis(20), &mut out);
        heard += out
            .iter()
            .filter(|i| matches!(i, Incoming::Operator { who, .. } if who == "surface"))
            .count();
    }
    heard
}

#[test]
fn operators_command_another_host_only_with_its_token_and_the_mission_view_crosses() {
    let ship = Domain::isolated("gwvs");
    let vehicle = Domain::isolated("gwvv");
    let port = free_port();
    // The vehicle's host: the executive, its view, the operator's token.
    let gv = start(&vehicle, &with_token(listening(port), TOKEN));
    let mut elink =
        ExecutiveLink::new(vehicle.node("mcs").expect("node"), &[], None).expect("link");
    let view = aal::ViewSender::open(vehicle.node("view").expect("node")).expect("view");

    // A surface station without the token: the view crosses, commands do not.
    let gs = start(&ship, &connecting(port));
    assert!(gs.wait_for_peer(Duration::from_secs(10)));
    assert!(gv.wait_for_peer(Duration::from_secs(10)));
    let mut watcher = aal::ViewReceiver::open(ship.node("hmi").expect("node")).expect("watcher");
    let got = eventually(Duration::from_secs(3), || {
        let _ = view.send(br#"{"hello": "surface"}"#);
        let m = watcher.receive().expect("receive");
        m.into_iter().next()
    })
    .expect("the view crosses");
    assert_eq!(got, br#"{"hello": "surface"}"#);
    watcher.ask().expect("ask");
    assert!(
        eventually(Duration::from_secs(3), || view
            .asked()
            .expect("asks")
            .then_some(()))
        .is_some(),
        "the surface's ask for the story reaches the executive"
    );
    let refused = gv.stats().refused;
    assert_eq!(
        operators_heard(&ship, &mut elink, Duration::from_millis(800)),
        0
    );
    assert!(gv.stats().refused > refused, "{:?}", gv.stats());
    assert!(
        gv.stats()
            .errors
            .iter()
            .any(|e| e.contains("do not carry this host's operator token")),
        "{:?}",
        gv.stats().errors
    );
    gs.stop().expect("stop");

    // A wrong token: refused too.
    let gs = start(
        &ship,
        &with_token(connecting(port), "fedcba9876543210-wrong"),
    );
    assert!(gs.wait_for_peer(Duration::from_secs(10)));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        operators_heard(&ship, &mut elink, Duration::from_millis(800)),
        0
    );
    gs.stop().expect("stop");

    // The right one: the command reaches the executive, once.
    let gs = start(&ship, &with_token(connecting(port), TOKEN));
    assert!(gs.wait_for_peer(Duration::from_secs(10)));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        operators_heard(&ship, &mut elink, Duration::from_millis(800)),
        1
    );
    gs.stop().expect("stop");
    gv.stop().expect("stop");
}
