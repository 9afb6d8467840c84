//! Across "hosts" (two iceoryx2 domains joined only by two gateways over loopback TCP), in
//! one process, measured in the same run:
//!
//! - **event → action round trip over the bridge**: an executive's `ExecutiveLink` on domain
//!   B dispatches an action to an architecture's `ArchitectureLink` on domain A, which answers
//!   with an event at once; timed on `CLOCK_MONOTONIC` from the dispatch to the event's
//!   arrival (two iceoryx2 hops and one Zenoh hop each way, the gateways' wake-ups);
//! - **baseline: a raw Zenoh ping-pong** between two other sessions of the same process on
//!   loopback (a 64-byte payload each way, the same publisher settings as the AAL's:
//!   reliable, blocking, real-time priority, express), no rauvi code;
//! - **blackboard records per second across hosts**: a writer on A publishing as fast as it
//!   can, the distinct records the mirror on B holds (latest-value semantics: at most one per
//!   entry per gateway poll reaches the other host);
//! - **bandwidth**: the gateway's bytes per second while the writer runs.
//!
//! The two round trips run in interleaved blocks (raw, bridge, raw, bridge, …), so a shared
//! machine's drift falls on both alike; the ratios are printed for p50 and p99.
//!
//! `cargo bench -p rauvi-gateway --bench hosts` (`-- --samples N --blocks B`)

use std::sync::mpsc;
use std::time::{Duration, Instant};

use aal::{ActionMsg, ArchitectureLink, EventMsg, ExecutiveLink, Incoming};
use blackboard::schema::{NAV, NavRecord, TARGET, VEHICLE};
use blackboard::{BoardReader, Domain, ProducerBuilder};
use gateway::{Gateway, GatewayConfig};
use runtime::{Clock, Monotonic};
use zenoh::Wait;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn quantile(sorted: &[u64], q: f64) -> f64 {
    sorted[((sorted.len() as f64 * q) as usize).min(sorted.len() - 1)] as f64 / 1e3
}

fn zenoh_session(listen: Option<u16>, connect: Option<u16>) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    let list = |p: Option<u16>| match p {
        Some(p) => format!("[\"tcp/127.0.0.1:{p}\"]"),
        None => "[]".into(),
    };
    c.insert_json5("mode", "\"peer\"").expect("mode");
    c.insert_json5("listen/endpoints", &list(listen))
        .expect("listen");
    c.insert_json5("connect/endpoints", &list(connect))
        .expect("connect");
    c.insert_json5("scouting/multicast/enabled", "false")
        .expect("scouting");
    c.insert_json5("scouting/gossip/enabled", "false")
        .expect("gossip");
    zenoh::open(c).wait().expect("a zenoh session")
}

fn publisher(s: &zenoh::Session, key: &str) -> zenoh::pubsub::Publisher<'static> {
    use zenoh::qos::{CongestionControl, Priority};
    s.declare_publisher(key.to_owned())
        .congestion_control(CongestionControl::Block)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .expect("publisher")
}

