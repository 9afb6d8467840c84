//! The transport: iceoryx2 publish-subscribe for actions and events, the Event service to
//! wake the receiver, dead-node detection for crashed peers.
//!
//! Per architecture `A`, five services:
//! - `rauvi/aal/A/actions` (executive → A) and `rauvi/aal/A/actions_ready` (its wake-up),
//! - `rauvi/aal/A/events` (A → executive),
//! - `rauvi/aal/A/events_ready` (A's heartbeats; the notifier-dead event of this service tells
//!   the executive that A's process died),
//! - `rauvi/aal/A/hello` (A's primitive list, kept as history for a late executive).
//!
//! And for the domain: `rauvi/aal/operator` (operators' commands) and `rauvi/aal/wake`, the
//! executive's one wake-up, which every architecture's event and every operator's command
//! notifies. The executive blocks on that one listener, as a bare iceoryx2 receiver would,
//! and reads the per-architecture listeners (heartbeats, deaths) only when it supervises.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use blackboard::Ipc;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventService;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubService;
use runtime::Clock as _;

use crate::Error;
use crate::messages::{ActionMsg, EventMsg, Hello, OperatorMsg};

/// Event id: data was published.
pub const DATA: EventId = EventId::new(1);
/// Event id: the architecture is alive (sent by [`ArchitectureLink::heartbeat`]); on an
/// architecture's `actions_ready`, the executive is (sent every [`SUPERVISION_PERIOD`]).
pub const HEARTBEAT: EventId = EventId::new(2);
/// Event id: iceoryx2's notifier-dead event (the peer's process died).
pub const DEAD: EventId = EventId::new(3);
/// Event id: an executive that has not had an architecture's hello asks for it (on the
/// architecture's `actions_ready`); the architecture's link answers by itself in
/// [`ArchitectureLink::wait`] and [`ArchitectureLink::drain`], so the two may start in
/// either order without the architecture calling [`ArchitectureLink::heartbeat`].
pub const HELLO: EventId = EventId::new(4);

/// Queued messages per subscriber: a burst larger than this is an error, never a silent loss.
pub const QUEUE: usize = 1024;

/// The operators' services: commands, and the executive's wake-up (public for a gateway that
/// carries them to another host, which must open them exactly as the links do).
pub struct OperatorServices {
    /// `rauvi/aal/operator`.
    pub commands: PubSubService<Ipc, OperatorMsg, ()>,
    /// `rauvi/aal/wake`.
    pub wake: EventService<Ipc>,
}

/// The executive's wake-up, notified by every architecture and operator of the domain.
fn wake_service(node: &Node<Ipc>) -> Result<EventService<Ipc>, Error> {
    node.service_builder(
        &ServiceName::new("rauvi/aal/wake").map_err(|e| Error::iox("service name", e))?,
    )
    .event()
    .event_id_max_value(8)
    .max_notifiers(MAX_NOTIFIERS)
    .open_or_create()
    .map_err(|e| Error::iox("opening the executive's wake-up service", e))
}

/// Architectures and operators that may be connected to one executive at a time.
pub const MAX_NOTIFIERS: usize = 64;

/// Opens (or creates) the operators' services of `node`'s domain.
pub fn operator_services(node: &Node<Ipc>) -> Result<OperatorServices, Error> {
    Ok(OperatorServices {
        commands: node
            .service_builder(
                &ServiceName::new("rauvi/aal/operator")
                    .map_err(|e| Error::iox("service name", e))?,
            )
            .publish_subscribe::<OperatorMsg>()
            .subscriber_max_buffer_size(64)
            .max_publishers(8)
            .open_or_create()
            .map_err(|e| Error::iox("opening the operator service", e))?,
        wake: wake_service(node)?,
    })
}

/// An operator's end: sends pause, resume and abort to the executive of its domain.
pub struct OperatorLink {
    commands: Publisher<Ipc, OperatorMsg, ()>,
    wake: Notifier<Ipc>,
    who: String,
    _services: OperatorServices,
    _node: Arc<Node<Ipc>>,
}

