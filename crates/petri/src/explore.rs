//! Exhaustive breadth-first exploration of the reachability graph of a 1-safe net.
//!
//! Markings are fixed-width bitsets (`[u64; W]`, `W` chosen from the place count) stored in
//! one flat arena (the breadth-first queue) and deduplicated in an open-addressing table of
//! cache-line buckets that keeps each marking inline, with its state index when edges are
//! recorded (without, an entry is the marking alone and a line holds one more). Exploration
//! is memory-bound, so it is pipelined: the successors of one batch of states are generated
//! and hashed, then the previous batch's successors are looked up, their lines already on
//! the way: each lookup prefetches the bucket of one successor of the newer batch. Large
//! tables ask for transparent huge pages, so that the random probes do not also miss the
//! TLB, and double in place in address space reserved for the largest table the exploration
//! can need. Enabled transitions are found from the marked places (a transition is examined
//! only where its trigger, the input place found marked least often so far, is marked), and
//! compacted without a branch per candidate. Breadth-first order gives shortest
//! counterexamples through parent pointers.
//!
//! Without recorded edges, a successor by a transition that commutes with the step that
//! created the state being expanded is not generated (see `Search::expand`; whether two
//! transitions commute is decided from their arcs, once): three to four firings in five on
//! the benchmark's parallel compositions. The state space found is the same, at the same
//! depths.

use std::time::{Duration, Instant};

use crate::marking::{Marking, ones};
use crate::net::{Net, PlaceId, TransitionId, by_place};

/// Options of one exploration.
#[derive(Clone, Debug)]
pub struct ExploreOptions {
    /// Stop (inconclusive) after this many distinct markings.
    pub max_states: usize,
    /// Keep the edges fired by internal transitions (needed for liveness and livelock checks).
    pub record_internal_edges: bool,
    /// Fire only internal transitions (what the player does without any event).
    pub internal_only: bool,
}

impl Default for ExploreOptions {
    fn default() -> Self {
        Self {
            max_states: 5_000_000,
            record_internal_edges: true,
            internal_only: false,
        }
    }
}

/// Why an exploration could not run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ExploreError {
    /// The net is too large for the bitset widths compiled in.
    #[error("the net has {0} places; exhaustive exploration supports at most {MAX_PLACES}")]
    TooManyPlaces(usize),
}

/// Largest net (in places) the explorer handles.
pub const MAX_PLACES: usize = 64 * 64;

/// A 1-safety violation seen while exploring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnsafeFiring {
    /// The state in which the transition was enabled.
    pub state: u32,
    /// The transition.
    pub transition: TransitionId,
    /// The place that would hold two tokens.
    pub place: PlaceId,
}

/// The explored reachability graph.
#[derive(Debug, Clone)]
pub struct StateSpace {
    pub(crate) words: usize,
    pub(crate) states: Vec<u64>,
    pub(crate) parent: Vec<(u32, u32)>,
    pub(crate) edge_off: Vec<u32>,
    pub(crate) edge_dst: Vec<u32>,
    pub(crate) edge_tr: Vec<u32>,
    /// States with no enabled transition (under the exploration's firing rule).
    pub dead: Vec<u32>,
    /// The first 1-safety violation, if any (the offending firing is not explored further).
    pub unsafe_firing: Option<UnsafeFiring>,
    /// Number of edges (all transitions fired, including to known states).
    pub edge_count: u64,
    /// Successors looked up in the table: every safe firing when edges are recorded, fewer
    /// without (commuting successors are found through another path).
    pub lookups: u64,
    /// Whether the state bound was reached.
    pub truncated: bool,
    /// Wall time of the exploration.
    pub elapsed: Duration,
    pub(crate) table_bytes: usize,
}

const NO_PARENT: u32 = u32::MAX;

impl StateSpace {
    /// Number of distinct markings found.
    pub fn len(&self) -> usize {
        self.parent.len()
    }
    /// Whether nothing was explored.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }
    /// Words per marking.
    pub fn words(&self) -> usize {
        self.words
    }
    /// The raw words of state `s`.
    pub fn state_words(&self, s: u32) -> &[u64] {
        let i = s as usize * self.words;
        &self.states[i..i + self.words]
    }
    /// State `s` as a marking.
    pub fn marking(&self, s: u32) -> Marking {
        Marking::from_words(self.state_words(s))
    }
    /// Whether place `p` is marked in state `s`.
    #[inline]
    pub fn has(&self, s: u32, p: PlaceId) -> bool {
        let i = p.index();
        self.states[s as usize * self.words + i / 64] >> (i % 64) & 1 == 1
    }
    /// The shortest firing sequence from the initial marking to state `s`.
    pub fn trace_to(&self, s: u32) -> Vec<TransitionId> {
        let mut out = Vec::new();
        let mut cur = s;
        while self.parent[cur as usize].0 != NO_PARENT {
            let (p, t) = self.parent[cur as usize];
            out.push(TransitionId(t));
            cur = p;
        }
        out.reverse();
        out
    }
    /// Recorded internal edges out of state `s` as (target, transition).
    pub fn internal_edges(&self, s: u32) -> impl Iterator<Item = (u32, TransitionId)> + '_ {
        let (a, b) = if self.edge_off.is_empty() {
            (0, 0)
        } else {
            (
                self.edge_off[s as usize] as usize,
                self.edge_off[s as usize + 1] as usize,
            )
        };
        (a..b).map(move |i| (self.edge_dst[i], TransitionId(self.edge_tr[i])))
    }
    /// Whether internal edges were recorded.
    pub fn has_edges(&self) -> bool {
        !self.edge_off.is_empty()
    }
    /// Bytes used by the state store, parents, edges and the (freed) hash table at its peak.
    pub fn memory_bytes(&self) -> usize {
        self.states.capacity() * 8
            + self.parent.capacity() * 8
            + self.table_bytes
            + (self.edge_off.capacity() + self.edge_dst.capacity() + self.edge_tr.capacity()) * 4
    }
}

