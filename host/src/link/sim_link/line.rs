//! One direction of the simulated line: queue, wire timing, faults and byte counters.

use std::collections::VecDeque;

use super::faults::{ByteFate, Faults};
use super::{Direction, FaultConfig, LineConfig, Outage, SimLinkConfigError};

/// Line time of one byte in units of `1/baud` microseconds: 10 bits (start, 8 data, stop) times
/// 10^6 microseconds per second.
const BYTE_TICKS: u64 = 10 * 1_000_000;

/// Byte counters of one direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LineStats {
    /// Bytes passed to `write`.
    pub bytes_written: u64,
    /// Bytes handed to the receiver by `read`.
    pub bytes_delivered: u64,
    /// Bytes refused because the transmit queue was full.
    pub bytes_dropped_queue_full: u64,
    /// Bytes lost on the line by the independent byte loss (fault injection).
    pub bytes_dropped_on_line: u64,
    /// Bytes lost inside a burst (and not by the independent loss).
    pub bytes_dropped_in_burst: u64,
    /// Bytes lost in an outage.
    pub bytes_dropped_outage: u64,
    /// Bytes sent with at least one bit flipped (fault injection, bursts included).
    pub bytes_corrupted: u64,
    /// Bursts started.
    pub bursts: u64,
    /// Bytes put on the wire inside a burst.
    pub bytes_in_bursts: u64,
    /// Frame delimiters (COBS zero bytes) written and not yet read: the frames still on their
    /// way when the counters were taken.
    pub frames_in_flight: u64,
}

impl LineStats {
    /// All dropped bytes.
    pub const fn bytes_dropped(&self) -> u64 {
        self.bytes_dropped_queue_full
            + self.bytes_dropped_on_line
            + self.bytes_dropped_in_burst
            + self.bytes_dropped_outage
    }
}

/// One direction: the transmitter's queue, the wire and the bytes awaiting the reader.
#[derive(Clone, Debug)]
pub(super) struct Line {
    /// Ticks per microsecond (= baud).
    ticks_per_us: u64,
    latency_ticks: u64,
    tx_queue_bytes: Option<usize>,
    /// When the last accepted byte has been shifted out.
    line_free_at: u64,
    /// (arrival time, byte), arrival times non-decreasing.
    in_flight: VecDeque<(u64, u8)>,
    faults: Faults,
    stats: LineStats,
}

impl Line {
    pub(super) fn new(
        direction: Direction,
        cfg: &LineConfig,
        outages: &[Outage],
        seed: u64,
    ) -> Result<Self, SimLinkConfigError> {
        if cfg.baud == 0 {
            return Err(SimLinkConfigError::ZeroBaud(direction));
        }
        let ticks_per_us = u64::from(cfg.baud);
        Ok(Self {
            ticks_per_us,
            latency_ticks: cfg.latency_us.saturating_mul(ticks_per_us),
            tx_queue_bytes: cfg.tx_queue_bytes,
            line_free_at: 0,
            in_flight: VecDeque::new(),
            faults: Faults::new(direction, &cfg.faults, outages, ticks_per_us, seed)?,
            stats: LineStats::default(),
        })
    }

    pub(super) fn ticks(&self, t_us: u64) -> u64 {
        t_us.saturating_mul(self.ticks_per_us)
    }

    /// Bytes written but not yet completely shifted out at `now`.
    pub(super) fn queued(&self, now: u64) -> u64 {
        self.line_free_at.saturating_sub(now).div_ceil(BYTE_TICKS)
    }

