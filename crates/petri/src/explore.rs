//! Exhaustive breadth-first exploration of the reachability graph of a 1-safe net.
//!
//! Markings are fixed-width bitsets (`[u64; W]`, `W` chosen from the place count) stored in
//! one flat arena (the breadth-first queue) and deduplicated in an open-addressing table that
//! keeps each marking inline with its index. Exploration is memory-bound, so the successors
//! of a state are computed first and their table slots touched together: the cache misses
//! overlap instead of queueing one after another. Only transitions whose
//! lowest-numbered input place is marked are examined for each state, so the cost per state
//! follows the number of tokens, not the size of the net. Breadth-first order gives shortest
//! counterexamples through parent pointers.

use std::time::{Duration, Instant};

use crate::marking::Marking;
use crate::net::{Net, PlaceId, TransitionId};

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
    words: usize,
    states: Vec<u64>,
    parent: Vec<(u32, u32)>,
    edge_off: Vec<u32>,
    edge_dst: Vec<u32>,
    edge_tr: Vec<u32>,
    /// States with no enabled transition (under the exploration's firing rule).
    pub dead: Vec<u32>,
    /// The first 1-safety violation, if any (the offending firing is not explored further).
    pub unsafe_firing: Option<UnsafeFiring>,
    /// Number of edges (all transitions fired, including to known states).
    pub edge_count: u64,
    /// Whether the state bound was reached.
    pub truncated: bool,
    /// Wall time of the exploration.
    pub elapsed: Duration,
    table_bytes: usize,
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

/// The net compiled for exploration: per-place candidate lists and per-transition word masks.
struct Compiled {
    first_off: Vec<u32>,
    first_tr: Vec<u32>,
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
        let np = net.place_count();
        let mut by_first: Vec<Vec<u32>> = vec![Vec::new(); np];
        let mut c = Compiled {
            first_off: Vec::with_capacity(np + 1),
            first_tr: Vec::new(),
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
            if internal_only && tr.trigger.is_event() {
                continue;
            }
            if let Some(first) = net.pre(t).iter().min() {
                by_first[first.index()].push(t.0);
            }
        }
        c.first_off.push(0);
        for list in by_first {
            c.first_tr.extend(list);
            c.first_off.push(c.first_tr.len() as u32);
        }
        c
    }
}

/// Open-addressing (linear probing) set of markings, each stored inline with its index.
struct Table<const W: usize> {
    slots: Vec<([u64; W], u32)>,
    mask: usize,
    len: usize,
}

const EMPTY: u32 = u32::MAX;

impl<const W: usize> Table<W> {
    fn new() -> Self {
        Self {
            slots: vec![([0; W], EMPTY); 1 << 12],
            mask: (1 << 12) - 1,
            len: 0,
        }
    }
    /// Reads the home slot of `h`, so that a later probe finds it in cache.
    #[inline]
    fn touch(&self, h: u64) -> u32 {
        self.slots[h as usize & self.mask].1
    }
    /// The index stored for `m`, or `new_idx` after inserting it (then `true`).
    #[inline]
    fn find_or_insert(&mut self, m: &[u64; W], h: u64, new_idx: u32) -> (u32, bool) {
        let mut i = h as usize & self.mask;
        loop {
            let slot = &mut self.slots[i];
            if slot.1 == EMPTY {
                *slot = (*m, new_idx);
                self.len += 1;
                if self.len * 20 > self.slots.len() * 17 {
                    self.grow();
                }
                return (new_idx, true);
            }
            if slot.0 == *m {
                return (slot.1, false);
            }
            i = (i + 1) & self.mask;
        }
    }
    fn find(&self, m: &[u64; W], h: u64) -> Option<u32> {
        let mut i = h as usize & self.mask;
        loop {
            let slot = &self.slots[i];
            if slot.1 == EMPTY {
                return None;
            }
            if slot.0 == *m {
                return Some(slot.1);
            }
            i = (i + 1) & self.mask;
        }
    }
    fn grow(&mut self) {
        let cap = self.slots.len() * 2;
        let old = std::mem::replace(&mut self.slots, vec![([0; W], EMPTY); cap]);
        self.mask = cap - 1;
        for (m, idx) in old {
            if idx != EMPTY {
                let mut i = mix(&m) as usize & self.mask;
                while self.slots[i].1 != EMPTY {
                    i = (i + 1) & self.mask;
                }
                self.slots[i] = (m, idx);
            }
        }
    }
    fn bytes(&self) -> usize {
        self.slots.capacity() * std::mem::size_of::<([u64; W], u32)>()
    }
}

/// Hash of a marking: one multiply-fold per word, then a 128-bit multiply finaliser so that
/// both the low bits (bucket) and the top bits (hashbrown's tag) depend on every place.
#[inline]
fn mix(words: &[u64]) -> u64 {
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
    macro_rules! dispatch {
        ($($w:literal),*) => {
            $(if need <= $w { return Ok(run::<$w>(&c, initial, opts)); })*
        };
    }
    dispatch!(1, 2, 4, 8, 16, 32, 64);
    Err(ExploreError::TooManyPlaces(net.place_count()))
}