/// The net compiled for exploration: per-transition word masks and input places.
struct Compiled {
    /// Input places of each transition that the firing rule allows (none for the others).
    inputs_off: Vec<u32>,
    inputs: Vec<u32>,
    pre_off: Vec<u32>,
    pre: Vec<(u32, u64)>,
    post_off: Vec<u32>,
    post: Vec<(u32, u64)>,
    is_event: Vec<bool>,
}

fn masks(places: &[PlaceId]) -> Vec<(u32, u64)> {
    let mut out: Vec<(u32, u64)> = Vec::with_capacity(places.len());
    for p in places {
        let w = (p.index() / 64) as u32;
        let bit = 1u64 << (p.index() % 64);
        match out.iter_mut().find(|(ww, _)| *ww == w) {
            Some((_, m)) => *m |= bit,
            None => out.push((w, bit)),
        }
    }
    out
}

impl Compiled {
    fn new(net: &Net, internal_only: bool) -> Self {
        let mut c = Compiled {
            inputs_off: vec![0],
            inputs: Vec::new(),
            pre_off: vec![0],
            pre: Vec::new(),
            post_off: vec![0],
            post: Vec::new(),
            is_event: Vec::with_capacity(net.transition_count()),
        };
        for (t, tr) in net.transitions() {
            c.pre.extend(masks(net.pre(t)));
            c.pre_off.push(c.pre.len() as u32);
            c.post.extend(masks(net.post(t)));
            c.post_off.push(c.post.len() as u32);
            c.is_event.push(tr.trigger.is_event());
            if !(internal_only && tr.trigger.is_event()) {
                c.inputs.extend(net.pre(t).iter().map(|p| p.0));
            }
            c.inputs_off.push(c.inputs.len() as u32);
        }
        c
    }
}

/// Candidate lists: for each place, the transitions whose trigger it is. A transition is
/// examined only in states where its trigger, one of its input places, is marked; the best
/// trigger is the input place marked least often.
struct Triggers {
    off: Vec<u32>,
    tr: Vec<u32>,
}

impl Triggers {
    /// Triggers chosen by how often each place is marked (`freq`), or the lowest-numbered
    /// input place without one. Ties go to the lowest-numbered place, so the choice is
    /// deterministic.
    fn choose(c: &Compiled, places: usize, freq: Option<&[u32]>) -> Self {
        let key = |p: &&u32| (freq.map_or(0, |f| f[**p as usize]), **p);
        let (off, mut tr) = by_place(places, || {
            (0..c.inputs_off.len() - 1).filter_map(move |t| {
                let inputs = &c.inputs[c.inputs_off[t] as usize..c.inputs_off[t + 1] as usize];
                let &p = inputs.iter().min_by_key(key)?;
                Some((p as usize, t as u32))
            })
        });
        // Room for copying a list in whole chunks (see `Search::expand`).
        tr.extend([0; CHUNK]);
        Triggers { off, tr }
    }
}

/// Candidates are gathered this many at a time, so that a list's length costs no branch.
const CHUNK: usize = 4;

/// One cache line of table memory.
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
struct Line([u64; 8]);

/// Table memory: a plain vector while small, an anonymous mapping with transparent huge pages
/// requested once it is large (random probes into hundreds of megabytes otherwise miss the
/// TLB on nearly every access).
enum Memory {
    Heap(Vec<Line>),
    Mapped(memmap2::MmapMut),
}

/// Tables from this size on are mapped, in whole huge pages (2 MiB on x86-64).
const MAP_FROM_BYTES: usize = 4 << 20;
const HUGE_PAGE: usize = 2 << 20;

impl Memory {
    fn zeroed(lines: usize) -> Self {
        let bytes = lines * 64;
        if bytes >= MAP_FROM_BYTES
            && let Ok(map) = memmap2::MmapOptions::new()
                .len(bytes.next_multiple_of(HUGE_PAGE))
                .map_anon()
        {
            #[cfg(target_os = "linux")]
            let _ = map.advise(memmap2::Advice::HugePage);
            return Memory::Mapped(map);
        }
        Memory::Heap(vec![Line([0; 8]); lines])
    }
    /// `lines` of address space for a table that grows in place: nothing is committed until
    /// written. `None` if the system refuses the reservation.
    fn reserved(lines: usize) -> Option<Self> {
        let map = memmap2::MmapOptions::new()
            .len((lines * 64).next_multiple_of(HUGE_PAGE))
            .no_reserve_swap()
            .map_anon()
            .ok()?;
        #[cfg(target_os = "linux")]
        let _ = map.advise(memmap2::Advice::HugePage);
        Some(Memory::Mapped(map))
    }
    #[inline]
    fn words(&self) -> &[u64] {
        match self {
            Memory::Heap(v) => bytemuck::cast_slice(v),
            Memory::Mapped(m) => bytemuck::cast_slice(m),
        }
    }
    #[inline]
    fn words_mut(&mut self) -> &mut [u64] {
        match self {
            Memory::Heap(v) => bytemuck::cast_slice_mut(v),
            Memory::Mapped(m) => bytemuck::cast_slice_mut(m),
        }
    }
}

/// Buckets after the last home bucket that a probe may run into (probes do not wrap around).
const TAIL: usize = 64;

