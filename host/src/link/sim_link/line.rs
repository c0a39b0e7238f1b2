//! One direction of the simulated line: queue, wire timing, faults and byte counters.

use std::collections::VecDeque;

use rand::distr::{Bernoulli, Distribution};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{Direction, FaultConfig, LineConfig, SimLinkConfigError};
use crate::sim::run::{STREAM_LINK_HOST_TO_MCU, STREAM_LINK_MCU_TO_HOST};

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
    /// Bytes lost on the line (fault injection).
    pub bytes_dropped_on_line: u64,
    /// Bytes sent with at least one bit flipped (fault injection).
    pub bytes_corrupted: u64,
}

impl LineStats {
    /// All dropped bytes.
    pub const fn bytes_dropped(&self) -> u64 {
        self.bytes_dropped_queue_full + self.bytes_dropped_on_line
    }
}

/// Compiled fault draws of one direction.
#[derive(Clone, Debug)]
struct Faults {
    drop: Option<Bernoulli>,
    flip: Option<Bernoulli>,
}

impl Faults {
    fn new(direction: Direction, cfg: FaultConfig) -> Result<Self, SimLinkConfigError> {
        let one = |field: &'static str, p: f64| -> Result<Option<Bernoulli>, SimLinkConfigError> {
            let bad = SimLinkConfigError::BadProbability {
                direction,
                field,
                value: p,
            };
            if p == 0.0 {
                return Ok(None);
            }
            Bernoulli::new(p).map(Some).map_err(|_| bad)
        };
        Ok(Self {
            drop: one("drop_probability", cfg.drop_probability)?,
            flip: one("bit_flip_probability", cfg.bit_flip_probability)?,
        })
    }
}

/// The seed stream of a direction's faults, one of the run's table of streams (so the link's
/// faults never draw the numbers of another random purpose on the same seed).
const fn fault_stream(direction: Direction) -> u64 {
    match direction {
        Direction::HostToMcu => STREAM_LINK_HOST_TO_MCU,
        Direction::McuToHost => STREAM_LINK_MCU_TO_HOST,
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
    rng: ChaCha8Rng,
    stats: LineStats,
}

impl Line {
    pub(super) fn new(
        direction: Direction,
        cfg: &LineConfig,
        seed: u64,
    ) -> Result<Self, SimLinkConfigError> {
        if cfg.baud == 0 {
            return Err(SimLinkConfigError::ZeroBaud(direction));
        }
        let ticks_per_us = u64::from(cfg.baud);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(fault_stream(direction));
        Ok(Self {
            ticks_per_us,
            latency_ticks: cfg.latency_us.saturating_mul(ticks_per_us),
            tx_queue_bytes: cfg.tx_queue_bytes,
            line_free_at: 0,
            in_flight: VecDeque::new(),
            faults: Faults::new(direction, cfg.faults)?,
            rng,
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
            let done = self.line_free_at.max(now).saturating_add(BYTE_TICKS);
            self.line_free_at = done;
            if let Some(drop) = self.faults.drop {
                if drop.sample(&mut self.rng) {
                    self.stats.bytes_dropped_on_line += 1;
                    continue;
                }
            }
            let mut wire = byte;
            if let Some(flip) = self.faults.flip {
                for bit in 0..8 {
                    if flip.sample(&mut self.rng) {
                        wire ^= 1 << bit;
                    }
                }
                if wire != byte {
                    self.stats.bytes_corrupted += 1;
                }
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
        self.stats
    }

    /// Replaces the faults from now on; the RNG stream continues.
    pub(super) fn set_faults(
        &mut self,
        direction: Direction,
        faults: FaultConfig,
    ) -> Result<(), SimLinkConfigError> {
        self.faults = Faults::new(direction, faults)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::run::{
        STREAM_FRAME_NOISE, STREAM_KEYS, STREAM_KEY_NOISE, STREAM_ODOMETRY, STREAM_WHEEL_NOISE,
    };
    use rand::Rng;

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
            let mut line = Line::new(direction, &LineConfig::default(), seed).unwrap();
            let draws = first_draws(&mut line.rng);
            assert_ne!(
                draws, key_draws,
                "{direction:?} draws the key-spacing numbers"
            );
            line_draws.push(draws);
        }
        assert_ne!(line_draws[0], line_draws[1]);
        let others = [
            STREAM_KEYS,
            STREAM_KEY_NOISE,
            STREAM_FRAME_NOISE,
            STREAM_WHEEL_NOISE,
            STREAM_ODOMETRY,
        ];
        for direction in [Direction::HostToMcu, Direction::McuToHost] {
            assert!(!others.contains(&fault_stream(direction)), "{direction:?}");
        }
    }
}
