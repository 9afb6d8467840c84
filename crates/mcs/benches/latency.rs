//! The executive's event path against the bare transport, measured in the same run.
//!
//! **rauvi**: an architecture sends `ok` for its running primitive; the executive
//! ([`Executive::run`], the Mission Control System's real loop) receives it, the player fires
//! (the task ends, the next one begins) and the next `enable` goes back; the architecture times
//! from sending the event to receiving that action on CLOCK_MONOTONIC (one clock, both ends
//! on it). **Baseline**: a bare iceoryx2 ping-pong between the same two ends
//! (publish-subscribe of a `u64` plus an Event-service wake-up each way, blocking waits), with
//! no rauvi code. Both block in the kernel between messages (no polling).
//!
//! Each is measured across processes (the architecture is this binary again, with a role)
//! and in one process (the architecture on a thread of its own), and with each end pinned to
//! a CPU: both on one core (every cycle either end spends is on the path) and on two cores
//! (the wake-ups cross cores: in a VM an inter-processor interrupt, often most of the round
//! trip). Unpinned, the scheduler picks one or the other from run to run and the figures
//! jump between them. The measurements run in interleaved rounds (bare, rauvi, bare again,
//! bare with wait sets), so a shared machine's drift falls on all of them alike, and the
//! ratios are printed for p50 and p99 — with "bare again / bare", the same code measured
//! twice, which shows how far noise alone moves a ratio (on this VM, p99 more than p50).
//!
//! Then a **breakdown** of the event path's stages, in one thread and without wake-ups:
//! what each costs on its own (the architecture's send, the executive's receive, the
//! player's input, the action's encoding, the publish and notify), and what the executive's
//! wait did on every wake before issue #21 (build a wait set, attach two listeners, drop it),
//! and a dead-node cleanup.
//!
//! `cargo bench -p rauvi-aal --bench latency` (`-- --samples N --blocks B --only TEXT`: only
//! the series whose name contains TEXT, e.g. `"one core, across"` or `"across processes:
//! rauvi"`, to profile one; `breakdown`: only that)

use std::io::Write as _;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use aal::{ActionMsg, ArchitectureLink, EventMsg, ExecutiveLink, Incoming};
use blackboard::{Domain, PREFIX_ENV};
use mcl::Catalog;
use mcs::{Executive, FaultPolicy};
use mission::{TaskId, Verb};
use petri::player::{Outcome, Player};
use petri::{CertifiedNet, NetBuilder, PrimitiveKind, Source};
use runtime::{Clock, Monotonic};

const ROLE: &str = "RAUVI_AAL_BENCH_ROLE";
/// The file a child process writes its latencies to.
const OUT: &str = "RAUVI_AAL_BENCH_OUT";
/// The CPU a child process pins itself to.
const CPU: &str = "RAUVI_AAL_BENCH_CPU";

/// Pins the calling thread to `cpu`.
fn pin(cpu: usize) {
    let mut set = nix::sched::CpuSet::new();
    set.set(cpu).expect("a CPU index");
    nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &set).expect("pinning");
}

/// Where the two ends run: the executive's CPU and the architecture's.
#[derive(Copy, Clone, Debug)]
struct Placement {
    name: &'static str,
    executive: usize,
    architecture: usize,
}

type Raw = iceoryx2::service::ipc::Service;

fn quantile(sorted: &[u64], q: f64) -> f64 {
    sorted[((sorted.len() as f64 * q) as usize).min(sorted.len() - 1)] as f64 / 1e3
}

/// p50 and p99 in µs, printed with the CPU time each end spent per round trip.
fn summary(what: &str, block: &mut Block) -> (f64, f64) {
    let lat = &mut block.lat;
    lat.sort_unstable();
    let (p50, p99) = (quantile(lat, 0.5), quantile(lat, 0.99));
    let per = |ns: u64| ns as f64 / lat.len() as f64 / 1e3;
    println!(
        "{what:<52} {:>6} samples  p50 {p50:>6.1} µs  p90 {:>6.1} µs  p99 {p99:>6.1} µs  \
         max {:>8.1} µs  CPU per round trip: executive {:.1} µs, architecture {:.1} µs",
        lat.len(),
        quantile(lat, 0.9),
        *lat.last().expect("samples") as f64 / 1e3,
        per(block.executive_cpu),
        per(block.architecture_cpu),
    );
    (p50, p99)
}