/// Open-addressing set of markings in buckets of `L` cache lines: a bucket holds `K` state
/// indices as 32-bit halves (stored `+ 1`, so that zeroed memory is an empty table), then
/// their `K` markings, or with `IDX` false (no edges recorded, no index ever needed) `K`
/// markings alone, a free entry being the empty marking; a full bucket overflows into the next (into a tail of `TAIL` buckets
/// after the last home bucket; a probe that would run past it makes the table grow). Finding a
/// marking that is present reads the first line of its home bucket almost always, so the
/// explorer fetches that line for many successors ahead of their lookups.
///
/// Large tables live in a mapping reserved for the largest table `max_states` can need and
/// double in place inside it: only the new half is fresh memory.
struct Table<const W: usize, const L: usize, const IDX: bool> {
    mem: Memory,
    /// Without indices, whether the empty marking (which marks a free entry) was stored.
    has_zero: bool,
    /// Buckets `mem` holds.
    room: usize,
    mask: usize,
    len: usize,
    limit: usize,
    /// Buckets of the largest table the exploration can need.
    most: usize,
}

/// A probe that found no free entry before the end of the tail.
const OFF_THE_END: usize = usize::MAX;
/// Where the empty marking goes in a table without indices (a flag, not an entry).
const ZERO: usize = usize::MAX - 1;

impl<const W: usize, const L: usize, const IDX: bool> Table<W, L, IDX> {
    /// Words per bucket.
    const B: usize = 8 * L;
    /// Entries per bucket: markings with their 32-bit state index, or (when the search
    /// needs no index, see [`explore`]) markings alone, the empty marking marking a free
    /// entry.
    const K: usize = if IDX { 64 * L / (8 * W + 4) } else { 8 * L / W };
    /// Words of indices, before the markings.
    const I: usize = if IDX { Self::K.div_ceil(2) } else { 0 };

    /// The marking of entry `k` of `bucket`.
    #[inline(always)]
    fn marking(bucket: &[u64], k: usize) -> &[u64] {
        &bucket[Self::I + k * W..Self::I + k * W + W]
    }
    /// Whether entry `k` of `bucket` holds a marking.
    #[inline(always)]
    fn occupied(bucket: &[u64], k: usize) -> bool {
        if IDX {
            (bucket[k / 2] >> (32 * (k % 2))) as u32 != 0
        } else {
            Self::marking(bucket, k).iter().fold(0, |a, &x| a | x) != 0
        }
    }
    /// The state index of entry `k` of `bucket` (0 without indices).
    #[inline(always)]
    fn index(bucket: &[u64], k: usize) -> u32 {
        if IDX {
            ((bucket[k / 2] >> (32 * (k % 2))) as u32).wrapping_sub(1)
        } else {
            0
        }
    }

