//! Markings of 1-safe nets as bitsets: one bit per place.

use std::fmt::Write as _;

use crate::net::{Net, PlaceId, TransitionId};

/// A marking of a 1-safe net: the set of marked places.
///
/// Two markings are equal when they mark the same places, whatever their word counts: the
/// explorer pads its markings to a word count it has code for (3 words are stored as 4),
/// while [`Marking::empty`] uses as few as the net needs.
#[derive(Clone, Debug, Default)]
pub struct Marking {
    words: Vec<u64>,
}

impl Marking {
    /// The words up to the last non-zero one.
    fn significant(&self) -> &[u64] {
        let n = self
            .words
            .iter()
            .rposition(|&w| w != 0)
            .map_or(0, |i| i + 1);
        &self.words[..n]
    }
}

impl PartialEq for Marking {
    fn eq(&self, other: &Self) -> bool {
        self.significant() == other.significant()
    }
}

impl Eq for Marking {}

impl std::hash::Hash for Marking {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.significant().hash(state);
    }
}

/// Why a transition could not fire.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FireError {
    /// An input place is empty.
    #[error("transition {} is not enabled: input place {} is empty", .0.0, .1.0)]
    NotEnabled(TransitionId, PlaceId),
    /// An output place already holds a token that the firing does not consume.
    #[error("firing transition {} would put a second token on place {}", .0.0, .1.0)]
    Unsafe(TransitionId, PlaceId),
}

impl Marking {
    /// The empty marking of a net with `places` places.
    pub fn empty(places: usize) -> Self {
        Self {
            words: vec![0; places.div_ceil(64).max(1)],
        }
    }

    /// A marking from raw words (bit `p % 64` of word `p / 64` is place `p`).
    pub fn from_words(words: &[u64]) -> Self {
        Self {
            words: words.to_vec(),
        }
    }

    /// The raw words.
    pub fn words(&self) -> &[u64] {
        &self.words
    }

    /// The rest marking of a net.
    pub fn rest(net: &Net) -> Self {
        let mut m = Self::empty(net.place_count());
        for &p in net.rest_places() {
            m.insert(p);
        }
        m
    }

    /// Whether place `p` is marked.
    #[inline]
    pub fn contains(&self, p: PlaceId) -> bool {
        let i = p.index();
        self.words
            .get(i / 64)
            .is_some_and(|w| w >> (i % 64) & 1 == 1)
    }

    /// Marks `p`; returns whether it was empty before.
    pub fn insert(&mut self, p: PlaceId) -> bool {
        let i = p.index();
        if i / 64 >= self.words.len() {
            self.words.resize(i / 64 + 1, 0);
        }
        let was = self.contains(p);
        self.words[i / 64] |= 1 << (i % 64);
        !was
    }

    /// Unmarks `p`; returns whether it was marked.
    pub fn remove(&mut self, p: PlaceId) -> bool {
        let was = self.contains(p);
        if was {
            self.words[p.index() / 64] &= !(1 << (p.index() % 64));
        }
        was
    }

    /// Marked places in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = PlaceId> + '_ {
        ones(self.words.iter().copied()).map(|p| PlaceId(p as u32))
    }

    /// Number of tokens.
    pub fn len(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether no place is marked.
    pub fn is_empty(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    /// Whether `t` is enabled.
    pub fn enables(&self, net: &Net, t: TransitionId) -> bool {
        net.pre(t).iter().all(|&p| self.contains(p))
    }

    /// Fires `t` with the 1-safe semantics the verifier and the player share.
    pub fn fire(&mut self, net: &Net, t: TransitionId) -> Result<(), FireError> {
        if let Some(&p) = net.pre(t).iter().find(|&&p| !self.contains(p)) {
            return Err(FireError::NotEnabled(t, p));
        }
        let mut next = self.clone();
        for &p in net.pre(t) {
            next.remove(p);
        }
        for &p in net.post(t) {
            if !next.insert(p) {
                return Err(FireError::Unsafe(t, p));
            }
        }
        *self = next;
        Ok(())
    }

    /// `{Goto.run, sequence.r2}` with full place names.
    pub fn display(&self, net: &Net) -> String {
        let mut s = String::from("{");
        for (i, p) in self.iter().enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            let _ = write!(s, "{}", net.place_name(p));
        }
        s.push('}');
        s
    }
}

/// The positions of the set bits of a bitset given word by word, in increasing order.
pub(crate) fn ones(words: impl IntoIterator<Item = u64>) -> impl Iterator<Item = usize> {
    words.into_iter().enumerate().flat_map(|(w, bits)| {
        let mut b = bits;
        std::iter::from_fn(move || {
            if b == 0 {
                return None;
            }
            let tz = b.trailing_zeros() as usize;
            b &= b - 1;
            Some(w * 64 + tz)
        })
    })
}
