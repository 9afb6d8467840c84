//! The explorer's set of markings: an open-addressing table of cache-line buckets that keeps
//! each marking inline (with its state index when edges are recorded), in memory that asks
//! for transparent huge pages once large and doubles in place; the prefetch and the hash the
//! search uses with it.

/// One cache line of table memory.
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(super) struct Line([u64; 8]);

/// Table memory: a plain vector while small, an anonymous mapping with transparent huge pages
/// requested once it is large (random probes into hundreds of megabytes otherwise miss the
/// TLB on nearly every access).
pub(super) enum Memory {
    Heap(Vec<Line>),
    Mapped(memmap2::MmapMut),
}

/// Tables from this size on are mapped, in whole huge pages (2 MiB on x86-64).
const MAP_FROM_BYTES: usize = 4 << 20;
const HUGE_PAGE: usize = 2 << 20;

impl Memory {
    pub(super) fn zeroed(lines: usize) -> Self {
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
    pub(super) fn reserved(lines: usize) -> Option<Self> {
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
    pub(super) fn words(&self) -> &[u64] {
        match self {
            Memory::Heap(v) => bytemuck::cast_slice(v),
            Memory::Mapped(m) => bytemuck::cast_slice(m),
        }
    }
    #[inline]
    pub(super) fn words_mut(&mut self) -> &mut [u64] {
        match self {
            Memory::Heap(v) => bytemuck::cast_slice_mut(v),
            Memory::Mapped(m) => bytemuck::cast_slice_mut(m),
        }
    }
}

/// Buckets after the last home bucket that a probe may run into (probes do not wrap around).
pub(super) const TAIL: usize = 64;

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
pub(super) struct Table<const W: usize, const L: usize, const IDX: bool> {
    pub(super) mem: Memory,
    /// Without indices, whether the empty marking (which marks a free entry) was stored.
    pub(super) has_zero: bool,
    /// Buckets `mem` holds.
    pub(super) room: usize,
    pub(super) mask: usize,
    pub(super) len: usize,
    pub(super) limit: usize,
    /// Buckets of the largest table the exploration can need.
    pub(super) most: usize,
}

/// A probe that found no free entry before the end of the tail.
pub(super) const OFF_THE_END: usize = usize::MAX;
/// Where the empty marking goes in a table without indices (a flag, not an entry).
pub(super) const ZERO: usize = usize::MAX - 1;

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
    pub(super) fn new(max_states: usize) -> Self {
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
    pub(super) fn home(mask: usize, h: u64) -> usize {
        (h >> 20) as usize & mask
    }
    /// Starts fetching the first line of `h`'s bucket.
    #[inline]
    pub(super) fn prefetch(words: &[u64], mask: usize, h: u64) {
        prefetch_line(&words[Self::home(mask, h) * Self::B]);
    }
    /// The index stored for `m`, or `Err((bucket start, entry))` where it belongs
    /// (`OFF_THE_END` as the start when the tail is full).
    #[inline(always)]
    pub(super) fn probe(
        words: &[u64],
        mask: usize,
        m: &[u64; W],
        h: u64,
    ) -> Result<u32, (usize, usize)> {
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
    pub(super) fn put(words: &mut [u64], (start, k): (usize, usize), m: &[u64; W], idx: u32) {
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
    pub(super) fn insert_new(&mut self, m: &[u64; W], h: u64, idx: u32) -> bool {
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
    pub(super) fn insert_first(&mut self, m: &[u64; W], h: u64) {
        let stored = self.insert_new(m, h, 0);
        debug_assert!(stored, "an empty table has room");
    }
    /// Doubles the home buckets: in place when the memory has room (an entry of bucket `b`
    /// stays at or before `b`, or moves to `b + n` or after, so in increasing `b` nothing is
    /// overwritten before it is read), else into new memory, reserved for the largest table
    /// once the table is large.
    #[inline(never)]
    pub(super) fn grow(&mut self) {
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
    pub(super) fn reallocate(&mut self, buckets: usize, extra: Vec<([u64; W], u32)>) {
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
    pub(super) fn bytes(&self) -> usize {
        (self.mask + 1 + TAIL) * Self::B * 8
    }
}

/// Asks the processor to bring the cache line of `at` into its caches, without waiting for it.
/// A load would do the same but hold up retirement until the line arrives, which limits how
/// many misses overlap to what the reorder buffer holds.
#[inline(always)]
#[allow(unsafe_code)]
pub(super) fn prefetch_line<T>(at: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint that never faults and changes nothing the program can
    // observe; the address comes from a live reference. SSE, which it needs, is part of the
    // x86-64 baseline.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>((at as *const T).cast());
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
