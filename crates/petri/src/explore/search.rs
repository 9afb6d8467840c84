//! The breadth-first search itself: the net compiled to word masks, the trigger places that
//! pick the candidate transitions, which transitions commute (so that, without edges, a
//! successor reached another way is not generated), and the pipelined expand-and-settle loop
//! over the table.

use std::time::Instant;

use super::table::{OFF_THE_END, Table, ZERO, mix};
use super::{ExploreOptions, NO_PARENT, StateSpace, UnsafeFiring};
use crate::marking::{Marking, ones};
use crate::net::{Net, PlaceId, TransitionId, by_place};

/// The net compiled for exploration: per-transition word masks and input places.
pub(super) struct Compiled {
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
    pub(super) fn new(net: &Net, internal_only: bool) -> Self {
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

/// For each transition `u` (as offsets into one list), the transitions `t < u` that do not
/// commute with `u` where the search uses it: in a state `s = p·u` (`u` fired safely from
/// `p`) in which `t` is enabled and fires safely, `s·t = (p·t)·u` when `t` was enabled and
/// safe in `p` and any input they share is put back by both. This follows from the arcs
/// alone: `t` is enabled in `p` when `u` newly marks none of its inputs, safe in `p` when `u`
/// empties none of its outputs, and a shared input must be put back by `t` (that `u` puts it
/// back follows from `t` being enabled in `s`). Transitions that share no place commute, so
/// only those sharing one are compared.
pub(super) fn dependencies<M: AsRef<[u64]>>(pre: &[M], post: &[M]) -> (Vec<u32>, Vec<u32>) {
    let w = pre.first().map_or(0, |m| m.as_ref().len());
    let (pre, post): (Vec<&[u64]>, Vec<&[u64]>) = (
        pre.iter().map(AsRef::as_ref).collect(),
        post.iter().map(AsRef::as_ref).collect(),
    );
    let (pre, post) = (&pre[..], &post[..]);
    // The places a transition reads or writes.
    let touched = move |t: usize| ones((0..w).map(move |k| pre[t][k] | post[t][k]));
    // The transitions touching each place, in increasing order.
    let (off, touching) = by_place(64 * w, || {
        (0..pre.len()).flat_map(move |t| touched(t).map(move |p| (p, t as u32)))
    });
    let commute = |t: usize, u: usize| {
        let mut clash = 0;
        for k in 0..w {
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

pub(super) fn run<const W: usize, const L: usize, const IDX: bool>(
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
