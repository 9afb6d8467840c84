//! Markings encoded by the net's one-token components, for the compact search: the places
//! are partitioned into groups that can never hold two tokens together (proved from the
//! arcs, below), and a marking is stored as one field per group, the number of its marked
//! place (or 0), instead of one bit per place. A group of `k` places takes
//! `⌈log₂(k + 1)⌉` bits; a place in no such group is a group of its own, one bit.
//!
//! **Why a group holds at most one token.** A set `G` of places is accepted when the initial
//! marking has at most one token in `G` and every transition puts no more tokens into `G`
//! than it takes out of it (`|t• ∩ G| ≤ |•t ∩ G|`). Then no firing raises the number of
//! tokens in `G`, so it stays at most one in every reachable marking, whatever the net
//! (1-safe or not). Such sets (*proofs*, which may overlap) are searched from each place
//! (adding an input place of every transition that would put a token into one without taking
//! one, with backtracking), and the groups are a partition into subsets of proofs; each is
//! checked against the rule before use, so the search's choices only decide how small the
//! encoding is, never whether it is right.
//!
//! Keys are up to 128 bits; the compact search stores each in as few bytes as the
//! encoding needs.
//!
//! In this encoding a transition is two masks and two values: enabled when
//! `key & in_mask == in_val` (the fields of its input groups name its input places), its
//! successor `(key & !out_mask) | out_val`; a firing is unsafe when it marks a single-place
//! group whose field is already set (`key & clash != 0`). A transition with two input places
//! in one group can never fire and is left out.

use crate::marking::Marking;
use crate::net::{Net, PlaceId, TransitionId};

/// A marking in the encoding.
pub type Key = u128;

/// The widest key the compact search stores.
pub const KEY_BITS: u32 = Key::BITS;

/// One group: its field in the key and its places (field value `i + 1` is `places[i]`).
#[derive(Clone, Debug)]
struct Group {
    shift: u32,
    width: u32,
    places: Vec<PlaceId>,
}

/// A transition in the encoding.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Coded {
    pub(crate) in_mask: Key,
    pub(crate) in_val: Key,
    pub(crate) out_mask: Key,
    pub(crate) out_val: Key,
    /// Fields of the single-place groups it marks without emptying them.
    pub(crate) clash: Key,
    /// It has two input places in one group: it never fires.
    pub(crate) never: bool,
}

/// The encoding of a net's markings by its one-token components.
#[derive(Clone, Debug)]
pub struct Encoding {
    groups: Vec<Group>,
    /// For each place: its group and its field value.
    of_place: Vec<(u32, u64)>,
    bits: u32,
}

/// Whether `g` (given as a membership vector) satisfies the rule: at most one initial token,
/// no transition putting more tokens into it than it takes out.
fn is_exclusive(net: &Net, initial: &Marking, members: &[PlaceId], inside: &[bool]) -> bool {
    if members.iter().filter(|&&p| initial.contains(p)).count() > 1 {
        return false;
    }
    // Every transition is looked at: only those putting a token into `G` can break the rule.
    net.transitions().all(|(t, _)| deficit(net, t, inside) <= 0)
}

/// Tokens `t` puts into the group beyond those it takes out of it.
fn deficit(net: &Net, t: TransitionId, inside: &[bool]) -> isize {
    let count = |ps: &[PlaceId]| ps.iter().filter(|p| inside[p.index()]).count() as isize;
    count(net.post(t)) - count(net.pre(t))
}

/// The producers of each place, for the search of proofs.
struct Producers<'n> {
    net: &'n Net,
    initial: &'n Marking,
    of: Vec<Vec<TransitionId>>,
}

