//! The configuration of a simulated line: per direction its baud rate, latency, queue and random
//! faults (independent byte errors and bursts); for the link, its outages.

use serde::{Deserialize, Serialize};
use std::fmt;

/// One direction of the link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Bytes written by the host, read by the MCU.
    HostToMcu,
    /// Bytes written by the MCU, read by the host.
    McuToHost,
}

impl Direction {
    pub(super) const fn index(self) -> usize {
        match self {
            Direction::HostToMcu => 0,
            Direction::McuToHost => 1,
        }
    }
}

/// Burst errors of one direction: a two-state (Gilbert-Elliott) chain stepped once per byte put
/// on the wire. Outside a burst a byte starts one with `enter_probability`; inside, each further
/// byte ends it (and is outside) with probability `1 / mean_length_bytes`, so burst lengths are
/// geometric with mean `mean_length_bytes`. Bytes inside a burst are lost and bit-flipped at the
/// burst's own rates, on top of the direction's independent faults. An idle line does not step
/// the chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BurstConfig {
    /// Probability that a byte outside a burst starts one [0, 1].
    pub enter_probability: f64,
    /// Mean burst length [bytes], at least 1.
    pub mean_length_bytes: f64,
    /// Probability that a byte inside a burst is lost [0, 1].
    pub drop_probability: f64,
    /// Probability that each bit of a byte inside a burst is inverted, independently [0, 1].
    pub bit_flip_probability: f64,
}

/// Random faults of one direction (all 0 and no burst: off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultConfig {
    /// Probability that a byte is lost on the line [0, 1].
    pub drop_probability: f64,
    /// Probability that each bit of a byte is inverted, independently [0, 1].
    pub bit_flip_probability: f64,
    /// Burst errors; `None`: none.
    pub burst: Option<BurstConfig>,
}

impl FaultConfig {
    /// No faults.
    pub const NONE: Self = Self {
        drop_probability: 0.0,
        bit_flip_probability: 0.0,
        burst: None,
    };
}

impl Default for FaultConfig {
    fn default() -> Self {
        Self::NONE
    }
}

/// Which directions an [`Outage`] cuts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutageDirection {
    /// Both directions.
    Both,
    /// Host -> MCU only.
    HostToMcu,
    /// MCU -> host only.
    McuToHost,
}

impl OutageDirection {
    /// Whether the outage cuts `direction`.
    pub const fn covers(self, direction: Direction) -> bool {
        matches!(
            (self, direction),
            (OutageDirection::Both, _)
                | (OutageDirection::HostToMcu, Direction::HostToMcu)
                | (OutageDirection::McuToHost, Direction::McuToHost)
        )
    }

    /// The name used in scenario files and metrics: `both`, `host-to-mcu`, `mcu-to-host`.
    pub const fn name(self) -> &'static str {
        match self {
            OutageDirection::Both => "both",
            OutageDirection::HostToMcu => "host-to-mcu",
            OutageDirection::McuToHost => "mcu-to-host",
        }
    }
}

/// A window of simulated time in which the line carries nothing: every byte whose first bit
/// goes onto the wire in `[start_s, start_s + duration_s)` is lost (it still takes line time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outage {
    /// Start, in the link's simulated time [s], at least 0.
    pub start_s: f64,
    /// Length [s], more than 0.
    pub duration_s: f64,
    /// The directions cut.
    pub direction: OutageDirection,
}

impl Outage {
    /// Start [us].
    pub fn start_us(&self) -> u64 {
        seconds_to_us(self.start_s)
    }

    /// End (the first instant the line carries bytes again) [us].
    pub fn end_us(&self) -> u64 {
        seconds_to_us(self.start_s + self.duration_s)
    }
}

/// Whole microseconds of a non-negative time (saturating; NaN gives 0).
fn seconds_to_us(t_s: f64) -> u64 {
    (t_s * 1e6).round() as u64
}

