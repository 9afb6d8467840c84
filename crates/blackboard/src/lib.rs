//! Typed, versioned state shared through iceoryx2 blackboards.
//!
//! - One blackboard per **producer** (vehicle navigation and status, arm state and
//!   perceptions, simulator ground truth): iceoryx2 allows exactly one writer per blackboard
//!   service, and the one-producer rule is also what keeps the data flow of the design one-way.
//! - Every value is a [`Stamped`]: a [`Header`] (timestamp on the producer's clock, sequence
//!   number, writer incarnation) and the `#[repr(C)]` value, written as one seqlocked entry, so
//!   a reader never sees the stamp of one update with the value of another.
//! - Readers ([`BoardReader`]) tell a fresh value from a stale one ([`Freshness`]), see when
//!   the writer is gone ([`WriterState::Gone`]: its process died or dropped the writer) and
//!   follow a restarted writer ([`WriterState::Restarted`]).
//!
//! # Restarting a writer (upstream bug iceoryx2#2008)
//! In iceoryx2 0.9.3 and 0.10.0 a writer killed while holding an entry handle leaves the
//! handle claimed for as long as the service lives: a new writer's `entry()` fails with
//! `HandleAlreadyExists`, and the service lives on while any reader holds it. So a producer
//! lives in *generations*: service `rauvi/bb/<producer>/g<N>`. A new writer first refuses to
//! start if any generation has a live writer, then takes the first generation it can write
//! (creating it, or reusing one whose handles are free), and readers that find their writer
//! gone look for a generation with a live writer and move there, releasing the old one
//! (which iceoryx2 then removes).

#![deny(unsafe_code)]

mod domain;
#[cfg(feature = "test-harness")]
pub mod harness;
pub mod schema;

use mission::Nanos;
use std::marker::PhantomData;
use std::sync::Arc;

use iceoryx2::port::reader::Reader as IoxReader;
use iceoryx2::port::reader::{BlackboardValue, EntryHandle, EntryHandleError};
use iceoryx2::port::writer::{EntryHandleMut, Writer as IoxWriter};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::blackboard::{BlackboardCreateError, BlackboardOpenError};
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::blackboard::PortFactory;

pub use domain::{DEFAULT_PREFIX, Domain, Isolated, PREFIX_ENV, ROLE_ENV};
pub use iceoryx2::prelude::ZeroCopySend;

/// The iceoryx2 service variant rauvi uses: inter-process, with ports that may move between
/// threads (the real-time scheduler runs each task on its own thread).
pub type Ipc = iceoryx2::service::ipc_threadsafe::Service;

/// Keys inside a producer's blackboard.
pub type KeyId = u64;

/// The most generations a producer goes through while old ones are still held by readers.
pub const MAX_GENERATIONS: u32 = 32;

/// Readers per generation (each [`BoardReader`] is one).
pub const MAX_READERS: usize = 64;

/// What comes with every value.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct Header {
    /// When the value was true, on the producer's clock.
    pub stamp: Nanos,
    /// 1 for the first update of this entry by this writer, then +1 per update; 0 = never
    /// written.
    pub seq: u64,
    /// The writer incarnation: changes when the producer restarts.
    pub incarnation: u64,
}

/// A value with its header, as stored in the blackboard.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct Stamped<T: ZeroCopySend> {
    /// Stamp, sequence number, writer.
    pub header: Header,
    /// The state.
    pub value: T,
}

/// Values a blackboard can hold.
pub trait State: Copy + Default + ZeroCopySend + Send + Sync + 'static {}
impl<T: Copy + Default + ZeroCopySend + Send + Sync + 'static> State for T {}

/// A typed key: which entry of a producer's blackboard, and what it holds.
#[derive(Debug)]
pub struct Key<T> {
    /// The entry's id.
    pub id: KeyId,
    /// A name for messages.
    pub name: &'static str,
    _value: PhantomData<fn() -> T>,
}

