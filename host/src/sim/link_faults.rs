//! What the link's faults did to a run: per outage of the simulated line, when the MCU last
//! heard the host, whether the controller stopped, when the wheels stood still and when it ran
//! again ([`OutageTracker`]); and every fault the firmware reported, as sent by the MCU and as
//! received by the host ([`FaultEvent`]).
//!
//! Times are simulated time since the host opened the session [s], the clock of the `[link]`
//! outages.

use crate::link::{Direction, Outage, OutageDirection};
use serde::{Deserialize, Serialize};
use vpf_protocol::{ControllerState, FaultCode};

/// A wheel turning slower than this stands still [rad/s] (0.08 mm/s at the rim with r = 8 cm).
pub const STANDSTILL_RADPS: f64 = 1e-3;

/// One fault the firmware reported (a `Fault` message).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultEvent {
    /// The fault.
    pub code: FaultCode,
    /// When the message was sent by the MCU, or received by the host [s].
    pub t_s: f64,
}

/// One outage of the link and what it did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutageReport {
    /// Start [s].
    pub start_s: f64,
    /// End: the line carries bytes again [s].
    pub end_s: f64,
    /// `end_s - start_s` [s].
    pub duration_s: f64,
    /// The directions cut.
    pub direction: OutageDirection,
    /// The last byte the MCU received before the line fell silent (bytes still on the wire at
    /// the start arrive after it); `None` for an outage that does not cut host -> MCU [s].
    pub last_byte_to_mcu_s: Option<f64>,
    /// The controller went from Running to Stopping or Stopped between the start and the first
    /// frame the MCU decoded after the end.
    pub controller_stopped: bool,
    /// When the controller left Running [s].
    pub stop_s: Option<f64>,
    /// When both wheels of the plant first stood still after the stop [s].
    pub standstill_s: Option<f64>,
    /// `standstill_s - last_byte_to_mcu_s` [s].
    pub time_to_standstill_s: Option<f64>,
    /// When the controller ran again after the stop [s].
    pub resumed_s: Option<f64>,
}

/// The state of one outage while the loop runs.
#[derive(Clone, Copy, Debug)]
struct Tracked {
    start_us: u64,
    end_us: u64,
    direction: OutageDirection,
    last_rx_us: Option<u64>,
    /// The first frame the MCU decoded at or after the end: the controller heard the host again.
    heard_again_us: Option<u64>,
    stop_us: Option<u64>,
    standstill_us: Option<u64>,
    resumed_us: Option<u64>,
}

/// Follows every outage of a run through the MCU's input, the controller's state and the plant.
#[derive(Clone, Debug, Default)]
pub struct OutageTracker {
    outages: Vec<Tracked>,
    running: bool,
}

fn seconds(t_us: u64) -> f64 {
    t_us as f64 * 1e-6
}

impl OutageTracker {
    /// Tracks `outages`.
    pub fn new(outages: &[Outage]) -> Self {
        Self {
            outages: outages
                .iter()
                .map(|o| Tracked {
                    start_us: o.start_us(),
                    end_us: o.end_us(),
                    direction: o.direction,
                    last_rx_us: None,
                    heard_again_us: None,
                    stop_us: None,
                    standstill_us: None,
                    resumed_us: None,
                })
                .collect(),
            running: false,
        }
    }

    /// The MCU received `bytes` bytes at `t_us`, and its decoder completed `frames` frames.
    pub fn mcu_received(&mut self, t_us: u64, bytes: u64, frames: u64) {
        for o in &mut self.outages {
            if bytes > 0 && t_us < o.end_us {
                o.last_rx_us = Some(t_us);
            }
            if frames > 0 && t_us >= o.end_us && o.heard_again_us.is_none() {
                o.heard_again_us = Some(t_us);
            }
        }
    }

    /// The controller's state after its tick at `t_us`.
    pub fn controller_state(&mut self, t_us: u64, state: ControllerState) {
        let running = state == ControllerState::Running;
        let stopping = matches!(state, ControllerState::Stopping | ControllerState::Stopped);
        for o in &mut self.outages {
            let in_window = t_us >= o.start_us && o.heard_again_us.is_none();
            if self.running && stopping && in_window && o.stop_us.is_none() {
                o.stop_us = Some(t_us);
            }
            if running && o.stop_us.is_some() && o.resumed_us.is_none() {
                o.resumed_us = Some(t_us);
            }
        }
        self.running = running;
    }

    /// The plant's wheel speeds at `t_us` [rad/s].
    pub fn wheels(&mut self, t_us: u64, left_radps: f64, right_radps: f64) {
        let still = left_radps.abs() <= STANDSTILL_RADPS && right_radps.abs() <= STANDSTILL_RADPS;
        for o in &mut self.outages {
            if still && o.stop_us.is_some() && o.standstill_us.is_none() {
                o.standstill_us = Some(t_us);
            }
        }
    }

