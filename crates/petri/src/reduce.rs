//! Partial-order reduction: a breadth-first search that fires, in each marking, only the
//! enabled transitions of a *stubborn set*, so that independent parallel branches are not
//! explored in every interleaving.
//!
//! A set `T` of transitions is stubborn in a marking `m` when
//! - **D1** for every enabled `t` in `T`, every transition that shares a place with `t` (as
//!   input or output) is in `T`; for every disabled `t` in `T`, every transition that can put
//!   a token on one chosen empty input place of `t` (its *scapegoat*) is in `T`. So no firing
//!   sequence outside `T` can enable a transition of `T`, and an enabled transition of `T`
//!   commutes with any such sequence;
//! - **D2** `T` holds an enabled transition when one is enabled.
//!
//! D1 and D2 preserve every reachable deadlock. The other properties are preserved by
//! *visibility classes* (a set holding an enabled transition of a class holds the class),
//! by adding to `T` what a path to a sought marking must fire (an *up-set*: the quiescence
//! and enabling goals), and by the cycle proviso on terminal strongly connected components
//! (see [`Goals`], and `docs/petri.md` for the argument).

use std::time::Instant;

use hashbrown::HashTable;
use hashbrown::hash_table::Entry;

use crate::explore::{ExploreError, MAX_PLACES, StateSpace, UnsafeFiring, mix};
use crate::marking::Marking;
use crate::net::{Net, PlaceId, TransitionId, by_place};

/// What the reduced search preserves besides the deadlocks and 1-safety violations.
#[derive(Clone, Debug, Default)]
pub struct Goals {
    /// Classes of *visible* transitions, one per property over the marking of some places
    /// (and the firing of some transitions): the transitions that can change what the
    /// property looks at. When a stubborn set holds an enabled transition of a class, it
    /// holds the whole class. With the cycle proviso, every sequence of what a class sees
    /// along a path of the full graph (its transitions fired, its places' marking) is seen
    /// along a path of the reduced graph.
    pub visible: Vec<Vec<TransitionId>>,
    /// Markings where no transition in this set fires safely (the verifier's *quiescent*
    /// markings, with its internal transitions): while one does, the stubborn set holds one
    /// that does (with its D1 closure, which holds every transition that can disable it).
    pub quiescent: Option<Vec<TransitionId>>,
    /// Transitions whose enabling is sought: they are in every stubborn set while none of
    /// them is enabled (so a marking enabling one of them is reached if there is one).
    pub enabling: Vec<TransitionId>,
}

/// Options of a reduced search.
#[derive(Clone, Debug)]
pub struct ReduceOptions {
    /// Stop (inconclusive) after this many distinct markings.
    pub max_states: usize,
    /// What to preserve besides deadlocks and 1-safety violations.
    pub goals: Goals,
}

/// The result of a reduced search.
#[derive(Debug, Clone)]
pub struct Reduced {
    /// The markings reached, with parents, dead markings and the first unsafe firing (no
    /// edges are kept).
    pub space: StateSpace,
    /// The markings where no transition of [`Goals::quiescent`] fires safely.
    pub quiescent: Vec<u32>,
    /// Transitions enabled in some marking reached.
    pub seen_enabled: Vec<bool>,
    /// Markings expanded fully (the cycle proviso, or no stubborn set smaller than the
    /// enabled set).
    pub full_expansions: usize,
}

/// The net compiled for the reduced search.
struct Compiled {
    words: usize,
    /// Per transition, `words` words each.
    pre: Vec<u64>,
    post: Vec<u64>,
    /// Transitions sharing a place with each transition (itself included).
    near_off: Vec<u32>,
    near: Vec<u32>,
    /// For each place, the transitions that mark it from empty (`p` in post, not in pre).
    prod_off: Vec<u32>,
    prod: Vec<u32>,
    /// Input places of each transition.
    in_off: Vec<u32>,
    inputs: Vec<u32>,
    /// The visibility classes of each transition, and each class's members.
    class_off: Vec<u32>,
    class_of: Vec<u32>,
    members: Vec<Vec<u32>>,
    quiescent: Option<Vec<bool>>,
}