// ---------------------------------------------------------------------------------------
// The bare iceoryx2 ping-pong.

/// One direction of the bare ping-pong: a publish-subscribe and an event service.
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

/// How a bare end blocks: on the listener's own `timed_wait`, or on a wait set built once
/// (then a non-blocking `try_wait` consumes the wake-up), the way rauvi's links do.
struct RawWait<'l> {
    listener: &'l iceoryx2::port::listener::Listener<Raw>,
    waitset: Option<iceoryx2::prelude::WaitSet<Raw>>,
}

impl<'l> RawWait<'l> {
    fn new(listener: &'l iceoryx2::port::listener::Listener<Raw>, path: Path) -> Self {
        use iceoryx2::prelude::*;
        let waitset = matches!(path, self::Path::RawWaitSet).then(|| {
            let ws = WaitSetBuilder::new()
                .signal_handling_mode(SignalHandlingMode::Disabled)
                .create::<Raw>()
                .expect("wait set");
            // Attached for good: the guard goes, the registration stays (dropping the wait
            // set closes its epoll instance; the listener outlives it).
            std::mem::forget(ws.attach_notification(listener).expect("attach"));
            ws
        });
        Self { listener, waitset }
    }

    fn wait(&self) {
        use iceoryx2::prelude::*;
        let timeout = Duration::from_millis(100);
        match &self.waitset {
            None => {
                self.listener.timed_wait(|_| {}, timeout).expect("wait");
            }
            Some(ws) => {
                ws.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout)
                    .expect("wait");
                self.listener.try_wait(|_| {}).expect("drain");
            }
        }
    }
}

