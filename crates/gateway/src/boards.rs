//! Blackboard records carried to the hosts that read them. A producer is either *local* (a
//! live writer here that is not the gateway: its entries are read every poll and each new
//! record is sent) or *mirrored* (its writer is on a peer: the gateway becomes the one writer
//! of a copy here, written with the origin's header — stamp, sequence, incarnation — so that
//! readers cannot tell the copy from the original but by its latency). A mirror writes a
//! record only if it is newer than the last one of the same incarnation: after a loss and a
//! reconnection the stream resumes with no record written twice or out of order. A peer that
//! (re)connects is sent every local entry's latest record.
//!
//! The simulator's truth carries the `CLOCK_MONOTONIC` epoch of its host (the mission
//! clock's zero); the mirror writes it on this host's clock, with the offset measured to the
//! record's origin (`clock`), and holds the truth back until one is measured.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use blackboard::schema::{NAV, NavRecord, SIM, TARGET, TRUTH, TargetRecord, TruthRecord, VEHICLE};
use blackboard::{
    BoardReader, BoardWriter, Header, Ipc, Key, Producer, ProducerBuilder, Stamped, State,
    WriterState,
};
use iceoryx2::prelude::*;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use zenoh::Wait;
use zenoh::sample::Locality;

use crate::pubsub::{declare_publisher, put, zenoh_err};
use crate::{GatewayError, Outbound, Routes, Shared};

/// How often a producer not known yet is looked for here.
const PROBE: Duration = Duration::from_millis(250);
/// How often a local producer's writer is checked (it may have restarted).
const CHECK: Duration = Duration::from_secs(1);

/// A record on the link.
#[derive(Serialize, Deserialize)]
#[serde(bound = "T: Serialize + DeserializeOwned")]
struct Record<T: State> {
    /// The sending gateway's Zenoh id (whose clock the record's epochs are on).
    origin: String,
    stamped: Stamped<T>,
}

/// One entry of a carried producer.
trait Entry: Send {
    fn declare(&self, b: ProducerBuilder) -> ProducerBuilder;
    fn take_writer(&mut self, p: &mut Producer) -> Result<(), blackboard::Error>;
    fn open_reader(&mut self, node: &Arc<Node<Ipc>>, producer: &str) -> bool;
    /// The record to send, if it changed since the last sent (or `again`).
    fn poll(&mut self, shared: &Shared, again: bool) -> Option<Vec<u8>>;
    /// Writes a peer's record into the mirror.
    fn deliver(&mut self, shared: &Shared, payload: &[u8]);
    fn check_writer(&mut self) -> bool;
    fn key(&self) -> &str;
}

struct Typed<T: State> {
    key: Key<T>,
    name: String,
    reader: Option<BoardReader<T>>,
    sent: Option<Header>,
    writer: Option<BoardWriter<T>>,
    written: Option<Header>,
    /// Puts a peer's value on this host's clock (the truth's epoch), given the peer's offset.
    clock: Option<fn(&mut T, i64)>,
}

impl<T: State + Serialize + DeserializeOwned> Entry for Typed<T> {
    fn declare(&self, b: ProducerBuilder) -> ProducerBuilder {
        b.entry(self.key)
    }

    fn take_writer(&mut self, p: &mut Producer) -> Result<(), blackboard::Error> {
        self.writer = Some(p.writer(self.key)?);
        Ok(())
    }

    fn open_reader(&mut self, node: &Arc<Node<Ipc>>, producer: &str) -> bool {
        match BoardReader::open(Arc::clone(node), producer, self.key, u64::MAX) {
            Ok(r) if r.read(0).writer() == WriterState::Alive => {
                self.reader = Some(r);
                true
            }
            _ => false,
        }
    }