impl OperatorLink {
    /// Connects operator `who`.
    pub fn connect(node: Arc<Node<Ipc>>, who: &str) -> Result<Self, Error> {
        let s = operator_services(&node)?;
        Ok(Self {
            commands: s.commands.publisher_builder().create().map_err(port_err)?,
            wake: s.wake.notifier_builder().create().map_err(port_err)?,
            who: who.to_owned(),
            _services: s,
            _node: node,
        })
    }

    /// Sends `command`.
    pub fn send(&self, command: mission::Command) -> Result<(), Error> {
        send_and_wake(
            &self.commands,
            &self.wake,
            OperatorMsg::new(command, &self.who),
        )
    }
}

/// One architecture's services (public for a gateway that carries them to another host, which
/// must open them exactly as the links do).
pub struct ArchitectureServices {
    /// `rauvi/aal/A/actions`.
    pub actions: PubSubService<Ipc, ActionMsg, ()>,
    /// `rauvi/aal/A/actions_ready`: [`DATA`] and [`HELLO`] to the architecture.
    pub actions_ready: EventService<Ipc>,
    /// `rauvi/aal/A/events`.
    pub events: PubSubService<Ipc, EventMsg, ()>,
    /// `rauvi/aal/A/events_ready`: [`HEARTBEAT`] and [`DEAD`] to the executive.
    pub events_ready: EventService<Ipc>,
    /// `rauvi/aal/A/hello`.
    pub hello: PubSubService<Ipc, Hello, ()>,
    /// `rauvi/aal/wake`, the executive's one wake-up.
    pub wake: EventService<Ipc>,
}

fn name(architecture: &str, what: &str) -> Result<ServiceName, Error> {
    ServiceName::new(&format!("rauvi/aal/{architecture}/{what}"))
        .map_err(|e| Error::iox("service name", e))
}

fn check_architecture(architecture: &str) -> Result<(), Error> {
    let ok = !architecture.is_empty()
        && architecture.len() <= 32
        && architecture
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(Error::ArchitectureName(architecture.to_owned()))
    }
}

fn port_err(e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::iox("creating a port", e)
}

/// Opens (or creates) the services of `architecture` in `node`'s domain.
pub fn architecture_services(
    node: &Node<Ipc>,
    architecture: &str,
) -> Result<ArchitectureServices, Error> {
    check_architecture(architecture)?;
    fn pubsub_err(e: impl std::error::Error + Send + Sync + 'static) -> Error {
        Error::iox("opening a publish-subscribe service", e)
    }
    fn event_err(e: impl std::error::Error + Send + Sync + 'static) -> Error {
        Error::iox("opening an event service", e)
    }
    Ok(ArchitectureServices {
        actions: node
            .service_builder(&name(architecture, "actions")?)
            .publish_subscribe::<ActionMsg>()
            .subscriber_max_buffer_size(QUEUE)
            .history_size(0)
            .open_or_create()
            .map_err(pubsub_err)?,
        actions_ready: node
            .service_builder(&name(architecture, "actions_ready")?)
            .event()
            .event_id_max_value(8)
            .open_or_create()
            .map_err(event_err)?,
        events: node
            .service_builder(&name(architecture, "events")?)
            .publish_subscribe::<EventMsg>()
            .subscriber_max_buffer_size(QUEUE)
            .history_size(0)
            .open_or_create()
            .map_err(pubsub_err)?,
        events_ready: node
            .service_builder(&name(architecture, "events_ready")?)
            .event()
            .event_id_max_value(8)
            .notifier_dead_event(DEAD)
            .open_or_create()
            .map_err(event_err)?,
        hello: node
            .service_builder(&name(architecture, "hello")?)
            .publish_subscribe::<Hello>()
            .history_size(1)
            .subscriber_max_buffer_size(4)
            .open_or_create()
            .map_err(pubsub_err)?,
        wake: wake_service(node)?,
    })
}