    pub(super) fn send(&mut self, t_us: u64, bytes: &[u8]) {
        let now = self.ticks(t_us);
        for &byte in bytes {
            self.stats.bytes_written += 1;
            if let Some(cap) = self.tx_queue_bytes {
                if self.queued(now) >= cap as u64 {
                    self.stats.bytes_dropped_queue_full += 1;
                    continue;
                }
            }
            let start = self.line_free_at.max(now);
            let done = start.saturating_add(BYTE_TICKS);
            self.line_free_at = done;
            let wire = match self.faults.apply(start, byte) {
                ByteFate::LostInOutage => {
                    self.stats.bytes_dropped_outage += 1;
                    continue;
                }
                ByteFate::LostOnLine => {
                    self.stats.bytes_dropped_on_line += 1;
                    continue;
                }
                ByteFate::LostInBurst => {
                    self.stats.bytes_dropped_in_burst += 1;
                    continue;
                }
                ByteFate::Delivered(wire) => wire,
            };
            if wire != byte {
                self.stats.bytes_corrupted += 1;
            }
            if wire == 0 {
                self.stats.frames_in_flight += 1;
            }
            self.in_flight
                .push_back((done.saturating_add(self.latency_ticks), wire));
        }
    }

    pub(super) fn recv(&mut self, t_us: u64, out: &mut [u8]) -> usize {
        let now = self.ticks(t_us);
        let mut n = 0;
        for slot in out.iter_mut() {
            match self.in_flight.front() {
                Some(&(arrival, byte)) if arrival <= now => {
                    *slot = byte;
                    if byte == 0 {
                        self.stats.frames_in_flight = self.stats.frames_in_flight.saturating_sub(1);
                    }
                    self.in_flight.pop_front();
                    n += 1;
                }
                _ => break,
            }
        }
        self.stats.bytes_delivered += n as u64;
        n
    }

    pub(super) fn available(&self, t_us: u64) -> usize {
        let now = self.ticks(t_us);
        self.in_flight
            .partition_point(|&(arrival, _)| arrival <= now)
    }

    /// Bytes on their way or waiting to be read.
    pub(super) fn pending(&self) -> usize {
        self.in_flight.len()
    }

    /// The counters.
    pub(super) fn stats(&self) -> LineStats {
        let bursts = self.faults.burst_counts();
        LineStats {
            bursts: bursts.bursts,
            bytes_in_bursts: bursts.bytes_in_bursts,
            ..self.stats
        }
    }

    /// Replaces the random faults from now on; the RNG streams and the outages continue.
    pub(super) fn set_faults(
        &mut self,
        direction: Direction,
        faults: &FaultConfig,
    ) -> Result<(), SimLinkConfigError> {
        self.faults.set(direction, faults)
    }
}

#[cfg(test)]
mod tests {
    use super::super::faults::{burst_stream, fault_stream};
    use super::*;
    use crate::sim::run::{
        STREAM_FRAME_NOISE, STREAM_KEYS, STREAM_KEY_NOISE, STREAM_ODOMETRY, STREAM_WHEEL_NOISE,
    };
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn first_draws<R: Rng>(rng: &mut R) -> [u64; 4] {
        [(); 4].map(|()| rng.random::<u64>())
    }

    #[test]
    fn fault_streams_are_their_own_and_not_the_key_spacing() {
        let seed = 42;
        let mut keys = ChaCha8Rng::seed_from_u64(seed);
        keys.set_stream(STREAM_KEYS);
        let key_draws = first_draws(&mut keys);
        let mut line_draws = Vec::new();
        for direction in [Direction::HostToMcu, Direction::McuToHost] {
            let mut line = Line::new(direction, &LineConfig::default(), &[], seed).unwrap();
            let (faults, bursts) = line.faults.rng_mut();
            for draws in [first_draws(faults), first_draws(bursts)] {
                assert_ne!(
                    draws, key_draws,
                    "{direction:?} draws the key-spacing numbers"
                );
                line_draws.push(draws);
            }
        }
        for (i, a) in line_draws.iter().enumerate() {
            assert!(
                !line_draws[i + 1..].contains(a),
                "two link streams share draws"
            );
        }
        let others = [
            STREAM_KEYS,
            STREAM_KEY_NOISE,
            STREAM_FRAME_NOISE,
            STREAM_WHEEL_NOISE,
            STREAM_ODOMETRY,
        ];
        for direction in [Direction::HostToMcu, Direction::McuToHost] {
            assert!(!others.contains(&fault_stream(direction)), "{direction:?}");
            assert!(!others.contains(&burst_stream(direction)), "{direction:?}");
        }
    }
}
