//! Event-to-action latency across processes over iceoryx2: an architecture process sends
//! `ok` for its running primitive; the executive process receives it, the player fires (the
//! task ends, the next one begins) and the next `enable` goes back; the architecture times
//! from sending the event to receiving that action on CLOCK_MONOTONIC (one clock, both ends
//! in the same process). Both sides block in the kernel between messages (no polling).
//!
//! The baseline, in the same run: a bare iceoryx2 ping-pong between the same two processes
//! (publish-subscribe of a `u64` plus an Event-service wake-up each way, blocking waits), with
//! no rauvi code and no player.
//!
//! `cargo bench -p rauvi-aal --bench latency` (`-- --samples N`)

use std::process::{Command, Stdio};
use std::time::Duration;

use aal::{ActionMsg, ArchitectureLink, EventMsg, ExecutiveLink, Incoming, Verb};
use blackboard::{Domain, PREFIX_ENV};
use petri::net::TaskId;
use petri::player::Player;
use petri::{NetBuilder, PrimitiveKind, Source};
use runtime::{Clock, Monotonic};

const ROLE: &str = "RAUVI_AAL_BENCH_ROLE";

type Raw = iceoryx2::service::ipc::Service;

fn percentiles(what: &str, mut lat: Vec<u64>) {
    lat.sort_unstable();
    let p = |q: f64| lat[((lat.len() as f64 * q) as usize).min(lat.len() - 1)] as f64 / 1e3;
    println!(
        "{what}, {} samples: p50 {:.1} µs  p99 {:.1} µs  max {:.1} µs",
        lat.len(),
        p(0.5),
        p(0.99),
        *lat.last().expect("samples") as f64 / 1e3
    );
}

/// One direction of the bare ping-pong: a publisher and a notifier, or a subscriber and a
/// listener.
fn raw_ports(
    node: &iceoryx2::prelude::Node<Raw>,
    name: &str,
) -> (
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Raw, u64, ()>,
    iceoryx2::service::port_factory::event::PortFactory<Raw>,
) {
    let data = node
        .service_builder(&format!("bench/{name}").as_str().try_into().expect("name"))
        .publish_subscribe::<u64>()
        .open_or_create()
        .expect("service");
    let ready = node
        .service_builder(
            &format!("bench/{name}_ready")
                .as_str()
                .try_into()
                .expect("name"),
        )
        .event()
        .open_or_create()
        .expect("service");
    (data, ready)
}

fn raw_node(domain: &Domain) -> iceoryx2::prelude::Node<Raw> {
    use iceoryx2::prelude::*;
    NodeBuilder::new()
        .config(domain.config())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Raw>()
        .expect("node")
}