/// Publishes `msg` and wakes the receiver's listener.
fn send_and_wake<T: std::fmt::Debug + ZeroCopySend>(
    publisher: &Publisher<Ipc, T, ()>,
    notifier: &Notifier<Ipc>,
    msg: T,
) -> Result<(), Error> {
    publisher
        .send_copy(msg)
        .map_err(|e| Error::iox("publishing", e))?;
    notifier
        .notify_with_custom_event_id(DATA)
        .map_err(|e| Error::iox("waking the receiver", e))?;
    Ok(())
}

/// The architecture's end: receives actions, sends events.
pub struct ArchitectureLink {
    architecture: String,
    actions: Subscriber<Ipc, ActionMsg, ()>,
    actions_ready: Listener<Ipc>,
    events: Publisher<Ipc, EventMsg, ()>,
    events_ready: Notifier<Ipc>,
    wake: Notifier<Ipc>,
    hello: Publisher<Ipc, Hello, ()>,
    seq: u64,
    /// When the executive was last heard (`CLOCK_MONOTONIC` ns; 0: never): an action's
    /// wake-up or its heartbeat.
    heard: AtomicU64,
    _services: ArchitectureServices,
    _node: Arc<Node<Ipc>>,
}

impl ArchitectureLink {
    /// Connects architecture `architecture`, announcing the primitives it executes.
    pub fn connect(
        node: Arc<Node<Ipc>>,
        architecture: &str,
        primitives: &[&str],
    ) -> Result<Self, Error> {
        let s = architecture_services(&node, architecture)?;
        let hello = Hello::new(architecture, primitives)?;
        let link = Self {
            architecture: architecture.to_owned(),
            actions: s.actions.subscriber_builder().create().map_err(port_err)?,
            actions_ready: s
                .actions_ready
                .listener_builder()
                .create()
                .map_err(port_err)?,
            events: s.events.publisher_builder().create().map_err(port_err)?,
            events_ready: s
                .events_ready
                .notifier_builder()
                .create()
                .map_err(port_err)?,
            wake: s.wake.notifier_builder().create().map_err(port_err)?,
            hello: s.hello.publisher_builder().create().map_err(port_err)?,
            seq: 0,
            heard: AtomicU64::new(0),
            _services: s,
            _node: node,
        };
        link.hello
            .send_copy(hello)
            .map_err(|e| Error::iox("sending hello", e))?;
        Ok(link)
    }

    /// The architecture's name.
    pub fn architecture(&self) -> &str {
        &self.architecture
    }

    /// The next action, if one is queued (never blocks, no system call: the wake-ups are
    /// consumed by [`wait`](Self::wait) and [`drain`](Self::drain); iceoryx2 coalesces them
    /// until then, so none pile up).
    pub fn try_recv(&self) -> Result<Option<ActionMsg>, Error> {
        match self.actions.receive() {
            Ok(Some(sample)) => Ok(Some(*sample)),
            Ok(None) => Ok(None),
            Err(e) => Err(Error::iox("receiving an action", e)),
        }
    }

    /// Every queued action, and how many receive errors were met (a periodic architecture
    /// calls this once per cycle, instead of [`wait`](Self::wait)).
    pub fn drain(&mut self) -> (Vec<ActionMsg>, u64) {
        let (mut asked, mut heard) = (false, false);
        let mut errors = u64::from(
            self.actions_ready
                .try_wait(|e| {
                    asked |= e.id == HELLO;
                    heard |= e.id != HELLO;
                })
                .is_err(),
        );
        if asked {
            self.answer_hello();
        }
        if heard {
            self.heard_now();
        }
        let mut actions = Vec::new();
        loop {
            match self.try_recv() {
                Ok(Some(a)) => actions.push(a),
                Ok(None) => return (actions, errors),
                Err(_) => {
                    errors += 1;
                    return (actions, errors);
                }
            }
        }
    }

    /// Sends a cycle's events, then a heartbeat; returns how many sends failed.
    pub fn finish_cycle(&mut self, events: Vec<EventMsg>) -> u64 {
        let mut errors = 0;
        for e in events {
            errors += u64::from(self.send(e).is_err());
        }
        errors + u64::from(self.heartbeat().is_err())
    }

