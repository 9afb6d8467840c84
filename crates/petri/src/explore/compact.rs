//! The compact search: breadth-first reachability with each stored state a key (the
//! marking encoded by the net's one-token components, see [`Encoding`]: as many bytes as
//! its bits need, up to 16) and nothing else.
//!
//! - **Keys** live packed in one array in breadth-first order, which is also the search's
//!   queue; the state number is the position. The array is a mapping reserved for
//!   `max_states` keys and committed as it fills, so it never holds more than it uses (a
//!   vector doubling would hold up to twice).
//! - **The index** is an open-addressing table of 32-bit slots: the state number plus one in
//!   the low bits, a tag from the key's hash in the bits `max_states` leaves free, so that a
//!   probe reads a key only when the tags agree. A probe looks at a cache line of sixteen
//!   slots at once (which are free, which carry the tag: one comparison each, no branch).
//!   It grows by 1.4 (not 2) when 80 % full, rebuilt from the keys after the old one is
//!   freed: between `4 / 0.8 = 5` and `4 × 1.4 / 0.8 = 7` bytes per state.
//! - **No parent pointers.** States are numbered by depth, and the search records where each
//!   depth begins; a trace is rebuilt backwards: a state's predecessor by a transition is
//!   unique (undo the firing on the key), and one at the depth before is in the index.
//!
//! So a stored state costs its key's bytes and at most 7 more (and two bytes while it waits
//! in the queue of creating transitions, which the commuting-successor rule needs), against the full
//! explorer's bitset marking, parent pointer and table entry. What it reports equals the
//! full explorer's: states, edges (every enabled firing), dead states, the first unsafe
//! firing met, and which transitions were ever enabled.

use std::time::{Duration, Instant};

use super::encoding::{Coded, Encoding, Key};
use super::search::dependencies;
use super::table::{Memory, prefetch_line};
use super::{ExploreError, ExploreOptions, UnsafeFiring};
use crate::marking::Marking;
use crate::net::{Net, PlaceId, TransitionId};

/// Address space for the keys, committed as it is touched, asking for transparent huge pages
/// once large (the keys' reads are random too).
fn mapping(bytes: usize) -> Option<memmap2::MmapMut> {
    let map = memmap2::MmapOptions::new()
        .len(bytes.max(1).next_multiple_of(4096))
        .no_reserve_swap()
        .map_anon()
        .ok()?;
    #[cfg(target_os = "linux")]
    if bytes >= 4 << 20 {
        let _ = map.advise(memmap2::Advice::HugePage);
    }
    Some(map)
}

/// The keys in state order, `width` bytes each, packed: a mapping reserved for
/// `max_states` keys and committed as it fills (a vector if the system refuses the
/// reservation). 16 bytes of room follow the last key, so that any key is read as one
/// 16-byte load.
struct Keys {
    mem: KeyMemory,
    width: usize,
    mask: Key,
    len: usize,
}

enum KeyMemory {
    Mapped(memmap2::MmapMut),
    Heap(Vec<u8>),
}

impl Keys {
    fn new(max: usize, bits: u32) -> Self {
        let width = bits.div_ceil(8).max(1) as usize;
        let bytes = max
            .saturating_add(2)
            .saturating_mul(width)
            .saturating_add(16);
        let mem = match mapping(bytes) {
            Some(map) => KeyMemory::Mapped(map),
            None => KeyMemory::Heap(vec![0; 16]),
        };
        let mask = if width >= 16 {
            Key::MAX
        } else {
            (1 << (8 * width)) - 1
        };
        Keys {
            mem,
            width,
            mask,
            len: 0,
        }
    }
    #[inline(always)]
    fn bytes_of(&self) -> &[u8] {
        match &self.mem {
            KeyMemory::Mapped(m) => m,
            KeyMemory::Heap(v) => v,
        }
    }
    #[inline(always)]
    fn get(&self, i: usize) -> Key {
        let at = i * self.width;
        let mut b = [0u8; 16];
        b.copy_from_slice(&self.bytes_of()[at..at + 16]);
        Key::from_le_bytes(b) & self.mask
    }
    #[inline(always)]
    fn push(&mut self, k: Key) {
        let (at, w) = (self.len * self.width, self.width);
        let bytes = match &mut self.mem {
            KeyMemory::Mapped(m) => &mut m[..],
            KeyMemory::Heap(v) => {
                v.resize(at + w + 16, 0);
                &mut v[..]
            }
        };
        bytes[at..at + w].copy_from_slice(&k.to_le_bytes()[..w]);
        self.len += 1;
    }
    /// Bytes committed: the pages of the mapping written so far.
    fn bytes(&self) -> usize {
        match &self.mem {
            KeyMemory::Mapped(_) => (self.len * self.width).next_multiple_of(4096),
            KeyMemory::Heap(v) => v.capacity(),
        }
    }
}