    /// An empty table for an exploration of at most `max_states` states.
    fn new(max_states: usize) -> Self {
        // `limit` below: 60 % of K entries per bucket; indices are 32-bit, so no table needs
        // more than 2^32 entries.
        let most =
            (max_states.min(1 << 32).saturating_mul(5) / (3 * Self::K) + 1).next_power_of_two();
        let buckets = 1 << 8;
        Self {
            mem: Memory::zeroed((buckets + TAIL) * L),
            has_zero: false,
            room: buckets + TAIL,
            mask: buckets - 1,
            len: 0,
            limit: Self::limit(buckets),
            most,
        }
    }
    /// Grow past 60 % full: a probe then rarely needs the next bucket, whose line was not
    /// prefetched (75 % was slower on the explore benchmark when this was chosen).
    fn limit(buckets: usize) -> usize {
        buckets * Self::K / 5 * 3
    }
    #[inline]
    fn home(mask: usize, h: u64) -> usize {
        (h >> 20) as usize & mask
    }
    /// Starts fetching the first line of `h`'s bucket.
    #[inline]
    fn prefetch(words: &[u64], mask: usize, h: u64) {
        prefetch_line(&words[Self::home(mask, h) * Self::B]);
    }
    /// The index stored for `m`, or `Err((bucket start, entry))` where it belongs
    /// (`OFF_THE_END` as the start when the tail is full).
    #[inline(always)]
    fn probe(words: &[u64], mask: usize, m: &[u64; W], h: u64) -> Result<u32, (usize, usize)> {
        let mut b = Self::home(mask, h);
        let end = mask + 1 + TAIL;
        loop {
            let start = b * Self::B;
            let bucket = &words[start..start + Self::B];
            // The whole bucket is compared, then one branch decides: which entry matches is
            // not predictable, whether one does mostly is.
            let (mut hit, mut free) = (Self::K, Self::K);
            for k in (0..Self::K).rev() {
                let mut diff = 0;
                for (x, y) in Self::marking(bucket, k).iter().zip(m) {
                    diff |= x ^ y;
                }
                let taken = Self::occupied(bucket, k);
                hit = if taken && diff == 0 { k } else { hit };
                free = if taken { free } else { k };
            }
            if hit < Self::K {
                return Ok(Self::index(bucket, hit));
            }
            if free < Self::K {
                return Err((start, free));
            }
            b += 1;
            if b == end {
                return Err((OFF_THE_END, 0));
            }
        }
    }
    #[inline(always)]
    fn put(words: &mut [u64], (start, k): (usize, usize), m: &[u64; W], idx: u32) {
        let at = start + Self::I + k * W;
        words[at..at + W].copy_from_slice(m);
        if IDX {
            words[start + k / 2] |= u64::from(idx + 1) << (32 * (k % 2));
        }
    }
    /// The entries of bucket `b` (in `words`), as (marking, index).
    fn entries(words: &[u64], b: usize) -> impl Iterator<Item = ([u64; W], u32)> + '_ {
        let bucket = &words[b * Self::B..(b + 1) * Self::B];
        (0..Self::K)
            .take_while(|&k| Self::occupied(bucket, k))
            .map(|k| {
                let mut m = [0u64; W];
                m.copy_from_slice(Self::marking(bucket, k));
                (m, Self::index(bucket, k))
            })
    }
    /// Stores `m`, known not to be present, as state `idx`: only a free entry is sought.
    /// `false` if the probe ran past the tail (nothing stored).
    fn insert_new(&mut self, m: &[u64; W], h: u64, idx: u32) -> bool {
        let stored = Self::put_new(self.mem.words_mut(), self.mask, m, h, idx);
        self.len += usize::from(stored);
        stored
    }
    /// [`insert_new`](Self::insert_new) on the table's words (not counted in `len`).
    #[inline(always)]
    fn put_new(words: &mut [u64], mask: usize, m: &[u64; W], h: u64, idx: u32) -> bool {
        let end = mask + 1 + TAIL;
        let mut b = Self::home(mask, h);
        while b < end {
            let start = b * Self::B;
            let bucket = &words[start..start + Self::B];
            if let Some(k) = (0..Self::K).find(|&k| !Self::occupied(bucket, k)) {
                Self::put(words, (start, k), m, idx);
                return true;
            }
            b += 1;
        }
        false
    }
    /// Stores the first marking (into an empty table).
    /// (Without indices an empty first marking is not recorded: it enables nothing, so it
    /// is never looked up again.)
    fn insert_first(&mut self, m: &[u64; W], h: u64) {
        let stored = self.insert_new(m, h, 0);
        debug_assert!(stored, "an empty table has room");
    }
    /// Doubles the home buckets: in place when the memory has room (an entry of bucket `b`
    /// stays at or before `b`, or moves to `b + n` or after, so in increasing `b` nothing is
    /// overwritten before it is read), else into new memory, reserved for the largest table
    /// once the table is large.
    #[inline(never)]
    fn grow(&mut self) {
        let n = self.mask + 1;
        if matches!(self.mem, Memory::Mapped(_)) && self.room >= 2 * n + TAIL {
            self.double_in_place();
        } else {
            self.reallocate(2 * n, Vec::new());
        }
    }
    fn double_in_place(&mut self) {
        let n = self.mask + 1;
        // The tail's entries first: their new places may be anywhere from n on.
        let mut spill: Vec<([u64; W], u32)> = Vec::new();
        {
            let words = self.mem.words_mut();
            for b in n..n + TAIL {
                spill.extend(Self::entries(words, b));
            }
            words[n * Self::B..(n + TAIL) * Self::B].fill(0);
        }
        self.mask = 2 * n - 1;
        self.limit = Self::limit(2 * n);
        let mask = self.mask;
        let mut lost = Vec::new();
        // A bucket's entries, taken out before it is refilled (K is at most 8).
        let mut here = [([0u64; W], 0u32); 8];
        for b in 0..n {
            let words = self.mem.words_mut();
            // The lines read and written next (sequential, but each 4 KiB page would
            // otherwise start the hardware prefetcher again).
            if b + 16 < n {
                prefetch_line(&words[(b + 16) * Self::B]);
                prefetch_line(&words[(b + 16 + n) * Self::B]);
            }
            let mut count = 0;
            for e in Self::entries(words, b) {
                here[count] = e;
                count += 1;
            }
            words[b * Self::B..(b + 1) * Self::B].fill(0);
            for &(m, idx) in &here[..count] {
                if !Self::put_new(words, mask, &m, mix(&m), idx) {
                    lost.push((m, idx));
                }
            }
        }
        let words = self.mem.words_mut();
        for (m, idx) in spill {
            if !Self::put_new(words, mask, &m, mix(&m), idx) {
                lost.push((m, idx));
            }
        }
        self.len -= lost.len();
        if !lost.is_empty() {
            // A cluster ran past the new tail: start again with room to spare.
            self.reallocate(4 * n, lost);
        }
    }
    /// Moves every entry (and `extra`) into new memory of `buckets` home buckets.
    fn reallocate(&mut self, buckets: usize, extra: Vec<([u64; W], u32)>) {
        let mut buckets = buckets;
        loop {
            let lines = (buckets + TAIL) * L;
            let reserve = (self.most.max(buckets) + TAIL) * L;
            let (mem, room) = match lines * 64 >= MAP_FROM_BYTES {
                true => match Memory::reserved(reserve) {
                    Some(mem) => (mem, self.most.max(buckets) + TAIL),
                    None => (Memory::zeroed(lines), buckets + TAIL),
                },
                false => (Memory::zeroed(lines), buckets + TAIL),
            };
            let mut next = Self {
                mem,
                has_zero: self.has_zero,
                room,
                mask: buckets - 1,
                len: 0,
                limit: Self::limit(buckets),
                most: self.most,
            };
            let words = self.mem.words();
            let all = (0..=self.mask + TAIL)
                .flat_map(|b| Self::entries(words, b))
                .chain(extra.iter().copied());
            let mut fits = true;
            for (m, idx) in all {
                if !next.insert_new(&m, mix(&m), idx) {
                    fits = false;
                    break;
                }
            }
            if fits {
                *self = next;
                return;
            }
            buckets *= 2;
        }
    }
    /// Bytes of table memory in use (a reservation beyond it is untouched).
    fn bytes(&self) -> usize {
        (self.mask + 1 + TAIL) * Self::B * 8
    }
}

/// Asks the processor to bring the cache line of `at` into its caches, without waiting for it.
/// A load would do the same but hold up retirement until the line arrives, which limits how
/// many misses overlap to what the reorder buffer holds.
#[inline(always)]
#[allow(unsafe_code)]
fn prefetch_line(at: &u64) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint that never faults and changes nothing the program can
    // observe; the address comes from a live reference. SSE, which it needs, is part of the
    // x86-64 baseline.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>((at as *const u64).cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = at;
}