    /// Blocks until an action arrives or `timeout` passes, consuming the wake-ups; `true` if
    /// woken by the executive. Then [`try_recv`](Self::try_recv) until it returns `None`.
    pub fn wait(&self, timeout: Duration) -> Result<bool, Error> {
        let (mut woken, mut asked, mut heard) = (false, false, false);
        wait_at_most(
            &self.actions_ready,
            |e| {
                asked |= e.id == HELLO;
                heard |= e.id != HELLO;
                woken |= e.id == DATA;
            },
            timeout,
        )
        .map_err(|e| Error::iox("waiting for actions", e))?;
        if asked {
            self.answer_hello();
        }
        if heard {
            self.heard_now();
        }
        Ok(woken)
    }

    fn heard_now(&self) {
        self.heard
            .store(runtime::Monotonic.now().max(1), Ordering::Relaxed);
    }

    /// How long since the executive was last heard (an action, or its heartbeat, which it
    /// sends every [`SUPERVISION_PERIOD`]), on `CLOCK_MONOTONIC`; `None` if it never was.
    /// Read after [`drain`](Self::drain) or [`wait`](Self::wait), which take the wake-ups.
    pub fn executive_silence(&self) -> Option<Duration> {
        match self.heard.load(Ordering::Relaxed) {
            0 => None,
            t => Some(Duration::from_nanos(
                runtime::Monotonic.now().saturating_sub(t),
            )),
        }
    }

    /// Hands the hello (kept as history) and the events to an executive that connected
    /// after this link.
    fn answer_hello(&self) {
        let _ = self.hello.update_connections();
        let _ = self.events.update_connections();
    }

    /// Sends `event` and wakes the executive.
    pub fn send(&mut self, mut event: EventMsg) -> Result<(), Error> {
        self.seq += 1;
        event.seq = self.seq;
        send_and_wake(&self.events, &self.wake, event)
    }

    /// Tells the executive this architecture is alive (call it at least once per silence
    /// limit the executive uses), and lets a late executive receive the hello.
    pub fn heartbeat(&self) -> Result<(), Error> {
        self.answer_hello();
        self.events_ready
            .notify_with_custom_event_id(HEARTBEAT)
            .map_err(|e| Error::iox("sending a heartbeat", e))?;
        Ok(())
    }
}

/// A fault the executive detected in an architecture.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The architecture's process died (iceoryx2 dead-node detection).
    Dead {
        /// Which.
        architecture: String,
    },
    /// Nothing (no event, no heartbeat) came from it for longer than the silence limit.
    Silent {
        /// Which.
        architecture: String,
        /// For how long.
        for_ms: u64,
    },
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::Dead { architecture } => {
                write!(f, "the {architecture} architecture's process died")
            }
            Fault::Silent {
                architecture,
                for_ms,
            } => write!(
                f,
                "the {architecture} architecture is silent for {for_ms} ms"
            ),
        }
    }
}

/// What the executive receives.
// Events are nearly all of it: boxing the large variant would allocate once per event on the
// event path instead of moving a few hundred bytes.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Incoming {
    /// An event from architecture number `from`.
    Event {
        /// The architecture's index.
        from: usize,
        /// The event.
        event: EventMsg,
    },
    /// A fault.
    Fault(Fault),
    /// An operator's command.
    Operator {
        /// The command.
        command: mission::Command,
        /// Who sent it.
        who: String,
    },
}

struct Peer {
    architecture: String,
    actions: Publisher<Ipc, ActionMsg, ()>,
    actions_ready: Notifier<Ipc>,
    events: Subscriber<Ipc, EventMsg, ()>,
    events_ready: Listener<Ipc>,
    hello: Subscriber<Ipc, Hello, ()>,
    announced: Option<Hello>,
    heard: Instant,
    /// Actions were published to it that it has not been woken for.
    unwoken: bool,
    dead: bool,
    silent: bool,
    _services: ArchitectureServices,
}