impl<T> Clone for Key<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Key<T> {}

impl<T> Key<T> {
    /// The key `id`, called `name` in messages.
    pub const fn new(id: KeyId, name: &'static str) -> Self {
        Self {
            id,
            name,
            _value: PhantomData,
        }
    }
}

/// Errors.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A domain prefix that iceoryx2 cannot use as a file-name prefix.
    #[error("`{0}` is not a domain prefix: use 1 to 32 letters, digits or `_`")]
    Prefix(String),
    /// A producer name that cannot be part of a service name.
    #[error("`{0}` is not a producer name: use letters, digits, `_` and `-`")]
    ProducerName(String),
    /// A second writer for a producer whose writer is alive.
    #[error("producer `{producer}` already has a live writer (generation {generation})")]
    WriterAlive {
        /// The producer.
        producer: String,
        /// Where its writer is.
        generation: u32,
    },
    /// No producer of this name.
    #[error("no producer `{0}` in this domain (is its process running?)")]
    NoProducer(String),
    /// The producer has no such key, or it holds another type.
    #[error(
        "producer `{producer}` has no entry `{key}` (id {id}) of type {ty}: the reader and the writer disagree on the layout"
    )]
    NoEntry {
        /// The producer.
        producer: String,
        /// The key's name.
        key: &'static str,
        /// The key's id.
        id: KeyId,
        /// The expected type.
        ty: &'static str,
    },
    /// Two entries of one producer with the same id.
    #[error("producer `{producer}` declares key id {id} twice")]
    DuplicateKey {
        /// The producer.
        producer: String,
        /// The id.
        id: KeyId,
    },
    /// Every generation is held.
    #[error(
        "producer `{0}` has no free generation: {MAX_GENERATIONS} old ones are still held by readers"
    )]
    Generations(String),
    /// A second writer for one entry of a producer.
    #[error("entry `{key}` of producer `{producer}` already has its writer")]
    EntryTaken {
        /// The producer.
        producer: String,
        /// The entry.
        key: &'static str,
    },
    /// Something iceoryx2 refused.
    #[error("iceoryx2: {what}: {source}")]
    Iox {
        /// What was being done.
        what: &'static str,
        /// iceoryx2's error, kept as the source.
        #[source]
        source: IoxError,
    },
}

impl Error {
    fn iox<E: std::error::Error + Send + Sync + 'static>(what: &'static str, e: E) -> Self {
        Error::Iox {
            what,
            source: IoxError::new(e),
        }
    }
}

/// An error iceoryx2 returned, kept whole as the source of ours (`Error::source` reaches it
/// and what caused it). Cheap to clone; two are equal when they say the same.
#[derive(Clone)]
pub struct IoxError(std::sync::Arc<dyn std::error::Error + Send + Sync>);

impl IoxError {
    /// Wraps iceoryx2's error.
    pub fn new<E: std::error::Error + Send + Sync + 'static>(e: E) -> Self {
        Self(std::sync::Arc::new(e))
    }
    /// iceoryx2's error.
    pub fn inner(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        &*self.0
    }
}

impl std::fmt::Debug for IoxError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&*self.0, f)
    }
}

impl std::fmt::Display for IoxError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(&*self.0, f)
    }
}

impl std::error::Error for IoxError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

impl PartialEq for IoxError {
    fn eq(&self, other: &Self) -> bool {
        self.to_string() == other.to_string()
    }
}

impl Eq for IoxError {}

fn service_name(producer: &str, generation: u32) -> Result<ServiceName, Error> {
    ServiceName::new(&format!("rauvi/bb/{producer}/g{generation}"))
        .map_err(|e| Error::iox("service name", e))
}

fn check_producer(producer: &str) -> Result<(), Error> {
    let ok = !producer.is_empty()
        && producer.len() <= 64
        && producer
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(Error::ProducerName(producer.to_owned()))
    }
}