    fn poll(&mut self, shared: &Shared, again: bool) -> Option<Vec<u8>> {
        let r = self.reader.as_ref()?.read(0);
        let header = *r.header();
        if header.seq == 0 || (!again && self.sent == Some(header)) {
            return None;
        }
        self.sent = Some(header);
        let record = Record {
            origin: shared.zid.clone(),
            stamped: Stamped {
                header,
                value: *r.value(),
            },
        };
        postcard::to_allocvec(&record).ok()
    }

    fn deliver(&mut self, shared: &Shared, payload: &[u8]) {
        let mut record: Record<T> = match postcard::from_bytes(payload) {
            Ok(r) => r,
            Err(e) => return shared.malformed(&self.name, &e.to_string()),
        };
        let h = record.stamped.header;
        if let Some(w) = self.written
            && w.incarnation == h.incarnation
            && h.seq <= w.seq
        {
            return shared.count(|c| c.stale += 1);
        }
        if let Some(adjust) = self.clock {
            let Some(offset) = shared.offset(&record.origin) else {
                return shared.count(|c| c.waiting_clock += 1);
            };
            adjust(&mut record.stamped.value, offset);
        }
        let Some(w) = self.writer.as_mut() else {
            return;
        };
        w.relay(record.stamped);
        self.written = Some(h);
        shared.count(|c| c.received += 1);
    }

    fn check_writer(&mut self) -> bool {
        self.reader
            .as_mut()
            .is_some_and(|r| r.check_writer().is_ok_and(|s| s != WriterState::Gone))
    }

    fn key(&self) -> &str {
        &self.name
    }
}

fn typed<T: State + Serialize + DeserializeOwned>(
    producer: &str,
    key: Key<T>,
    clock: Option<fn(&mut T, i64)>,
) -> Box<dyn Entry> {
    Box::new(Typed {
        key,
        name: format!("bb/{producer}/{}", key.name),
        reader: None,
        sent: None,
        writer: None,
        written: None,
        clock,
    })
}

fn truth_on_our_clock(t: &mut TruthRecord, offset: i64) {
    t.epoch = crate::clock::to_ours(t.epoch, offset);
}

enum Mode {
    /// Neither a local writer nor a peer's records seen yet.
    Unknown { probed: Option<Instant> },
    /// The writer is here: its records are sent.
    Local { checked: Instant },
    /// The writer is on a peer: the gateway writes the copy (its producer kept for as long).
    Mirror { _producer: Producer },
}

/// One carried producer.
struct Board {
    producer: &'static str,
    entries: Vec<Box<dyn Entry>>,
    publishers: Vec<zenoh::pubsub::Publisher<'static>>,
    mode: Mode,
}

/// The carried producers: the vehicle's navigation and target, the simulator's truth.
pub(crate) struct Boards {
    node: Arc<Node<Ipc>>,
    boards: Arc<Mutex<Vec<Board>>>,
    snapshot: u64,
}

impl Outbound for Boards {
    fn poll(&mut self, shared: &Shared) -> Result<(), GatewayError> {
        let round = shared.snapshot_round();
        let again = round != self.snapshot;
        self.snapshot = round;
        let mut boards = self.boards.lock().unwrap_or_else(|e| e.into_inner());
        let now = Instant::now();
        for b in boards.iter_mut() {
            match &mut b.mode {
                Mode::Unknown { probed } => {
                    if probed.is_some_and(|t| now.duration_since(t) < PROBE) {
                        continue;
                    }
                    *probed = Some(now);
                    let producer = b.producer;
                    if b.entries
                        .iter_mut()
                        .all(|e| e.open_reader(&self.node, producer))
                    {
                        b.mode = Mode::Local { checked: now };
                    }
                    continue;
                }
                Mode::Local { checked } => {
                    if now.duration_since(*checked) >= CHECK {
                        *checked = now;
                        // A writer gone for good leaves the records stale; one that restarted
                        // is followed by the reader.
                        for e in &mut b.entries {
                            e.check_writer();
                        }
                    }
                }
                Mode::Mirror { .. } => continue,
            }
            for (e, p) in b.entries.iter_mut().zip(&b.publishers) {
                if let Some(bytes) = e.poll(shared, again) {
                    put(shared, p, bytes, 1)?;
                }
            }
        }
        Ok(())
    }
}

