//! Where the bytes, frames and camera frames of a run went: the link per direction (from the
//! simulated line and the two decoders) and the fate of every camera frame, whose causes add up
//! to the frames that did not reach the controller as a valid measurement.

use super::mcu::MeasurementFate;
use crate::link::LineStats;
use serde::{Deserialize, Serialize};
use vpf_protocol::DecodeStats;

/// One direction of the serial link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DirectionAccounting {
    /// Bytes the sender wrote.
    pub bytes_sent: u64,
    /// Bytes lost: refused by the full transmit queue, dropped on the line, in a burst or in an
    /// outage.
    pub bytes_dropped: u64,
    /// Of those, refused by the full transmit queue.
    pub bytes_dropped_queue_full: u64,
    /// Of those, dropped on the line by the independent byte loss.
    pub bytes_dropped_on_line: u64,
    /// Of those, dropped inside a burst.
    pub bytes_dropped_in_burst: u64,
    /// Of those, dropped in an outage.
    pub bytes_dropped_outage: u64,
    /// Bytes delivered with at least one bit flipped.
    pub bytes_bit_flipped: u64,
    /// Bursts of errors started.
    pub bursts: u64,
    /// Bytes put on the wire inside a burst.
    pub bytes_in_bursts: u64,
    /// Frames the sender wrote.
    pub frames_sent: u64,
    /// Frames the receiver decoded into a message.
    pub frames_decoded: u64,
    /// Frames the receiver rejected for a bad CRC (or too short to carry one).
    pub frames_rejected_crc: u64,
    /// Frames the receiver rejected as invalid COBS.
    pub frames_rejected_cobs: u64,
    /// Frames the receiver rejected as longer than its buffer.
    pub frames_rejected_oversize: u64,
    /// Frames with a valid CRC that are no message the receiver knows.
    pub frames_rejected_unknown: u64,
    /// Frames still on the line when the run ended (their end written, not yet read).
    pub frames_in_flight: u64,
    /// Frames sent but never decoded and no longer on the line (lost or corrupted); `None` when
    /// the receiver decoded more frames than were sent (counts that do not add up).
    pub frames_lost: Option<u64>,
    /// Whether the receiver decoded no more frames than were sent; false is a counting error.
    pub frames_consistent: bool,
}

impl DirectionAccounting {
    /// The accounting of one direction from the line's counters, the frames the sender wrote and
    /// the receiver's decoder.
    pub fn new(line: &LineStats, frames_sent: u64, decoder: &DecodeStats) -> Self {
        let decoded = u64::from(decoder.frames_ok);
        Self {
            bytes_sent: line.bytes_written,
            bytes_dropped: line.bytes_dropped(),
            bytes_dropped_queue_full: line.bytes_dropped_queue_full,
            bytes_dropped_on_line: line.bytes_dropped_on_line,
            bytes_dropped_in_burst: line.bytes_dropped_in_burst,
            bytes_dropped_outage: line.bytes_dropped_outage,
            bytes_bit_flipped: line.bytes_corrupted,
            bursts: line.bursts,
            bytes_in_bursts: line.bytes_in_bursts,
            frames_sent,
            frames_decoded: decoded,
            frames_rejected_crc: u64::from(decoder.crc_errors),
            frames_rejected_cobs: u64::from(decoder.cobs_errors),
            frames_rejected_oversize: u64::from(decoder.oversize),
            frames_rejected_unknown: u64::from(decoder.unknown_message),
            frames_in_flight: line.frames_in_flight,
            frames_lost: frames_sent
                .checked_sub(decoded)
                .map(|n| n.saturating_sub(line.frames_in_flight)),
            frames_consistent: decoded <= frames_sent,
        }
    }
}

/// Both directions of the serial link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkAccounting {
    /// Host to MCU (configuration, plan, measurements), decoded by the MCU.
    pub host_to_mcu: DirectionAccounting,
    /// MCU to host (acks, telemetry, requests, faults), decoded by the host session.
    pub mcu_to_host: DirectionAccounting,
}

/// Measurements the controller decoded but did not hold, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ControllerRejections {
    /// Arrived while the controller was not running.
    pub not_running: u64,
    /// Taken against another key image than the target.
    pub other_target: u64,
    /// Not newer than the newest one seen.
    pub old: u64,
    /// Captured before the controller's last stop, or older than the measurement timeout.
    pub stale: u64,
    /// Carried a non-finite value (or a flag the host did not set).
    pub invalid: u64,
}

impl ControllerRejections {
    /// All of them.
    pub fn total(&self) -> u64 {
        self.not_running + self.other_target + self.old + self.stale + self.invalid
    }
}

/// The fate of every camera frame taken while the controller had a key image to head for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameAccounting {
    /// Frames taken.
    pub frames: u64,
    /// Frames the host estimator flagged invalid (sent as such; never used).
    pub invalid_at_host: u64,
    /// Valid frames the controller held as its measurement.
    pub used: u64,
    /// Valid frames still waiting for their processing latency when the run ended.
    pub not_sent: u64,
    /// Valid frames sent and decoded by the controller, then not held.
    pub rejected: ControllerRejections,
    /// Valid frames sent (all sent frames minus the invalid ones).
    pub valid_sent: u64,
}