type Board = PortFactory<Ipc, KeyId>;

fn open(node: &Node<Ipc>, producer: &str, generation: u32) -> Result<Option<Board>, Error> {
    match node
        .service_builder(&service_name(producer, generation)?)
        .blackboard_opener::<KeyId>()
        .max_readers(1)
        .open()
    {
        Ok(board) => Ok(Some(board)),
        Err(BlackboardOpenError::DoesNotExist | BlackboardOpenError::IsMarkedForDestruction) => {
            Ok(None)
        }
        Err(e) => Err(Error::iox("opening a blackboard", e)),
    }
}

/// Writers alive in this board, after the node cleaned up dead nodes.
fn live_writers(board: &Board) -> usize {
    board.dynamic_config().number_of_writers()
}

/// The generation that has a live writer, if any.
fn find_live(node: &Node<Ipc>, producer: &str) -> Result<Option<(u32, Board)>, Error> {
    let _ = node.try_cleanup_dead_nodes();
    for generation in 0..MAX_GENERATIONS {
        if let Some(board) = open(node, producer, generation)?
            && live_writers(&board) > 0
        {
            return Ok(Some((generation, board)));
        }
    }
    Ok(None)
}

type Creator = iceoryx2::service::builder::blackboard::Creator<KeyId, Ipc>;
type Adder = Box<dyn Fn(Creator) -> Creator>;
/// Takes and releases an entry's handle: `false` if the entry is missing, of another type,
/// or still claimed by a dead writer (iceoryx2#2008).
type Probe = Box<dyn Fn(&IoxWriter<Ipc, KeyId>) -> bool>;

/// Declares a producer's entries, then creates its writer.
pub struct ProducerBuilder {
    node: Arc<Node<Ipc>>,
    producer: String,
    adders: Vec<Adder>,
    probes: Vec<Probe>,
    ids: Vec<KeyId>,
}

impl ProducerBuilder {
    /// The producer `producer` of `node`'s domain.
    pub fn new(node: Arc<Node<Ipc>>, producer: &str) -> Self {
        Self {
            node,
            producer: producer.to_owned(),
            adders: Vec::new(),
            probes: Vec::new(),
            ids: Vec::new(),
        }
    }

    /// An entry with its initial value (readers see it with `seq == 0`).
    pub fn entry<T: State>(mut self, key: Key<T>) -> Self {
        self.ids.push(key.id);
        self.adders.push(Box::new(move |c| {
            c.add::<Stamped<T>>(key.id, Stamped::default())
        }));
        self.probes
            .push(Box::new(move |w| w.entry::<Stamped<T>>(&key.id).is_ok()));
        self
    }

    /// Creates the writer: refuses if the producer has a live writer, otherwise takes the
    /// first generation it can write (see the crate docs on restarts).
    pub fn create(self) -> Result<Producer, Error> {
        check_producer(&self.producer)?;
        let mut ids = self.ids.clone();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::DuplicateKey {
                producer: self.producer,
                id: w[0],
            });
        }
        if let Some((generation, _)) = find_live(&self.node, &self.producer)? {
            return Err(Error::WriterAlive {
                producer: self.producer,
                generation,
            });
        }
        for generation in 0..MAX_GENERATIONS {
            let name = service_name(&self.producer, generation)?;
            let mut creator = self
                .node
                .service_builder(&name)
                .blackboard_creator::<KeyId>()
                .max_readers(MAX_READERS);
            for add in &self.adders {
                creator = add(creator);
            }
            let board = match creator.create() {
                Ok(board) => board,
                Err(
                    BlackboardCreateError::AlreadyExists
                    | BlackboardCreateError::IsBeingCreatedByAnotherInstance,
                ) => match open(&self.node, &self.producer, generation)? {
                    Some(board) => board,
                    None => continue,
                },
                Err(e) => return Err(Error::iox("creating a blackboard", e)),
            };
            let writer = match board.writer_builder().create() {
                Ok(writer) => writer,
                // A writer of this generation appeared since the check: it is alive.
                Err(iceoryx2::port::writer::WriterCreateError::ExceedsMaxSupportedWriters) => {
                    return Err(Error::WriterAlive {
                        producer: self.producer,
                        generation,
                    });
                }
                Err(e) => return Err(Error::iox("creating a writer", e)),
            };
            // Probe every entry: a generation whose dead writer still holds a handle
            // (iceoryx2#2008) or whose layout differs is skipped.
            let usable = self.probes.iter().all(|probe| probe(&writer));
            if !usable {
                continue;
            }
            let incarnation = (u64::from(std::process::id()) << 20)
                ^ (u64::from(generation) << 8)
                ^ (std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_nanos() as u64)
                    & 0xff_ffff_ffff);
            return Ok(Producer {
                inner: Arc::new(ProducerInner {
                    producer: self.producer,
                    generation,
                    incarnation: incarnation.max(1),
                    writer,
                    _board: board,
                    _node: self.node,
                }),
                claimed: Vec::new(),
            });
        }
        Err(Error::Generations(self.producer))
    }
}