impl Compiled {
    fn new(net: &Net, goals: &Goals) -> Self {
        let words = net.place_count().div_ceil(64).max(1);
        let nt = net.transition_count();
        let mut pre = vec![0u64; nt * words];
        let mut post = vec![0u64; nt * words];
        for (t, _) in net.transitions() {
            for p in net.pre(t) {
                pre[t.index() * words + p.index() / 64] |= 1 << (p.index() % 64);
            }
            for p in net.post(t) {
                post[t.index() * words + p.index() / 64] |= 1 << (p.index() % 64);
            }
        }
        let np = net.place_count();
        let (touch_off, touching) = by_place(np, || {
            net.transitions().flat_map(move |(t, _)| {
                let mut ps: Vec<usize> = net
                    .pre(t)
                    .iter()
                    .chain(net.post(t))
                    .map(|p| p.index())
                    .collect();
                ps.sort_unstable();
                ps.dedup();
                ps.into_iter().map(move |p| (p, t.0))
            })
        });
        let (prod_off, prod) = by_place(np, || {
            net.transitions().flat_map(move |(t, _)| {
                net.post(t)
                    .iter()
                    .filter(move |p| !net.pre(t).contains(p))
                    .map(move |p| (p.index(), t.0))
            })
        });
        let (mut near_off, mut near) = (vec![0u32], Vec::new());
        let mut seen = vec![u32::MAX; nt];
        for (t, _) in net.transitions() {
            for p in net.pre(t).iter().chain(net.post(t)) {
                for &u in
                    &touching[touch_off[p.index()] as usize..touch_off[p.index() + 1] as usize]
                {
                    if seen[u as usize] != t.0 {
                        seen[u as usize] = t.0;
                        near.push(u);
                    }
                }
            }
            near_off.push(near.len() as u32);
        }
        let (mut in_off, mut inputs) = (vec![0u32], Vec::new());
        for (t, _) in net.transitions() {
            inputs.extend(net.pre(t).iter().map(|p| p.0));
            in_off.push(inputs.len() as u32);
        }
        let members: Vec<Vec<u32>> = goals
            .visible
            .iter()
            .map(|class| {
                let mut m: Vec<u32> = class.iter().map(|t| t.0).collect();
                m.sort_unstable();
                m.dedup();
                m
            })
            .collect();
        let (class_off, class_of) = by_place(nt, || {
            members
                .iter()
                .enumerate()
                .flat_map(|(k, m)| m.iter().map(move |&t| (t as usize, k as u32)))
        });
        let quiescent = goals.quiescent.as_ref().map(|ts| {
            let mut q = vec![false; nt];
            for t in ts {
                q[t.index()] = true;
            }
            q
        });
        Compiled {
            words,
            pre,
            post,
            near_off,
            near,
            prod_off,
            prod,
            in_off,
            inputs,
            class_off,
            class_of,
            members,
            quiescent,
        }
    }
    fn pre(&self, t: u32) -> &[u64] {
        &self.pre[t as usize * self.words..(t as usize + 1) * self.words]
    }
    fn post(&self, t: u32) -> &[u64] {
        &self.post[t as usize * self.words..(t as usize + 1) * self.words]
    }
    fn producers(&self, p: u32) -> &[u32] {
        &self.prod[self.prod_off[p as usize] as usize..self.prod_off[p as usize + 1] as usize]
    }
    fn enabled(&self, m: &[u64], t: u32) -> bool {
        self.pre(t).iter().zip(m).all(|(&a, &b)| a & b == a)
    }
    /// Whether `t`, enabled in `m`, would put a second token on a place.
    fn unsafe_place(&self, m: &[u64], t: u32) -> Option<usize> {
        let (pre, post) = (self.pre(t), self.post(t));
        (0..self.words).find_map(|k| {
            let clash = m[k] & !pre[k] & post[k];
            (clash != 0).then(|| k * 64 + clash.trailing_zeros() as usize)
        })
    }
}

/// A stubborn set under construction: membership bits and the work list of its closure.
struct Closure {
    member: Vec<bool>,
    list: Vec<u32>,
    work: Vec<u32>,
    /// Visibility classes added whole, and which.
    opened: Vec<bool>,
    opened_list: Vec<u32>,
    /// Enabled members closed so far.
    enabled_members: usize,
}