/// The index: 32-bit slots, `id + 1` in the low `id_bits`, a tag above; `n` home slots and
/// a tail of [`TAIL`] that probes run into (they do not wrap around).
struct Index {
    mem: Memory,
    n: usize,
    id_bits: u32,
    len: usize,
    limit: usize,
}

/// A probe's outcome: the state found, or the free slot where it goes, or no free slot
/// before the end of the tail (the index must grow).
enum Probe {
    Found(u32),
    Free(usize),
    OffTheEnd,
}

/// The index grows when this full, by this factor: between `4 / 0.8 = 5` and
/// `4 × 1.4 / 0.8 = 7` bytes per state.
const FULL: (usize, usize) = (4, 5);
const GROWTH: (usize, usize) = (7, 5);
/// Slots after the last home slot.
const TAIL: usize = 1024;
/// Slots examined at once: a cache line.
const LANES: usize = 16;

impl Index {
    fn with_slots(n: usize, id_bits: u32) -> Self {
        let n = n.max(64).next_multiple_of(LANES);
        // The explorer's table memory: cache-line aligned, huge pages once large.
        let mem = Memory::zeroed((n + TAIL).div_ceil(LANES));
        Index {
            mem,
            n,
            id_bits,
            len: 0,
            limit: n / FULL.1 * FULL.0,
        }
    }
    #[inline(always)]
    fn slots(&self) -> &[u32] {
        &bytemuck::cast_slice(self.mem.words())[..self.n + TAIL]
    }
    #[inline(always)]
    fn slots_mut(&mut self) -> &mut [u32] {
        let n = self.n + TAIL;
        &mut bytemuck::cast_slice_mut(self.mem.words_mut())[..n]
    }
    #[inline(always)]
    fn home(&self, h: u64) -> usize {
        ((h as u128 * self.n as u128) >> 64) as usize
    }
    /// The tag of hash `h`, in place above the id bits (0 when the ids take all 32).
    #[inline(always)]
    fn tag(&self, h: u64) -> u32 {
        if self.id_bits >= 32 {
            0
        } else {
            ((h as u32) >> self.id_bits) << self.id_bits
        }
    }
    #[inline(always)]
    fn id_mask(&self) -> u32 {
        if self.id_bits >= 32 {
            u32::MAX
        } else {
            (1 << self.id_bits) - 1
        }
    }
    #[inline(always)]
    fn prefetch(&self, h: u64) {
        prefetch_line(&self.slots()[self.home(h)]);
    }
    /// The slots of the line at `i` (a multiple of [`LANES`]) that are empty, and those
    /// that are taken with `tag`, as bit masks (one comparison per lane, no branch), lanes
    /// below `from` left out of both.
    #[inline(always)]
    fn lanes(&self, i: usize, from: usize, tag: u32) -> (u32, u32, [u32; LANES]) {
        let mut chunk = [0u32; LANES];
        chunk.copy_from_slice(&self.slots()[i..i + LANES]);
        let id_mask = self.id_mask();
        let (mut free, mut hit) = (0u32, 0u32);
        for (k, &s) in chunk.iter().enumerate() {
            free |= u32::from(s == 0) << k;
            hit |= u32::from(s != 0 && s & !id_mask == tag) << k;
        }
        let keep = u32::MAX << from;
        (free & keep, hit & keep, chunk)
    }
    /// Fetches the key that `key`'s first slot with a matching tag names (the slots are
    /// expected in cache).
    #[inline(always)]
    fn prefetch_key(&self, keys: &Keys, h: u64) {
        let home = self.home(h);
        let (free, hit, chunk) = self.lanes(home & !(LANES - 1), home % LANES, self.tag(h));
        let first = if free == 0 {
            hit
        } else {
            hit & ((1u32 << free.trailing_zeros()) - 1)
        };
        if first != 0 {
            let s = chunk[first.trailing_zeros() as usize];
            let at = ((s & self.id_mask()) - 1) as usize * keys.width;
            prefetch_line(&keys.bytes_of()[at]);
        }
    }
    /// Linear probing from the home slot, a line at a time.
    #[inline(always)]
    fn probe(&self, keys: &Keys, key: Key, h: u64) -> Probe {
        let tag = self.tag(h);
        let id_mask = self.id_mask();
        let home = self.home(h);
        let (mut i, mut from) = (home & !(LANES - 1), home % LANES);
        loop {
            let (free, hit, chunk) = self.lanes(i, from, tag);
            // The taken slots with the tag before the first free one.
            let mut cand = if free == 0 {
                hit
            } else {
                hit & ((1u32 << free.trailing_zeros()) - 1)
            };
            while cand != 0 {
                let id = (chunk[cand.trailing_zeros() as usize] & id_mask) - 1;
                if keys.get(id as usize) == key {
                    return Probe::Found(id);
                }
                cand &= cand - 1;
            }
            if free != 0 {
                return Probe::Free(i + free.trailing_zeros() as usize);
            }
            (i, from) = (i + LANES, 0);
            if i + LANES > self.n + TAIL {
                return Probe::OffTheEnd;
            }
        }
    }
    #[inline(always)]
    fn put(&mut self, slot: usize, id: u32, h: u64) {
        let tag = self.tag(h);
        self.slots_mut()[slot] = tag | (id + 1);
        self.len += 1;
    }
    /// Frees the slots, then builds a larger table from the keys (larger again should a
    /// probe run off the end of the tail).
    fn grow(&mut self, keys: &Keys) {
        let (id_bits, mut n) = (self.id_bits, self.n);
        loop {
            *self = Index::with_slots(1, id_bits);
            n = n / GROWTH.1 * GROWTH.0;
            *self = Index::with_slots(n, id_bits);
            if self.refill(keys) {
                return;
            }
        }
    }
    /// Inserts every key (all distinct); `false` if a probe ran off the end.
    fn refill(&mut self, keys: &Keys) -> bool {
        // Every key is new here: its first free slot from home is its place. The slots
        // are fetched a few dozen keys ahead.
        const AHEAD: usize = 32;
        let mut hashes = [0u64; AHEAD];
        for (id, h) in hashes.iter_mut().enumerate().take(keys.len) {
            *h = hash(keys.get(id));
            self.prefetch(*h);
        }
        for id in 0..keys.len {
            let h = hashes[id % AHEAD];
            if id + AHEAD < keys.len {
                let next = hash(keys.get(id + AHEAD));
                hashes[id % AHEAD] = next;
                self.prefetch(next);
            }
            let home = self.home(h);
            let (mut i, mut from) = (home & !(LANES - 1), home % LANES);
            loop {
                let (free, _, _) = self.lanes(i, from, 0);
                if free != 0 {
                    self.put(i + free.trailing_zeros() as usize, id as u32, h);
                    break;
                }
                (i, from) = (i + LANES, 0);
                if i + LANES > self.n + TAIL {
                    return false;
                }
            }
        }
        true
    }
    fn bytes(&self) -> usize {
        (self.n + TAIL) * 4
    }
}