/// The raw Zenoh ping-pong: one round trip per call.
struct Raw {
    ping: zenoh::pubsub::Publisher<'static>,
    pongs: mpsc::Receiver<()>,
    _sessions: [zenoh::Session; 2],
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Raw {
    fn new() -> Self {
        let port = free_port();
        let a = zenoh_session(Some(port), None);
        let b = zenoh_session(None, Some(port));
        let pong = publisher(&a, "bench/pong");
        let echo = a
            .declare_subscriber("bench/ping")
            .callback(move |s| {
                let _ = pong.put(s.payload().to_bytes().into_owned()).wait();
            })
            .wait()
            .expect("echo");
        let (tx, rx) = mpsc::channel();
        let back = b
            .declare_subscriber("bench/pong")
            .callback(move |_| {
                let _ = tx.send(());
            })
            .wait()
            .expect("pong");
        let ping = publisher(&b, "bench/ping");
        let raw = Self {
            ping,
            pongs: rx,
            _sessions: [a, b],
            _subs: vec![echo, back],
        };
        // Until the two sessions see each other's subscribers.
        while raw.once(Duration::from_millis(100)).is_none() {}
        raw
    }

    fn once(&self, timeout: Duration) -> Option<u64> {
        let t0 = Monotonic.now();
        self.ping.put(vec![0u8; 64]).wait().expect("ping");
        self.pongs.recv_timeout(timeout).ok()?;
        Some(Monotonic.now() - t0)
    }
}

/// The bridge: an executive on B, an echoing architecture on A.
struct Bridge {
    elink: ExecutiveLink,
    _stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    inbox: Vec<Incoming>,
}

impl Bridge {
    fn once(&mut self, timeout: Duration) -> Option<u64> {
        let t0 = Monotonic.now();
        self.elink
            .dispatch(0, ActionMsg::default())
            .expect("dispatch");
        let deadline = Instant::now() + timeout;
        loop {
            self.inbox.clear();
            self.elink
                .wait(Duration::from_millis(50), &mut self.inbox)
                .expect("wait");
            if self
                .inbox
                .iter()
                .any(|i| matches!(i, Incoming::Event { .. }))
            {
                return Some(Monotonic.now() - t0);
            }
            if Instant::now() >= deadline {
                return None;
            }
        }
    }
}

fn main() {
    let samples = arg("--samples", 1000);
    let blocks = arg("--blocks", 6);
    let a = Domain::isolated("bencha");
    let b = Domain::isolated("benchb");
    let port = free_port();
    let ga = Gateway::start(
        &a,
        &GatewayConfig {
            listen: vec![format!("tcp/127.0.0.1:{port}")],
            ..GatewayConfig::default()
        },
    )
    .expect("gateway A");
    let gb = Gateway::start(
        &b,
        &GatewayConfig {
            connect: vec![format!("tcp/127.0.0.1:{port}")],
            ..GatewayConfig::default()
        },
    )
    .expect("gateway B");
    assert!(
        gb.wait_for_peer(Duration::from_secs(10)),
        "the gateways meet"
    );

    // The architecture on A: every action answered at once with an event.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let node = a.node("vehicle").expect("node");
    let flag = stop.clone();
    let (ready_tx, ready_rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut link = ArchitectureLink::connect(node, "vehicle", &["Echo"]).expect("link");
        let _ = ready_tx.send(());
        while !flag.load(std::sync::atomic::Ordering::Relaxed) {
            let _ = link.wait(Duration::from_millis(20));
            while let Ok(Some(a)) = link.try_recv() {
                let _ = link.send(EventMsg::outcome(
                    mission::TaskId(a.task),
                    mission::TaskOutcome::Ok,
                    "",
                    0,
                ));
            }
            let _ = link.heartbeat();
        }
    });
    ready_rx.recv().expect("the architecture is up");
    let mut elink =
        ExecutiveLink::new(b.node("mcs").expect("node"), &["vehicle"], None).expect("elink");
    elink
        .providers(Duration::from_secs(10))
        .expect("the hello crosses");
    let mut bridge = Bridge {
        elink,
        _stop: stop.clone(),
        inbox: Vec::new(),
    };
    let raw = Raw::new();
    // Warm-up.
    for _ in 0..200 {
        let _ = bridge.once(Duration::from_secs(1));
        let _ = raw.once(Duration::from_secs(1));
    }
    let (mut r, mut g) = (Vec::new(), Vec::new());
    let mut lost = 0;
    for _ in 0..blocks {
        for _ in 0..samples {
            match raw.once(Duration::from_secs(1)) {
                Some(t) => r.push(t),
                None => lost += 1,
            }
        }
        for _ in 0..samples {
            match bridge.once(Duration::from_secs(1)) {
                Some(t) => g.push(t),
                None => lost += 1,
            }
        }
    }
    r.sort_unstable();
    g.sort_unstable();
    let (r50, r99, g50, g99) = (
        quantile(&r, 0.5),
        quantile(&r, 0.99),
        quantile(&g, 0.5),
        quantile(&g, 0.99),
    );
    println!(
        "round trip, {} × {} each, interleaved blocks ({lost} lost):",
        blocks, samples
    );
    println!("  raw zenoh ping-pong          p50 {r50:8.1} µs  p99 {r99:8.1} µs");
    println!("  event → action over bridge   p50 {g50:8.1} µs  p99 {g99:8.1} µs");
    println!(
        "  ratio bridge / raw           p50 {:8.2}×    p99 {:8.2}×",
        g50 / r50,
        g99 / r99
    );
    stop.store(true, std::sync::atomic::Ordering::Relaxed);

    // Blackboard records across hosts, and the bytes the gateways move meanwhile.
    let mut producer = ProducerBuilder::new(a.node("nav").expect("node"), VEHICLE)
        .entry(NAV)
        .entry(TARGET)
        .create()
        .expect("producer");
    let mut nav = producer.writer(NAV).expect("writer");
    nav.publish(1, NavRecord::default());
    let reader = loop {
        if let Ok(r) = BoardReader::open(b.node("arm").expect("node"), VEHICLE, NAV, u64::MAX) {
            break r;
        }
        nav.publish(1, NavRecord::default());
        std::thread::sleep(Duration::from_millis(5));
    };
    let (sent0, received0) = (ga.stats(), gb.stats());
    let t0 = Instant::now();
    let (mut written, mut seen, mut last) = (0u64, 0u64, 0u64);
    while t0.elapsed() < Duration::from_secs(2) {
        nav.publish(written, NavRecord::default());
        written += 1;
        let s = reader.read(0).header().seq;
        if s != last {
            seen += 1;
            last = s;
        }
        std::thread::sleep(Duration::from_micros(100));
    }
    let secs = t0.elapsed().as_secs_f64();
    let (sent1, received1) = (ga.stats(), gb.stats());
    println!(
        "blackboard across hosts: {:.0} records/s written on A, {:.0} distinct records/s read on B \
         ({} ms gateway poll: the latest of each entry per poll), mirror writes {:.0}/s",
        written as f64 / secs,
        seen as f64 / secs,
        GatewayConfig::default().poll.as_millis(),
        (received1.received - received0.received) as f64 / secs,
    );
    println!(
        "bandwidth meanwhile: A sent {:.1} kB/s, B received {:.1} kB/s (one NavRecord ≈ {} B on the wire)",
        (sent1.bytes_sent - sent0.bytes_sent) as f64 / secs / 1e3,
        (received1.bytes_received - received0.bytes_received) as f64 / secs / 1e3,
        sent1.bytes_sent.saturating_sub(sent0.bytes_sent) / (sent1.sent - sent0.sent).max(1),
    );
}