struct ProducerInner {
    producer: String,
    generation: u32,
    incarnation: u64,
    writer: IoxWriter<Ipc, KeyId>,
    _board: Board,
    _node: Arc<Node<Ipc>>,
}

/// The one writer of a producer's blackboard.
pub struct Producer {
    inner: Arc<ProducerInner>,
    claimed: Vec<KeyId>,
}

impl std::fmt::Debug for Producer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Producer")
            .field("producer", &self.inner.producer)
            .field("generation", &self.inner.generation)
            .finish_non_exhaustive()
    }
}

impl Producer {
    /// The generation this writer writes.
    pub fn generation(&self) -> u32 {
        self.inner.generation
    }

    /// This writer's incarnation (in every header it writes).
    pub fn incarnation(&self) -> u64 {
        self.inner.incarnation
    }

    /// The writer of one entry (once per key).
    pub fn writer<T: State>(&mut self, key: Key<T>) -> Result<BoardWriter<T>, Error> {
        let no_entry = || Error::NoEntry {
            producer: self.inner.producer.clone(),
            key: key.name,
            id: key.id,
            ty: std::any::type_name::<T>(),
        };
        if self.claimed.contains(&key.id) {
            return Err(Error::EntryTaken {
                producer: self.inner.producer.clone(),
                key: key.name,
            });
        }
        let handle = self
            .inner
            .writer
            .entry::<Stamped<T>>(&key.id)
            .map_err(|_| no_entry())?;
        self.claimed.push(key.id);
        Ok(BoardWriter {
            handle,
            seq: 0,
            incarnation: self.inner.incarnation,
            _inner: Arc::clone(&self.inner),
        })
    }
}

/// Writes one entry.
///
/// A producer declares its entries and creates its writer; any process of the domain reads
/// them (a seqlocked copy out of shared memory, no system call), with their freshness:
///
/// ```
/// use blackboard::{BoardReader, Domain, Freshness, Key, ProducerBuilder};
///
/// const DEPTH: Key<f64> = Key::new(1, "depth");
/// let domain = Domain::isolated("doc");
/// let mut producer = ProducerBuilder::new(domain.node("nav")?, "nav")
///     .entry(DEPTH)
///     .create()?;
/// let mut writer = producer.writer(DEPTH)?;
/// // A reader that calls a value older than 0.5 s stale (on the producer's clock, ns).
/// let reader = BoardReader::open(domain.node("mcs")?, "nav", DEPTH, 500_000_000)?;
/// assert_eq!(reader.read(0).freshness(), Freshness::NeverWritten);
/// writer.publish(1_000_000_000, 12.5);
/// assert_eq!(reader.read(1_100_000_000).fresh(), Some(&12.5));
/// assert_eq!(reader.read(2_000_000_000).freshness(), Freshness::Stale);
/// # Ok::<(), blackboard::Error>(())
/// ```
pub struct BoardWriter<T: State> {
    handle: EntryHandleMut<Ipc, KeyId, Stamped<T>>,
    seq: u64,
    incarnation: u64,
    _inner: Arc<ProducerInner>,
}