/// Hash of a marking: one multiply-fold per word, then a 128-bit multiply finaliser so that
/// every bit depends on every place.
#[inline]
pub(crate) fn mix(words: &[u64]) -> u64 {
    let mut h: u64 = 0x243f_6a88_85a3_08d3;
    for &w in words {
        let x = (h ^ w) as u128 * 0x9e37_79b9_7f4a_7c15u128;
        h = (x as u64) ^ ((x >> 64) as u64);
    }
    let x = h as u128 * 0xff51_afd7_ed55_8ccdu128;
    (x as u64) ^ ((x >> 64) as u64)
}

/// Explores the reachability graph of `net` from `initial`.
pub fn explore(
    net: &Net,
    initial: &Marking,
    opts: &ExploreOptions,
) -> Result<StateSpace, ExploreError> {
    let np = net.place_count().max(1);
    let need = np.div_ceil(64);
    let c = Compiled::new(net, opts.internal_only);
    // Words per marking, and cache lines per table bucket (one line while three markings
    // fit in it; a probe then reads one line).
    macro_rules! dispatch {
        ($(($w:literal, $l:literal)),*) => {
            $(if need <= $w {
                return Ok(match opts.record_internal_edges {
                    true => run::<$w, $l, true>(&c, np, initial, opts),
                    false => run::<$w, $l, false>(&c, np, initial, opts),
                });
            })*
        };
    }
    dispatch!((1, 1), (2, 1), (4, 2), (8, 4), (16, 8), (32, 16), (64, 32));
    Err(ExploreError::TooManyPlaces(net.place_count()))
}

/// For each transition `u` (as offsets into one list), the transitions `t < u` that do not
/// commute with `u` where the search uses it: in a state `s = p·u` (`u` fired safely from
/// `p`) in which `t` is enabled and fires safely, `s·t = (p·t)·u` when `t` was enabled and
/// safe in `p` and any input they share is put back by both. This follows from the arcs
/// alone: `t` is enabled in `p` when `u` newly marks none of its inputs, safe in `p` when `u`
/// empties none of its outputs, and a shared input must be put back by `t` (that `u` puts it
/// back follows from `t` being enabled in `s`). Transitions that share no place commute, so
/// only those sharing one are compared.
fn dependencies<const W: usize>(pre: &[[u64; W]], post: &[[u64; W]]) -> (Vec<u32>, Vec<u32>) {
    // The places a transition reads or writes.
    let touched = |t: usize| ones((0..W).map(move |k| pre[t][k] | post[t][k]));
    // The transitions touching each place, in increasing order.
    let (off, touching) = by_place(64 * W, || {
        (0..pre.len()).flat_map(move |t| touched(t).map(move |p| (p, t as u32)))
    });
    let commute = |t: usize, u: usize| {
        let mut clash = 0;
        for k in 0..W {
            let marked_by_u = post[u][k] & !pre[u][k];
            let emptied_by_u = pre[u][k] & !post[u][k];
            let marked_by_t = post[t][k] & !pre[t][k];
            clash |= (pre[t][k] & marked_by_u)
                | (marked_by_t & emptied_by_u)
                | (pre[t][k] & pre[u][k] & !post[t][k]);
        }
        clash == 0
    };
    let (mut dep_off, mut dep) = (Vec::with_capacity(pre.len() + 1), Vec::new());
    dep_off.push(0);
    // `seen[t] == u + 1`: `t` already compared with `u`.
    let mut seen = vec![0u32; pre.len()];
    for u in 0..pre.len() {
        for p in touched(u) {
            for &t in &touching[off[p] as usize..off[p + 1] as usize] {
                if t as usize >= u {
                    break;
                }
                if seen[t as usize] != u as u32 + 1 {
                    seen[t as usize] = u as u32 + 1;
                    if !commute(t as usize, u) {
                        dep.push(t);
                    }
                }
            }
        }
        dep_off.push(dep.len() as u32);
    }
    (dep_off, dep)
}

/// A successor waiting for its table lookup.
#[derive(Clone, Copy)]
struct Succ<const W: usize> {
    next: [u64; W],
    hash: u64,
    tr: u32,
    src: u32,
}

/// The exploration in progress (see [`run`]).
/// `IDX`: internal edges are recorded (and the table keeps state indices for them).
struct Search<'c, const W: usize, const L: usize, const IDX: bool> {
    c: &'c Compiled,
    pre: Vec<[u64; W]>,
    post: Vec<[u64; W]>,
    /// Scratch: the candidates and the enabled transitions of the state being expanded.
    cand: Vec<u32>,
    enabled: Vec<u32>,
    /// Without recorded edges, the [`dependencies`] of each transition.
    dep_off: Vec<u32>,
    dep: Vec<u32>,
    /// Scratch: the transitions that do not commute with the creating one, as a bitset.
    dep_mark: Vec<u64>,
    triggers: Triggers,
    /// Number of states at which the triggers are chosen again.
    review_at: usize,
    table: Table<W, L, IDX>,
    states: Vec<u64>,
    parent: Vec<(u32, u32)>,
    edge_off: Vec<u32>,
    edge_dst: Vec<u32>,
    edge_tr: Vec<u32>,
    max_states: usize,
    dead: Vec<u32>,
    unsafe_firing: Option<UnsafeFiring>,
    edge_count: u64,
    lookups: u64,
    truncated: bool,
}