/// The architecture's end of the bare ping-pong: sends pings, times the pongs.
fn raw_pinger(domain: &Domain, samples: usize, path: Path) -> (Vec<u64>, u64) {
    use iceoryx2::prelude::PortFactory as _;
    let node = raw_node(domain);
    let (ping, ping_ready) = raw_ports(&node, "ping");
    let (pong, pong_ready) = raw_ports(&node, "pong");
    let publisher = ping.publisher_builder().create().expect("port");
    let notifier = ping_ready.notifier_builder().create().expect("port");
    let subscriber = pong.subscriber_builder().create().expect("port");
    let listener = pong_ready.listener_builder().create().expect("port");
    let wait = RawWait::new(&listener, path);
    let clock = Monotonic;
    // Wait until the other side is connected.
    while ping.dynamic_config().number_of_subscribers() == 0 {
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut lat = Vec::with_capacity(samples);
    let cpu = thread_cpu();
    while lat.len() < samples {
        let t0 = clock.now();
        publisher.send_copy(t0).expect("send");
        notifier.notify().expect("notify");
        loop {
            wait.wait();
            if subscriber.receive().expect("receive").is_some() {
                break;
            }
        }
        lat.push(clock.now() - t0);
    }
    (lat, thread_cpu() - cpu)
}

/// The executive's end of the bare ping-pong: answers every ping until `done` says so.
fn raw_ponger(domain: &Domain, path: Path, done: &dyn Fn() -> bool) -> u64 {
    let node = raw_node(domain);
    let (ping, ping_ready) = raw_ports(&node, "ping");
    let (pong, pong_ready) = raw_ports(&node, "pong");
    let subscriber = ping.subscriber_builder().create().expect("port");
    let listener = ping_ready.listener_builder().create().expect("port");
    let publisher = pong.publisher_builder().create().expect("port");
    let notifier = pong_ready.notifier_builder().create().expect("port");
    let wait = RawWait::new(&listener, path);
    let cpu = thread_cpu();
    while !done() {
        wait.wait();
        while let Some(s) = subscriber.receive().expect("receive") {
            publisher.send_copy(*s).expect("send");
            notifier.notify().expect("notify");
        }
    }
    thread_cpu() - cpu
}

// ---------------------------------------------------------------------------------------
// rauvi's event path.

/// An architecture that answers `ok` to every enable at once, and times each event to the
/// next enable; it leaves after the `samples`th.
fn architecture(domain: &Domain, samples: usize) -> (Vec<u64>, u64) {
    let node = domain.node("bench-arch").expect("node");
    let mut link = ArchitectureLink::connect(node, "bench", &["Goto"]).expect("link");
    let clock = Monotonic;
    let mut lat = Vec::with_capacity(samples);
    let mut sent_at: Option<u64> = None;
    let cpu = thread_cpu();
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
    (lat, thread_cpu() - cpu)
}

/// A sequence of `n` `Goto`s: every `ok` ends one task and begins the next.
fn sequence(n: usize) -> CertifiedNet {
    let act = PrimitiveKind::Action.certified().expect("builtin");
    let mut b = NetBuilder::with_capacity(n);
    let tasks = (0..n)
        .map(|_| b.task(act, "Goto", vec![], Source::label("Goto")))
        .collect();
    let root = b.sequence(Source::label("seq"), tasks).expect("builds");
    b.finish(root).expect("builds")
}

/// The Mission Control System's loop on a sequence as long as the architecture's samples;
/// the CPU time its run took.
fn executive(domain: &Domain, samples: usize) -> u64 {
    let net = sequence(samples + 1);
    let node = domain.node("bench-mcs").expect("node");
    let link = ExecutiveLink::new(node, &["bench"], None).expect("link");
    let catalog = Catalog::builtin().expect("catalog");
    let mut exec = Executive::new(
        &net,
        &catalog,
        link,
        Duration::from_secs(30),
        FaultPolicy::default(),
    )
    .expect("binds");
    let clock = Monotonic;
    let cpu = thread_cpu();
    exec.start(clock.now()).expect("start");
    let outcome = exec
        .run(&clock, Some(clock.now() + 600 * runtime::SECOND))
        .expect("runs");
    let cpu = thread_cpu() - cpu;
    assert_eq!(outcome, Some(Outcome::Ok), "the bench's mission ends ok");
    cpu
}

/// The CPU time (user and system) the calling thread has used, in ns.
fn thread_cpu() -> u64 {
    use nix::sys::resource::{UsageWho, getrusage};
    let u = getrusage(UsageWho::RUSAGE_THREAD).expect("getrusage");
    let ns =
        |t: nix::sys::time::TimeVal| t.tv_sec() as u64 * 1_000_000_000 + t.tv_usec() as u64 * 1000;
    ns(u.user_time()) + ns(u.system_time())
}

/// One block's round trips and the CPU time each end spent on them.
#[derive(Default)]
struct Block {
    lat: Vec<u64>,
    /// The executive's end (or the bare answerer), ns.
    executive_cpu: u64,
    /// The architecture's end (or the bare pinger), ns.
    architecture_cpu: u64,
    /// Each block's own p50 and p99, µs, in the order run.
    blocks: Vec<(f64, f64)>,
}

impl Block {
    fn extend(&mut self, mut other: Block) {
        other.lat.sort_unstable();
        self.blocks
            .push((quantile(&other.lat, 0.5), quantile(&other.lat, 0.99)));
        self.lat.extend(other.lat);
        self.executive_cpu += other.executive_cpu;
        self.architecture_cpu += other.architecture_cpu;
    }
}

// ---------------------------------------------------------------------------------------
// The four measurements.

#[derive(Copy, Clone, Debug)]
enum Path {
    Raw,
    RawWaitSet,
    Rauvi,
    /// The bare ping-pong once more, to show how far two runs of the same code differ.
    RawAgain,
}

/// One block across processes: the child plays the architecture and writes its latencies.
fn across_processes(path: Path, at: Placement, samples: usize) -> Block {
    pin(at.executive);
    let domain = Domain::isolated("aalbench");
    let out = std::env::temp_dir().join(format!(
        "rauvi-aal-bench-{}-{path:?}.lat",
        std::process::id()
    ));
    let mut child = Command::new(std::env::current_exe().expect("exe"))
        .args(["--samples", &samples.to_string()])
        .env(ROLE, format!("{path:?}"))
        .env(PREFIX_ENV, domain.prefix())
        .env(OUT, &out)
        .env(CPU, at.architecture.to_string())
        .stdout(Stdio::inherit())
        .spawn()
        .expect("spawn the architecture");
    let executive_cpu = match path {
        Path::Raw | Path::RawWaitSet | Path::RawAgain => {
            let child_done = std::cell::RefCell::new(&mut child);
            raw_ponger(&domain, path, &|| {
                child_done.borrow_mut().try_wait().expect("child").is_some()
            })
        }
        Path::Rauvi => executive(&domain, samples),
    };
    assert!(child.wait().expect("child").success(), "the child failed");
    let bytes = std::fs::read(&out).expect("the child's latencies");
    let _ = std::fs::remove_file(&out);
    // Its CPU time first, then the latencies.
    let mut words = bytes
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")));
    let architecture_cpu = words.next().expect("the child's CPU time");
    Block {
        lat: words.collect(),
        executive_cpu,
        architecture_cpu,
        blocks: Vec::new(),
    }
}

/// One block in one process: the architecture on a thread of its own.
fn in_process(path: Path, at: Placement, samples: usize) -> Block {
    pin(at.executive);
    let domain = Domain::isolated("aalbench");
    let d = (*domain).clone();
    let done = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&done);
    let arch = std::thread::spawn(move || {
        pin(at.architecture);
        let lat = match path {
            Path::Raw | Path::RawWaitSet | Path::RawAgain => raw_pinger(&d, samples, path),
            Path::Rauvi => architecture(&d, samples),
        };
        flag.store(true, Ordering::SeqCst);
        lat
    });
    let executive_cpu = match path {
        Path::Raw | Path::RawWaitSet | Path::RawAgain => {
            raw_ponger(&domain, path, &|| done.load(Ordering::SeqCst))
        }
        Path::Rauvi => executive(&domain, samples),
    };
    let (lat, architecture_cpu) = arch.join().expect("the architecture thread");
    Block {
        lat,
        executive_cpu,
        architecture_cpu,
        blocks: Vec::new(),
    }
}