/// Closes `g` under the rule, depth first: the producers of `g[k..]` are checked in order,
/// and a transition putting more tokens into `g` than it takes out gets one of its input
/// places added, each tried in turn (not initially marked first, then those more of the
/// place's producers share, then those with fewer producers) until the rest closes. Adding a place only makes its own producers short, and
/// those are checked when its turn comes, so one pass in order is complete. `false` when no
/// choice closes within `budget` tries or two initial tokens would be inside.
fn close(
    pr: &Producers<'_>,
    g: &mut Vec<PlaceId>,
    inside: &mut [bool],
    mut k: usize,
    initial_tokens: usize,
    budget: &mut usize,
) -> bool {
    while k < g.len() {
        let p = g[k];
        for &t in &pr.of[p.index()] {
            if deficit(pr.net, t, inside) <= 0 {
                continue;
            }
            let mut cands: Vec<PlaceId> = pr
                .net
                .pre(t)
                .iter()
                .copied()
                .filter(|q| !inside[q.index()])
                .collect();
            // An input shared by more of `p`'s producers settles more of them at once.
            let shared = |q: &PlaceId| {
                pr.of[p.index()]
                    .iter()
                    .filter(|&&u| pr.net.pre(u).contains(q))
                    .count()
            };
            cands.sort_by_key(|q| {
                (
                    pr.initial.contains(*q),
                    std::cmp::Reverse(shared(q)),
                    pr.of[q.index()].len(),
                    q.0,
                )
            });
            for q in cands {
                if *budget == 0 {
                    return false;
                }
                *budget -= 1;
                let tokens = initial_tokens + usize::from(pr.initial.contains(q));
                if tokens > 1 {
                    continue;
                }
                inside[q.index()] = true;
                g.push(q);
                if close(pr, g, inside, k, tokens, budget) {
                    return true;
                }
                g.pop();
                inside[q.index()] = false;
            }
            return false;
        }
        k += 1;
    }
    true
}

impl Encoding {
    /// Finds one-token components of `net` from `initial` and lays out their fields. `None`
    /// when the key would need more than 128 bits.
    pub fn of(net: &Net, initial: &Marking) -> Option<Self> {
        let np = net.place_count();
        let mut producers: Vec<Vec<TransitionId>> = vec![Vec::new(); np];
        let mut consumers: Vec<Vec<TransitionId>> = vec![Vec::new(); np];
        for (t, _) in net.transitions() {
            for p in net.post(t) {
                producers[p.index()].push(t);
            }
            for p in net.pre(t) {
                consumers[p.index()].push(t);
            }
        }
        // Growing proofs costs closures: at most this many tries in all. The searches from
        // the seeds, and those of the growing, at most this many choices each in all (a
        // net that makes them backtrack gets a longer key, not a longer wait).
        let mut tries = 64 * np.max(64);
        let mut searching = 16384 * np.max(64);
        let mut growing = searching;
        // Proofs: for each place in fewer than nine so far, a group under the rule that
        // holds it, closed from it alone (proofs may overlap).
        let pr = Producers {
            net,
            initial,
            of: producers,
        };
        let mut inside = vec![false; np];
        // Proofs holding each place: a place in nine is not a seed any more.
        let mut covered = vec![0u8; np];
        let mut proofs: Vec<Vec<PlaceId>> = Vec::new();
        // Seeds: the initially marked places first (their groups are the threads of the
        // net), then the others in order.
        let mut seeds: Vec<usize> = (0..np).collect();
        seeds.sort_by_key(|&p| !initial.contains(PlaceId(p as u32)));
        for seed in seeds {
            if covered[seed] > 8 {
                continue;
            }
            let mut g = vec![PlaceId(seed as u32)];
            inside[seed] = true;
            let mut budget = (64 * np.max(16)).min(searching);
            let given = budget;
            let tokens = usize::from(initial.contains(PlaceId(seed as u32)));
            let ok = tokens <= 1 && close(&pr, &mut g, &mut inside, 0, tokens, &mut budget);
            searching -= given - budget;
            if !ok {
                for q in &g {
                    inside[q.index()] = false;
                }
                continue;
            }
            // Grow it forward: each place a transition taking from it leads to, kept
            // when the group still closes (a larger proof makes a larger part).
            let mut k = 0;
            while k < g.len() && tries > 0 {
                let p = g[k];
                k += 1;
                for &t in &consumers[p.index()] {
                    for &q in net.post(t) {
                        if inside[q.index()] || tries == 0 {
                            continue;
                        }
                        tries -= 1;
                        let before = g.len();
                        let tokens = g.iter().filter(|&&r| initial.contains(r)).count()
                            + usize::from(initial.contains(q));
                        inside[q.index()] = true;
                        g.push(q);
                        let mut budget = (8 * np.max(16)).min(growing);
                        let given = budget;
                        let closed = tokens <= 1
                            && close(&pr, &mut g, &mut inside, before, tokens, &mut budget);
                        growing -= given - budget;
                        if !closed {
                            for r in &g[before..] {
                                inside[r.index()] = false;
                            }
                            g.truncate(before);
                        }
                    }
                }
            }
            for q in &g {
                inside[q.index()] = false;
                covered[q.index()] = covered[q.index()].saturating_add(1);
            }
            proofs.push(g);
        }
        // The partition (a subset of a proof holds at most one token too; the places in no
        // proof stay single), the shorter key of two greedy ones: each round takes the
        // proof with the most places not yet taken (`lazy`), or the proofs are taken
        // largest first (not lazy), each giving its places not yet taken as a part.
        let partition = |lazy: bool| {
            let mut taken = vec![false; np];
            let mut parts: Vec<Vec<PlaceId>> = Vec::new();
            let mut order: Vec<usize> = (0..proofs.len()).collect();
            order.sort_by_key(|&i| std::cmp::Reverse(proofs[i].len()));
            let mut next = order.into_iter();
            loop {
                let left = |g: &Vec<PlaceId>| g.iter().filter(|p| !taken[p.index()]).count();
                let pick = if lazy {
                    proofs
                        .iter()
                        .enumerate()
                        .max_by_key(|(i, g)| (left(g), std::cmp::Reverse(*i)))
                        .filter(|(_, g)| left(g) > 1)
                        .map(|(i, _)| i)
                } else {
                    next.next()
                };
                let Some(best) = pick else { break };
                let mut part: Vec<PlaceId> = proofs[best]
                    .iter()
                    .copied()
                    .filter(|p| !taken[p.index()])
                    .collect();
                part.sort();
                for p in &part {
                    taken[p.index()] = true;
                }
                if !part.is_empty() {
                    parts.push(part);
                }
            }
            parts.extend(
                (0..np)
                    .filter(|&p| !taken[p])
                    .map(|p| vec![PlaceId(p as u32)]),
            );
            parts
        };
        let bits = |parts: &[Vec<PlaceId>]| -> u32 {
            parts
                .iter()
                .map(|g| u64::BITS - (g.len() as u64).leading_zeros())
                .sum()
        };
        let (lazy, largest) = (partition(true), partition(false));
        let parts = if bits(&lazy) <= bits(&largest) {
            lazy
        } else {
            largest
        };
        Self::from_parts(net, initial, parts, &proofs)
    }

