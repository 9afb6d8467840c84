//! The AAL's wake-ups that carry meaning across hosts, one way each, decided by where the
//! architecture lives (learnt from its hello and events):
//! - its heartbeats and its death (`events_ready`: [`aal::HEARTBEAT`], [`aal::DEAD`]) go from
//!   its host to the others, which notify them on their own `events_ready`;
//! - an executive's request for its hello ([`aal::HELLO`] on `actions_ready`) goes from the
//!   other hosts to its host, whose gateway answers with the hello it keeps;
//! - the executive's heartbeat ([`aal::HEARTBEAT`] on `actions_ready`) goes from the other
//!   hosts to its host, whose gateway notifies it there (the architecture's own safety
//!   measures on a lost link rest on it).
//!
//! A gateway never notifies what it forwards, so no wake-up comes back. It notifies
//! `events_ready` only once the architecture is known to be elsewhere: its notifier's death
//! (the gateway's) would otherwise read, on the architecture's own host, as the
//! architecture's.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use aal::{ArchitectureServices, DEAD, HEARTBEAT, HELLO, Hello};
use blackboard::Ipc;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventService;
use serde::{Deserialize, Serialize};
use zenoh::Wait;
use zenoh::sample::Locality;

use crate::pubsub::{declare_publisher, iox_err, send, zenoh_err};
use crate::{GatewayError, Location, Outbound, Routes, Shared};

/// What `aal/A/alive` carries.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub(crate) enum Alive {
    /// A heartbeat.
    Beat,
    /// The architecture's process died (its host's dead-node detection).
    Dead,
}

/// How long a local architecture may be unheard before the gateway cleans up dead nodes
/// (which is what delivers the notifier-dead event).
const QUIET: Duration = aal::SUPERVISION_PERIOD;
/// Hello requests forwarded at most this often per architecture (an executive asks every
/// few milliseconds while it waits).
const REQUEST_GAP: Duration = Duration::from_millis(20);

pub(crate) struct Signals {
    architecture: String,
    node: Arc<Node<Ipc>>,
    events_ready: Listener<Ipc>,
    actions_ready: Listener<Ipc>,
    alive: zenoh::pubsub::Publisher<'static>,
    hello_request: zenoh::pubsub::Publisher<'static>,
    hello: zenoh::pubsub::Publisher<'static>,
    executive: zenoh::pubsub::Publisher<'static>,
    heard: Instant,
    cleaned: Instant,
    asked: Option<Instant>,
    snapshot: u64,
}

impl Outbound for Signals {
    fn poll(&mut self, shared: &Shared) -> Result<(), GatewayError> {
        let here = shared.location(&self.architecture);
        let (mut beat, mut dead) = (false, false);
        self.events_ready
            .try_wait(|e| {
                beat |= e.id == HEARTBEAT;
                dead |= e.id == DEAD;
            })
            .map_err(iox_err("reading heartbeats"))?;
        let (mut asked, mut executive) = (false, false);
        self.actions_ready
            .try_wait(|e| {
                asked |= e.id == HELLO;
                executive |= e.id == HEARTBEAT;
            })
            .map_err(iox_err("reading hello requests"))?;
        let now = Instant::now();
        // A peer that (re)connected gets the hello again.
        let round = shared.snapshot_round();
        if round != self.snapshot {
            self.snapshot = round;
            if let Some(h) = shared.local_hello(&self.architecture) {
                answer(shared, &self.hello, h);
            }
        }
        if here == Location::Local {
            let tell = |a: Alive| send(shared, &self.alive, &self.architecture, &a, 1);
            if beat {
                self.heard = now;
                tell(Alive::Beat)?;
            }
            if dead {
                tell(Alive::Dead)?;
            }
            if now.duration_since(self.heard) >= QUIET && now.duration_since(self.cleaned) >= QUIET
            {
                self.cleaned = now;
                let _ = self.node.try_cleanup_dead_nodes();
            }
        } else {
            if asked
                && self
                    .asked
                    .is_none_or(|t| now.duration_since(t) >= REQUEST_GAP)
            {
                self.asked = Some(now);
                self.hello_request
                    .put(Vec::<u8>::new())
                    .wait()
                    .map_err(zenoh_err("asking for a hello"))?;
                shared.count(|c| c.sent += 1);
            }
            // The executive here heartbeats an architecture that is elsewhere.
            if executive {
                self.executive
                    .put(Vec::<u8>::new())
                    .wait()
                    .map_err(zenoh_err("sending the executive's heartbeat"))?;
                shared.count(|c| c.sent += 1);
            }
        }
        Ok(())
    }
}

/// The peers' side: notifies `events_ready` here (created once the architecture is known to
/// be elsewhere), and answers hello requests with the hello kept.
struct Inbound {
    node: Arc<Node<Ipc>>,
    notifier: Option<(Notifier<Ipc>, ArchitectureServices)>,
}