/// The child's side of the bare ping-pong: sends pings, times the pongs.
fn raw_pinger(samples: usize) {
    use iceoryx2::prelude::PortFactory as _;
    let domain = Domain::from_env().expect("domain");
    let node = raw_node(&domain);
    let (ping, ping_ready) = raw_ports(&node, "ping");
    let (pong, pong_ready) = raw_ports(&node, "pong");
    let publisher = ping.publisher_builder().create().expect("port");
    let notifier = ping_ready.notifier_builder().create().expect("port");
    let subscriber = pong.subscriber_builder().create().expect("port");
    let listener = pong_ready.listener_builder().create().expect("port");
    let clock = Monotonic;
    // Wait until the other side is connected.
    while ping.dynamic_config().number_of_subscribers() == 0 {
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut lat = Vec::with_capacity(samples);
    while lat.len() < samples {
        let t0 = clock.now();
        publisher.send_copy(t0).expect("send");
        notifier.notify().expect("notify");
        loop {
            listener
                .timed_wait(|_| {}, Duration::from_millis(100))
                .expect("wait");
            if subscriber.receive().expect("receive").is_some() {
                break;
            }
        }
        lat.push(clock.now() - t0);
    }
    percentiles(
        "baseline: bare iceoryx2 ping-pong across processes (round trip, two wake-ups)",
        lat,
    );
}

/// The parent's side: answers every ping.
fn raw_ponger(domain: &Domain, samples: usize) {
    let node = raw_node(domain);
    let (ping, ping_ready) = raw_ports(&node, "ping");
    let (pong, pong_ready) = raw_ports(&node, "pong");
    let subscriber = ping.subscriber_builder().create().expect("port");
    let listener = ping_ready.listener_builder().create().expect("port");
    let publisher = pong.publisher_builder().create().expect("port");
    let notifier = pong_ready.notifier_builder().create().expect("port");
    let mut child = Command::new(std::env::current_exe().expect("exe"))
        .args(["--samples", &samples.to_string()])
        .env(ROLE, "raw")
        .env(PREFIX_ENV, domain.prefix())
        .stdout(Stdio::inherit())
        .spawn()
        .expect("spawn the pinger");
    while child.try_wait().expect("child").is_none() {
        listener
            .timed_wait(|_| {}, Duration::from_millis(100))
            .expect("wait");
        while let Some(s) = subscriber.receive().expect("receive") {
            publisher.send_copy(*s).expect("send");
            notifier.notify().expect("notify");
        }
    }
}

fn architecture(samples: usize) {
    let domain = Domain::from_env().expect("domain");
    let node = domain.node("bench-arch").expect("node");
    let mut link = ArchitectureLink::connect(node, "bench", &["Goto"]).expect("link");
    let clock = Monotonic;
    let mut lat = Vec::with_capacity(samples);
    let mut sent_at: Option<u64> = None;
    while lat.len() < samples {
        if !link.wait(Duration::from_millis(100)).expect("wait") {
            link.heartbeat().expect("heartbeat");
        }
        while let Some(a) = link.try_recv().expect("recv") {
            if a.kind() != Ok(Verb::Enable) {
                continue;
            }
            let now = clock.now();
            if let Some(t0) = sent_at.take() {
                lat.push(now - t0);
            }
            let t = clock.now();
            link.send(EventMsg::new(TaskId(a.task), "ok", "", t).expect("event"))
                .expect("send");
            sent_at = Some(t);
        }
    }
    percentiles(
        "rauvi: event-to-action across processes (AAL + player, round trip, two wake-ups)",
        lat,
    );
}

fn executive(samples: usize) {
    let domain = Domain::isolated("aalbench");
    let mut child = Command::new(std::env::current_exe().expect("exe"))
        .args(["--samples", &samples.to_string()])
        .env(ROLE, "architecture")
        .env(PREFIX_ENV, domain.prefix())
        .stdout(Stdio::inherit())
        .spawn()
        .expect("spawn the architecture");
    let node = domain.node("bench-mcs").expect("node");
    let mut link = ExecutiveLink::new(node, &["bench"], None).expect("link");
    link.providers(Duration::from_secs(30)).expect("hello");

    let act = PrimitiveKind::Action.certified().expect("builtin");
    let mut b = NetBuilder::with_capacity(samples + 2);
    let tasks = (0..samples + 2)
        .map(|_| b.task(act, "Goto", vec![], Source::label("Goto")))
        .collect();
    let root = b.sequence(Source::label("seq"), tasks).expect("builds");
    let net = b.finish(root).expect("builds");
    let mut player = Player::new(&net).expect("player").without_trace();
    let clock = Monotonic;
    let send = |link: &mut ExecutiveLink, actions: Vec<petri::net::Action>| {
        for a in actions {
            let msg = ActionMsg::from_action(net.net(), &a, clock.now()).expect("action");
            link.dispatch(0, msg).expect("dispatch");
        }
    };
    let first = player.start(clock.now()).expect("start");
    send(&mut link, first);
    let mut inbox = Vec::new();
    while player.finished().is_none() {
        if child.try_wait().expect("child").is_some() {
            break;
        }
        link.wait(Duration::from_millis(100), &mut inbox)
            .expect("wait");
        for i in inbox.drain(..) {
            if let Incoming::Event { event, .. } = i {
                let actions = player.input(clock.now(), event.to_input()).expect("input");
                send(&mut link, actions);
            }
        }
    }
    child.wait().expect("architecture");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let samples = args
        .iter()
        .position(|a| a == "--samples")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    match std::env::var(ROLE).as_deref() {
        Ok("raw") => raw_pinger(samples),
        Ok(_) => architecture(samples),
        Err(_) => {
            // `cargo test --benches` runs this without `--bench`: keep it short there.
            let samples = if args.iter().any(|a| a == "--bench") {
                samples
            } else {
                200
            };
            let domain = Domain::isolated("rawbench");
            raw_ponger(&domain, samples);
            executive(samples);
        }
    }
}