#[inline(always)]
fn hash(k: Key) -> u64 {
    super::table::mix(&[k as u64, (k >> 64) as u64])
}

/// The result of a compact search.
pub struct CompactSpace {
    enc: Encoding,
    codes: Vec<Coded>,
    /// Transitions the firing rule lets fire.
    fires: Vec<bool>,
    keys: Keys,
    index: Index,
    /// The first state of each depth.
    layers: Vec<u32>,
    /// States with no enabled transition (under the exploration's firing rule).
    pub dead: Vec<u32>,
    /// The first 1-safety violation met, if any (not explored further).
    pub unsafe_firing: Option<UnsafeFiring>,
    /// Every enabled firing, to known states included.
    pub edge_count: u64,
    /// Whether the state bound was reached.
    pub truncated: bool,
    /// Wall time of the exploration.
    pub elapsed: Duration,
    enabled_seen: Vec<bool>,
    peak: usize,
}

impl CompactSpace {
    /// Number of distinct markings found.
    pub fn len(&self) -> usize {
        self.keys.len
    }
    /// Whether nothing was explored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Bits per key.
    pub fn key_bits(&self) -> u32 {
        self.enc.bits()
    }
    /// The encoding in use.
    pub fn encoding(&self) -> &Encoding {
        &self.enc
    }
    /// State `s` as a marking.
    pub fn marking(&self, s: u32) -> Marking {
        self.enc.decode(self.keys.get(s as usize))
    }
    /// Whether place `p` is marked in state `s`.
    pub fn has(&self, s: u32, p: PlaceId) -> bool {
        self.enc.has(self.keys.get(s as usize), p)
    }
    /// Whether transition `t` was enabled in some marking found.
    pub fn was_enabled(&self, t: TransitionId) -> bool {
        self.enabled_seen[t.index()]
    }
    /// Peak bytes of the stored states: the keys, the index and the queue of creating
    /// transitions, each at its largest (which is at the end).
    pub fn memory_bytes(&self) -> usize {
        self.peak
    }
    /// The depth of state `s` (its distance from the initial marking).
    pub fn depth(&self, s: u32) -> usize {
        self.layers.partition_point(|&l| l <= s) - 1
    }
    /// A shortest firing sequence from the initial marking to state `s`, rebuilt backwards:
    /// for each depth, the first transition (by number) whose firing undone on the key
    /// gives a state of the depth before.
    pub fn trace_to(&self, s: u32) -> Vec<TransitionId> {
        let keys = &self.keys;
        let mut out = Vec::new();
        let (mut cur, mut d) = (s, self.depth(s));
        while d > 0 {
            let key = keys.get(cur as usize);
            let (lo, hi) = (self.layers[d - 1], self.layers[d]);
            let step = self.codes.iter().enumerate().find_map(|(t, c)| {
                if !self.fires[t] || key & c.out_mask != c.out_val {
                    return None;
                }
                let before = (key & !c.out_mask) | c.in_val;
                match self.index.probe(keys, before, hash(before)) {
                    Probe::Found(p) if (lo..hi).contains(&p) => Some((p, t)),
                    _ => None,
                }
            });
            let Some((p, t)) = step else {
                // Unreachable: every state past depth 0 has a predecessor one depth up.
                break;
            };
            out.push(TransitionId(t as u32));
            cur = p;
            d -= 1;
        }
        out.reverse();
        out
    }
}