impl<const W: usize, const L: usize, const IDX: bool> Search<'_, W, L, IDX> {
    /// Fires the enabled transitions of states `from..to` into `out`, with their hashes.
    ///
    /// Without recorded edges, a successor that is known to be reached through another path
    /// is not generated here (it is still counted as an edge): for state `s = p·u` (reached
    /// from `p` by `u`) and `t < u` that commutes with `u` (see [`dependencies`]) — enabled and
    /// safe in `p`, any input they share put back by both — `s·t = (p·t)·u`, and `u` fires
    /// safely from `p·t`, a state no deeper than `s`. Along such alternatives the last
    /// transition's id grows, so the chain ends at a firing from a state at the same depth:
    /// every state is still found, at its breadth-first depth.
    ///
    /// A skipped `t` that is unsafe in `s` is still reported: the place it would mark twice
    /// is marked in `p` (then `t` is unsafe in `p`, a shallower state) or was marked by `u`
    /// (then `u` is unsafe in `p·t`, and `u > t`). Among the unsafe firings of least depth,
    /// the one by the greatest transition is therefore not skipped.
    fn expand(&mut self, from: usize, to: usize, out: &mut Vec<Succ<W>>) {
        let mut edges = 0u64;
        for cur in from..to {
            let mut m = [0u64; W];
            m.copy_from_slice(&self.states[cur * W..cur * W + W]);
            // The creating transition `u`: successors by `t < u` that commute with it are
            // skipped, those by the `t < u` that do not are marked.
            let (p_idx, u) = self.parent[cur];
            let skip = !IDX && p_idx != NO_PARENT;
            let (below, deps) = if skip {
                let (a, b) = (self.dep_off[u as usize], self.dep_off[u as usize + 1]);
                (u, &self.dep[a as usize..b as usize])
            } else {
                (0, &[][..])
            };
            let dep_mark = &mut self.dep_mark;
            for &t in deps {
                dep_mark[t as usize / 64] |= 1 << (t % 64);
            }
            // The candidates (transitions whose trigger is marked), gathered in whole chunks
            // so that the length of each list costs no branch; then the enabled ones to
            // fire, compacted without a branch per candidate (whether a candidate is enabled
            // is what a branch predictor cannot guess).
            let trig = &self.triggers;
            let cand = &mut self.cand;
            let mut c = 0;
            for (w, &word) in m.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let p = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let (mut a, b) = (trig.off[p] as usize, trig.off[p + 1] as usize);
                    loop {
                        cand[c..c + CHUNK].copy_from_slice(&trig.tr[a..a + CHUNK]);
                        c += (b - a).min(CHUNK);
                        a += CHUNK;
                        if a >= b {
                            break;
                        }
                    }
                }
            }
            let enabled = &mut self.enabled;
            let (mut n, mut all) = (0, 0);
            for &t in &cand[..c] {
                let pre = &self.pre[t as usize];
                let mut missing = 0;
                for k in 0..W {
                    missing |= pre[k] & !m[k];
                }
                let on = missing == 0;
                let fire = t >= below || dep_mark[t as usize / 64] >> (t % 64) & 1 != 0;
                all += usize::from(on);
                enabled[n] = t;
                n += usize::from(on & fire);
            }
            for &t in deps {
                dep_mark[t as usize / 64] = 0;
            }
            if all == 0 {
                self.dead.push(cur as u32);
            }
            edges += all as u64;
            for &t in &enabled[..n] {
                let (pre, post) = (&self.pre[t as usize], &self.post[t as usize]);
                let mut next = [0u64; W];
                let mut any_clash = 0;
                for k in 0..W {
                    let kept = m[k] & !pre[k];
                    any_clash |= kept & post[k];
                    next[k] = kept | post[k];
                }
                if any_clash != 0 {
                    if self.unsafe_firing.is_none() {
                        let mut clash = [0u64; W];
                        for k in 0..W {
                            clash[k] = m[k] & !pre[k] & post[k];
                        }
                        let w = clash.iter().position(|&x| x != 0).unwrap_or(0);
                        let place = w * 64 + clash[w].trailing_zeros() as usize;
                        self.unsafe_firing = Some(UnsafeFiring {
                            state: cur as u32,
                            transition: TransitionId(t),
                            place: PlaceId(place as u32),
                        });
                    }
                    continue;
                }
                out.push(Succ {
                    next,
                    hash: 0,
                    tr: t,
                    src: cur as u32,
                });
            }
        }
        // Their buckets are prefetched while the previous batch is looked up (`settle`).
        for s in out.iter_mut() {
            s.hash = mix(&s.next);
        }
        self.edge_count += edges;
    }
    /// Chooses the triggers again from how often each place is marked in (up to) 4096
    /// states spread over those found so far; the next review comes at eight times as many.
    fn review_triggers(&mut self, places: usize) {
        let n = self.parent.len();
        let step = n.div_ceil(4096).max(1);
        let mut freq = vec![0u32; places];
        for s in (0..n).step_by(step) {
            for p in ones(self.states[s * W..s * W + W].iter().copied()) {
                freq[p] += 1;
            }
        }
        self.triggers = Triggers::choose(self.c, places, Some(&freq));
        self.review_at = n.saturating_mul(8);
    }
    /// Looks the successors up in order (so that new states are numbered breadth-first),
    /// storing the new ones and recording edges, and prefetches the buckets of the next
    /// batch's successors (`coming`), one per lookup. Spread out like this the prefetches
    /// overlap with the work; issued all at once they would queue for the few line fill
    /// buffers and stall the core (N = 6 ran slower so when this was chosen).
    fn settle(&mut self, succ: &[Succ<W>], coming: &[Succ<W>]) {
        let mut rest = succ;
        let mut ahead = coming.iter();
        let mut full = false;
        while !rest.is_empty() {
            if full || self.table.len >= self.table.limit {
                self.table.grow();
                full = false;
            }
            let mask = self.table.mask;
            let limit = self.table.limit;
            let words = self.table.mem.words_mut();
            let mut done = 0;
            for s in rest {
                if self.table.len >= limit {
                    break;
                }
                if let Some(c) = ahead.next() {
                    Table::<W, L, IDX>::prefetch(words, mask, c.hash);
                }
                let found = if !IDX && s.next == [0; W] {
                    // The empty marking, which the table without indices cannot hold.
                    if self.table.has_zero {
                        Ok(0)
                    } else {
                        Err((ZERO, 0))
                    }
                } else {
                    Table::<W, L, IDX>::probe(words, mask, &s.next, s.hash)
                };
                let dst = match found {
                    Ok(dst) => dst,
                    Err((OFF_THE_END, _)) => {
                        full = true;
                        break;
                    }
                    Err(_) if self.parent.len() >= self.max_states => {
                        // A new marking is not stored any more.
                        self.truncated = true;
                        done += 1;
                        continue;
                    }
                    Err(slot) => {
                        let n = self.parent.len() as u32;
                        if slot.0 == ZERO {
                            self.table.has_zero = true;
                        } else {
                            Table::<W, L, IDX>::put(words, slot, &s.next, n);
                            self.table.len += 1;
                        }
                        self.states.extend_from_slice(&s.next);
                        self.parent.push((s.src, s.tr));
                        n
                    }
                };
                done += 1;
                if IDX {
                    // Close the edge lists of the sources before `src` (they come in order).
                    while self.edge_off.len() <= s.src as usize {
                        self.edge_off.push(self.edge_dst.len() as u32);
                    }
                    if !self.c.is_event[s.tr as usize] {
                        self.edge_dst.push(dst);
                        self.edge_tr.push(s.tr);
                    }
                }
            }
            rest = &rest[done..];
        }
        let words = self.table.mem.words();
        for c in ahead {
            Table::<W, L, IDX>::prefetch(words, self.table.mask, c.hash);
        }
    }
}