/// The board routes; returns the outbound half and the subscribers to keep.
pub(crate) fn boards(
    session: &zenoh::Session,
    shared: &Arc<Shared>,
    node: &Arc<Node<Ipc>>,
) -> Result<Routes, GatewayError> {
    let list: Vec<(&'static str, Vec<Box<dyn Entry>>)> = vec![
        (
            VEHICLE,
            vec![
                typed::<NavRecord>(VEHICLE, NAV, None),
                typed::<TargetRecord>(VEHICLE, TARGET, None),
            ],
        ),
        (
            SIM,
            vec![typed::<TruthRecord>(SIM, TRUTH, Some(truth_on_our_clock))],
        ),
    ];
    let mut boards = Vec::new();
    for (producer, entries) in list {
        let publishers = entries
            .iter()
            .map(|e| declare_publisher(session, &shared.key(e.key()), false))
            .collect::<Result<Vec<_>, _>>()?;
        boards.push(Board {
            producer,
            entries,
            publishers,
            mode: Mode::Unknown { probed: None },
        });
    }
    let boards = Arc::new(Mutex::new(boards));
    let mut subs = Vec::new();
    let n = boards.lock().unwrap_or_else(|e| e.into_inner()).len();
    for bi in 0..n {
        let keys: Vec<String> = {
            let b = boards.lock().unwrap_or_else(|e| e.into_inner());
            b[bi].entries.iter().map(|e| e.key().to_owned()).collect()
        };
        for (ei, key) in keys.into_iter().enumerate() {
            let (s, all, node) = (Arc::clone(shared), Arc::clone(&boards), Arc::clone(node));
            let sub = session
                .declare_subscriber(shared.key(&key))
                .allowed_origin(Locality::Remote)
                .callback(move |sample| {
                    let payload = sample.payload().to_bytes();
                    s.count(|c| c.bytes_received += payload.len() as u64);
                    let mut boards = all.lock().unwrap_or_else(|e| e.into_inner());
                    let b = &mut boards[bi];
                    if !mirror(&s, &node, b) {
                        return;
                    }
                    b.entries[ei].deliver(&s, &payload);
                })
                .wait()
                .map_err(zenoh_err("subscribing to records"))?;
            subs.push(sub);
        }
    }
    Ok((
        Box::new(Boards {
            node: Arc::clone(node),
            boards,
            snapshot: 0,
        }),
        subs,
    ))
}

/// Makes `b` a mirror if it is not known yet; `false` if its writer is here (a peer's records
/// for a producer that lives here are refused).
fn mirror(shared: &Shared, node: &Arc<Node<Ipc>>, b: &mut Board) -> bool {
    match b.mode {
        Mode::Mirror { .. } => return true,
        Mode::Local { .. } => {
            shared.count(|c| c.refused += 1);
            return false;
        }
        Mode::Unknown { .. } => {}
    }
    let mut builder = ProducerBuilder::new(Arc::clone(node), b.producer);
    for e in &b.entries {
        builder = e.declare(builder);
    }
    let made = builder.create().and_then(|mut p| {
        for e in &mut b.entries {
            e.take_writer(&mut p)?;
        }
        Ok(p)
    });
    match made {
        Ok(p) => {
            b.mode = Mode::Mirror { _producer: p };
            true
        }
        Err(blackboard::Error::WriterAlive { .. }) => {
            // Its writer is here after all: the next poll reads it.
            shared.count(|c| c.refused += 1);
            false
        }
        Err(e) => {
            shared.error(format!("mirroring the {} blackboard: {e}", b.producer));
            false
        }
    }
}
