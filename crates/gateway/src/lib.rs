//! The Zenoh gateway: joins the iceoryx2 domain of one host to the other hosts of a mission.
//!
//! Each host runs one gateway (any `rauvi-cli node` started with `--zenoh-listen` or
//! `--zenoh-connect`). It carries an **allowlist** of the host's services and nothing else
//! (`docs/hosts.md`):
//! - the AAL of each architecture named in [`GatewayConfig::architectures`]: actions, events,
//!   hellos (`pubsub`), heartbeats, deaths and hello requests (`signals`), and the operators'
//!   commands;
//! - the blackboard records a remote host reads: the vehicle's navigation and target, the
//!   simulator's truth (`boards`), with their stamp, sequence and incarnation, and a snapshot
//!   to a peer that (re)connects;
//! - the simulator's readings, commands and camera frames, for a simulator on another host.
//!
//! Where a service's messages come from decides where they go: what a local port published
//! is sent to the peers, what a peer sent is published here by the gateway's own port (and
//! never sent back). Zenoh runs in peer mode with multicast scouting and gossip off by
//! default: only the endpoints given are contacted. The clocks of the hosts are compared by
//! ping-pong (`clock`); [`Gateway::stats`] says the offsets measured.
//!
//! ```no_run
//! use blackboard::Domain;
//! use gateway::{Gateway, GatewayConfig};
//!
//! let domain = Domain::with_prefix("host_a_")?;
//! let gw = Gateway::start(&domain, &GatewayConfig {
//!     listen: vec!["tcp/127.0.0.1:7447".into()],
//!     ..GatewayConfig::default()
//! })?;
//! // ... the host's nodes run; another host connects to tcp/127.0.0.1:7447 ...
//! let stats = gw.stop()?;
//! println!("{} messages sent, {} received", stats.sent, stats.received);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod boards;
mod clock;
mod config;
mod pubsub;
mod signals;

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use aal::Hello;
use blackboard::{Domain, Ipc, ProducerBuilder};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use runtime::Clock;
use zenoh::Wait;
use zenoh::sample::{Locality, SampleKind};

pub use aal::AccessToken;
pub use clock::PeerClock;
pub use config::{Auth, GatewayConfig};

use pubsub::{RouteSpec, declare_publisher, iox_err, zenoh_err};

/// Why a gateway failed.
#[derive(Debug, thiserror::Error)]
pub enum GatewayError {
    /// A bad configuration field.
    #[error("gateway configuration: {0}")]
    Config(String),
    /// Zenoh refused.
    #[error("zenoh: {what}: {reason}")]
    Zenoh {
        /// What was being done.
        what: &'static str,
        /// Zenoh's words.
        reason: String,
    },
    /// iceoryx2 refused.
    #[error("iceoryx2: {what}: {source}")]
    Iox {
        /// What was being done.
        what: &'static str,
        /// iceoryx2's error.
        #[source]
        source: blackboard::IoxError,
    },
    /// The AAL's services could not be opened.
    #[error(transparent)]
    Aal(#[from] aal::Error),
    /// A blackboard could not be opened.
    #[error(transparent)]
    Blackboard(#[from] blackboard::Error),
    /// The simulator's services could not be opened.
    #[error(transparent)]
    Sim(#[from] bridge::ipc::IpcError),
    /// A message could not be encoded.
    #[error("encoding a message for {key}: {reason}")]
    Encode {
        /// Its key expression.
        key: String,
        /// Why.
        reason: String,
    },
    /// Another gateway already bridges this domain (one per host: two would send every
    /// message twice).
    #[error("domain `{0}` is already bridged by another gateway (one per host is enough)")]
    AlreadyBridged(String),
    /// The gateway's thread panicked.
    #[error("the gateway's thread stopped: {0}")]
    Thread(String),
}

/// What a gateway did.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct GatewayStats {
    /// Messages sent to the peers.
    pub sent: u64,
    /// Peers' messages delivered here.
    pub received: u64,
    /// Payload bytes sent to the peers.
    pub bytes_sent: u64,
    /// Payload bytes that came from the peers.
    pub bytes_received: u64,
    /// Peers' messages that did not decode (dropped, each counted; the first few named in
    /// `errors`).
    pub malformed: u64,
    /// Peers' messages refused: for an architecture or producer that lives here, or a
    /// heartbeat of an architecture that does.
    pub refused: u64,
    /// Blackboard records older than the mirror's latest of the same writer (dropped).
    pub stale: u64,
    /// Truth records held back until the clock offset to their host was measured.
    pub waiting_clock: u64,
    /// The peers connected now (their Zenoh ids).
    pub peers: Vec<String>,
    /// Each peer's clock, as measured.
    pub clocks: Vec<PeerClock>,
    /// The first errors met (publishing here, notifying, decoding), with where.
    pub errors: Vec<String>,
}

/// Errors kept in [`GatewayStats::errors`].
const ERRORS_KEPT: usize = 16;

/// Where an architecture runs, as its messages tell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum Location {
    #[default]
    Unknown,
    Local,
    Remote,
}

#[derive(Default)]
struct Architecture {
    location: Location,
    hello: Option<Hello>,
}

/// What the gateway's thread and its Zenoh callbacks share.
pub(crate) struct Shared {
    zid: String,
    namespace: String,
    architectures: Mutex<HashMap<String, Architecture>>,
    stats: Mutex<GatewayStats>,
    clocks: Mutex<BTreeMap<String, clock::Estimator>>,
    peers: Mutex<BTreeSet<String>>,
    /// Bumped when a peer appears: every local entry and hello is sent again.
    snapshot: AtomicU64,
    /// What the operators' commands must carry (`GatewayConfig::operator_token`).
    operator_token: Option<aal::AccessToken>,
}

impl Shared {
    fn key(&self, tail: &str) -> String {
        format!("{}/{tail}", self.namespace)
    }