/// Configuration of one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineConfig {
    /// Line rate (bit/s), 10 bits per byte. At least 1.
    pub baud: u32,
    /// Fixed delay from a byte's last bit to its arrival (us) (e.g. a USB-serial adapter's poll).
    pub latency_us: u64,
    /// Capacity of the transmit queue (bytes), the byte on the wire included; `None`: unbounded.
    pub tx_queue_bytes: Option<usize>,
    /// Random faults.
    pub faults: FaultConfig,
}

impl Default for LineConfig {
    /// 115200 baud, 1 ms latency, unbounded queue, no faults.
    fn default() -> Self {
        Self {
            baud: 115_200,
            latency_us: 1_000,
            tx_queue_bytes: None,
            faults: FaultConfig::NONE,
        }
    }
}

/// Configuration of a [`SimLink`](super::SimLink).
#[derive(Clone, Debug, PartialEq)]
pub struct SimLinkConfig {
    /// The host -> MCU direction.
    pub host_to_mcu: LineConfig,
    /// The MCU -> host direction.
    pub mcu_to_host: LineConfig,
    /// Seed of the fault RNGs (used only when faults are on).
    pub seed: u64,
    /// Outages, in any order (they may overlap).
    pub outages: Vec<Outage>,
}

impl SimLinkConfig {
    /// Both directions alike, no outage.
    pub const fn symmetric(line: LineConfig, seed: u64) -> Self {
        Self {
            host_to_mcu: line,
            mcu_to_host: line,
            seed,
            outages: Vec::new(),
        }
    }
}

impl Default for SimLinkConfig {
    /// [`LineConfig::default`] both ways, seed 0, no outage.
    fn default() -> Self {
        Self::symmetric(LineConfig::default(), 0)
    }
}

/// A [`SimLinkConfig`] that cannot be simulated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimLinkConfigError {
    /// `baud` is 0.
    ZeroBaud(Direction),
    /// A probability is outside [0, 1] or not a number.
    BadProbability {
        /// Which direction.
        direction: Direction,
        /// Which field (`drop_probability`, `burst.enter_probability`, ...).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// `burst.mean_length_bytes` is below 1 or not finite.
    BadBurstLength {
        /// Which direction.
        direction: Direction,
        /// The value given.
        value: f64,
    },
    /// An outage's start is negative or not finite, or its length not finite and positive.
    BadOutage {
        /// Its place in [`SimLinkConfig::outages`].
        index: usize,
        /// Which field (`start_s`, `duration_s`).
        field: &'static str,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for SimLinkConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimLinkConfigError::ZeroBaud(d) => write!(f, "sim link {d:?}: baud must be at least 1"),
            SimLinkConfigError::BadProbability {
                direction,
                field,
                value,
            } => write!(
                f,
                "sim link {direction:?}: {field} = {value} is not in [0, 1]"
            ),
            SimLinkConfigError::BadBurstLength { direction, value } => write!(
                f,
                "sim link {direction:?}: burst.mean_length_bytes = {value} must be a number >= 1"
            ),
            SimLinkConfigError::BadOutage {
                index,
                field,
                value,
            } => {
                let must = if *field == "start_s" {
                    "a number >= 0"
                } else {
                    "a number > 0"
                };
                write!(
                    f,
                    "sim link: outages[{index}].{field} = {value} must be {must}"
                )
            }
        }
    }
}

impl std::error::Error for SimLinkConfigError {}

impl SimLinkConfig {
    /// Checks the outages (the lines are checked when a link is built from them).
    pub fn check_outages(&self) -> Result<(), SimLinkConfigError> {
        for (index, o) in self.outages.iter().enumerate() {
            if !(o.start_s.is_finite() && o.start_s >= 0.0) {
                return Err(SimLinkConfigError::BadOutage {
                    index,
                    field: "start_s",
                    value: o.start_s,
                });
            }
            if !(o.duration_s.is_finite() && o.duration_s > 0.0) {
                return Err(SimLinkConfigError::BadOutage {
                    index,
                    field: "duration_s",
                    value: o.duration_s,
                });
            }
        }
        Ok(())
    }
}