/// The heartbeat, death and hello-request routes of `architecture`; returns the outbound half
/// and the subscribers to keep.
pub(crate) fn signals(
    session: &zenoh::Session,
    shared: &Arc<Shared>,
    node: &Arc<Node<Ipc>>,
    architecture: &str,
    services: &ArchitectureServices,
) -> Result<Routes, GatewayError> {
    let alive_key = shared.key(&format!("aal/{architecture}/alive"));
    let executive_key = shared.key(&format!("aal/{architecture}/executive_alive"));
    let request_key = shared.key(&format!("aal/{architecture}/hello_request"));
    let hello_key = shared.key(&format!("aal/{architecture}/hello"));
    let listener = |s: &EventService<Ipc>| {
        s.listener_builder()
            .create()
            .map_err(iox_err("creating the gateway's listener"))
    };
    let out = Signals {
        architecture: architecture.to_owned(),
        node: Arc::clone(node),
        events_ready: listener(&services.events_ready)?,
        actions_ready: listener(&services.actions_ready)?,
        alive: declare_publisher(session, &alive_key, true)?,
        hello_request: declare_publisher(session, &request_key, true)?,
        hello: declare_publisher(session, &hello_key, true)?,
        executive: declare_publisher(session, &executive_key, true)?,
        heard: Instant::now(),
        cleaned: Instant::now(),
        asked: None,
        snapshot: 0,
    };
    let inbound = Mutex::new(Inbound {
        node: Arc::clone(node),
        notifier: None,
    });
    let (s, a, k) = (
        Arc::clone(shared),
        architecture.to_owned(),
        alive_key.clone(),
    );
    let alive_sub = session
        .declare_subscriber(alive_key)
        .allowed_origin(Locality::Remote)
        .callback(move |sample| {
            let payload = sample.payload().to_bytes();
            s.count(|c| c.bytes_received += payload.len() as u64);
            let alive: Alive = match postcard::from_bytes(&payload) {
                Ok(x) => x,
                Err(e) => return s.malformed(&k, &e.to_string()),
            };
            if !s.seen_elsewhere(&a) {
                return s.count(|c| c.refused += 1);
            }
            let mut i = inbound.lock().unwrap_or_else(|e| e.into_inner());
            if i.notifier.is_none() {
                let made = aal::architecture_services(&i.node, &a)
                    .map_err(|e| e.to_string())
                    .and_then(|services| {
                        let n = services
                            .events_ready
                            .notifier_builder()
                            .create()
                            .map_err(|e| e.to_string())?;
                        Ok((n, services))
                    });
                match made {
                    Ok(n) => i.notifier = Some(n),
                    Err(e) => return s.error(format!("a notifier for {a}'s heartbeats: {e}")),
                }
            }
            let id = match alive {
                Alive::Beat => HEARTBEAT,
                Alive::Dead => DEAD,
            };
            if let Some((n, _)) = &i.notifier {
                match n.notify_with_custom_event_id(id) {
                    Ok(_) => s.count(|c| c.received += 1),
                    Err(e) => s.error(format!("notifying {a}'s heartbeat here: {e}")),
                }
            }
        })
        .wait()
        .map_err(zenoh_err("subscribing"))?;
    let hello_pub = declare_publisher(session, &hello_key, true)?;
    let (s, a) = (Arc::clone(shared), architecture.to_owned());
    let request_sub = session
        .declare_subscriber(request_key)
        .allowed_origin(Locality::Remote)
        .callback(move |_| {
            let Some(hello) = s.local_hello(&a) else {
                return;
            };
            answer(&s, &hello_pub, hello);
        })
        .wait()
        .map_err(zenoh_err("subscribing"))?;
    // The executive's heartbeat, for an architecture that lives here.
    let notifier = services
        .actions_ready
        .notifier_builder()
        .create()
        .map_err(iox_err("creating the gateway's notifier"))?;
    let (s, a) = (Arc::clone(shared), architecture.to_owned());
    let executive_sub = session
        .declare_subscriber(executive_key)
        .allowed_origin(Locality::Remote)
        .callback(move |sample| {
            s.count(|c| c.bytes_received += sample.payload().len() as u64);
            if s.location(&a) != Location::Local {
                return;
            }
            match notifier.notify_with_custom_event_id(HEARTBEAT) {
                Ok(_) => s.count(|c| c.received += 1),
                Err(e) => s.error(format!("notifying the executive's heartbeat to {a}: {e}")),
            }
        })
        .wait()
        .map_err(zenoh_err("subscribing"))?;
    Ok((Box::new(out), vec![alive_sub, request_sub, executive_sub]))
}

/// Sends the kept `hello` to the peers (as the hello route does: a batch of one).
pub(crate) fn answer(shared: &Shared, publisher: &zenoh::pubsub::Publisher<'static>, hello: Hello) {
    if let Err(e) = send(shared, publisher, "a hello", [hello].as_slice(), 1) {
        shared.error(format!("answering a hello request: {e}"));
    }
}