/// The child's side of [`across_processes`].
fn child(role: &str, samples: usize) {
    if let Some(cpu) = std::env::var(CPU).ok().and_then(|c| c.parse().ok()) {
        pin(cpu);
    }
    let domain = Domain::from_env().expect("domain");
    let (lat, cpu) = match role {
        "Raw" | "RawAgain" => raw_pinger(&domain, samples, Path::Raw),
        "RawWaitSet" => raw_pinger(&domain, samples, Path::RawWaitSet),
        _ => architecture(&domain, samples),
    };
    let path = std::env::var(OUT).expect("the output file");
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).expect("output file"));
    f.write_all(&cpu.to_le_bytes()).expect("write");
    for l in lat {
        f.write_all(&l.to_le_bytes()).expect("write");
    }
    f.flush().expect("write");
}

// ---------------------------------------------------------------------------------------
// The breakdown.

/// Mean and median of one stage, in ns.
struct Stage {
    name: &'static str,
    ns: Vec<u64>,
}

impl Stage {
    fn new(name: &'static str, n: usize) -> Self {
        Self {
            name,
            ns: Vec::with_capacity(n),
        }
    }

    fn print(&mut self) {
        self.ns.sort_unstable();
        let mean = self.ns.iter().sum::<u64>() as f64 / self.ns.len() as f64;
        println!(
            "  {:<58} mean {:>8.2} µs  p50 {:>8.2} µs",
            self.name,
            mean / 1e3,
            quantile(&self.ns, 0.5)
        );
    }
}