    /// Lays out `parts` (a partition of the places). A part of several places must lie
    /// inside one of `proofs` that the rule accepts (checked here, whatever found them);
    /// one that does not is split into single places. `None` beyond [`KEY_BITS`] bits.
    fn from_parts(
        net: &Net,
        initial: &Marking,
        parts: Vec<Vec<PlaceId>>,
        proofs: &[Vec<PlaceId>],
    ) -> Option<Self> {
        let np = net.place_count();
        let mut inside = vec![false; np];
        let valid: Vec<bool> = proofs
            .iter()
            .map(|g| {
                for p in g {
                    inside[p.index()] = true;
                }
                let ok = is_exclusive(net, initial, g, &inside);
                for p in g {
                    inside[p.index()] = false;
                }
                ok
            })
            .collect();
        let mut checked: Vec<Vec<PlaceId>> = Vec::new();
        for part in parts {
            let proved = part.len() == 1
                || proofs
                    .iter()
                    .zip(&valid)
                    .any(|(g, &ok)| ok && part.iter().all(|p| g.contains(p)));
            if proved {
                checked.push(part);
            } else {
                checked.extend(part.into_iter().map(|p| vec![p]));
            }
        }
        let mut of_place = vec![(0u32, 0u64); np];
        let mut shift = 0u32;
        let mut out = Vec::with_capacity(checked.len());
        for (gi, places) in checked.into_iter().enumerate() {
            let width = u64::BITS - (places.len() as u64).leading_zeros();
            for (i, p) in places.iter().enumerate() {
                of_place[p.index()] = (gi as u32, i as u64 + 1);
            }
            out.push(Group {
                shift,
                width,
                places,
            });
            shift += width;
        }
        let e = Encoding {
            groups: out,
            of_place,
            bits: shift,
        };
        (e.bits <= KEY_BITS).then_some(e)
    }

    /// Bits of a key.
    pub fn bits(&self) -> u32 {
        self.bits
    }

    /// Groups of more than one place, and the places they hold.
    pub fn components(&self) -> (usize, usize) {
        let big = self.groups.iter().filter(|g| g.places.len() > 1);
        (big.clone().count(), big.map(|g| g.places.len()).sum())
    }

    /// Each component's field: its shift and width.
    pub(crate) fn fields(&self) -> Vec<(u32, u32)> {
        self.groups.iter().map(|g| (g.shift, g.width)).collect()
    }

    /// The component of `p`, the field value that says `p` is marked, and the component's
    /// size.
    pub(crate) fn field_of(&self, p: PlaceId) -> (u32, u64, usize) {
        let (g, v) = self.of_place[p.index()];
        (g, v, self.groups[g as usize].places.len())
    }

