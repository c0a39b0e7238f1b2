//! The measurement filter's gain (method.md §7.2) remembered by measurement interval: the
//! camera's frame period repeats (on a board that stamps frames with its tick time, two or
//! three intervals alternate), so the exponential of [`law::filter_gain`] is computed once per
//! distinct interval instead of at every frame (on the MCU about a hundred instructions of a
//! measurement frame's handling, docs/method.md §9).

use crate::law;

/// Remembered intervals.
const ENTRIES: usize = 3;

/// The last [`ENTRIES`] distinct (interval, filter time constant) pairs and their gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct GainMemo {
    /// (interval [us], the time constant's bits, gain); an interval of `u64::MAX` is empty.
    entries: [(u64, u32, f32); ENTRIES],
    /// The entry replaced next.
    next: usize,
}

impl GainMemo {
    /// Nothing remembered.
    pub(crate) const fn new() -> Self {
        Self {
            entries: [(u64::MAX, 0, 0.0); ENTRIES],
            next: 0,
        }
    }

    /// [`law::filter_gain`] of an interval of `dt_us` and `filter_s`, the same value bit for bit.
    pub(crate) fn gain(&mut self, dt_us: u64, filter_s: f32) -> f32 {
        let key = (dt_us, filter_s.to_bits());
        if let Some(&(_, _, g)) = self
            .entries
            .iter()
            .find(|(d, f, _)| (*d, *f) == key && *d != u64::MAX)
        {
            return g;
        }
        let g = law::filter_gain(crate::smooth::us_to_seconds(dt_us), filter_s);
        if let Some(slot) = self.entries.get_mut(self.next) {
            *slot = (dt_us, key.1, g);
        }
        self.next = (self.next + 1) % ENTRIES;
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remembered_gains_are_the_computed_ones() {
        let mut memo = GainMemo::new();
        for round in 0..3 {
            for dt_us in [33_333u64, 30_000, 40_000, 20_000, 0, 1_000_000] {
                for filter_s in [0.0f32, 0.05, 0.2] {
                    let expected = law::filter_gain(crate::smooth::us_to_seconds(dt_us), filter_s);
                    let got = memo.gain(dt_us, filter_s);
                    assert_eq!(
                        got.to_bits(),
                        expected.to_bits(),
                        "{round} {dt_us} {filter_s}"
                    );
                }
            }
        }
        // An interval of u64::MAX is computed, never taken for an empty entry.
        let g = memo.gain(u64::MAX, 0.1);
        assert_eq!(
            g.to_bits(),
            law::filter_gain(crate::smooth::us_to_seconds(u64::MAX), 0.1).to_bits()
        );
    }
}
