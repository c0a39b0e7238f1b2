//! The fault draws of one direction: independent byte loss and bit flips (the direction's fault
//! stream), the burst chain with its own loss and flips (the direction's burst stream), and the
//! outage windows. Every byte put on the wire takes the same draws whatever its fate, so adding
//! bursts or an outage leaves the independent faults of the other bytes as they were.

use rand::distr::{Bernoulli, Distribution};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{BurstConfig, Direction, FaultConfig, Outage, SimLinkConfigError};
use crate::sim::run::{
    STREAM_LINK_BURST_HOST_TO_MCU, STREAM_LINK_BURST_MCU_TO_HOST, STREAM_LINK_HOST_TO_MCU,
    STREAM_LINK_MCU_TO_HOST,
};

/// The seed stream of a direction's independent faults.
pub(super) const fn fault_stream(direction: Direction) -> u64 {
    match direction {
        Direction::HostToMcu => STREAM_LINK_HOST_TO_MCU,
        Direction::McuToHost => STREAM_LINK_MCU_TO_HOST,
    }
}

/// The seed stream of a direction's burst chain and in-burst faults.
pub(super) const fn burst_stream(direction: Direction) -> u64 {
    match direction {
        Direction::HostToMcu => STREAM_LINK_BURST_HOST_TO_MCU,
        Direction::McuToHost => STREAM_LINK_BURST_MCU_TO_HOST,
    }
}

/// What became of one byte on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ByteFate {
    /// Lost in an outage.
    LostInOutage,
    /// Lost by the independent byte loss.
    LostOnLine,
    /// Lost inside a burst.
    LostInBurst,
    /// Delivered as this byte (perhaps with bits flipped).
    Delivered(u8),
}

/// A probability as a draw; `None` for 0 (which then draws no number).
fn bernoulli(
    direction: Direction,
    field: &'static str,
    p: f64,
) -> Result<Option<Bernoulli>, SimLinkConfigError> {
    if p == 0.0 {
        return Ok(None);
    }
    Bernoulli::new(p)
        .map(Some)
        .map_err(|_| SimLinkConfigError::BadProbability {
            direction,
            field,
            value: p,
        })
}

/// Flips each bit of `byte` with `flip` (8 draws), or nothing without it.
fn flip_bits(byte: u8, flip: Option<Bernoulli>, rng: &mut ChaCha8Rng) -> u8 {
    let Some(flip) = flip else {
        return byte;
    };
    let mut wire = byte;
    for bit in 0..8 {
        if flip.sample(rng) {
            wire ^= 1 << bit;
        }
    }
    wire
}

/// The compiled burst chain.
#[derive(Clone, Debug)]
struct Burst {
    enter: Option<Bernoulli>,
    leave: Option<Bernoulli>,
    drop: Option<Bernoulli>,
    flip: Option<Bernoulli>,
}

impl Burst {
    fn new(direction: Direction, cfg: &BurstConfig) -> Result<Self, SimLinkConfigError> {
        let length = cfg.mean_length_bytes;
        if !(length.is_finite() && length >= 1.0) {
            return Err(SimLinkConfigError::BadBurstLength {
                direction,
                value: length,
            });
        }
        Ok(Self {
            enter: bernoulli(direction, "burst.enter_probability", cfg.enter_probability)?,
            leave: bernoulli(direction, "burst.mean_length_bytes", 1.0 / length)?,
            drop: bernoulli(direction, "burst.drop_probability", cfg.drop_probability)?,
            flip: bernoulli(
                direction,
                "burst.bit_flip_probability",
                cfg.bit_flip_probability,
            )?,
        })
    }
}

/// Counts of the burst chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct BurstCounts {
    /// Bursts started.
    pub bursts: u64,
    /// Bytes put on the wire inside a burst.
    pub bytes_in_bursts: u64,
}

/// The faults of one direction and their random state.
#[derive(Clone, Debug)]
pub(super) struct Faults {
    drop: Option<Bernoulli>,
    flip: Option<Bernoulli>,
    burst: Option<Burst>,
    in_burst: bool,
    /// Outage windows of this direction, `[start, end)` in line ticks.
    outages: Vec<(u64, u64)>,
    rng: ChaCha8Rng,
    burst_rng: ChaCha8Rng,
    counts: BurstCounts,
}

impl Faults {
    /// The faults of `direction` from `cfg`, the outages that cut it (as line ticks of
    /// `ticks_per_us`) and the run's seed.
    pub(super) fn new(
        direction: Direction,
        cfg: &FaultConfig,
        outages: &[Outage],
        ticks_per_us: u64,
        seed: u64,
    ) -> Result<Self, SimLinkConfigError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(fault_stream(direction));
        let mut burst_rng = ChaCha8Rng::seed_from_u64(seed);
        burst_rng.set_stream(burst_stream(direction));
        let outages = outages
            .iter()
            .filter(|o| o.direction.covers(direction))
            .map(|o| {
                (
                    o.start_us().saturating_mul(ticks_per_us),
                    o.end_us().saturating_mul(ticks_per_us),
                )
            })
            .collect();
        let mut faults = Self {
            drop: None,
            flip: None,
            burst: None,
            in_burst: false,
            outages,
            rng,
            burst_rng,
            counts: BurstCounts::default(),
        };
        faults.set(direction, cfg)?;
        Ok(faults)
    }

    /// Replaces the random faults; the streams and the outages stay. Without a burst the chain
    /// is outside one.
    pub(super) fn set(
        &mut self,
        direction: Direction,
        cfg: &FaultConfig,
    ) -> Result<(), SimLinkConfigError> {
        let burst = cfg
            .burst
            .as_ref()
            .map(|b| Burst::new(direction, b))
            .transpose()?;
        self.drop = bernoulli(direction, "drop_probability", cfg.drop_probability)?;
        self.flip = bernoulli(direction, "bit_flip_probability", cfg.bit_flip_probability)?;
        self.in_burst &= burst.is_some();
        self.burst = burst;
        Ok(())
    }

    /// The fate of `byte` whose first bit goes onto the wire at line tick `start`.
    pub(super) fn apply(&mut self, start: u64, byte: u8) -> ByteFate {
        let lost_on_line = self.drop.is_some_and(|d| d.sample(&mut self.rng));
        let mut wire = if lost_on_line {
            byte
        } else {
            flip_bits(byte, self.flip, &mut self.rng)
        };
        let mut lost_in_burst = false;
        if let Some(b) = &self.burst {
            let rng = &mut self.burst_rng;
            self.in_burst = if self.in_burst {
                !b.leave.is_some_and(|l| l.sample(rng))
            } else {
                let entered = b.enter.is_some_and(|e| e.sample(rng));
                self.counts.bursts += u64::from(entered);
                entered
            };
            if self.in_burst {
                self.counts.bytes_in_bursts += 1;
                lost_in_burst = b.drop.is_some_and(|d| d.sample(rng));
                if !lost_in_burst {
                    wire = flip_bits(wire, b.flip, rng);
                }
            }
        }
        if self.outages.iter().any(|&(a, e)| (a..e).contains(&start)) {
            ByteFate::LostInOutage
        } else if lost_on_line {
            ByteFate::LostOnLine
        } else if lost_in_burst {
            ByteFate::LostInBurst
        } else {
            ByteFate::Delivered(wire)
        }
    }

    /// The burst chain's counts.
    pub(super) fn burst_counts(&self) -> BurstCounts {
        self.counts
    }

    #[cfg(test)]
    pub(super) fn rng_mut(&mut self) -> (&mut ChaCha8Rng, &mut ChaCha8Rng) {
        (&mut self.rng, &mut self.burst_rng)
    }
}
