//! The configuration of a simulated line: per direction its baud rate, latency, queue and faults.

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

/// Random faults of one direction (both 0: off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultConfig {
    /// Probability that a byte is lost on the line [0, 1].
    pub drop_probability: f64,
    /// Probability that each bit of a byte is inverted, independently [0, 1].
    pub bit_flip_probability: f64,
}

impl FaultConfig {
    /// No faults.
    pub const NONE: Self = Self {
        drop_probability: 0.0,
        bit_flip_probability: 0.0,
    };
}

impl Default for FaultConfig {
    fn default() -> Self {
        Self::NONE
    }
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimLinkConfig {
    /// The host -> MCU direction.
    pub host_to_mcu: LineConfig,
    /// The MCU -> host direction.
    pub mcu_to_host: LineConfig,
    /// Seed of the fault RNG (used only when faults are on).
    pub seed: u64,
}

impl SimLinkConfig {
    /// Both directions alike.
    pub const fn symmetric(line: LineConfig, seed: u64) -> Self {
        Self {
            host_to_mcu: line,
            mcu_to_host: line,
            seed,
        }
    }
}

impl Default for SimLinkConfig {
    /// [`LineConfig::default`] both ways, seed 0.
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
        /// Which field.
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
        }
    }
}

impl std::error::Error for SimLinkConfigError {}
