//! Publish-subscribe services carried both ways: what a local publisher sent goes to the peers
//! (each poll's samples in one Zenoh message, in order), what a peer sent is published here by
//! the gateway's own publisher, whose samples the gateway never sends back (iceoryx2 names
//! every sample's publisher).

use std::sync::{Arc, Mutex};

use blackboard::Ipc;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventService;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubService;
use serde::Serialize;
use serde::de::DeserializeOwned;
use zenoh::Wait;
use zenoh::sample::Locality;

use crate::{GatewayError, Outbound, Shared};

/// A route's outbound half and the Zenoh subscriber of its inbound half.
pub(crate) type Route = (Box<dyn Outbound>, zenoh::pubsub::Subscriber<()>);

/// What the gateway can carry on a publish-subscribe service.
pub(crate) trait Msg:
    Copy + std::fmt::Debug + ZeroCopySend + Serialize + DeserializeOwned + Send + Sync + 'static
{
}
impl<T> Msg for T where
    T: Copy + std::fmt::Debug + ZeroCopySend + Serialize + DeserializeOwned + Send + Sync + 'static
{
}

/// A hook on each message: `false` drops it (the gateway's bookkeeping of where an
/// architecture lives rides on its hellos and events).
pub(crate) type Hook<T> = Box<dyn Fn(&Shared, &T) -> bool + Send + Sync>;

/// How a route behaves.
pub(crate) struct RouteSpec<T> {
    /// The key expression's tail (after the namespace).
    pub key: String,
    /// Notified with [`aal::DATA`] after a peer's messages are published here.
    pub wake: Option<Notifier<Ipc>>,
    /// Called on each local message before it is sent.
    pub outgoing: Option<Hook<T>>,
    /// Called on each peer's message before it is published here.
    pub incoming: Option<Hook<T>>,
    /// The AAL's messages are latency-critical and must not be lost; readings and commands
    /// are superseded by the next.
    pub critical: bool,
    /// A service with history (the hellos): the gateway's publisher hands it to subscribers
    /// that connect after it published.
    pub history: bool,
    /// The operators' commands: what is sent carries this gateway's operator token
    /// ([`crate::GatewayConfig::operator_token`]); what comes is published here only if it
    /// carries the same, and refused otherwise.
    pub guarded: bool,
}

/// A guarded route's batch on the link: the sender's token, if it has one, and the messages.
#[derive(serde::Serialize, serde::Deserialize)]
struct Guarded<'a, T> {
    token: Option<&'a str>,
    batch: Vec<T>,
}

/// Puts `bytes` (carrying `messages` messages) on `publisher` and counts them.
pub(crate) fn put(
    shared: &Shared,
    publisher: &zenoh::pubsub::Publisher<'static>,
    bytes: Vec<u8>,
    messages: u64,
) -> Result<(), GatewayError> {
    let n = bytes.len() as u64;
    publisher.put(bytes).wait().map_err(zenoh_err("sending"))?;
    shared.count(|c| {
        c.sent += messages;
        c.bytes_sent += n;
    });
    Ok(())
}

/// Encodes `value` for the link (postcard) and [`put`]s it.
pub(crate) fn send<T: Serialize + ?Sized>(
    shared: &Shared,
    publisher: &zenoh::pubsub::Publisher<'static>,
    key: &str,
    value: &T,
    messages: u64,
) -> Result<(), GatewayError> {
    let bytes = postcard::to_allocvec(value).map_err(|e| GatewayError::Encode {
        key: key.to_owned(),
        reason: e.to_string(),
    })?;
    put(shared, publisher, bytes, messages)
}

pub(crate) fn zenoh_err(what: &'static str) -> impl Fn(zenoh::Error) -> GatewayError {
    move |e| GatewayError::Zenoh {
        what,
        reason: e.to_string(),
    }
}

pub(crate) fn iox_err<E: std::error::Error + Send + Sync + 'static>(
    what: &'static str,
) -> impl Fn(E) -> GatewayError {
    move |e| GatewayError::Iox {
        what,
        source: blackboard::IoxError::new(e),
    }
}

struct Out<T: Msg> {
    subscriber: Subscriber<Ipc, T, ()>,
    own: iceoryx2::identifiers::UniquePublisherId,
    publisher: zenoh::pubsub::Publisher<'static>,
    outgoing: Option<Hook<T>>,
    batch: Vec<T>,
    key: String,
    inbound: Arc<Mutex<In<T>>>,
    history: bool,
    guarded: bool,
}