impl Closure {
    fn new(nt: usize, classes: usize) -> Self {
        Self {
            member: vec![false; nt],
            list: Vec::new(),
            work: Vec::new(),
            opened: vec![false; classes],
            opened_list: Vec::new(),
            enabled_members: 0,
        }
    }
    fn clear(&mut self) {
        for &t in &self.list {
            self.member[t as usize] = false;
        }
        for &k in &self.opened_list {
            self.opened[k as usize] = false;
        }
        self.list.clear();
        self.work.clear();
        self.opened_list.clear();
        self.enabled_members = 0;
    }
    fn add(&mut self, t: u32) {
        if !self.member[t as usize] {
            self.member[t as usize] = true;
            self.list.push(t);
            self.work.push(t);
        }
    }
    fn copy_from(&mut self, other: &Closure) {
        self.clear();
        for &t in &other.list {
            self.member[t as usize] = true;
            self.list.push(t);
        }
        for &k in &other.opened_list {
            self.opened[k as usize] = true;
            self.opened_list.push(k);
        }
        self.enabled_members = other.enabled_members;
    }
    /// Closes the set under D1 in marking `m` (`enabled[t]`: `t` is enabled in `m`), and
    /// under visibility: an enabled member brings its classes whole. Gives up (`false`,
    /// the set left unclosed) once it holds more than `limit` enabled transitions.
    fn close(&mut self, c: &Compiled, m: &[u64], enabled: &[bool], limit: usize) -> bool {
        while let Some(t) = self.work.pop() {
            let t = t as usize;
            if enabled[t] {
                self.enabled_members += 1;
                if self.enabled_members > limit {
                    return false;
                }
                for &u in &c.near[c.near_off[t] as usize..c.near_off[t + 1] as usize] {
                    self.add(u);
                }
                for &k in &c.class_of[c.class_off[t] as usize..c.class_off[t + 1] as usize] {
                    if !self.opened[k as usize] {
                        self.opened[k as usize] = true;
                        self.opened_list.push(k);
                        for &u in &c.members[k as usize] {
                            self.add(u);
                        }
                    }
                }
            } else {
                // The scapegoat: the empty input place with the fewest producers not yet in
                // the set (each of them would be added).
                let ins = &c.inputs[c.in_off[t] as usize..c.in_off[t + 1] as usize];
                let empty = ins
                    .iter()
                    .filter(|&&p| m[p as usize / 64] >> (p % 64) & 1 == 0);
                let Some(&p) = empty.min_by_key(|&&p| {
                    c.producers(p)
                        .iter()
                        .filter(|&&u| !self.member[u as usize])
                        .count()
                }) else {
                    continue;
                };
                for &u in c.producers(p) {
                    self.add(u);
                }
            }
        }
        true
    }
}

/// The search in progress.
struct Search<'a> {
    c: Compiled,
    goals: &'a Goals,
    nt: usize,
    max_states: usize,
    arena: Vec<u64>,
    parent: Vec<(u32, u32)>,
    /// The markings found, as their indices into `arena`.
    index: HashTable<u32>,
    /// The reduced graph's edges, as (source, transition, target), in the order fired.
    edges: Vec<(u32, u32, u32)>,
    dead: Vec<u32>,
    quiescent: Vec<u32>,
    seen_enabled: Vec<bool>,
    unsafe_firing: Option<UnsafeFiring>,
    truncated: bool,
    full_expansions: usize,
    // Scratch for one marking.
    m: Vec<u64>,
    next: Vec<u64>,
    enabled: Vec<bool>,
    fires: Vec<bool>,
    en_list: Vec<u32>,
    forced: Closure,
    trial: Closure,
    best: Closure,
}