    /// The report of every outage, in the order configured.
    pub fn reports(&self) -> Vec<OutageReport> {
        self.outages
            .iter()
            .map(|o| {
                let cuts_mcu_input = o.direction.covers(Direction::HostToMcu);
                let last_rx = o.last_rx_us.filter(|_| cuts_mcu_input);
                OutageReport {
                    start_s: seconds(o.start_us),
                    end_s: seconds(o.end_us),
                    duration_s: seconds(o.end_us - o.start_us.min(o.end_us)),
                    direction: o.direction,
                    last_byte_to_mcu_s: last_rx.map(seconds),
                    controller_stopped: o.stop_us.is_some(),
                    stop_s: o.stop_us.map(seconds),
                    standstill_s: o.standstill_us.map(seconds),
                    time_to_standstill_s: last_rx
                        .zip(o.standstill_us)
                        .map(|(rx, still)| seconds(still.saturating_sub(rx))),
                    resumed_s: o.resumed_us.map(seconds),
                }
            })
            .collect()
    }
}

/// The largest time from the last byte the MCU received before an outage to the wheels at
/// standstill, over the outages the controller stopped in; `None` when it stopped in none.
pub fn stop_time_after_link_loss_s(outages: &[OutageReport]) -> Option<f64> {
    outages
        .iter()
        .filter_map(|o| o.time_to_standstill_s)
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outage(start_s: f64, duration_s: f64, direction: OutageDirection) -> Outage {
        Outage {
            start_s,
            duration_s,
            direction,
        }
    }

    #[test]
    fn an_outage_that_stops_the_controller_is_timed_from_the_last_byte_to_standstill() {
        let mut t = OutageTracker::new(&[
            outage(1.0, 2.0, OutageDirection::Both),
            outage(5.0, 0.1, OutageDirection::Both),
        ]);
        t.controller_state(900_000, ControllerState::Running);
        // Bytes in flight arrive just after the start; nothing more until the end.
        t.mcu_received(990_000, 10, 1);
        t.mcu_received(1_001_000, 5, 0);
        t.controller_state(1_200_000, ControllerState::Running);
        t.controller_state(1_210_000, ControllerState::Stopping);
        t.wheels(1_300_000, 0.5, 0.4);
        t.controller_state(1_500_000, ControllerState::Stopped);
        t.wheels(1_560_000, 0.0, 0.0005);
        t.wheels(1_600_000, 0.0, 0.0);
        t.mcu_received(3_020_000, 20, 2);
        t.controller_state(3_100_000, ControllerState::Running);
        // The short outage: the controller runs through it.
        t.mcu_received(5_000_500, 3, 1);
        t.mcu_received(5_100_200, 30, 2);
        t.controller_state(5_200_000, ControllerState::Running);
        let r = t.reports();
        let near = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-9);
        assert!(near(r[0].last_byte_to_mcu_s, 1.001), "{r:?}");
        assert!(r[0].controller_stopped);
        assert!(near(r[0].stop_s, 1.21), "{r:?}");
        assert!(near(r[0].standstill_s, 1.56), "{r:?}");
        assert!(near(r[0].time_to_standstill_s, 0.559), "{r:?}");
        assert!(near(r[0].resumed_s, 3.1), "{r:?}");
        assert!((r[0].duration_s - 2.0).abs() < 1e-9);
        assert!(!r[1].controller_stopped);
        assert_eq!((r[1].standstill_s, r[1].time_to_standstill_s), (None, None));
        let worst = stop_time_after_link_loss_s(&r).unwrap();
        assert!((worst - 0.559).abs() < 1e-9);
        assert_eq!(stop_time_after_link_loss_s(&r[1..]), None);
    }

    #[test]
    fn a_stop_before_the_outage_or_after_the_host_is_heard_again_is_not_the_outages() {
        let mut t = OutageTracker::new(&[outage(1.0, 0.5, OutageDirection::McuToHost)]);
        t.controller_state(900_000, ControllerState::Running);
        t.controller_state(950_000, ControllerState::Stopping);
        t.controller_state(1_100_000, ControllerState::Running);
        t.mcu_received(1_400_000, 10, 1);
        t.mcu_received(1_600_000, 10, 1);
        t.controller_state(1_700_000, ControllerState::Stopping);
        let r = t.reports();
        assert!(!r[0].controller_stopped, "{r:?}");
        // An outage of MCU -> host only leaves the MCU's input: no last byte before it.
        assert_eq!(r[0].last_byte_to_mcu_s, None);
    }
}