impl FrameAccounting {
    /// A frame taken: its measurement valid or not.
    pub fn taken(&mut self, valid: bool) {
        self.frames += 1;
        if !valid {
            self.invalid_at_host += 1;
        }
    }

    /// A valid frame written to the link.
    pub fn sent_valid(&mut self) {
        self.valid_sent += 1;
    }

    /// A valid frame decoded by the controller, with its fate.
    pub fn decoded(&mut self, fate: MeasurementFate) {
        let r = &mut self.rejected;
        match fate {
            MeasurementFate::Used => self.used += 1,
            MeasurementFate::NotRunning => r.not_running += 1,
            MeasurementFate::OtherTarget => r.other_target += 1,
            MeasurementFate::Old => r.old += 1,
            MeasurementFate::Stale => r.stale += 1,
            MeasurementFate::Invalid => r.invalid += 1,
        }
    }

    /// Valid frames sent but never decoded by the controller; `None` when the controller decoded
    /// more valid frames than were sent (counts that do not add up).
    pub fn checked_lost_on_link(&self) -> Option<u64> {
        self.valid_sent
            .checked_sub(self.used + self.rejected.total())
    }

    /// Valid frames sent but never decoded by the controller; 0 when the counts do not add up,
    /// which [`FrameAccounting::consistent`] reports.
    pub fn lost_on_link(&self) -> u64 {
        self.checked_lost_on_link().unwrap_or(0)
    }

    /// Whether the counts add up: the controller decoded no more valid frames than were sent,
    /// and every valid frame taken was sent or is still waiting (so `frames = used + dropped`).
    pub fn consistent(&self) -> bool {
        self.checked_lost_on_link().is_some()
            && self.invalid_at_host + self.valid_sent + self.not_sent == self.frames
    }

    /// Frames that did not reach the controller as a valid measurement, whatever the cause:
    /// invalid at the host + not sent + lost on the link + rejected by the controller.
    pub fn dropped(&self) -> u64 {
        self.invalid_at_host + self.not_sent + self.lost_on_link() + self.rejected.total()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_causes_add_up_to_the_dropped_frames() {
        let mut a = FrameAccounting::default();
        for valid in [true, true, true, true, false, true] {
            a.taken(valid);
        }
        for _ in 0..4 {
            a.sent_valid();
        }
        a.not_sent = 1;
        a.decoded(MeasurementFate::Used);
        a.decoded(MeasurementFate::Old);
        // Two valid frames sent and never decoded.
        assert_eq!(a.lost_on_link(), 2);
        assert_eq!(a.dropped(), 5);
        assert_eq!(a.frames, a.used + a.dropped());
        assert!(a.consistent());
    }

    #[test]
    fn counts_that_do_not_add_up_are_reported() {
        let mut a = FrameAccounting::default();
        a.taken(true);
        a.sent_valid();
        a.decoded(MeasurementFate::Used);
        assert!(a.consistent());
        // The controller decoded a valid frame more than was sent.
        a.decoded(MeasurementFate::Old);
        assert_eq!(a.checked_lost_on_link(), None);
        assert!(!a.consistent());
        // A valid frame taken but neither sent nor waiting.
        let mut b = FrameAccounting::default();
        b.taken(true);
        b.taken(true);
        b.sent_valid();
        assert_eq!(b.checked_lost_on_link(), Some(1));
        assert!(!b.consistent());
    }

    #[test]
    fn a_direction_counts_lost_frames() {
        let line = LineStats {
            bytes_written: 100,
            bytes_delivered: 86,
            bytes_dropped_queue_full: 4,
            bytes_dropped_on_line: 6,
            bytes_dropped_in_burst: 3,
            bytes_dropped_outage: 1,
            bytes_corrupted: 2,
            bursts: 1,
            bytes_in_bursts: 5,
            frames_in_flight: 1,
        };
        let dec = DecodeStats {
            frames_ok: 7,
            crc_errors: 2,
            cobs_errors: 0,
            unknown_message: 0,
            oversize: 1,
        };
        let d = DirectionAccounting::new(&line, 10, &dec);
        // 10 sent, 7 decoded, 1 still on the line: 2 lost.
        assert_eq!((d.bytes_dropped, d.frames_lost), (14, Some(2)));
        assert_eq!(d.frames_in_flight, 1);
        assert_eq!((d.bytes_dropped_in_burst, d.bytes_dropped_outage), (3, 1));
        assert_eq!(d.frames_rejected_crc, 2);
        assert!(d.frames_consistent);
        // More frames decoded than sent: reported, not read as 0 lost.
        let d = DirectionAccounting::new(&line, 6, &dec);
        assert_eq!((d.frames_lost, d.frames_consistent), (None, false));
    }
}
