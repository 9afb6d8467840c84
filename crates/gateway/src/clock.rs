//! The clock offset between two hosts' `CLOCK_MONOTONIC`, measured by ping-pong over the link:
//! a ping leaves at `t0` (ours), the peer stamps its reply `t1` (theirs), it is back at `t2`
//! (ours); the peer's clock reads `t1 - (t0 + t2) / 2` ahead of ours, within half the round
//! trip. The round with the smallest round trip of the last few is kept (the least queued).

use serde::{Deserialize, Serialize};

/// What the gateway knows of one peer's clock.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PeerClock {
    /// The peer gateway's Zenoh id.
    pub peer: String,
    /// How far the peer's `CLOCK_MONOTONIC` is ahead of ours (ns): a time `t` stamped there
    /// is `t - offset` here.
    pub offset: i64,
    /// The round trip of the measurement kept (ns): the offset is known within half of it.
    pub rtt: u64,
    /// Rounds measured.
    pub rounds: u64,
}

/// A ping.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(crate) struct Ping {
    /// The asker's send time, on its clock.
    pub t0: u64,
}

/// A pong.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(crate) struct Pong {
    /// The ping's `t0`, echoed.
    pub t0: u64,
    /// The answerer's clock when it answered.
    pub t1: u64,
}

/// Rounds kept for the minimum-round-trip filter.
const WINDOW: usize = 16;

/// The rounds measured with one peer.
#[derive(Clone, Debug, Default)]
pub(crate) struct Estimator {
    rounds: Vec<(u64, i64)>,
    total: u64,
}

impl Estimator {
    /// A round: sent at `t0` and back at `t2` on our clock, answered at `t1` on theirs. A
    /// reply older than what it answers (`t2 < t0`) is not a round.
    pub fn add(&mut self, t0: u64, t1: u64, t2: u64) {
        if t2 < t0 {
            return;
        }
        let rtt = t2 - t0;
        let mid = i128::from(t0) + i128::from(rtt / 2);
        let offset = (i128::from(t1) - mid).clamp(i128::from(i64::MIN), i128::from(i64::MAX));
        if self.rounds.len() == WINDOW {
            self.rounds.remove(0);
        }
        self.rounds.push((rtt, offset as i64));
        self.total += 1;
    }

    /// The offset (ns, theirs − ours) and round trip of the best recent round.
    pub fn best(&self) -> Option<(i64, u64)> {
        self.rounds
            .iter()
            .min_by_key(|(rtt, _)| *rtt)
            .map(|&(rtt, offset)| (offset, rtt))
    }

    /// Rounds measured in all.
    pub fn rounds(&self) -> u64 {
        self.total
    }
}

/// `t`, stamped on a clock `offset` ahead of ours, on our clock.
pub(crate) fn to_ours(t: u64, offset: i64) -> u64 {
    (i128::from(t) - i128::from(offset)).clamp(0, i128::from(u64::MAX)) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offset_is_found_within_half_the_round_trip_and_queued_rounds_are_passed_over() {
        let mut e = Estimator::default();
        // Their clock is 5 s ahead; the link takes 100 µs each way, one round was queued.
        let ahead = 5_000_000_000i64;
        let (up, down) = (100_000u64, 100_000u64);
        for (i, extra) in [(0u64, 9_000_000u64), (1, 0), (2, 3_000_000)] {
            let t0 = 1_000_000_000 + i * 10_000_000;
            let t1 = (t0 + up + extra) as i64 + ahead;
            let t2 = t0 + up + extra + down;
            e.add(t0, t1 as u64, t2);
        }
        let (offset, rtt) = e.best().unwrap_or_default();
        assert_eq!(rtt, 200_000);
        assert!((offset - ahead).abs() <= 100_000, "{offset}");
        assert_eq!(e.rounds(), 3);
        // A truth epoch stamped there is ours minus the offset.
        assert_eq!(
            to_ours(7_000_000_000, offset),
            (7_000_000_000 - offset) as u64
        );
        // A reply from before its ping is no round.
        e.add(10, 5, 9);
        assert_eq!(e.rounds(), 3);
    }

    #[test]
    fn only_the_last_rounds_count() {
        let mut e = Estimator::default();
        e.add(0, 0, 10); // a fast round long ago, offset −5
        for k in 0..WINDOW as u64 {
            e.add(100 * (k + 1), 100 * (k + 1) + 1_000, 100 * (k + 1) + 50);
        }
        let (offset, rtt) = e.best().unwrap_or_default();
        assert_eq!(rtt, 50, "the old round is out of the window");
        assert_eq!(offset, 1_000 - 25);
    }
}