    /// The place of the single-place component whose field is bit `bit`.
    pub(crate) fn place_at(&self, bit: u32) -> PlaceId {
        self.groups
            .iter()
            .find(|g| g.shift == bit)
            .map_or(PlaceId(0), |g| g.places[0])
    }

    fn field(&self, g: u32) -> Key {
        let g = &self.groups[g as usize];
        ((1 << g.width) - 1) << g.shift
    }

    fn value(&self, p: PlaceId) -> (Key, Key) {
        let (g, v) = self.of_place[p.index()];
        (self.field(g), Key::from(v) << self.groups[g as usize].shift)
    }

    /// The key of `m`; `None` if `m` marks two places of one group (a marking no run from
    /// the initial marking reaches).
    pub fn encode(&self, m: &Marking) -> Option<Key> {
        let mut key: Key = 0;
        for (i, _) in self.of_place.iter().enumerate() {
            let p = PlaceId(i as u32);
            if m.contains(p) {
                let (field, val) = self.value(p);
                if key & field != 0 {
                    return None;
                }
                key |= val;
            }
        }
        Some(key)
    }

    /// The marking of `key`, over `places` places.
    pub fn decode(&self, key: Key) -> Marking {
        let mut m = Marking::empty(self.of_place.len());
        for g in &self.groups {
            let v = (key >> g.shift) & ((1 << g.width) - 1);
            if v != 0
                && let Some(&p) = g.places.get(v as usize - 1)
            {
                m.insert(p);
            }
        }
        m
    }

    /// Whether place `p` is marked in `key`.
    #[inline]
    pub fn has(&self, key: Key, p: PlaceId) -> bool {
        let (field, val) = self.value(p);
        key & field == val
    }

    /// Transition `t` in the encoding.
    pub(crate) fn code(&self, net: &Net, t: TransitionId) -> Coded {
        let mut c = Coded::default();
        for &p in net.pre(t) {
            let (field, val) = self.value(p);
            if c.in_mask & field != 0 {
                c.never = true;
            }
            c.in_mask |= field;
            c.in_val |= val;
        }
        c.out_mask = c.in_mask;
        for &p in net.post(t) {
            let (field, val) = self.value(p);
            if c.in_mask & field == 0 {
                // Marking a place whose part the firing does not empty: for a single place
                // that is set, a second token. (A part of several places is empty here,
                // by its proof: the check never fires for one.)
                c.clash |= field;
            }
            c.out_mask |= field;
            c.out_val |= val;
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classic::{philosophers, token_ring};

    /// Every reachable marking round-trips through its key, and each transition's coded
    /// firing equals the bitset firing.
    fn agrees(net: &Net, initial: &Marking) {
        let enc = Encoding::of(net, initial).expect("fits");
        let codes: Vec<Coded> = net.transitions().map(|(t, _)| enc.code(net, t)).collect();
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![initial.clone()];
        seen.insert(initial.clone());
        while let Some(m) = stack.pop() {
            let key = enc.encode(&m).expect("encodes");
            assert_eq!(enc.decode(key), m);
            for (t, _) in net.transitions() {
                let c = codes[t.index()];
                let on = !c.never && key & c.in_mask == c.in_val;
                assert_eq!(on, m.enables(net, t), "{t:?} enabling");
                if !on {
                    continue;
                }
                let mut next = m.clone();
                let fired = next.fire(net, t);
                assert_eq!(fired.is_err(), key & c.clash != 0, "{t:?} safety");
                if fired.is_ok() {
                    assert_eq!(enc.decode((key & !c.out_mask) | c.out_val), next);
                    if seen.insert(next.clone()) {
                        stack.push(next);
                    }
                }
            }
        }
    }

    #[test]
    fn classic_nets_fire_alike_encoded() {
        let p = philosophers(5);
        agrees(&p.net, &p.initial);
        let r = token_ring(20);
        agrees(&r.net, &r.initial);
        // A ring's stations form one component: far fewer bits than places.
        let enc = Encoding::of(&r.net, &r.initial).expect("fits");
        assert!(
            enc.bits() < r.net.place_count() as u32 / 2,
            "{}",
            enc.bits()
        );
    }

    #[test]
    fn a_group_breaking_the_rule_is_split() {
        let p = philosophers(3);
        // All places in one group: the initial marking has several tokens in it.
        let all: Vec<PlaceId> = (0..p.net.place_count() as u32).map(PlaceId).collect();
        let enc =
            Encoding::from_parts(&p.net, &p.initial, vec![all.clone()], &[all]).expect("fits");
        assert_eq!(enc.bits(), p.net.place_count() as u32);
        assert_eq!(enc.components(), (0, 0));
    }
}