impl<T: Msg> Outbound for Out<T> {
    fn poll(&mut self, shared: &Shared) -> Result<(), GatewayError> {
        if self.history {
            let i = self.inbound.lock().unwrap_or_else(|e| e.into_inner());
            let _ = i.publisher.update_connections();
        }
        self.batch.clear();
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(iox_err("receiving a local message"))?
        {
            if sample.origin() == self.own {
                continue;
            }
            let m = *sample;
            if self.outgoing.as_ref().is_none_or(|h| h(shared, &m)) {
                self.batch.push(m);
            }
        }
        if self.batch.is_empty() {
            return Ok(());
        }
        let n = self.batch.len() as u64;
        if self.guarded {
            let g = Guarded {
                token: shared.operator_token.as_ref().map(aal::AccessToken::secret),
                batch: std::mem::take(&mut self.batch),
            };
            send(shared, &self.publisher, &self.key, &g, n)?;
            self.batch = g.batch;
        } else {
            send(shared, &self.publisher, &self.key, &self.batch, n)?;
        }
        Ok(())
    }
}

struct In<T: Msg> {
    publisher: Publisher<Ipc, T, ()>,
    wake: Option<Notifier<Ipc>>,
    incoming: Option<Hook<T>>,
    guarded: bool,
}

impl<T: Msg> In<T> {
    /// The batch a peer sent, if it may be published here.
    fn unpack(&self, shared: &Shared, key: &str, payload: &[u8]) -> Option<Vec<T>> {
        let decoded = if self.guarded {
            postcard::from_bytes::<Guarded<T>>(payload).map(|g| {
                let admitted = match (&shared.operator_token, g.token) {
                    (Some(mine), Some(theirs)) => mine.matches(theirs.as_bytes()),
                    _ => false,
                };
                (admitted, g.batch)
            })
        } else {
            postcard::from_bytes::<Vec<T>>(payload).map(|b| (true, b))
        };
        match decoded {
            Ok((true, batch)) => Some(batch),
            Ok((false, batch)) => {
                shared.count(|c| c.refused += batch.len() as u64);
                shared.error(format!(
                    "{} message(s) on {key} refused: {}",
                    batch.len(),
                    if shared.operator_token.is_some() {
                        "they do not carry this host's operator token"
                    } else {
                        "this host takes no operator commands from other hosts (no operator token given)"
                    }
                ));
                None
            }
            Err(e) => {
                shared.malformed(key, &e.to_string());
                None
            }
        }
    }

    fn deliver(&self, shared: &Shared, key: &str, payload: &[u8]) {
        let Some(batch) = self.unpack(shared, key, payload) else {
            return;
        };
        let mut published = 0u64;
        for m in batch {
            if !self.incoming.as_ref().is_none_or(|h| h(shared, &m)) {
                shared.count(|c| c.refused += 1);
                continue;
            }
            match self.publisher.send_copy(m) {
                Ok(_) => published += 1,
                Err(e) => shared.error(format!("publishing {key} here: {e}")),
            }
        }
        if published > 0 {
            shared.count(|c| c.received += published);
            if let Some(w) = &self.wake
                && let Err(e) = w.notify_with_custom_event_id(aal::DATA)
            {
                shared.error(format!("waking the receiver of {key}: {e}"));
            }
        }
    }
}

/// A notifier of `service` for [`RouteSpec::wake`].
pub(crate) fn notifier(service: &EventService<Ipc>) -> Result<Notifier<Ipc>, GatewayError> {
    service
        .notifier_builder()
        .create()
        .map_err(iox_err("creating the gateway's notifier"))
}

/// Carries `service` both ways under `spec.key`: returns the outbound half (polled by the
/// gateway's thread) and the Zenoh subscriber that delivers the peers' messages (kept alive
/// by the gateway).
pub(crate) fn route<T: Msg>(
    session: &zenoh::Session,
    shared: &Arc<Shared>,
    service: &PubSubService<Ipc, T, ()>,
    spec: RouteSpec<T>,
) -> Result<Route, GatewayError> {
    let key = shared.key(&spec.key);
    let publisher = service
        .publisher_builder()
        .create()
        .map_err(iox_err("creating the gateway's publisher"))?;
    let subscriber = service
        .subscriber_builder()
        .create()
        .map_err(iox_err("creating the gateway's subscriber"))?;
    let own = publisher.id();
    let wake = spec.wake;
    let zpub = declare_publisher(session, &key, spec.critical)?;
    let inbound = Arc::new(Mutex::new(In {
        publisher,
        wake,
        incoming: spec.incoming,
        guarded: spec.guarded,
    }));
    let i = Arc::clone(&inbound);
    let s = Arc::clone(shared);
    let k = key.clone();
    let sub = session
        .declare_subscriber(key.clone())
        .allowed_origin(Locality::Remote)
        .callback(move |sample| {
            let payload = sample.payload().to_bytes();
            s.count(|c| c.bytes_received += payload.len() as u64);
            let i = i.lock().unwrap_or_else(|e| e.into_inner());
            i.deliver(&s, &k, &payload);
        })
        .wait()
        .map_err(zenoh_err("subscribing"))?;
    Ok((
        Box::new(Out {
            subscriber,
            own,
            publisher: zpub,
            outgoing: spec.outgoing,
            batch: Vec::new(),
            key,
            inbound,
            history: spec.history,
            guarded: spec.guarded,
        }),
        sub,
    ))
}

