//! The controller's two failsafes, each a small watchdog with its own timer (method.md §4, Algorithm 1's
//! safety part; like a command timeout in a robot driver):
//!
//! * [`LinkWatchdog`]: no frame at all from the host for `link_timeout_ms` while running: the
//!   controller raises `LinkTimeout` and stops with the emergency deceleration
//!   (`link_loss_decel_radps2`); the host resumes with `Start` when the link returns.
//! * [`MeasurementWatchdog`]: no valid measurement for `measurement_timeout_ms`: the controller
//!   raises `MeasurementTimeout` and drops the RT term (omega_t = 0, feedforward only). A
//!   measurement counts from its capture time (received time minus `age_us`), so a frame that
//!   spent long in the estimator or on the link is not taken as fresher than it is. No valid
//!   measurement for `measurement_stop_ms`: the controller raises `MeasurementLost`, stops within
//!   the deceleration limit and holds; the next valid measurement for the target resumes it with
//!   the reference (13) restarted at that measurement.
//! * [`MonotonicClock`]: the clock contract. `now_us` of every tick and message is monotonic
//!   microseconds; a time earlier than the latest one seen raises `ClockBackwards` and stops.

/// Milliseconds to microseconds.
pub fn ms_to_us(t_ms: u32) -> u64 {
    u64::from(t_ms) * 1000
}

/// Time since the last frame from the host.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinkWatchdog {
    last_frame_us: u64,
}

impl LinkWatchdog {
    /// A watchdog that last heard the host at `now_us`.
    pub const fn new(now_us: u64) -> Self {
        Self {
            last_frame_us: now_us,
        }
    }

    /// A frame from the host arrived at `now_us`.
    pub fn frame(&mut self, now_us: u64) {
        self.last_frame_us = now_us;
    }

    /// True when nothing was heard for more than `timeout_ms` at `now_us`.
    pub fn expired(&self, now_us: u64, timeout_ms: u32) -> bool {
        now_us.saturating_sub(self.last_frame_us) > ms_to_us(timeout_ms)
    }
}

/// Time since the capture of the newest valid measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeasurementWatchdog {
    last_capture_us: u64,
}

impl MeasurementWatchdog {
    /// A watchdog whose timer starts at `now_us` (as if a measurement was captured then).
    pub const fn new(now_us: u64) -> Self {
        Self {
            last_capture_us: now_us,
        }
    }

    /// A valid measurement received at `now_us`, captured `age_us` before. The capture time
    /// saturates at 0 and never moves the timer back (a measurement older than the newest one
    /// seen, or than the timer's start, does not shorten the time left).
    pub fn valid_measurement(&mut self, now_us: u64, age_us: u32) {
        let capture_us = now_us.saturating_sub(u64::from(age_us));
        self.last_capture_us = self.last_capture_us.max(capture_us);
    }

    /// True while the newest valid measurement is at most `timeout_ms` old at `now_us`.
    pub fn is_fresh(&self, now_us: u64, timeout_ms: u32) -> bool {
        now_us.saturating_sub(self.last_capture_us) <= ms_to_us(timeout_ms)
    }
}

/// The latest time the controller was given, to check that its clock never goes back.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MonotonicClock {
    latest_us: Option<u64>,
}

impl MonotonicClock {
    /// A clock that has seen no time yet.
    pub const fn new() -> Self {
        Self { latest_us: None }
    }

    /// The latest time seen [us] (0 before any).
    pub fn latest_us(&self) -> u64 {
        self.latest_us.unwrap_or(0)
    }

    /// Takes `now_us`; false when it is earlier than the latest time seen (which is kept).
    pub fn observe(&mut self, now_us: u64) -> bool {
        let forward = self.latest_us.is_none_or(|latest_us| now_us >= latest_us);
        if forward {
            self.latest_us = Some(now_us);
        }
        forward
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_may_stand_still_but_not_go_back() {
        let mut clock = MonotonicClock::new();
        assert!(clock.observe(5));
        assert!(clock.observe(5));
        assert!(clock.observe(9));
        assert!(!clock.observe(8));
        // The latest time is kept: 8 is still behind it.
        assert!(!clock.observe(8));
        assert!(clock.observe(9));
    }

    #[test]
    fn link_expires_only_after_the_timeout_and_a_frame_rearms_it() {
        let mut link = LinkWatchdog::new(1_000_000);
        assert!(
            !link.expired(1_200_000, 200),
            "exactly the timeout is not expired"
        );
        assert!(link.expired(1_200_001, 200));
        link.frame(1_150_000);
        assert!(!link.expired(1_300_000, 200));
        assert!(link.expired(1_360_000, 200));
        // A clock before the last frame (never in practice) does not expire it.
        assert!(!link.expired(0, 200));
    }

    #[test]
    fn measurement_freshness_counts_from_the_capture_time() {
        let mut m = MeasurementWatchdog::new(0);
        assert!(m.is_fresh(250_000, 250));
        assert!(!m.is_fresh(250_001, 250));
        // Received at 1.0 s, captured 100 ms before: stale 250 ms after the capture.
        m.valid_measurement(1_000_000, 100_000);
        assert!(m.is_fresh(1_150_000, 250));
        assert!(!m.is_fresh(1_150_001, 250));
    }

    #[test]
    fn measurement_capture_time_never_goes_negative_or_back() {
        // An age larger than the clock: capture at 0, not a wrapped time in the future.
        let mut m = MeasurementWatchdog::new(0);
        m.valid_measurement(50_000, u32::MAX);
        assert!(m.is_fresh(250_000, 250));
        assert!(!m.is_fresh(250_001, 250));
        // An older capture than the newest one seen keeps the newest.
        let mut m = MeasurementWatchdog::new(0);
        m.valid_measurement(1_000_000, 0);
        m.valid_measurement(1_010_000, 200_000);
        assert!(m.is_fresh(1_250_000, 250));
        // A timer restarted at a start is not moved back by a frame captured before it.
        let mut m = MeasurementWatchdog::new(2_000_000);
        m.valid_measurement(2_010_000, 500_000);
        assert!(m.is_fresh(2_250_000, 250));
    }
}