impl Peer {
    /// Reads its listener: a heartbeat makes it heard at `now`; its death is pushed to `out`.
    fn listen(&mut self, now: Instant, out: &mut Vec<Incoming>) -> Result<(), Error> {
        if self.dead {
            return Ok(());
        }
        let mut died = false;
        let mut heard = false;
        self.events_ready
            .try_wait(|a| {
                heard = true;
                died |= a.id == DEAD;
            })
            .map_err(|e| Error::iox("draining wake-ups", e))?;
        if died {
            self.dead = true;
            out.push(Incoming::Fault(Fault::Dead {
                architecture: self.architecture.clone(),
            }));
        } else if heard {
            self.heard = now;
            self.silent = false;
        }
        Ok(())
    }
}

struct OperatorInbox {
    commands: Subscriber<Ipc, OperatorMsg, ()>,
    _services: OperatorServices,
}

/// The executive's end: one peer per architecture, and the operators' commands.
///
/// It blocks on one listener, the domain's wake-up, which every event and every operator's
/// command notifies: a wake-up costs what it costs a bare iceoryx2 receiver. The peers' own
/// listeners (heartbeats, the notifier-dead event) are read when it supervises, every
/// [`SUPERVISION_PERIOD`], and on every [`poll`](Self::poll).
pub struct ExecutiveLink {
    wake: Listener<Ipc>,
    node: Arc<Node<Ipc>>,
    peers: Vec<Peer>,
    operator: OperatorInbox,
    seq: u64,
    silence: Option<Duration>,
    supervised: Instant,
}

/// How often the executive reads its peers' heartbeats and, while one of them has not been
/// heard for this long, asks iceoryx2 to clean up dead nodes (which is what delivers the
/// notifier-dead event). The cleanup scans every node of the machine; a peer that sends
/// events or heartbeats is alive, so it stays off the event path while they flow.
pub const SUPERVISION_PERIOD: Duration = Duration::from_millis(50);

impl ExecutiveLink {
    /// Links to `architectures`. `silence`: report [`Fault::Silent`] after this long without
    /// anything from a peer (`None`: only dead processes are faults).
    pub fn new(
        node: Arc<Node<Ipc>>,
        architectures: &[&str],
        silence: Option<Duration>,
    ) -> Result<Self, Error> {
        let mut peers = Vec::new();
        for &a in architectures {
            let s = architecture_services(&node, a)?;
            peers.push(Peer {
                architecture: a.to_owned(),
                actions: s.actions.publisher_builder().create().map_err(port_err)?,
                actions_ready: s
                    .actions_ready
                    .notifier_builder()
                    .create()
                    .map_err(port_err)?,
                events: s.events.subscriber_builder().create().map_err(port_err)?,
                events_ready: s
                    .events_ready
                    .listener_builder()
                    .create()
                    .map_err(port_err)?,
                hello: s.hello.subscriber_builder().create().map_err(port_err)?,
                announced: None,
                heard: Instant::now(),
                unwoken: false,
                dead: false,
                silent: false,
                _services: s,
            });
        }
        let o = operator_services(&node)?;
        Ok(Self {
            wake: o.wake.listener_builder().create().map_err(port_err)?,
            operator: OperatorInbox {
                commands: o.commands.subscriber_builder().create().map_err(port_err)?,
                _services: o,
            },
            node,
            peers,
            seq: 0,
            silence,
            supervised: Instant::now(),
        })
    }