impl<T: State> BoardWriter<T> {
    /// Publishes `value`, true at `stamp`. Returns its sequence number.
    #[inline]
    pub fn publish(&mut self, stamp: Nanos, value: T) -> u64 {
        self.seq += 1;
        self.handle.update_with_copy(Stamped {
            header: Header {
                stamp,
                seq: self.seq,
                incarnation: self.incarnation,
            },
            value,
        });
        self.seq
    }

    /// Writes `stamped` as it is, header included: for a relay (the Zenoh gateway) that
    /// mirrors another host's producer, so that readers see the origin's stamp, sequence and
    /// incarnation. The relay is the one writer of its host's copy.
    pub fn relay(&mut self, stamped: Stamped<T>) {
        self.seq = stamped.header.seq;
        self.handle.update_with_copy(stamped);
    }

    /// The incarnation this writer stamps its own updates with.
    pub fn incarnation(&self) -> u64 {
        self.incarnation
    }

    /// The last sequence number published.
    pub fn seq(&self) -> u64 {
        self.seq
    }
}

/// Whether a value is current.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Freshness {
    /// The writer has not written this entry yet (the value is the initial default).
    NeverWritten,
    /// Younger than the reader's maximum age.
    Fresh,
    /// Older than the maximum age by the reader's clock.
    Stale,
}

/// What a reader knows of the writer, as of its last [`BoardReader::check_writer`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum WriterState {
    /// A live writer.
    Alive,
    /// No live writer: its process died or it was dropped. Values stay readable (the last
    /// one written) and turn stale.
    Gone,
    /// A new writer took over (in generation `generation`); the reader now reads it.
    Restarted {
        /// The new writer's generation.
        generation: u32,
    },
}

/// One read: the copy taken out of shared memory, and what the reader knows about it.
pub struct Read<T: State> {
    raw: BlackboardValue<Stamped<T>>,
    age: Nanos,
    freshness: Freshness,
    writer: WriterState,
}

impl<T: State> Read<T> {
    /// The value.
    #[inline]
    pub fn value(&self) -> &T {
        &self.raw.value
    }
    /// Its header.
    #[inline]
    pub fn header(&self) -> &Header {
        &self.raw.header
    }
    /// `now - stamp`, 0 if the stamp is in the reader's future.
    pub fn age(&self) -> Nanos {
        self.age
    }
    /// Fresh or stale.
    pub fn freshness(&self) -> Freshness {
        self.freshness
    }
    /// The value if it is fresh (`None` if never written or stale).
    pub fn fresh(&self) -> Option<&T> {
        (self.freshness == Freshness::Fresh).then(|| self.value())
    }
    /// The writer, as of the last check.
    pub fn writer(&self) -> WriterState {
        self.writer
    }
}

impl<T: State + std::fmt::Debug> std::fmt::Debug for Read<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Read")
            .field("value", self.value())
            .field("header", self.header())
            .field("age", &self.age)
            .field("freshness", &self.freshness)
            .field("writer", &self.writer)
            .finish()
    }
}

struct Connection<T: State> {
    generation: u32,
    handle: EntryHandle<Ipc, KeyId, Stamped<T>>,
    _reader: IoxReader<Ipc, KeyId>,
    board: Board,
}

/// Reads one entry of a producer, follows its writer across restarts.
pub struct BoardReader<T: State> {
    node: Arc<Node<Ipc>>,
    producer: String,
    key: Key<T>,
    max_age: Nanos,
    conn: Connection<T>,
    writer: WriterState,
}

