//! The controller's measurement-loss stop and clock check (method.md §7.11; the watchdogs are in
//! [`crate::failsafe`]).

use vpf_protocol::{ControllerState, FaultCode, Measurement};

use crate::failsafe::ms_to_us;

use super::Controller;

impl Controller {
    /// No valid measurement for `measurement_stop_ms` while running: `MeasurementLost`, stop
    /// and hold until a valid measurement for the target resumes ([`Controller::measurement`]).
    /// The segment time does not run while stopped, so the segment does not time out.
    pub(super) fn lose_measurements(&mut self, now_us: u64) {
        let stop_ms = self.params.measurement_stop_ms;
        let running = self.state == ControllerState::Running;
        if running && !self.measurement_watchdog.is_fresh(now_us, stop_ms) {
            self.set_fault(FaultCode::MeasurementTimeout, false);
            self.set_fault(FaultCode::MeasurementLost, true);
            self.begin_stop(ControllerState::Stopped);
            self.held_for_measurements = true;
        }
    }

    /// True when `m`, arriving at `now_us`, was captured before the latest stop began or is
    /// older than `measurement_timeout_ms`.
    pub(super) fn is_stale(&self, m: &Measurement, now_us: u64) -> bool {
        let age_us = u64::from(m.age_us);
        let capture_us = now_us.saturating_sub(age_us);
        let before_stop = self
            .stop_began_us
            .is_some_and(|stop_us| capture_us < stop_us);
        before_stop || age_us > ms_to_us(self.params.measurement_timeout_ms)
    }

    /// The clock contract ([`Controller::tick`]): false, with `ClockBackwards` raised and a stop,
    /// when `now_us` is earlier than the latest time seen.
    pub(super) fn observe_clock(&mut self, now_us: u64) -> bool {
        if self.clock.observe(now_us) {
            return true;
        }
        self.set_fault(FaultCode::ClockBackwards, true);
        self.held_for_measurements = false;
        if self.state == ControllerState::Running {
            self.begin_stop(ControllerState::Stopped);
        }
        false
    }
}