/// The creator of the initial state.
const NO_CREATOR: u16 = u16::MAX;

/// Candidates are gathered this many at a time, so that a list's length costs no branch.
const CHUNK: usize = 4;

/// Explores `net` from `initial` with compact stored states. Fails when the key would need
/// more than 128 bits (the full explorer takes such nets).
pub fn explore_compact(
    net: &Net,
    initial: &Marking,
    opts: &ExploreOptions,
) -> Result<CompactSpace, ExploreError> {
    let start = Instant::now();
    let enc = Encoding::of(net, initial).ok_or(ExploreError::TooWide)?;
    let init = enc.encode(initial).ok_or(ExploreError::TooWide)?;
    let nt = net.transition_count();
    let codes: Vec<Coded> = net.transitions().map(|(t, _)| enc.code(net, t)).collect();
    // Transitions without input places never fire (as in the full explorer).
    let fires: Vec<bool> = net
        .transitions()
        .map(|(t, tr)| {
            let barred = opts.internal_only && tr.trigger.is_event();
            !(barred || codes[t.index()].never || net.pre(t).is_empty())
        })
        .collect();
    // Candidate lists per (component, value): each transition under its trigger, the input
    // place of the largest component (marked least often, as a rule).
    let fields = enc.fields();
    let mut base = Vec::with_capacity(fields.len() + 1);
    base.push(0usize);
    for &(_, width) in &fields {
        base.push(base.last().copied().unwrap_or(0) + (1usize << width));
    }
    let slots = base.last().copied().unwrap_or(0);
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); slots];
    for (t, _) in net.transitions() {
        if !fires[t.index()] {
            continue;
        }
        let trigger = net
            .pre(t)
            .iter()
            .map(|&p| enc.field_of(p))
            .max_by_key(|&(g, _, size)| (size, std::cmp::Reverse(g)));
        if let Some((g, v, _)) = trigger {
            lists[base[g as usize] + v as usize].push(t.0);
        }
    }
    let mut off = Vec::with_capacity(slots + 1);
    let mut tr: Vec<u32> = Vec::new();
    off.push(0u32);
    for l in &lists {
        tr.extend(l);
        off.push(tr.len() as u32);
    }
    tr.extend([0; CHUNK]);
    let max_states = opts.max_states.clamp(1, u32::MAX as usize - 1);
    let id_bits = u64::BITS - (max_states as u64 + 1).leading_zeros();
    let mut keys = Keys::new(max_states, enc.bits());
    let mut index = Index::with_slots(1024, id_bits);
    let mut layers = vec![0u32];
    let mut dead = Vec::new();
    let mut unsafe_firing = None;
    let mut edge_count = 0u64;
    let mut truncated = false;
    let mut enabled_seen = vec![false; nt];
    let h0 = hash(init);
    if let Probe::Free(slot) = index.probe(&keys, init, h0) {
        index.put(slot, 0, h0);
    }
    keys.push(init);

    // Pipelined: a batch's successors are generated while the two before it are on their
    // way through the index (below).
    const BATCH: usize = 32;
    let mut ready: Vec<(Key, u64, u32, u32)> = Vec::with_capacity(BATCH * 16);
    let mut coming: Vec<(Key, u64, u32, u32)> = Vec::with_capacity(BATCH * 16);
    let mut settling: Vec<(Key, u64, u32, u32)> = Vec::with_capacity(BATCH * 16);
    let mut cand = vec![0u32; nt + CHUNK * (fields.len() + 1)];
    // Which transitions commute (from the arcs, as the full explorer decides it), and the
    // creating transition of each state not yet expanded (only the queue's: freed as the
    // search goes).
    let words = net.place_count().div_ceil(64).max(1);
    let dense = |ps: &[PlaceId]| {
        let mut m = vec![0u64; words];
        for p in ps {
            m[p.index() / 64] |= 1 << (p.index() % 64);
        }
        m
    };
    let pre: Vec<Vec<u64>> = net.transitions().map(|(t, _)| dense(net.pre(t))).collect();
    let post: Vec<Vec<u64>> = net.transitions().map(|(t, _)| dense(net.post(t))).collect();
    let (dep_off, dep) = dependencies(&pre, &post);
    let mut dep_mark = vec![0u64; nt.div_ceil(64)];
    // (Two bytes each: a net of 65,535 transitions or more does without the rule.)
    let mut creators: std::collections::VecDeque<u16> = std::collections::VecDeque::new();
    creators.push_back(NO_CREATOR);
    let mut cur = 0usize;
    loop {
        let to = (cur + BATCH).min(keys.len);
        for s in cur..to {
            let key = keys.get(s);
            let mut c = 0;
            for (g, &(shift, width)) in fields.iter().enumerate() {
                let v = (key >> shift) & ((1 << width) - 1);
                let at = base[g] + v as usize;
                let (mut a, b) = (off[at] as usize, off[at + 1] as usize);
                while a < b {
                    cand[c..c + CHUNK].copy_from_slice(&tr[a..a + CHUNK]);
                    c += (b - a).min(CHUNK);
                    a += CHUNK;
                }
            }
            // The creating transition `u`: successors by the `t < u` that commute with it
            // are reached another way and not generated (as in the full explorer).
            let u = creators.pop_front().unwrap_or(NO_CREATOR);
            let (below, deps) = if u == NO_CREATOR {
                (0, &[][..])
            } else {
                let (a, b) = (dep_off[u as usize], dep_off[u as usize + 1]);
                (u32::from(u), &dep[a as usize..b as usize])
            };
            for &t in deps {
                dep_mark[t as usize / 64] |= 1 << (t % 64);
            }
            let mut any = false;
            for &t in &cand[..c] {
                let code = &codes[t as usize];
                if key & code.in_mask != code.in_val {
                    continue;
                }
                any = true;
                edge_count += 1;
                enabled_seen[t as usize] = true;
                if key & code.clash != 0 {
                    if unsafe_firing.is_none() {
                        let bit = (key & code.clash).trailing_zeros();
                        unsafe_firing = Some(UnsafeFiring {
                            state: s as u32,
                            transition: TransitionId(t),
                            place: enc.place_at(bit),
                        });
                    }
                    continue;
                }
                if t < below && dep_mark[t as usize / 64] >> (t % 64) & 1 == 0 {
                    continue;
                }
                let next = (key & !code.out_mask) | code.out_val;
                coming.push((next, hash(next), s as u32, t));
            }
            for &t in deps {
                dep_mark[t as usize / 64] = 0;
            }
            if !any {
                dead.push(s as u32);
            }
        }
        cur = to;
        // Three batches in flight, one step each per successor: the newest's index lines
        // are fetched; the middle one's lines, arrived by now, name the key each is likely
        // to be compared with, and that key is fetched; the oldest is looked up, its lines
        // and keys in cache. Spread out like this the misses overlap with the work.
        let most = coming.len().max(ready.len()).max(settling.len());
        for j in 0..most {
            if let Some(&(_, h, _, _)) = coming.get(j) {
                index.prefetch(h);
            }
            if let Some(&(_, h, _, _)) = ready.get(j) {
                index.prefetch_key(&keys, h);
            }
            let Some(&(next, h, src, by)) = settling.get(j) else {
                continue;
            };
            if index.len >= index.limit {
                index.grow(&keys);
            }
            let mut found = index.probe(&keys, next, h);
            while let Probe::OffTheEnd = found {
                index.grow(&keys);
                found = index.probe(&keys, next, h);
            }
            match found {
                Probe::Found(_) | Probe::OffTheEnd => {}
                Probe::Free(_) if keys.len >= max_states => truncated = true,
                Probe::Free(slot) => {
                    let id = keys.len as u32;
                    // A new state one deeper than the deepest so far opens its depth.
                    if src >= *layers.last().unwrap_or(&0) {
                        layers.push(id);
                    }
                    index.put(slot, id, h);
                    keys.push(next);
                    creators.push_back(u16::try_from(by).unwrap_or(NO_CREATOR));
                }
            }
        }
        settling.clear();
        std::mem::swap(&mut settling, &mut ready);
        std::mem::swap(&mut ready, &mut coming);
        if ready.is_empty() && settling.is_empty() && cur >= keys.len {
            break;
        }
    }
    layers.push(keys.len as u32);
    // The keys, the index (the old one is freed before a larger one is made) and the
    // creators' queue (a deque does not shrink) only grow: their sum is largest now.
    let peak = keys.bytes() + index.bytes() + creators.capacity() * 2;
    Ok(CompactSpace {
        enc,
        codes,
        fires,
        keys,
        index,
        layers,
        dead,
        unsafe_firing,
        edge_count,
        truncated,
        elapsed: start.elapsed(),
        enabled_seen,
        peak,
    })
}