    fn count(&self, f: impl FnOnce(&mut GatewayStats)) {
        f(&mut self.stats.lock().unwrap_or_else(|e| e.into_inner()));
    }

    fn error(&self, e: String) {
        self.count(|s| {
            if s.errors.len() < ERRORS_KEPT {
                s.errors.push(e);
            }
        });
    }

    fn malformed(&self, key: &str, why: &str) {
        self.count(|s| {
            s.malformed += 1;
            if s.errors.len() < ERRORS_KEPT {
                s.errors
                    .push(format!("a malformed message on {key}: {why}"));
            }
        });
    }

    fn location(&self, architecture: &str) -> Location {
        let a = self.architectures.lock().unwrap_or_else(|e| e.into_inner());
        a.get(architecture)
            .map_or(Location::Unknown, |a| a.location)
    }

    /// A local port published for `architecture`: it lives here.
    fn seen_here(&self, architecture: &str, hello: Option<Hello>) {
        let mut a = self.architectures.lock().unwrap_or_else(|e| e.into_inner());
        let e = a.entry(architecture.to_owned()).or_default();
        e.location = Location::Local;
        if hello.is_some() {
            e.hello = hello;
        }
    }

    /// A peer sent for `architecture`: it lives elsewhere, unless it lives here (then
    /// `false`: the message is refused).
    fn seen_elsewhere(&self, architecture: &str) -> bool {
        let mut a = self.architectures.lock().unwrap_or_else(|e| e.into_inner());
        let e = a.entry(architecture.to_owned()).or_default();
        if e.location == Location::Local {
            return false;
        }
        e.location = Location::Remote;
        true
    }

    fn local_hello(&self, architecture: &str) -> Option<Hello> {
        let a = self.architectures.lock().unwrap_or_else(|e| e.into_inner());
        a.get(architecture)
            .filter(|a| a.location == Location::Local)
            .and_then(|a| a.hello)
    }

    fn stats(&self) -> GatewayStats {
        let mut s = self.stats.lock().unwrap_or_else(|e| e.into_inner()).clone();
        s.peers = self
            .peers
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .cloned()
            .collect();
        s.clocks = self
            .clocks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .filter_map(|(peer, e)| {
                e.best().map(|(offset, rtt)| PeerClock {
                    peer: peer.clone(),
                    offset,
                    rtt,
                    rounds: e.rounds(),
                })
            })
            .collect();
        s
    }

    fn snapshot_round(&self) -> u64 {
        self.snapshot.load(Ordering::Acquire)
    }