impl Search<'_> {
    /// Loads marking `s` and finds what is enabled in it and what fires safely.
    fn load(&mut self, s: usize) {
        let w = self.c.words;
        self.m.copy_from_slice(&self.arena[s * w..(s + 1) * w]);
        for &t in &self.en_list {
            self.enabled[t as usize] = false;
            self.fires[t as usize] = false;
        }
        self.en_list.clear();
        for t in 0..self.nt as u32 {
            if self.c.enabled(&self.m, t) {
                self.enabled[t as usize] = true;
                self.en_list.push(t);
                if self.c.unsafe_place(&self.m, t).is_none() {
                    self.fires[t as usize] = true;
                }
            }
        }
    }

    /// Fires `t` from marking `s` (loaded): stores the target if new and records the edge.
    fn fire(&mut self, s: usize, t: u32) {
        let w = self.c.words;
        let (pre, post) = (self.c.pre(t), self.c.post(t));
        for k in 0..w {
            self.next[k] = (self.m[k] & !pre[k]) | post[k];
        }
        let arena = &self.arena;
        let at = |i: u32| &arena[i as usize * w..(i as usize + 1) * w];
        let dst = match self
            .index
            .entry(mix(&self.next), |&i| at(i) == self.next, |&i| mix(at(i)))
        {
            Entry::Occupied(e) => *e.get(),
            Entry::Vacant(_) if self.parent.len() >= self.max_states => {
                self.truncated = true;
                return;
            }
            Entry::Vacant(e) => {
                let d = self.parent.len() as u32;
                e.insert(d);
                self.arena.extend_from_slice(&self.next);
                self.parent.push((s as u32, t));
                d
            }
        };
        self.edges.push((s as u32, t, dst));
    }

    /// Expands marking `s` for the first time: records what it is (dead, quiescent, an
    /// unsafe firing) and fires its stubborn set.
    fn expand(&mut self, s: usize) {
        self.load(s);
        for &t in &self.en_list {
            self.seen_enabled[t as usize] = true;
        }
        if self.unsafe_firing.is_none()
            && let Some(&t) = self.en_list.iter().find(|&&t| !self.fires[t as usize])
        {
            let place = self.c.unsafe_place(&self.m, t).unwrap_or(0);
            self.unsafe_firing = Some(UnsafeFiring {
                state: s as u32,
                transition: TransitionId(t),
                place: PlaceId(place as u32),
            });
        }
        let quiet = self.c.quiescent.as_ref().map(|q| {
            !self
                .en_list
                .iter()
                .any(|&t| q[t as usize] && self.fires[t as usize])
        });
        if quiet == Some(true) {
            self.quiescent.push(s as u32);
        }
        if self.en_list.is_empty() {
            self.dead.push(s as u32);
            return;
        }
        let creator = self.parent[s].1;
        let full = !self.stubborn(quiet == Some(false), creator);
        if full {
            self.full_expansions += 1;
        }
        for k in 0..self.en_list.len() {
            let t = self.en_list[k];
            if self.fires[t as usize] && (full || self.best.member[t as usize]) {
                self.fire(s, t);
            }
        }
    }

    /// Chooses a stubborn set for the loaded marking into `best`; `false` when the marking
    /// is to be expanded fully (no smaller set).
    fn stubborn(&mut self, needs_quiet_goal: bool, creator: u32) -> bool {
        let c = &self.c;
        let m = &self.m;
        let forced = &mut self.forced;
        forced.clear();
        if !self.goals.enabling.iter().any(|t| self.enabled[t.index()]) {
            for t in &self.goals.enabling {
                forced.add(t.0);
            }
        }
        forced.close(c, m, &self.enabled, usize::MAX);
        let enabled = &self.enabled;
        let fires = &self.fires;
        let quiet =
            |t: u32| c.quiescent.as_ref().is_some_and(|q| q[t as usize]) && fires[t as usize];
        // D2, and the quiescence goal: one transition of the set that the goal watches
        // fires safely.
        let ok = |s: &Closure| {
            s.list.iter().any(|&t| enabled[t as usize])
                && (!needs_quiet_goal || s.list.iter().any(|&t| quiet(t)))
        };
        if ok(forced) {
            self.best.copy_from(forced);
        } else {
            // Among sets of as few enabled transitions, one that goes on where the step
            // that created this marking left off (it takes a token that step put): the
            // search then follows one branch at a time, and a cycle closes over the
            // markings already found instead of starting again beside them.
            let goes_on = |e: u32| {
                creator != u32::MAX
                    && c.pre(e)
                        .iter()
                        .zip(c.post(creator))
                        .any(|(a, b)| a & b != 0)
            };
            let mut best_count = (usize::MAX, true);
            for &e in &self.en_list {
                if (needs_quiet_goal && !quiet(e)) || forced.member[e as usize] {
                    continue;
                }
                self.trial.copy_from(forced);
                self.trial.add(e);
                // A set is kept only if it has fewer enabled transitions than the best so
                // far, or as few and goes on: larger ones are given up half-way.
                let limit = match goes_on(e) && best_count.1 {
                    true => best_count.0,
                    false => best_count.0.saturating_sub(1),
                };
                if !self.trial.close(c, m, enabled, limit) || !ok(&self.trial) {
                    continue;
                }
                let count = self.trial.enabled_members;
                if (count, !goes_on(e)) < best_count {
                    best_count = (count, !goes_on(e));
                    std::mem::swap(&mut self.best, &mut self.trial);
                    if best_count == (1, false) {
                        break;
                    }
                }
            }
            if best_count.0 == usize::MAX {
                return false;
            }
        }
        !self.en_list.iter().all(|&t| self.best.member[t as usize])
    }

    /// The cycle proviso, checked on the graph built so far: in every terminal strongly
    /// connected component, every transition enabled somewhere in it must be fired
    /// somewhere in it. Returns the markings to expand fully (one per component that
    /// breaks it: the first with an enabled transition never fired in the component).
    fn ignored(&mut self) -> Vec<u32> {
        let n = self.parent.len();
        let (off, dst) = {
            let (mut off, mut dst) = (vec![0u32; n + 1], vec![0u32; self.edges.len()]);
            for &(s, _, _) in &self.edges {
                off[s as usize + 1] += 1;
            }
            for k in 0..n {
                off[k + 1] += off[k];
            }
            let mut fill = off.clone();
            for &(s, _, d) in &self.edges {
                dst[fill[s as usize] as usize] = d;
                fill[s as usize] += 1;
            }
            (off, dst)
        };
        let comp = strong_components(n, &off, &dst);
        let count = comp.iter().map(|&k| k as usize + 1).max().unwrap_or(0);
        // Terminal: no edge leaves the component.
        let mut terminal = vec![true; count];
        for &(s, _, d) in &self.edges {
            if comp[s as usize] != comp[d as usize] {
                terminal[comp[s as usize] as usize] = false;
            }
        }
        // Transitions fired inside each terminal component.
        let mut fired: std::collections::HashSet<(u32, u32)> = std::collections::HashSet::new();
        for &(s, t, _) in &self.edges {
            if terminal[comp[s as usize] as usize] {
                fired.insert((comp[s as usize], t));
            }
        }
        let mut done = vec![false; count];
        let mut out = Vec::new();
        for (s, &k) in comp.iter().enumerate() {
            if !terminal[k as usize] || done[k as usize] {
                continue;
            }
            self.load(s);
            if self
                .en_list
                .iter()
                .any(|&t| self.fires[t as usize] && !fired.contains(&(k, t)))
            {
                done[k as usize] = true;
                out.push(s as u32);
            }
        }
        out
    }
}