    /// Waits until every architecture has said hello (at most `timeout`), and returns what
    /// each provides, for the executive to bind a mission to (`mcs::bind`).
    pub fn providers(&mut self, timeout: Duration) -> Result<Vec<Provider>, Error> {
        let deadline = Instant::now() + timeout;
        loop {
            for p in &mut self.peers {
                while let Some(h) = p
                    .hello
                    .receive()
                    .map_err(|e| Error::iox("receiving hello", e))?
                {
                    p.announced = Some(*h);
                    p.heard = Instant::now();
                }
            }
            if self.peers.iter().all(|p| p.announced.is_some()) {
                break;
            }
            // An architecture that connected before this link hands its hello over when it
            // is asked (or at its next heartbeat).
            for p in self.peers.iter().filter(|p| p.announced.is_none()) {
                let _ = p.actions_ready.notify_with_custom_event_id(HELLO);
            }
            if Instant::now() >= deadline {
                return Err(Error::NotConnected(
                    self.peers
                        .iter()
                        .filter(|p| p.announced.is_none())
                        .map(|p| p.architecture.clone())
                        .collect(),
                ));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(self
            .peers
            .iter()
            .map(|p| Provider {
                architecture: p.architecture.clone(),
                primitives: p
                    .announced
                    .iter()
                    .flat_map(|h| h.primitives().map(str::to_owned))
                    .collect(),
            })
            .collect())
    }

    /// Sends `action` to architecture number `to` and wakes it.
    pub fn dispatch(&mut self, to: usize, action: ActionMsg) -> Result<(), Error> {
        self.send(to, action)?;
        self.flush()
    }

    /// Publishes `action` to architecture number `to` without waking it yet: a round's
    /// actions go out together and each architecture is woken once, by
    /// [`flush`](Self::flush) (on one core, a wake-up per action would switch to the
    /// architecture and back for each).
    pub fn send(&mut self, to: usize, mut action: ActionMsg) -> Result<(), Error> {
        let peer = self
            .peers
            .get_mut(to)
            .ok_or(Error::NoSuchArchitecture(to))?;
        if peer.dead {
            return Err(Error::PeerDead(peer.architecture.clone()));
        }
        self.seq += 1;
        action.seq = self.seq;
        peer.actions
            .send_copy(action)
            .map_err(|e| Error::iox("publishing", e))?;
        peer.unwoken = true;
        Ok(())
    }

    /// Wakes every architecture that was [sent](Self::send) actions since the last flush.
    pub fn flush(&mut self) -> Result<(), Error> {
        for p in self.peers.iter_mut().filter(|p| p.unwoken) {
            p.unwoken = false;
            p.actions_ready
                .notify_with_custom_event_id(DATA)
                .map_err(|e| Error::iox("waking the receiver", e))?;
        }
        Ok(())
    }

    /// Everything that arrived, without blocking: events in arrival order per peer, then
    /// faults, then operators' commands. It reads every listener (a lockstep scheduler calls
    /// this once per release) and supervises when it is time to.
    pub fn poll(&mut self, out: &mut Vec<Incoming>) -> Result<(), Error> {
        self.wake
            .try_wait(|_| {})
            .map_err(|e| Error::iox("draining wake-ups", e))?;
        self.listen(out)?;
        self.supervise(out)?;
        self.collect(out)
    }

    /// Reads each live peer's listener: its heartbeats, or its death.
    fn listen(&mut self, out: &mut Vec<Incoming>) -> Result<(), Error> {
        let now = Instant::now();
        for p in &mut self.peers {
            p.listen(now, out)?;
        }
        Ok(())
    }

    /// Every [`SUPERVISION_PERIOD`]: reads the peers' listeners and, if a live one has not
    /// been heard for that long, cleans up dead nodes and reads them again.
    fn supervise(&mut self, out: &mut Vec<Incoming>) -> Result<(), Error> {
        let now = Instant::now();
        if now.duration_since(self.supervised) < SUPERVISION_PERIOD {
            return Ok(());
        }
        self.supervised = now;
        // The executive's own heartbeat: an architecture that stops hearing it (a lost link)
        // may take its own safety measures.
        for p in self.peers.iter().filter(|p| !p.dead) {
            let _ = p.actions_ready.notify_with_custom_event_id(HEARTBEAT);
        }
        self.listen(out)?;
        let quiet = self
            .peers
            .iter()
            .any(|p| !p.dead && now.duration_since(p.heard) >= SUPERVISION_PERIOD);
        if quiet {
            let _ = self.node.try_cleanup_dead_nodes();
            self.listen(out)?;
        }
        Ok(())
    }

    /// Receives what every subscriber holds (no system call), and reports the peers that
    /// stayed silent too long.
    fn collect(&mut self, out: &mut Vec<Incoming>) -> Result<(), Error> {
        let now = Instant::now();
        for (i, p) in self.peers.iter_mut().enumerate() {
            while let Some(sample) = p
                .events
                .receive()
                .map_err(|e| Error::iox("receiving an event", e))?
            {
                p.heard = now;
                p.silent = false;
                out.push(Incoming::Event {
                    from: i,
                    event: *sample,
                });
            }
            let overdue = |p: &Peer| {
                !p.dead
                    && !p.silent
                    && self
                        .silence
                        .is_some_and(|l| now.duration_since(p.heard) > l)
            };
            if overdue(p) {
                // Its listener is read only every SUPERVISION_PERIOD: a heartbeat may wait.
                p.listen(now, out)?;
            }
            if overdue(p) {
                p.silent = true;
                out.push(Incoming::Fault(Fault::Silent {
                    architecture: p.architecture.clone(),
                    for_ms: now.duration_since(p.heard).as_millis() as u64,
                }));
            }
        }
        while let Some(m) = self
            .operator
            .commands
            .receive()
            .map_err(|e| Error::iox("receiving an operator command", e))?
        {
            if let Some(command) = m.command() {
                out.push(Incoming::Operator {
                    command,
                    who: m.who.as_str().to_owned(),
                });
            }
        }
        Ok(())
    }

    /// Sleeps until an architecture or an operator wakes the executive or `timeout` passes,
    /// then returns what arrived (no polling loop: the thread blocks in the kernel on the
    /// wake-up's listener). It wakes on its own in time to supervise and for the silence
    /// limit.
    pub fn wait(&mut self, timeout: Duration, out: &mut Vec<Incoming>) -> Result<(), Error> {
        // What is already queued needs no wait (and no system call to find).
        self.collect(out)?;
        if out.is_empty() {
            self.supervise(out)?;
        }
        if !out.is_empty() {
            return Ok(());
        }
        let now = Instant::now();
        let mut timeout =
            timeout.min((self.supervised + SUPERVISION_PERIOD).saturating_duration_since(now));
        if let Some(limit) = self.silence {
            for p in self.peers.iter().filter(|p| !p.dead && !p.silent) {
                timeout = timeout.min((p.heard + limit).saturating_duration_since(now));
            }
        }
        wait_at_most(&self.wake, |_| {}, timeout).map_err(|e| Error::iox("waiting", e))?;
        self.collect(out)
    }

    /// The architectures, in the order given.
    pub fn architectures(&self) -> impl Iterator<Item = &str> {
        self.peers.iter().map(|p| p.architecture.as_str())
    }

    /// Whether architecture `n` was seen dead.
    pub fn is_dead(&self, n: usize) -> bool {
        self.peers.get(n).is_some_and(|p| p.dead)
    }

    /// Whether architecture `n` has been silent for longer than the silence limit (it may
    /// be heard again).
    pub fn is_silent(&self, n: usize) -> bool {
        self.peers.get(n).is_some_and(|p| p.silent)
    }
}

/// Waits on `listener` for at most `timeout`. iceoryx2's `timed_wait` sets the socket's
/// receive timeout, whose resolution is a microsecond, and a receive timeout of zero means
/// none: a wait for less than a microsecond blocked until the next wake-up, possibly for ever
/// (an executive whose supervision or timer was due right then hung in CI). Such a wait only
/// takes what is there.
fn wait_at_most<F: FnMut(EventActivation)>(
    listener: &Listener<Ipc>,
    callback: F,
    timeout: Duration,
) -> Result<u64, ListenerWaitError> {
    if timeout < Duration::from_micros(1) {
        listener.try_wait(callback)
    } else {
        listener.timed_wait(callback, timeout)
    }
}

/// An architecture and the primitives it executes (from its [`Hello`], or given by an
/// in-process integration).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Provider {
    /// Its name (`vehicle`, `arm`).
    pub architecture: String,
    /// The primitives.
    pub primitives: Vec<String>,
}