    /// The measured offset of `peer`'s clock (ns ahead of ours).
    fn offset(&self, peer: &str) -> Option<i64> {
        if peer == self.zid {
            return Some(0);
        }
        let c = self.clocks.lock().unwrap_or_else(|e| e.into_inner());
        c.get(peer).and_then(|e| e.best()).map(|(offset, _)| offset)
    }
}

/// Routes' outbound half and the Zenoh subscribers of their inbound halves.
pub(crate) type Routes = (Box<dyn Outbound>, Vec<zenoh::pubsub::Subscriber<()>>);

/// The outbound half of a route: the gateway's thread polls it on every wake-up.
pub(crate) trait Outbound: Send {
    fn poll(&mut self, shared: &Shared) -> Result<(), GatewayError>;
}

/// A running gateway.
pub struct Gateway {
    shared: Arc<Shared>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<(), GatewayError>>>,
    session: zenoh::Session,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    _token: zenoh::liveliness::LivelinessToken,
}

/// Whether a live gateway bridges `domain` (started by any node of the host).
pub fn bridged(domain: &Domain) -> bool {
    domain
        .node("probe")
        .ok()
        .and_then(|n| blackboard::BoardReader::open(n, "gateway", CLAIM, u64::MAX).ok())
        .is_some_and(|r| r.read(0).writer() == blackboard::WriterState::Alive)
}

/// What a domain's gateway knows of the link, as it stands, read by the host's other nodes
/// (a bridged `node mcs` whose own node is not the gateway reports the hosts' clocks from
/// it); `None` if no live gateway bridges the domain.
pub fn link(domain: &Domain) -> Option<GatewayStats> {
    let node = domain.node("probe").ok()?;
    let r = blackboard::BoardReader::open(node, "gateway", LINK, u64::MAX).ok()?;
    let read = r.read(0);
    (read.writer() == blackboard::WriterState::Alive
        && read.freshness() != blackboard::Freshness::NeverWritten)
        .then(|| read.value().stats())
}

/// The claim of a domain by its gateway (the process id).
const CLAIM: blackboard::Key<u64> = blackboard::Key::new(1, "pid");

/// The link as the gateway publishes it on its domain's `gateway` blackboard.
const LINK: blackboard::Key<LinkRecord> = blackboard::Key::new(2, "link");

/// Peers a [`LinkRecord`] names.
const LINK_PEERS: usize = 4;

/// The link's state on the `gateway` blackboard (twice a second).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
struct LinkRecord {
    peers: u32,
    clocks: u32,
    peer: [[u8; 32]; LINK_PEERS],
    offset: [i64; LINK_PEERS],
    rtt: [u64; LINK_PEERS],
    rounds: [u64; LINK_PEERS],
    sent: u64,
    received: u64,
    bytes_sent: u64,
    bytes_received: u64,
    malformed: u64,
    refused: u64,
    stale: u64,
}

impl LinkRecord {
    fn of(s: &GatewayStats) -> Self {
        let mut r = LinkRecord {
            peers: s.peers.len() as u32,
            clocks: s.clocks.len().min(LINK_PEERS) as u32,
            sent: s.sent,
            received: s.received,
            bytes_sent: s.bytes_sent,
            bytes_received: s.bytes_received,
            malformed: s.malformed,
            refused: s.refused,
            stale: s.stale,
            ..LinkRecord::default()
        };
        for (i, c) in s.clocks.iter().take(LINK_PEERS).enumerate() {
            let n = c.peer.len().min(32);
            r.peer[i][..n].copy_from_slice(&c.peer.as_bytes()[..n]);
            r.offset[i] = c.offset;
            r.rtt[i] = c.rtt;
            r.rounds[i] = c.rounds;
        }
        r
    }

