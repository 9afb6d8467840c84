//! Event-to-action latency across processes over iceoryx2: an architecture process sends
//! `ok` for its running primitive; the executive process receives it, the player fires (the
//! task ends, the next one begins) and the next `enable` goes back; the architecture times
//! from sending the event to receiving that action on CLOCK_MONOTONIC (one clock, both ends
//! in the same process). Both sides block in the kernel between messages (no polling).
//!
//! `cargo bench -p rauvi-aal --bench latency` (`-- --samples N`)

use std::process::{Command, Stdio};
use std::time::Duration;

use aal::{ActionMsg, ArchitectureLink, EventMsg, ExecutiveLink, Incoming, verb};
use blackboard::{Domain, PREFIX_ENV};
use petri::net::TaskId;
use petri::player::Player;
use petri::{NetBuilder, PrimitiveKind, Source};
use runtime::{Clock, Monotonic};

const ROLE: &str = "RAUVI_AAL_BENCH_ROLE";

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
            if a.verb != verb::ENABLE {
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
    lat.sort_unstable();
    let p = |q: f64| lat[((lat.len() as f64 * q) as usize).min(lat.len() - 1)] as f64 / 1e3;
    println!(
        "event-to-action across processes over iceoryx2 (player in the loop), {} samples: p50 {:.1} µs  p99 {:.1} µs  max {:.1} µs",
        lat.len(),
        p(0.5),
        p(0.99),
        *lat.last().expect("samples") as f64 / 1e3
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
    let mut player = Player::new(&net.net, net.interface)
        .expect("player")
        .without_trace();
    let clock = Monotonic;
    let send = |link: &mut ExecutiveLink, actions: Vec<petri::net::Action>| {
        for a in actions {
            let msg = ActionMsg::from_action(&net.net, &a, clock.now()).expect("action");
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
    if std::env::var(ROLE).is_ok() {
        architecture(samples);
    } else {
        // `cargo test --benches` runs this without `--bench`: keep it short there.
        let samples = if args.iter().any(|a| a == "--bench") {
            samples
        } else {
            200
        };
        executive(samples);
    }
}