fn run<const W: usize>(c: &Compiled, initial: &Marking, opts: &ExploreOptions) -> StateSpace {
    let start = Instant::now();
    let mut init = [0u64; W];
    for (i, w) in initial.words().iter().enumerate().take(W) {
        init[i] = *w;
    }
    let mut states: Vec<u64> = Vec::with_capacity(1024 * W);
    let mut n_states = 0usize;
    let mut parent: Vec<(u32, u32)> = Vec::with_capacity(1024);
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
    let pre_dense = dense(&c.pre_off, &c.pre);
    let post_dense = dense(&c.post_off, &c.post);
    let mut table: Table<W> = Table::new();
    let mut succ: Vec<([u64; W], u32, u64, u32)> = Vec::with_capacity(256);
    let mut edge_off: Vec<u32> = Vec::new();
    let mut edge_dst: Vec<u32> = Vec::new();
    let mut edge_tr: Vec<u32> = Vec::new();
    let record = opts.record_internal_edges;
    if record {
        edge_off.push(0);
    }
    let mut dead = Vec::new();
    let mut unsafe_firing = None;
    let mut edge_count = 0u64;
    let mut truncated = false;

    states.extend_from_slice(&init);
    n_states += 1;
    parent.push((NO_PARENT, NO_PARENT));
    table.find_or_insert(&init, mix(&init), 0);

    // States are expanded in batches so that the table probes of many successors overlap.
    const BATCH: usize = 16;
    let mut cur = 0usize;
    while cur < n_states {
        let batch_end = (cur + BATCH).min(n_states);
        while cur < batch_end {
            let mut m = [0u64; W];
            m.copy_from_slice(&states[cur * W..cur * W + W]);
            let mut enabled_any = false;
            for (w, &word) in m.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let p = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let (a, b) = (c.first_off[p] as usize, c.first_off[p + 1] as usize);
                    for &t in &c.first_tr[a..b] {
                        let t = t as usize;
                        let (pre, post) = (&pre_dense[t], &post_dense[t]);
                        let mut enabled = true;
                        for k in 0..W {
                            enabled &= m[k] & pre[k] == pre[k];
                        }
                        if !enabled {
                            continue;
                        }
                        enabled_any = true;
                        edge_count += 1;
                        let mut next = [0u64; W];
                        let mut clash = 0u64;
                        let mut clash_word = 0usize;
                        for k in 0..W {
                            let kept = m[k] & !pre[k];
                            let both = kept & post[k];
                            if both != 0 && clash == 0 {
                                clash = both;
                                clash_word = k;
                            }
                            next[k] = kept | post[k];
                        }
                        if clash != 0 {
                            if unsafe_firing.is_none() {
                                let place = clash_word * 64 + clash.trailing_zeros() as usize;
                                unsafe_firing = Some(UnsafeFiring {
                                    state: cur as u32,
                                    transition: TransitionId(t as u32),
                                    place: PlaceId(place as u32),
                                });
                            }
                            continue;
                        }
                        succ.push((next, t as u32, mix(&next), cur as u32));
                    }
                }
            }
            if !enabled_any {
                dead.push(cur as u32);
            }
            cur += 1;
        }
        // Touch every successor's slot first: the loads are independent, so their cache
        // misses overlap; the probes below then mostly hit.
        let mut acc = 0u32;
        for &(_, _, h, _) in &succ {
            acc ^= table.touch(h);
        }
        std::hint::black_box(acc);
        for &(next, t, h, src) in &succ {
            let dst = if n_states >= opts.max_states {
                // Only look up: a new marking is not stored any more.
                match table.find(&next, h) {
                    Some(dst) => dst,
                    None => {
                        truncated = true;
                        continue;
                    }
                }
            } else {
                let (dst, fresh) = table.find_or_insert(&next, h, n_states as u32);
                if fresh {
                    states.extend_from_slice(&next);
                    n_states += 1;
                    parent.push((src, t));
                }
                dst
            };
            if record {
                // Close the edge lists of the sources before `src` (they come in order).
                while edge_off.len() <= src as usize {
                    edge_off.push(edge_dst.len() as u32);
                }
                if !c.is_event[t as usize] {
                    edge_dst.push(dst);
                    edge_tr.push(t);
                }
            }
        }
        succ.clear();
        if record {
            while edge_off.len() <= cur {
                edge_off.push(edge_dst.len() as u32);
            }
        }
    }
    let table_bytes = table.bytes();
    drop(table);
    StateSpace {
        table_bytes,
        words: W,
        states,
        parent,
        edge_off,
        edge_dst,
        edge_tr,
        dead,
        unsafe_firing,
        edge_count,
        truncated,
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