    fn stats(&self) -> GatewayStats {
        let n = (self.clocks as usize).min(LINK_PEERS);
        let name = |b: &[u8; 32]| {
            let end = b.iter().position(|&x| x == 0).unwrap_or(32);
            String::from_utf8_lossy(&b[..end]).into_owned()
        };
        GatewayStats {
            sent: self.sent,
            received: self.received,
            bytes_sent: self.bytes_sent,
            bytes_received: self.bytes_received,
            malformed: self.malformed,
            refused: self.refused,
            stale: self.stale,
            clocks: (0..n)
                .map(|i| PeerClock {
                    peer: name(&self.peer[i]),
                    offset: self.offset[i],
                    rtt: self.rtt[i],
                    rounds: self.rounds[i],
                })
                .collect(),
            ..GatewayStats::default()
        }
    }
}

/// `CLOCK_MONOTONIC` (ns).
fn mono() -> u64 {
    runtime::Monotonic.now()
}

/// A clock round with each peer this often.
const PING: Duration = Duration::from_millis(500);

#[derive(serde::Serialize, serde::Deserialize)]
struct PingMsg {
    from: String,
    ping: clock::Ping,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct PongMsg {
    from: String,
    pong: clock::Pong,
}

impl Gateway {
    /// Opens the Zenoh session of `config` and carries `domain`'s allowlisted services.
    pub fn start(domain: &Domain, config: &GatewayConfig) -> Result<Self, GatewayError> {
        let zconfig = config.zenoh()?;
        let session = zenoh::open(zconfig)
            .wait()
            .map_err(zenoh_err("opening the session"))?;
        let shared = Arc::new(Shared {
            zid: session.zid().to_string(),
            namespace: config.namespace.clone(),
            architectures: Mutex::new(HashMap::new()),
            stats: Mutex::new(GatewayStats::default()),
            clocks: Mutex::new(BTreeMap::new()),
            peers: Mutex::new(BTreeSet::new()),
            snapshot: AtomicU64::new(0),
            operator_token: config.operator_token.clone(),
        });
        let node = domain.node("gateway")?;
        // One gateway per domain: its claim is the one writer of the `gateway` blackboard.
        let (claim, link) = match ProducerBuilder::new(Arc::clone(&node), "gateway")
            .entry(CLAIM)
            .entry(LINK)
            .create()
        {
            Ok(mut p) => {
                let mut w = p.writer(CLAIM)?;
                w.publish(0, u64::from(std::process::id()));
                let link = p.writer(LINK)?;
                ((p, w), link)
            }
            Err(blackboard::Error::WriterAlive { .. }) => {
                return Err(GatewayError::AlreadyBridged(domain.prefix().to_owned()));
            }
            Err(e) => return Err(e.into()),
        };
        let mut outbound: Vec<Box<dyn Outbound>> = Vec::new();
        let mut subscribers = Vec::new();
        let mut wakers: Vec<Listener<Ipc>> = Vec::new();
        // The services the ports were made from live as long as the ports.
        let mut services = Vec::new();
        let listener = |s: &iceoryx2::service::port_factory::event::PortFactory<Ipc>| {
            s.listener_builder()
                .create()
                .map_err(iox_err("creating the gateway's wake-up listener"))
        };

        for a in &config.architectures {
            let s = aal::architecture_services(&node, a)?;
            let arch = a.clone();
            let (o, sub) = pubsub::route(
                &session,
                &shared,
                &s.hello,
                RouteSpec {
                    key: format!("aal/{a}/hello"),
                    wake: None,
                    outgoing: Some(Box::new(move |sh: &Shared, h: &Hello| {
                        sh.seen_here(&arch, Some(*h));
                        true
                    })),
                    incoming: Some(Box::new({
                        let arch = a.clone();
                        move |sh: &Shared, _| sh.seen_elsewhere(&arch)
                    })),
                    critical: true,
                    history: true,
                    guarded: false,
                },
            )?;
            outbound.push(o);
            subscribers.push(sub);
            let (o, sub) = pubsub::route(
                &session,
                &shared,
                &s.actions,
                RouteSpec {
                    key: format!("aal/{a}/actions"),
                    wake: Some(pubsub::notifier(&s.actions_ready)?),
                    outgoing: None,
                    incoming: None,
                    critical: true,
                    history: false,
                    guarded: false,
                },
            )?;
            outbound.push(o);
            subscribers.push(sub);
            let (o, sub) = pubsub::route(
                &session,
                &shared,
                &s.events,
                RouteSpec {
                    key: format!("aal/{a}/events"),
                    wake: Some(pubsub::notifier(&s.wake)?),
                    outgoing: Some(Box::new({
                        let arch = a.clone();
                        move |sh: &Shared, _| {
                            sh.seen_here(&arch, None);
                            true
                        }
                    })),
                    incoming: Some(Box::new({
                        let arch = a.clone();
                        move |sh: &Shared, _| sh.seen_elsewhere(&arch)
                    })),
                    critical: true,
                    history: false,
                    guarded: false,
                },
            )?;
            outbound.push(o);
            subscribers.push(sub);
            let (o, subs) = signals::signals(&session, &shared, &node, a, &s)?;
            outbound.push(o);
            subscribers.extend(subs);
            wakers.push(listener(&s.actions_ready)?);
            wakers.push(listener(&s.events_ready)?);
            services.push(s);
        }
        let operator = aal::operator_services(&node)?;
        let (out, sub) = pubsub::route(
            &session,
            &shared,
            &operator.commands,
            RouteSpec {
                key: "aal/operator".into(),
                wake: Some(pubsub::notifier(&operator.wake)?),
                outgoing: None,
                incoming: None,
                critical: true,
                history: false,
                guarded: true,
            },
        )?;
        outbound.push(out);
        subscribers.push(sub);
        wakers.push(listener(&operator.wake)?);

        let sim = bridge::ipc::sim_services(&node)?;
        let (o, sub) = pubsub::route(&session, &shared, &sim.readings, plain("sim/readings"))?;
        outbound.push(o);
        subscribers.push(sub);
        let (o, sub) = pubsub::route(&session, &shared, &sim.commands, plain("sim/commands"))?;
        outbound.push(o);
        subscribers.push(sub);
        let (o, sub) = pubsub::slices(
            &session,
            &shared,
            &sim.images,
            pubsub::SliceSpec {
                key: "sim/images",
                initial_len: 640 * 480,
                check: |h: &bridge::ipc::ImageHeader, pixels| {
                    if u64::from(h.width) * u64::from(h.height) == pixels.len() as u64 {
                        Ok(())
                    } else {
                        Err("a frame whose size is not width × height")
                    }
                },
            },
        )?;
        outbound.push(o);
        subscribers.push(sub);

        // The mission's live view, for observers on any host, and their asks for its story.
        let view = aal::view_services(&node)?;
        let (o, sub) = pubsub::slices(
            &session,
            &shared,
            &view.view,
            pubsub::SliceSpec {
                key: "mission/view",
                initial_len: 4096,
                check: |_: &(), bytes| {
                    if bytes.is_empty() {
                        Err("an empty mission view message")
                    } else {
                        Ok(())
                    }
                },
            },
        )?;
        outbound.push(o);
        subscribers.push(sub);
        let (o, sub) = pubsub::route(&session, &shared, &view.ask, plain("mission/ask"))?;
        outbound.push(o);
        subscribers.push(sub);

        let (o, subs) = boards::boards(&session, &shared, &node)?;
        outbound.push(o);
        subscribers.extend(subs);

        subscribers.extend(clock_routes(&session, &shared)?);
        let token = session
            .liveliness()
            .declare_token(shared.key(&format!("gw/peer/{}", shared.zid)))
            .wait()
            .map_err(zenoh_err("declaring the gateway's presence"))?;
        subscribers.push(presence(&session, &shared)?);
        let ping = declare_publisher(&session, &shared.key("gw/ping"), true)?;

        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (shared, stop, poll) = (Arc::clone(&shared), Arc::clone(&stop), config.poll);
            std::thread::Builder::new()
                .name("gateway".into())
                .spawn(move || {
                    let _services = (services, sim, operator, view, claim);
                    run(&shared, &stop, poll, outbound, wakers, ping, link)
                })
                .map_err(|e| GatewayError::Thread(e.to_string()))?
        };
        Ok(Self {
            shared,
            stop,
            thread: Some(thread),
            session,
            _subscribers: subscribers,
            _token: token,
        })
    }