fn breakdown(n: usize) {
    println!("breakdown, one thread, no wake-ups ({n} rounds):");
    let domain = Domain::isolated("aalbreak");
    let clock = Monotonic;
    let mut arch =
        ArchitectureLink::connect(domain.node("bd-arch").expect("node"), "bd", &["Goto"])
            .expect("link");
    let exec_node = domain.node("bd-mcs").expect("node");
    let mut exec = ExecutiveLink::new(Arc::clone(&exec_node), &["bd"], None).expect("link");
    // The architecture connected first: its heartbeat hands the hello to the late executive.
    arch.heartbeat().expect("heartbeat");
    exec.providers(Duration::from_secs(10)).expect("hello");
    let net = sequence(n + 2);
    let mut player = Player::new(&net).expect("player");
    let mut pending: Vec<ActionMsg> = player
        .start(clock.now())
        .expect("start")
        .iter()
        .map(|a| mcs::action_message(net.net(), a, 0).expect("action"))
        .collect();
    for m in pending.drain(..) {
        exec.dispatch(0, m).expect("dispatch");
    }
    let mut stages = [
        "architecture: receive the enable (drain)",
        "architecture: event encode + publish + notify",
        "executive: receive (poll: wake-ups, samples, operator)",
        "executive: player input (one task ends, the next begins)",
        "executive: action encode (ActionMsg::from_action)",
        "executive: publish + notify (dispatch)",
    ]
    .map(|name| Stage::new(name, n));
    let mut inbox = Vec::new();
    for _ in 0..n {
        let t0 = clock.now();
        let (actions, errors) = arch.drain();
        let t1 = clock.now();
        assert_eq!(errors, 0);
        let enable = actions
            .iter()
            .find(|a| a.kind() == Ok(Verb::Enable))
            .expect("an enable");
        let t2 = clock.now();
        arch.send(EventMsg::new(TaskId(enable.task), "ok", "", t2).expect("event"))
            .expect("send");
        let t3 = clock.now();
        exec.poll(&mut inbox).expect("poll");
        let t4 = clock.now();
        let Some(Incoming::Event { event, .. }) = inbox.pop() else {
            panic!("the event arrives");
        };
        let t5 = clock.now();
        let fired = player.input(t5, event.to_input()).expect("input");
        let t6 = clock.now();
        pending.extend(
            fired
                .iter()
                .map(|a| mcs::action_message(net.net(), a, t6).expect("action")),
        );
        let t7 = clock.now();
        for m in pending.drain(..) {
            exec.dispatch(0, m).expect("dispatch");
        }
        let t8 = clock.now();
        for (s, dt) in stages
            .iter_mut()
            .zip([t1 - t0, t3 - t2, t4 - t3, t6 - t5, t7 - t6, t8 - t7])
        {
            s.ns.push(dt);
        }
    }
    for s in &mut stages {
        s.print();
    }
    let clock_cost = {
        let t0 = clock.now();
        for _ in 0..1000 {
            std::hint::black_box(clock.now());
        }
        (clock.now() - t0) as f64 / 1000.0
    };
    println!("  (each stage includes one clock read: {clock_cost:.0} ns)");

    // What the executive's wait did on every wake before it kept one wait set.
    use iceoryx2::prelude::*;
    let node = raw_node(&domain);
    let (_, a) = raw_ports(&node, "a");
    let (_, b) = raw_ports(&node, "b");
    let la = a.listener_builder().create().expect("port");
    let lb = b.listener_builder().create().expect("port");
    let mut per_wait = Stage::new("a wait set per wait: create, attach two listeners, drop", n);
    let mut cleanup = Stage::new("a dead-node cleanup (try_cleanup_dead_nodes)", n / 10);
    for _ in 0..n {
        let t0 = clock.now();
        let ws = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Raw>()
            .expect("wait set");
        let g1 = ws.attach_notification(&la).expect("attach");
        let g2 = ws.attach_notification(&lb).expect("attach");
        drop((g1, g2));
        drop(ws);
        per_wait.ns.push(clock.now() - t0);
    }
    for _ in 0..n / 10 {
        let t0 = clock.now();
        let _ = exec_node.try_cleanup_dead_nodes();
        cleanup.ns.push(clock.now() - t0);
    }
    per_wait.print();
    cleanup.print();
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str, default: usize| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    };
    let samples = flag("--samples", 20_000);
    if let Ok(role) = std::env::var(ROLE) {
        child(&role, samples);
        return;
    }
    // `cargo test --benches` runs this without `--bench`: keep it short there.
    let bench = args.iter().any(|a| a == "--bench");
    let (samples, blocks) = if bench {
        (samples, flag("--blocks", 10).max(1))
    } else {
        (200, 2)
    };
    let per_block = (samples / blocks).max(1);
    // The CPUs this process may use (a container or `taskset` may allow fewer than the
    // machine has).
    let cpus: Vec<usize> = {
        let set = nix::sched::sched_getaffinity(nix::unistd::Pid::from_raw(0)).expect("affinity");
        (0..nix::sched::CpuSet::count())
            .filter(|&c| set.is_set(c).unwrap_or(false))
            .collect()
    };
    let mut placements = vec![Placement {
        name: "one core",
        executive: cpus[0],
        architecture: cpus[0],
    }];
    if let Some(&second) = cpus.get(1) {
        placements.push(Placement {
            name: "two cores",
            executive: cpus[0],
            architecture: second,
        });
    }
    println!(
        "event → action round trips, {blocks} interleaved blocks of {per_block} samples each:"
    );
    type Run = fn(Path, Placement, usize) -> Block;
    let series: Vec<(Placement, &str, Path, Run)> = placements
        .iter()
        .flat_map(|&at| {
            [
                (at, "across processes", Path::Raw, across_processes as Run),
                (at, "across processes", Path::Rauvi, across_processes),
                (at, "across processes", Path::RawAgain, across_processes),
                (at, "across processes", Path::RawWaitSet, across_processes),
                (at, "in one process", Path::Raw, in_process),
                (at, "in one process", Path::Rauvi, in_process),
                (at, "in one process", Path::RawAgain, in_process),
                (at, "in one process", Path::RawWaitSet, in_process),
            ]
        })
        .collect();
    // `--only TEXT`: the series whose name contains it (to profile one, say).
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1));
    let label = |at: Placement, how: &str, path: Path| {
        let what = match path {
            Path::Raw => "bare iceoryx2",
            Path::RawWaitSet => "bare iceoryx2, wait sets",
            Path::Rauvi => "rauvi event → action",
            Path::RawAgain => "bare iceoryx2, again",
        };
        format!("{}, {how}: {what}", at.name)
    };
    let series: Vec<_> = series
        .into_iter()
        .filter(|&(at, how, path, _)| {
            only.is_none_or(|o| label(at, how, path).contains(o.as_str()))
        })
        .collect();
    let mut lat: Vec<Block> = series.iter().map(|_| Block::default()).collect();
    for _ in 0..blocks {
        for (l, &(at, _, path, run)) in lat.iter_mut().zip(&series) {
            l.extend(run(path, at, per_block));
        }
    }
    // Per placement and process layout, each path measured: its pooled (p50, p99) and its
    // blocks' own.
    type Figures = ((f64, f64), Vec<(f64, f64)>);
    let mut groups: Vec<(String, [Option<Figures>; 4])> = Vec::new();
    for (&(at, how, path, _), l) in series.iter().zip(&mut lat) {
        let pooled = summary(&label(at, how, path), l);
        let group = format!("{}, {how}", at.name);
        if groups.last().is_none_or(|(g, _)| *g != group) {
            groups.push((group, [None, None, None, None]));
        }
        groups.last_mut().expect("just pushed").1[path as usize] =
            Some((pooled, std::mem::take(&mut l.blocks)));
    }
    println!(
        "ratios: of the pooled percentiles, and [the median of the blocks' own ratios, each \
         block against the other's block of the same round]; \"bare again / bare\" is the same \
         code twice: how far the machine's noise alone moves a ratio"
    );
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for (what, [bare, waitset, rauvi, again]) in &groups {
        for (top, base, name) in [
            (rauvi, bare, "rauvi / bare"),
            (rauvi, waitset, "rauvi / bare with wait sets"),
            (again, bare, "bare again / bare"),
        ] {
            if let (Some((b, bb)), Some((r, rb))) = (base, top) {
                let per = |q: fn(&(f64, f64)) -> f64| {
                    median(bb.iter().zip(rb).map(|(b, r)| q(r) / q(b)).collect())
                };
                println!(
                    "  {name:<27} {what:<27} p50 {:.2}× [{:.2}×]  p99 {:.2}× [{:.2}×]",
                    r.0 / b.0,
                    per(|x| x.0),
                    r.1 / b.1,
                    per(|x| x.1),
                );
            }
        }
    }
    if only.is_none_or(|o| "breakdown".contains(o.as_str())) {
        breakdown(if bench { 20_000 } else { 200 });
    }
}