/// A Zenoh publisher: the AAL's messages reliable, blocking under congestion, real-time
/// priority and sent at once; the rest dropped under congestion (the next one supersedes).
pub(crate) fn declare_publisher(
    session: &zenoh::Session,
    key: &str,
    critical: bool,
) -> Result<zenoh::pubsub::Publisher<'static>, GatewayError> {
    use zenoh::qos::{CongestionControl, Priority};
    let b = session.declare_publisher(key.to_owned());
    let b = if critical {
        b.congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
    } else {
        b.congestion_control(CongestionControl::Drop)
            .priority(Priority::DataHigh)
    };
    b.wait().map_err(zenoh_err("declaring a publisher"))
}

/// How a service of byte slices is carried (the camera's frames, the mission's view): each
/// slice one Zenoh message, with its user header.
pub(crate) struct SliceSpec<H> {
    /// The key expression's tail (after the namespace).
    pub key: &'static str,
    /// The first allocation of the gateway's publisher (it grows for larger slices).
    pub initial_len: usize,
    /// Why a peer's slice is refused (`Err`), if it is.
    pub check: fn(&H, &[u8]) -> Result<(), &'static str>,
}

/// A header the gateway can carry with a slice.
pub(crate) trait SliceHeader: Msg + Default {}
impl<T: Msg + Default> SliceHeader for T {}

struct SlicesOut<H: SliceHeader> {
    subscriber: Subscriber<Ipc, [u8], H>,
    own: iceoryx2::identifiers::UniquePublisherId,
    publisher: zenoh::pubsub::Publisher<'static>,
    key: String,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Slice<'a, H> {
    header: H,
    #[serde(borrow)]
    bytes: &'a [u8],
}

impl<H: SliceHeader> Outbound for SlicesOut<H> {
    fn poll(&mut self, shared: &Shared) -> Result<(), GatewayError> {
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(iox_err("receiving a slice"))?
        {
            if sample.origin() == self.own {
                continue;
            }
            let slice = Slice {
                header: *sample.user_header(),
                bytes: sample.payload(),
            };
            send(shared, &self.publisher, &self.key, &slice, 1)?;
        }
        Ok(())
    }
}

/// Carries a service of byte slices both ways, dropped under congestion (the next one
/// supersedes a frame; the mission's view asks for its story when it sees a gap).
pub(crate) fn slices<H: SliceHeader>(
    session: &zenoh::Session,
    shared: &Arc<Shared>,
    service: &PubSubService<Ipc, [u8], H>,
    spec: SliceSpec<H>,
) -> Result<Route, GatewayError> {
    let key = shared.key(spec.key);
    let publisher = service
        .publisher_builder()
        .initial_max_slice_len(spec.initial_len)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(iox_err("creating the gateway's slice publisher"))?;
    let subscriber = service
        .subscriber_builder()
        .create()
        .map_err(iox_err("creating the gateway's slice subscriber"))?;
    let own = publisher.id();
    let zpub = declare_publisher(session, &key, false)?;
    let publisher = Mutex::new(publisher);
    let s = Arc::clone(shared);
    let k = key.clone();
    let check = spec.check;
    let sub = session
        .declare_subscriber(key.clone())
        .allowed_origin(Locality::Remote)
        .callback(move |sample| {
            let payload = sample.payload().to_bytes();
            s.count(|c| c.bytes_received += payload.len() as u64);
            let slice: Slice<H> = match postcard::from_bytes(&payload) {
                Ok(f) => f,
                Err(e) => return s.malformed(&k, &e.to_string()),
            };
            let h = slice.header;
            if let Err(why) = check(&h, slice.bytes) {
                return s.malformed(&k, why);
            }
            let p = publisher.lock().unwrap_or_else(|e| e.into_inner());
            let sent = p
                .loan_slice_uninit(slice.bytes.len())
                .map_err(|e| e.to_string())
                .and_then(|mut sample| {
                    *sample.user_header_mut() = h;
                    sample
                        .write_from_slice(slice.bytes)
                        .send()
                        .map_err(|e| e.to_string())
                });
            match sent {
                Ok(_) => s.count(|c| c.received += 1),
                Err(e) => s.error(format!("publishing {k} here: {e}")),
            }
        })
        .wait()
        .map_err(zenoh_err("subscribing to slices"))?;
    Ok((
        Box::new(SlicesOut {
            subscriber,
            own,
            publisher: zpub,
            key,
        }),
        sub,
    ))
}