    /// This gateway's Zenoh id.
    pub fn zid(&self) -> &str {
        &self.shared.zid
    }

    /// What it did so far, the peers connected and their clocks.
    pub fn stats(&self) -> GatewayStats {
        self.shared.stats()
    }

    /// Waits until a peer is connected, at most `timeout`; `true` if one is.
    pub fn wait_for_peer(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            if !self
                .shared
                .peers
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .is_empty()
            {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Stops carrying, closes the session and says what it did.
    pub fn stop(mut self) -> Result<GatewayStats, GatewayError> {
        self.halt()?;
        Ok(self.stats())
    }

    fn halt(&mut self) -> Result<(), GatewayError> {
        self.stop.store(true, Ordering::Release);
        let result = match self.thread.take() {
            Some(t) => t
                .join()
                .map_err(|_| GatewayError::Thread("it panicked".into()))
                .and_then(|r| r),
            None => Ok(()),
        };
        let _ = self.session.close().wait();
        result
    }
}

impl Drop for Gateway {
    fn drop(&mut self) {
        let _ = self.halt();
    }
}

fn plain<T>(key: &str) -> RouteSpec<T> {
    RouteSpec {
        key: key.into(),
        wake: None,
        outgoing: None,
        incoming: None,
        critical: false,
        history: false,
        guarded: false,
    }
}

/// The gateway's thread: blocks until a local port wakes it (an event, an action, a
/// heartbeat, an operator's command) or the poll period passes, then polls every route.
fn run(
    shared: &Shared,
    stop: &AtomicBool,
    poll: Duration,
    mut outbound: Vec<Box<dyn Outbound>>,
    wakers: Vec<Listener<Ipc>>,
    ping: zenoh::pubsub::Publisher<'static>,
    mut link: blackboard::BoardWriter<LinkRecord>,
) -> Result<(), GatewayError> {
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(iox_err("creating the gateway's wait set"))?;
    let mut guards = Vec::new();
    for w in &wakers {
        guards.push(
            waitset
                .attach_notification(w)
                .map_err(iox_err("attaching a listener"))?,
        );
    }
    let mut pinged: Option<Instant> = None;
    let mut round = shared.snapshot_round();
    while !stop.load(Ordering::Acquire) {
        waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, poll)
            .map_err(iox_err("waiting"))?;
        for w in &wakers {
            let _ = w.try_wait(|_| {});
        }
        for o in &mut outbound {
            if let Err(e) = o.poll(shared) {
                shared.error(e.to_string());
            }
        }
        let now = Instant::now();
        let fresh_peer = shared.snapshot_round() != round;
        if fresh_peer || pinged.is_none_or(|t| now.duration_since(t) >= PING) {
            round = shared.snapshot_round();
            pinged = Some(now);
            let msg = PingMsg {
                from: shared.zid.clone(),
                ping: clock::Ping { t0: mono() },
            };
            if let Ok(bytes) = postcard::to_allocvec(&msg) {
                let _ = ping.put(bytes).wait();
            }
            link.publish(mono(), LinkRecord::of(&shared.stats()));
        }
    }
    drop(guards);
    Ok(())
}

/// Answers the peers' pings and measures their clocks from the pongs.
fn clock_routes(
    session: &zenoh::Session,
    shared: &Arc<Shared>,
) -> Result<Vec<zenoh::pubsub::Subscriber<()>>, GatewayError> {
    let (s, sess) = (Arc::clone(shared), session.clone());
    let pings = session
        .declare_subscriber(shared.key("gw/ping"))
        .allowed_origin(Locality::Remote)
        .callback(move |sample| {
            let payload = sample.payload().to_bytes();
            s.count(|c| c.bytes_received += payload.len() as u64);
            let Ok(p) = postcard::from_bytes::<PingMsg>(&payload) else {
                return s.malformed("gw/ping", "not a ping");
            };
            let pong = PongMsg {
                from: s.zid.clone(),
                pong: clock::Pong {
                    t0: p.ping.t0,
                    t1: mono(),
                },
            };
            if let Ok(bytes) = postcard::to_allocvec(&pong) {
                let _ = sess
                    .put(s.key(&format!("gw/pong/{}", p.from)), bytes)
                    .wait();
            }
        })
        .wait()
        .map_err(zenoh_err("subscribing to pings"))?;
    let s = Arc::clone(shared);
    let pongs = session
        .declare_subscriber(shared.key(&format!("gw/pong/{}", shared.zid)))
        .allowed_origin(Locality::Remote)
        .callback(move |sample| {
            let t2 = mono();
            let payload = sample.payload().to_bytes();
            s.count(|c| c.bytes_received += payload.len() as u64);
            let Ok(p) = postcard::from_bytes::<PongMsg>(&payload) else {
                return s.malformed("gw/pong", "not a pong");
            };
            let mut c = s.clocks.lock().unwrap_or_else(|e| e.into_inner());
            c.entry(p.from).or_default().add(p.pong.t0, p.pong.t1, t2);
        })
        .wait()
        .map_err(zenoh_err("subscribing to pongs"))?;
    Ok(vec![pings, pongs])
}

/// Follows the peers' presence (their liveliness tokens): one that appears gets a snapshot.
fn presence(
    session: &zenoh::Session,
    shared: &Arc<Shared>,
) -> Result<zenoh::pubsub::Subscriber<()>, GatewayError> {
    let s = Arc::clone(shared);
    let prefix = shared.key("gw/peer/");
    session
        .liveliness()
        .declare_subscriber(shared.key("gw/peer/*"))
        .history(true)
        .callback(move |sample| {
            let Some(zid) = sample.key_expr().as_str().strip_prefix(&prefix) else {
                return;
            };
            if zid == s.zid {
                return;
            }
            let mut peers = s.peers.lock().unwrap_or_else(|e| e.into_inner());
            match sample.kind() {
                SampleKind::Put => {
                    peers.insert(zid.to_owned());
                    s.snapshot.fetch_add(1, Ordering::AcqRel);
                }
                SampleKind::Delete => {
                    peers.remove(zid);
                }
            }
        })
        .wait()
        .map_err(zenoh_err("following the peers"))
}