fn run<const W: usize, const L: usize, const IDX: bool>(
    c: &Compiled,
    places: usize,
    initial: &Marking,
    opts: &ExploreOptions,
) -> StateSpace {
    let start = Instant::now();
    let mut init = [0u64; W];
    for (i, w) in initial.words().iter().enumerate().take(W) {
        init[i] = *w;
    }
    // Dense per-transition masks: with W known at compile time, enabling and firing are a
    // few word operations.
    let dense = |off: &[u32], arcs: &[(u32, u64)]| -> Vec<[u64; W]> {
        (0..off.len() - 1)
            .map(|t| {
                let mut d = [0u64; W];
                for &(w, m) in &arcs[off[t] as usize..off[t + 1] as usize] {
                    d[w as usize] |= m;
                }
                d
            })
            .collect()
    };
    let (pre, post) = (dense(&c.pre_off, &c.pre), dense(&c.post_off, &c.post));
    let (dep_off, dep) = match IDX {
        false => dependencies(&pre, &post),
        true => (Vec::new(), Vec::new()),
    };
    let mut s: Search<W, L, IDX> = Search {
        c,
        pre,
        post,
        dep_off,
        dep,
        // Each transition is the candidate of one place at most; the last chunk copied
        // may run CHUNK past the candidates.
        cand: vec![0; c.is_event.len() + CHUNK],
        enabled: vec![0; c.is_event.len()],
        dep_mark: vec![0; c.is_event.len().div_ceil(64)],
        triggers: Triggers::choose(c, places, None),
        review_at: 1 << 12,
        table: Table::new(opts.max_states.max(1)),
        states: Vec::with_capacity(1024 * W),
        parent: Vec::with_capacity(1024),
        edge_off: Vec::new(),
        edge_dst: Vec::new(),
        edge_tr: Vec::new(),
        max_states: opts.max_states.max(1),
        dead: Vec::new(),
        unsafe_firing: None,
        edge_count: 0,
        lookups: 0,
        truncated: false,
    };
    if IDX {
        s.edge_off.push(0);
    }
    s.states.extend_from_slice(&init);
    s.parent.push((NO_PARENT, NO_PARENT));
    s.table.insert_first(&init, mix(&init));

    // Software pipeline: the successors of one batch of states are generated before those
    // of the previous batch are looked up, and their buckets are prefetched during those
    // lookups, so the cache misses of one batch overlap with the work on the other. States
    // are numbered in lookup order, which stays breadth-first.
    const BATCH: usize = 32;
    let mut ready: Vec<Succ<W>> = Vec::with_capacity(BATCH * 16);
    let mut coming: Vec<Succ<W>> = Vec::with_capacity(BATCH * 16);
    let mut cur = 0usize;
    loop {
        let to = (cur + BATCH).min(s.parent.len());
        s.expand(cur, to, &mut coming);
        cur = to;
        s.lookups += ready.len() as u64;
        s.settle(&ready, &coming);
        ready.clear();
        if s.parent.len() >= s.review_at {
            s.review_triggers(places);
        }
        std::mem::swap(&mut ready, &mut coming);
        if ready.is_empty() && cur >= s.parent.len() {
            break;
        }
    }
    if IDX {
        while s.edge_off.len() <= s.parent.len() {
            s.edge_off.push(s.edge_dst.len() as u32);
        }
    }
    StateSpace {
        table_bytes: s.table.bytes(),
        words: W,
        states: s.states,
        parent: s.parent,
        edge_off: s.edge_off,
        edge_dst: s.edge_dst,
        edge_tr: s.edge_tr,
        dead: s.dead,
        unsafe_firing: s.unsafe_firing,
        edge_count: s.edge_count,
        lookups: s.lookups,
        truncated: s.truncated,
        elapsed: start.elapsed(),
    }
}