/// Strongly connected components of a graph in compressed rows (iterative Tarjan):
/// the component of each vertex.
fn strong_components(n: usize, off: &[u32], dst: &[u32]) -> Vec<u32> {
    const NONE: u32 = u32::MAX;
    let mut index = vec![NONE; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![NONE; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut call: Vec<(u32, u32)> = Vec::new();
    let (mut next_index, mut next_comp) = (0u32, 0u32);
    for root in 0..n as u32 {
        if index[root as usize] != NONE {
            continue;
        }
        call.push((root, off[root as usize]));
        index[root as usize] = next_index;
        low[root as usize] = next_index;
        next_index += 1;
        stack.push(root);
        on_stack[root as usize] = true;
        while let Some(&mut (v, ref mut e)) = call.last_mut() {
            if *e < off[v as usize + 1] {
                let u = dst[*e as usize];
                *e += 1;
                if index[u as usize] == NONE {
                    index[u as usize] = next_index;
                    low[u as usize] = next_index;
                    next_index += 1;
                    stack.push(u);
                    on_stack[u as usize] = true;
                    call.push((u, off[u as usize]));
                } else if on_stack[u as usize] {
                    low[v as usize] = low[v as usize].min(index[u as usize]);
                }
            } else {
                call.pop();
                if let Some(&(p, _)) = call.last() {
                    low[p as usize] = low[p as usize].min(low[v as usize]);
                }
                if low[v as usize] == index[v as usize] {
                    while let Some(u) = stack.pop() {
                        on_stack[u as usize] = false;
                        comp[u as usize] = next_comp;
                        if u == v {
                            break;
                        }
                    }
                    next_comp += 1;
                }
            }
        }
    }
    comp
}

/// Explores the reduced reachability graph of `net` from `initial`.
///
/// Every deadlock reachable in the full graph is reached; so is a 1-safety violation when
/// there is one; so is every kind of marking the [`Goals`] name. Counterexamples are
/// shortest in the reduced graph (not always in the full one) and are real firing
/// sequences of the net.
pub fn explore_reduced(
    net: &Net,
    initial: &Marking,
    opts: &ReduceOptions,
) -> Result<Reduced, ExploreError> {
    if net.place_count() > MAX_PLACES {
        return Err(ExploreError::TooManyPlaces(net.place_count()));
    }
    let start = Instant::now();
    let c = Compiled::new(net, &opts.goals);
    let w = c.words;
    let nt = net.transition_count();
    let classes = opts.goals.visible.len();
    let mut init = vec![0u64; w];
    for (k, x) in initial.words().iter().enumerate().take(w) {
        init[k] = *x;
    }
    let mut index = HashTable::new();
    index.insert_unique(mix(&init), 0, |_| mix(&init));
    let mut s = Search {
        c,
        goals: &opts.goals,
        nt,
        max_states: opts.max_states.max(1),
        arena: init,
        parent: vec![(u32::MAX, u32::MAX)],
        index,
        edges: Vec::new(),
        dead: Vec::new(),
        quiescent: Vec::new(),
        seen_enabled: vec![false; nt],
        unsafe_firing: None,
        truncated: false,
        full_expansions: 0,
        m: vec![0; w],
        next: vec![0; w],
        enabled: vec![false; nt],
        fires: vec![false; nt],
        en_list: Vec::new(),
        forced: Closure::new(nt, classes),
        trial: Closure::new(nt, classes),
        best: Closure::new(nt, classes),
    };
    let mut cur = 0;
    loop {
        while cur < s.parent.len() {
            s.expand(cur);
            cur += 1;
        }
        if s.truncated {
            break;
        }
        let again = s.ignored();
        if again.is_empty() {
            break;
        }
        for q in again {
            // Fire what the stubborn set left out.
            s.load(q as usize);
            let done: std::collections::HashSet<u32> =
                s.edges.iter().filter(|e| e.0 == q).map(|e| e.1).collect();
            for k in 0..s.en_list.len() {
                let t = s.en_list[k];
                if s.fires[t as usize] && !done.contains(&t) {
                    s.fire(q as usize, t);
                }
            }
            s.full_expansions += 1;
        }
    }
    let lookups = s.edges.len() as u64;
    let space = StateSpace {
        words: w,
        table_bytes: s.index.allocation_size() + s.edges.capacity() * 12,
        states: s.arena,
        parent: s.parent,
        edge_off: Vec::new(),
        edge_dst: Vec::new(),
        edge_tr: Vec::new(),
        dead: s.dead,
        unsafe_firing: s.unsafe_firing,
        edge_count: lookups,
        lookups,
        truncated: s.truncated,
        elapsed: start.elapsed(),
    };
    Ok(Reduced {
        space,
        quiescent: s.quiescent,
        seen_enabled: s.seen_enabled,
        full_expansions: s.full_expansions,
    })
}

/// Transitions of `internal` that may lie on a cycle of firings made of them alone: the
/// support of every semi-positive T-invariant over them is inside. A cycle of the
/// reachability graph returns to its marking, so its firing counts form such an invariant;
/// with the result empty no reachable cycle fires only these transitions. Computed by
/// removing, until nothing changes, every transition that empties a place no remaining one
/// marks, or marks a place no remaining one empties.
pub fn cycle_support(net: &Net, internal: &[TransitionId]) -> Vec<TransitionId> {
    let np = net.place_count();
    let mut alive = vec![false; net.transition_count()];
    for t in internal {
        alive[t.index()] = true;
    }
    // Net effect of each transition on each place it changes: +1 or -1.
    let effect = |t: TransitionId| {
        let pre = net.pre(t);
        let post = net.post(t);
        pre.iter()
            .filter(|p| !post.contains(p))
            .map(|p| (p.index(), -1i8))
            .chain(
                post.iter()
                    .filter(|p| !pre.contains(p))
                    .map(|p| (p.index(), 1i8)),
            )
            .collect::<Vec<_>>()
    };
    let effects: Vec<Vec<(usize, i8)>> = net.transitions().map(|(t, _)| effect(t)).collect();
    // For each place, how many live transitions mark it and how many empty it.
    let mut marks = vec![0u32; np];
    let mut empties = vec![0u32; np];
    for t in internal {
        for &(p, e) in &effects[t.index()] {
            if e > 0 {
                marks[p] += 1;
            } else {
                empties[p] += 1;
            }
        }
    }
    let mut changed = true;
    while changed {
        changed = false;
        for t in internal {
            if !alive[t.index()] {
                continue;
            }
            let starved = effects[t.index()].iter().any(|&(p, e)| match e > 0 {
                true => empties[p] == 0,
                false => marks[p] == 0,
            });
            if starved {
                alive[t.index()] = false;
                changed = true;
                for &(p, e) in &effects[t.index()] {
                    if e > 0 {
                        marks[p] -= 1;
                    } else {
                        empties[p] -= 1;
                    }
                }
            }
        }
    }
    internal
        .iter()
        .copied()
        .filter(|t| alive[t.index()])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classic::build;

    /// An internal-only net from place names (marked or not) and transitions (name,
    /// input and output place indices).
    fn net(places: &[(&str, bool)], transitions: &[(&str, &[usize], &[usize])]) -> (Net, Marking) {
        let places: Vec<(String, bool)> = places.iter().map(|&(p, m)| (p.into(), m)).collect();
        let transitions: Vec<_> = transitions
            .iter()
            .map(|&(t, pre, post)| (t.to_owned(), pre.to_vec(), post.to_vec()))
            .collect();
        let c = build("test", &places, &transitions);
        (c.net, c.initial)
    }

    /// A ring that cycles for ever beside a process whose second step puts a second token
    /// on a place. The stubborn sets pick the ring (its transitions come first) and would
    /// never advance the process: only the cycle proviso finds the unsafe firing.
    #[test]
    fn the_cycle_proviso_finds_what_a_cycling_neighbour_would_hide() {
        let (net, init) = net(
            &[
                ("a0", true),
                ("a1", false),
                ("b0", true),
                ("b1", false),
                ("x", true),
            ],
            &[
                ("ring0", &[0], &[1]),
                ("ring1", &[1], &[0]),
                ("step", &[2], &[3]),
                ("clash", &[3], &[4]),
            ],
        );
        let opts = ReduceOptions {
            max_states: 100,
            goals: Goals::default(),
        };
        let r = explore_reduced(&net, &init, &opts).expect("explores");
        let u = r.space.unsafe_firing.expect("the second token is found");
        assert_eq!(net.transition_name(u.transition), "test.clash");
        assert!(r.full_expansions > 0);
    }

    #[test]
    fn a_loop_of_internal_steps_is_a_cycle_support_and_a_chain_is_not() {
        let (net, _) = net(
            &[("p0", false), ("p1", false), ("p2", false), ("p3", false)],
            &[
                ("chain", &[0], &[1]),
                ("go", &[2], &[3]),
                ("back", &[3], &[2]),
            ],
        );
        let [chain, go, back] = [0, 1, 2].map(TransitionId);
        assert_eq!(cycle_support(&net, &[chain]), vec![]);
        assert_eq!(cycle_support(&net, &[chain, go, back]), vec![go, back]);
        // Without `back` among them (an event, say), `go` alone cannot cycle.
        assert_eq!(cycle_support(&net, &[chain, go]), vec![]);
    }
}
