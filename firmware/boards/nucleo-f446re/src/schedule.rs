//! Time on the board: a wrapping millisecond count (incremented by the base-tick interrupt)
//! extended to microseconds since power-up, and the divider that runs the controller every
//! `BASE_TICK_HZ / tick_hz` base ticks.

/// Extends the wrapping `u32` millisecond count to a `u64` microsecond clock.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MillisClock {
    last_ms: u32,
    wraps: u64,
}

impl MillisClock {
    /// A clock at 0 ms.
    pub const fn new() -> Self {
        Self {
            last_ms: 0,
            wraps: 0,
        }
    }

    /// Microseconds since power-up for the count `ms` (read at least once per wrap, 49 days).
    pub fn now_us(&mut self, ms: u32) -> u64 {
        if ms < self.last_ms {
            self.wraps = self.wraps.saturating_add(1);
        }
        self.last_ms = ms;
        (self.wraps << 32 | u64::from(ms)).saturating_mul(1_000)
    }
}

/// Says on which base ticks the controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ControlSchedule {
    base_hz: u32,
    since_tick: u32,
}

impl ControlSchedule {
    /// A schedule on a base tick of `base_hz`; the first base tick runs the controller.
    pub const fn new(base_hz: u32) -> Self {
        Self {
            base_hz,
            since_tick: u32::MAX,
        }
    }

    /// Base ticks between two controller ticks at `tick_hz` (at least 1; a `tick_hz` above the
    /// base rate runs at the base rate).
    pub fn divider(&self, tick_hz: u16) -> u32 {
        (self.base_hz / u32::from(tick_hz).max(1)).max(1)
    }

    /// Called on every base tick: true when the controller ticks on this one.
    pub fn base_tick(&mut self, tick_hz: u16) -> bool {
        self.since_tick = self.since_tick.saturating_add(1);
        if self.since_tick >= self.divider(tick_hz) {
            self.since_tick = 0;
            true
        } else {
            false
        }
    }
}

/// Extends a 16-bit timer count (a quadrature encoder on TIM3/TIM4) to a wrapping `i32`, given
/// it is read at least once per half turn of the counter (32,768 counts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Count16 {
    last: Option<u16>,
    total: i32,
}

impl Count16 {
    /// A count at 0.
    pub const fn new() -> Self {
        Self {
            last: None,
            total: 0,
        }
    }

    /// The cumulative count for the raw reading `raw` (the first reading is the origin).
    pub fn update(&mut self, raw: u16) -> i32 {
        if let Some(last) = self.last {
            // Two's complement: the wrapping difference is the signed step.
            let step = raw.wrapping_sub(last) as i16;
            self.total = self.total.wrapping_add(i32::from(step));
        }
        self.last = Some(raw);
        self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_counts_microseconds_across_a_wrap() {
        let mut c = MillisClock::new();
        assert_eq!(c.now_us(5), 5_000);
        assert_eq!(c.now_us(u32::MAX), u64::from(u32::MAX) * 1_000);
        assert_eq!(c.now_us(2), (u64::from(u32::MAX) + 3) * 1_000);
    }

    #[test]
    fn the_controller_runs_every_divider_base_ticks() {
        let mut s = ControlSchedule::new(1_000);
        let ran: Vec<bool> = (0..25).map(|_| s.base_tick(100)).collect();
        let at: Vec<usize> = ran
            .iter()
            .enumerate()
            .filter(|r| *r.1)
            .map(|r| r.0)
            .collect();
        assert_eq!(at, vec![0, 10, 20]);
        assert_eq!(s.divider(1_000), 1);
        assert_eq!(s.divider(5_000), 1);
        assert_eq!(s.divider(0), 1_000);
        assert_eq!(s.divider(300), 3);
    }

    #[test]
    fn a_16_bit_count_extends_through_its_wrap_both_ways() {
        let mut c = Count16::new();
        assert_eq!(c.update(65_530), 0);
        assert_eq!(c.update(4), 10);
        assert_eq!(c.update(65_520), -10);
        for _ in 0..4 {
            // Four turns forward in steps of 20,000.
            let raw = c.last.map_or(0, |l| l.wrapping_add(20_000));
            c.update(raw);
        }
        assert_eq!(c.total, -10 + 80_000);
    }
}