/// Counts of a reachability graph: states, edges, dead states.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct GraphCounts {
    /// Distinct markings.
    pub states: usize,
    /// Edges (firings).
    pub edges: u64,
    /// Markings with nothing enabled.
    pub dead: usize,
}

/// The obviously-correct reference search: depth-first (a different search order from the
/// explorer's breadth-first one) over [`Marking::fire`] with a std `HashSet`, trying every
/// transition in every state. Tests check that the fast explorer finds the same counts;
/// benchmarks use it as the baseline. `None` if a firing is unsafe or the bound is hit.
pub fn reference_counts(net: &Net, initial: &Marking, max_states: usize) -> Option<GraphCounts> {
    use std::collections::HashSet;
    let mut seen: HashSet<Marking> = HashSet::new();
    let mut stack = vec![initial.clone()];
    seen.insert(initial.clone());
    let mut counts = GraphCounts {
        states: 1,
        edges: 0,
        dead: 0,
    };
    while let Some(m) = stack.pop() {
        let mut any = false;
        for (t, _) in net.transitions() {
            if !m.enables(net, t) {
                continue;
            }
            any = true;
            counts.edges += 1;
            let mut next = m.clone();
            next.fire(net, t).ok()?;
            if seen.insert(next.clone()) {
                counts.states += 1;
                if counts.states > max_states {
                    return None;
                }
                stack.push(next);
            }
        }
        if !any {
            counts.dead += 1;
        }
    }
    Some(counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `count` markings (one word) whose home among `buckets` buckets is `bucket`.
    fn homed_at(buckets: usize, bucket: usize, count: usize) -> Vec<[u64; 1]> {
        (1u64..)
            .map(|m| [m])
            .filter(|m| Table::<1, 1, true>::home(buckets - 1, mix(m)) == bucket)
            .take(count)
            .collect()
    }

    /// Every marking of `ms` is found, under its index where the table keeps them.
    fn assert_all_found<const IDX: bool>(t: &Table<1, 1, IDX>, ms: &[[u64; 1]]) {
        for (i, m) in ms.iter().enumerate() {
            let got = Table::<1, 1, IDX>::probe(t.mem.words(), t.mask, m, mix(m));
            let want = if IDX { i as u32 } else { 0 };
            assert_eq!(got, Ok(want), "marking {i} of {}", ms.len());
        }
        assert_eq!(t.len, ms.len());
    }

    /// The table tests, for both layouts (with and without state indices).
    macro_rules! both_layouts {
        ($($name:ident => $body:ident;)*) => {$(
            #[test]
            fn $name() {
                $body::<true>();
                $body::<false>();
            }
        )*};
    }
    both_layouts! {
        a_probe_past_the_tail_is_reported_and_growth_makes_room => past_the_tail;
        doubling_in_place_keeps_every_entry => doubling_in_place;
        reallocation_takes_extra_entries => reallocation_with_extra;
    }

    fn past_the_tail<const IDX: bool>() {
        let mut t = Table::<1, 1, IDX>::new(1 << 20);
        let n = t.mask + 1;
        let per_bucket = Table::<1, 1, IDX>::K;
        // Every marking homed at the last bucket: it and the tail fill, then one more is off
        // the end.
        let ms = homed_at(n, n - 1, (TAIL + 1) * per_bucket + 1);
        let (fit, last) = ms.split_at(ms.len() - 1);
        for (i, m) in fit.iter().enumerate() {
            assert!(t.insert_new(m, mix(m), i as u32), "entry {i} fits");
        }
        assert!(!t.insert_new(&last[0], mix(&last[0]), fit.len() as u32));
        assert_eq!(
            Table::<1, 1, IDX>::probe(t.mem.words(), t.mask, &last[0], mix(&last[0])),
            Err((OFF_THE_END, 0))
        );
        t.grow();
        assert!(t.insert_new(&last[0], mix(&last[0]), fit.len() as u32));
        assert_all_found(&t, &ms);
    }

    fn doubling_in_place<const IDX: bool>() {
        let mut t = Table::<1, 1, IDX>::new(1 << 20);
        // A reserved mapping with room for several doublings, as large tables get.
        let n = t.mask + 1;
        t.mem = Memory::reserved(8 * n + TAIL).expect("address space");
        t.room = 8 * n + TAIL;
        // Crowd the end (entries spill into the tail) and fill the rest to the limit.
        let mut ms = homed_at(n, n - 1, (TAIL / 2) * Table::<1, 1, IDX>::K);
        let crowd: std::collections::HashSet<u64> = ms.iter().map(|m| m[0]).collect();
        ms.extend(
            (1u64..)
                .filter(|m| !crowd.contains(m))
                .map(|m| [m])
                .take(t.limit - ms.len()),
        );
        for (i, m) in ms.iter().enumerate() {
            assert!(t.insert_new(m, mix(m), i as u32));
        }
        for _ in 0..3 {
            t.grow();
            assert!(matches!(t.mem, Memory::Mapped(_)), "still the reservation");
            assert_all_found(&t, &ms);
        }
        assert_eq!(t.mask + 1, 8 * n);
    }

    fn reallocation_with_extra<const IDX: bool>() {
        let mut t = Table::<1, 1, IDX>::new(1 << 20);
        let ms: Vec<[u64; 1]> = (1u64..200).map(|m| [m]).collect();
        for (i, m) in ms[..100].iter().enumerate() {
            assert!(t.insert_new(m, mix(m), i as u32));
        }
        let extra = ms[100..]
            .iter()
            .enumerate()
            .map(|(i, m)| (*m, (100 + i) as u32))
            .collect();
        let n = t.mask + 1;
        t.reallocate(4 * n, extra);
        assert_eq!(t.mask + 1, 4 * n);
        assert_all_found(&t, &ms);
    }
}