impl<T: State> std::fmt::Debug for BoardReader<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BoardReader")
            .field("producer", &self.producer)
            .field("key", &self.key.name)
            .field("generation", &self.conn.generation)
            .field("writer", &self.writer)
            .finish_non_exhaustive()
    }
}

impl<T: State> BoardReader<T> {
    /// Reads `key` of `producer`; a value older than `max_age` (ns, on the producer's clock)
    /// is stale. Connects to the generation with a live writer, or else to the newest that
    /// exists (whose writer is then gone).
    pub fn open(
        node: Arc<Node<Ipc>>,
        producer: &str,
        key: Key<T>,
        max_age: Nanos,
    ) -> Result<Self, Error> {
        check_producer(producer)?;
        let (generation, board, writer) = match find_live(&node, producer)? {
            Some((g, board)) => (g, board, WriterState::Alive),
            None => {
                let mut found = None;
                for g in 0..MAX_GENERATIONS {
                    if let Some(board) = open(&node, producer, g)? {
                        found = Some((g, board));
                    }
                }
                let (g, board) = found.ok_or_else(|| Error::NoProducer(producer.to_owned()))?;
                (g, board, WriterState::Gone)
            }
        };
        let conn = connect(board, generation, producer, key)?;
        Ok(Self {
            node,
            producer: producer.to_owned(),
            key,
            max_age,
            conn,
            writer,
        })
    }

    /// The current value (no system call: a seqlocked copy out of shared memory).
    #[inline]
    pub fn read(&self, now: Nanos) -> Read<T> {
        let raw = self.conn.handle.get();
        let age = now.saturating_sub(raw.header.stamp);
        let freshness = if raw.header.seq == 0 {
            Freshness::NeverWritten
        } else if age > self.max_age {
            Freshness::Stale
        } else {
            Freshness::Fresh
        };
        Read {
            raw,
            age,
            freshness,
            writer: self.writer,
        }
    }

    /// Looks at the writer: cleans up dead nodes of the domain (a killed writer is seen
    /// here), and if the writer is gone, moves to a generation with a live writer if there is
    /// one. This touches the file system: call it at a supervisory rate, or when
    /// [`read`](Self::read) says stale.
    pub fn check_writer(&mut self) -> Result<WriterState, Error> {
        let _ = self.node.try_cleanup_dead_nodes();
        if live_writers(&self.conn.board) > 0 {
            self.writer = WriterState::Alive;
            return Ok(self.writer);
        }
        self.writer = match find_live(&self.node, &self.producer)? {
            Some((generation, board)) if generation != self.conn.generation => {
                self.conn = connect(board, generation, &self.producer, self.key)?;
                WriterState::Restarted { generation }
            }
            Some(_) => WriterState::Alive,
            None => WriterState::Gone,
        };
        let state = self.writer;
        if matches!(state, WriterState::Restarted { .. }) {
            self.writer = WriterState::Alive;
        }
        Ok(state)
    }

    /// The generation read.
    pub fn generation(&self) -> u32 {
        self.conn.generation
    }

    /// Whether the entry changed since `last` was read. Never misses a change; may say
    /// `true` once for an update that landed while `last` was being read.
    pub fn changed_since(&self, last: &Read<T>) -> bool {
        !self.conn.handle.is_up_to_date(&last.raw)
    }
}

fn connect<T: State>(
    board: Board,
    generation: u32,
    producer: &str,
    key: Key<T>,
) -> Result<Connection<T>, Error> {
    let reader = board
        .reader_builder()
        .create()
        .map_err(|e| Error::iox("creating a reader", e))?;
    let handle =
        reader
            .entry::<Stamped<T>>(&key.id)
            .map_err(|EntryHandleError::EntryDoesNotExist| Error::NoEntry {
                producer: producer.to_owned(),
                key: key.name,
                id: key.id,
                ty: std::any::type_name::<T>(),
            })?;
    Ok(Connection {
        generation,
        handle,
        _reader: reader,
        board,
    })
}
