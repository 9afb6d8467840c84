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
//! created the state being expanded is not generated (see `search.rs`, `Search::expand`; whether two
//! transitions commute is decided from their arcs, once): three to four firings in five on
//! the benchmark's parallel compositions. The state space found is the same, at the same
//! depths.

use std::time::Duration;

use crate::marking::Marking;
use crate::net::{Net, PlaceId, TransitionId};

mod compact;
mod encoding;
mod search;
mod table;

pub use compact::{CompactSpace, explore_compact};
pub use encoding::{Encoding, Key};

use search::{Compiled, run};
pub(crate) use table::mix;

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
    /// The net's markings do not fit the compact search's 128-bit keys.
    #[error("the net's markings need more than 128 bits in the compact encoding")]
    TooWide,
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

pub(super) const NO_PARENT: u32 = u32::MAX;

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
