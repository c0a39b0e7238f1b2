//! A deterministic in-memory full-duplex serial line, driven by a simulated clock.
//!
//! One [`SimLink`] holds both directions and the clock. The simulator sets the time with
//! [`SimLink::advance`] (microseconds, e.g. once per 1 ms tick) and talks through the two
//! [`SimEndpoint`] views, [`SimLink::host`] and [`SimLink::mcu`], which implement [`ByteLink`]:
//! a write happens at the current time, a read returns the bytes that have arrived by then.
//!
//! Timing per direction (a UART with 8N1 framing, 10 bits per byte): a byte written at `t` starts
//! shifting out when the line is free (bytes queue behind each other), is on the wire for
//! `10 / baud` seconds, and arrives `latency_us` after its last bit. Time is kept exactly in
//! units of `1/baud` microseconds (a byte is 10^7 of them), so long runs do not drift. Delivery is
//! lazy: nothing happens between calls, so a tick costs O(bytes moved).
//!
//! Optional, per direction: a bounded transmit queue (bytes not yet fully shifted out, the one on
//! the wire included) that drops and counts bytes written while it is full; and faults from a
//! seeded ChaCha8 RNG (one stream per direction, so one direction's traffic does not change the
//! other's faults): a byte is lost on the line with `drop_probability` (it still takes line time),
//! and each bit of a byte is flipped with `bit_flip_probability`. Faults are off by default and
//! draw no random numbers then.

use std::collections::VecDeque;
use std::fmt;
use std::io;

use rand::distr::{Bernoulli, Distribution};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::ByteLink;

/// Line time of one byte in units of `1/baud` microseconds: 10 bits (start, 8 data, stop) times
/// 10^6 microseconds per second.
const BYTE_TICKS: u64 = 10 * 1_000_000;

/// One direction of the link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Bytes written by the host, read by the MCU.
    HostToMcu,
    /// Bytes written by the MCU, read by the host.
    McuToHost,
}

impl Direction {
    const fn index(self) -> usize {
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

/// Configuration of a [`SimLink`].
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

/// One direction: the transmitter's queue, the wire and the bytes awaiting the reader.
#[derive(Clone, Debug)]
struct Line {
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
    fn new(direction: Direction, cfg: &LineConfig, seed: u64) -> Result<Self, SimLinkConfigError> {
        if cfg.baud == 0 {
            return Err(SimLinkConfigError::ZeroBaud(direction));
        }
        let ticks_per_us = u64::from(cfg.baud);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(direction.index() as u64);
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

    fn ticks(&self, t_us: u64) -> u64 {
        t_us.saturating_mul(self.ticks_per_us)
    }

    /// Bytes written but not yet completely shifted out at `now`.
    fn queued(&self, now: u64) -> u64 {
        self.line_free_at.saturating_sub(now).div_ceil(BYTE_TICKS)
    }

    fn send(&mut self, t_us: u64, bytes: &[u8]) {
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

    fn recv(&mut self, t_us: u64, out: &mut [u8]) -> usize {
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

    fn available(&self, t_us: u64) -> usize {
        let now = self.ticks(t_us);
        self.in_flight
            .partition_point(|&(arrival, _)| arrival <= now)
    }
}

/// The simulated line: both directions and the clock. See the module docs.
#[derive(Clone, Debug)]
pub struct SimLink {
    now_us: u64,
    lines: [Line; 2],
}

impl SimLink {
    /// A link at time 0 with both directions idle.
    pub fn new(cfg: SimLinkConfig) -> Result<Self, SimLinkConfigError> {
        Ok(Self {
            now_us: 0,
            lines: [
                Line::new(Direction::HostToMcu, &cfg.host_to_mcu, cfg.seed)?,
                Line::new(Direction::McuToHost, &cfg.mcu_to_host, cfg.seed)?,
            ],
        })
    }

    /// Sets the clock to `now_us`; the clock never goes back (an earlier time is ignored).
    pub fn advance(&mut self, now_us: u64) {
        self.now_us = self.now_us.max(now_us);
    }

    /// The current simulated time (us).
    pub const fn now_us(&self) -> u64 {
        self.now_us
    }

    /// The host's end: writes go host -> MCU, reads come MCU -> host.
    pub fn host(&mut self) -> SimEndpoint<'_> {
        SimEndpoint {
            link: self,
            tx: Direction::HostToMcu,
            rx: Direction::McuToHost,
        }
    }

    /// The MCU's end: writes go MCU -> host, reads come host -> MCU.
    pub fn mcu(&mut self) -> SimEndpoint<'_> {
        SimEndpoint {
            link: self,
            tx: Direction::McuToHost,
            rx: Direction::HostToMcu,
        }
    }

    /// Writes `bytes` into `direction` at the current time.
    pub fn send(&mut self, direction: Direction, bytes: &[u8]) {
        let now = self.now_us;
        self.lines[direction.index()].send(now, bytes);
    }

    /// Reads the bytes of `direction` that have arrived by now into `out`; returns the count.
    pub fn recv(&mut self, direction: Direction, out: &mut [u8]) -> usize {
        let now = self.now_us;
        self.lines[direction.index()].recv(now, out)
    }

    /// Bytes of `direction` that have arrived and wait to be read.
    pub fn available(&self, direction: Direction) -> usize {
        self.lines[direction.index()].available(self.now_us)
    }

    /// Bytes of `direction` on their way or waiting to be read (not lost, not yet read).
    pub fn pending(&self, direction: Direction) -> usize {
        self.lines[direction.index()].in_flight.len()
    }

    /// The counters of `direction`.
    pub fn stats(&self, direction: Direction) -> LineStats {
        self.lines[direction.index()].stats
    }

    /// Changes the faults of `direction` from now on (e.g. a burst of noise mid-run). The RNG
    /// stream continues, so runs stay reproducible.
    pub fn set_faults(
        &mut self,
        direction: Direction,
        faults: FaultConfig,
    ) -> Result<(), SimLinkConfigError> {
        self.lines[direction.index()].faults = Faults::new(direction, faults)?;
        Ok(())
    }
}

/// One end of a [`SimLink`], borrowed for a call or a tick.
pub struct SimEndpoint<'a> {
    link: &'a mut SimLink,
    tx: Direction,
    rx: Direction,
}

impl SimEndpoint<'_> {
    /// Bytes that have arrived at this end and wait to be read.
    pub fn available(&self) -> usize {
        self.link.available(self.rx)
    }
}

impl ByteLink for SimEndpoint<'_> {
    /// Never fails: bytes refused by a full queue are dropped and counted.
    fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.link.send(self.tx, bytes);
        Ok(())
    }

    /// Never blocks: returns what has arrived by the link's current time.
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        Ok(self.link.recv(self.rx, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(baud: u32, latency_us: u64) -> LineConfig {
        LineConfig {
            baud,
            latency_us,
            ..LineConfig::default()
        }
    }

    fn link(cfg: LineConfig, seed: u64) -> SimLink {
        SimLink::new(SimLinkConfig::symmetric(cfg, seed)).unwrap()
    }

    /// Reads everything the MCU end has at time `t_us`.
    fn mcu_read_at(l: &mut SimLink, t_us: u64) -> Vec<u8> {
        l.advance(t_us);
        let mut buf = [0u8; 4096];
        let n = l.mcu().read(&mut buf).unwrap();
        buf[..n].to_vec()
    }

    #[test]
    fn a_100_byte_burst_at_115200_takes_8_7_ms_plus_latency_in_order_never_early() {
        let mut l = link(line(115_200, 500), 0);
        let burst: Vec<u8> = (0..100).collect();
        l.host().write(&burst).unwrap();
        let byte_us = 10.0 * 1e6 / 115_200.0; // 86.806 us
        let mut got = Vec::new();
        let mut first_at = None;
        let mut last_at = None;
        for t in 0..=12_000u64 {
            let new = mcu_read_at(&mut l, t);
            if !new.is_empty() {
                first_at.get_or_insert(t);
                last_at = Some(t);
            }
            got.extend(new);
            // Byte k (0-based) has its last bit out at (k+1) * byte_us: none may come sooner.
            let may = ((t as f64 - 500.0) / byte_us + 1e-9)
                .floor()
                .clamp(0.0, 100.0) as usize;
            assert!(
                got.len() <= may,
                "t={t}: {} bytes, at most {may}",
                got.len()
            );
            // And none may be late by a microsecond or more.
            let must = ((t as f64 - 500.0 - 1.0) / byte_us)
                .floor()
                .clamp(0.0, 100.0) as usize;
            assert!(
                got.len() >= must,
                "t={t}: {} bytes, at least {must}",
                got.len()
            );
        }
        assert_eq!(got, burst);
        // First byte: 500 + 86.8 -> 587 us; last: 500 + 8680.6 -> 9181 us.
        assert_eq!(first_at, Some(587));
        assert_eq!(last_at, Some(9181));
        let s = l.stats(Direction::HostToMcu);
        assert_eq!(
            (s.bytes_written, s.bytes_delivered, s.bytes_dropped()),
            (100, 100, 0)
        );
        // The other direction saw nothing.
        assert_eq!(l.stats(Direction::McuToHost), LineStats::default());
    }

    #[test]
    fn bytes_queue_behind_each_other_and_an_idle_line_gives_no_credit() {
        let mut l = link(line(115_200, 0), 0);
        l.host().write(&[1; 10]).unwrap();
        l.advance(100);
        l.host().write(&[2; 10]).unwrap();
        // The 11th byte starts when the 10th is out (868.1 us), not at 100 us: out at 954.9 us.
        assert_eq!(mcu_read_at(&mut l, 954), vec![1; 10]);
        assert_eq!(mcu_read_at(&mut l, 955), vec![2]);
        // The 20th byte is out at 1736.1 us.
        assert_eq!(mcu_read_at(&mut l, 1736), vec![2; 8]);
        assert_eq!(mcu_read_at(&mut l, 1737), vec![2]);
        // Written long after the line went idle: one byte time from the write.
        l.advance(5_000);
        l.host().write(&[3]).unwrap();
        assert_eq!(mcu_read_at(&mut l, 5_086), Vec::<u8>::new());
        assert_eq!(mcu_read_at(&mut l, 5_087), vec![3]);
    }

    #[test]
    fn the_clock_does_not_go_back_and_reads_can_be_partial() {
        let mut l = link(line(1_000_000, 0), 0);
        l.host().write(&[7, 8, 9]).unwrap();
        l.advance(100);
        l.advance(5);
        assert_eq!(l.now_us(), 100);
        assert_eq!(l.mcu().available(), 3);
        let mut two = [0u8; 2];
        assert_eq!(l.mcu().read(&mut two).unwrap(), 2);
        assert_eq!(two, [7, 8]);
        assert_eq!(l.pending(Direction::HostToMcu), 1);
        assert_eq!(mcu_read_at(&mut l, 100), vec![9]);
    }

    #[test]
    fn a_full_tx_queue_drops_and_counts() {
        let cfg = LineConfig {
            tx_queue_bytes: Some(16),
            ..line(115_200, 0)
        };
        let mut l = link(cfg, 0);
        let burst: Vec<u8> = (0..100).collect();
        l.host().write(&burst).unwrap();
        let s = l.stats(Direction::HostToMcu);
        assert_eq!((s.bytes_written, s.bytes_dropped_queue_full), (100, 84));
        // After 8 byte times (694.4 us) half the queue is free again.
        l.advance(695);
        l.host().write(&burst).unwrap();
        let got = mcu_read_at(&mut l, 1_000_000);
        let mut want: Vec<u8> = (0..16).collect();
        want.extend(0..8);
        assert_eq!(got, want);
        let s = l.stats(Direction::HostToMcu);
        assert_eq!(s.bytes_dropped_queue_full, 84 + 92);
        assert_eq!(s.bytes_delivered, 24);
    }

    /// Sends `n` bytes (pattern i % 251) host -> MCU in 1 ms ticks at 1 Mbaud and returns what
    /// arrived and the stats.
    fn run_faulty(faults: FaultConfig, seed: u64, n: usize) -> (Vec<u8>, LineStats) {
        let cfg = LineConfig {
            faults,
            ..line(1_000_000, 0)
        };
        let mut l = link(cfg, seed);
        let sent: Vec<u8> = (0..n).map(|i| (i % 251) as u8).collect();
        let mut got = Vec::new();
        for (tick, chunk) in sent.chunks(50).enumerate() {
            l.advance(tick as u64 * 1_000);
            l.host().write(chunk).unwrap();
            got.extend(mcu_read_at(&mut l, tick as u64 * 1_000));
        }
        got.extend(mcu_read_at(&mut l, 1_000_000_000));
        (got, l.stats(Direction::HostToMcu))
    }

    #[test]
    fn bit_flips_are_counted_exactly_and_match_the_rate() {
        let p = 0.01;
        let n = 100_000;
        let (got, s) = run_faulty(
            FaultConfig {
                drop_probability: 0.0,
                bit_flip_probability: p,
            },
            7,
            n,
        );
        assert_eq!(got.len(), n);
        let differing = got
            .iter()
            .enumerate()
            .filter(|&(i, &b)| b != (i % 251) as u8)
            .count() as u64;
        assert_eq!(differing, s.bytes_corrupted);
        // P(byte corrupted) = 1 - (1 - p)^8 = 7.73%: 7727 expected, sd 84.
        let expected = n as f64 * (1.0 - (1.0 - p).powi(8));
        assert!(
            (s.bytes_corrupted as f64 - expected).abs() < 5.0 * 84.0,
            "{s:?}"
        );
        assert_eq!(s.bytes_delivered, n as u64);
    }

    #[test]
    fn line_drops_are_counted_and_match_the_rate() {
        let n = 100_000;
        let (got, s) = run_faulty(
            FaultConfig {
                drop_probability: 0.1,
                bit_flip_probability: 0.0,
            },
            11,
            n,
        );
        assert_eq!(got.len() as u64 + s.bytes_dropped_on_line, n as u64);
        assert_eq!(s.bytes_delivered, got.len() as u64);
        // 10000 expected, sd 95.
        assert!(
            (s.bytes_dropped_on_line as f64 - 10_000.0).abs() < 5.0 * 95.0,
            "{s:?}"
        );
        assert_eq!(s.bytes_corrupted, 0);
    }

    #[test]
    fn faults_are_reproducible_per_seed_and_off_by_default() {
        let faults = FaultConfig {
            drop_probability: 0.05,
            bit_flip_probability: 0.002,
        };
        let a = run_faulty(faults, 42, 20_000);
        let b = run_faulty(faults, 42, 20_000);
        let c = run_faulty(faults, 43, 20_000);
        assert_eq!(a, b);
        assert_ne!(a.0, c.0);
        let clean = run_faulty(FaultConfig::NONE, 42, 20_000);
        assert_eq!(clean.0.len(), 20_000);
        assert_eq!(clean.1.bytes_dropped() + clean.1.bytes_corrupted, 0);
    }

    #[test]
    fn the_two_directions_are_independent() {
        let mut l = link(line(115_200, 200), 3);
        l.host().write(b"to mcu").unwrap();
        l.mcu().write(b"to host, longer").unwrap();
        l.advance(10_000);
        let mut buf = [0u8; 64];
        let n = l.host().read(&mut buf).unwrap();
        assert_eq!(&buf[..n], b"to host, longer");
        let n = l.mcu().read(&mut buf).unwrap();
        assert_eq!(&buf[..n], b"to mcu");
        assert_eq!(l.stats(Direction::HostToMcu).bytes_delivered, 6);
        assert_eq!(l.stats(Direction::McuToHost).bytes_delivered, 15);
    }

    #[test]
    fn set_faults_applies_from_now_on() {
        let mut l = link(line(1_000_000, 0), 5);
        l.host().write(&[0x55; 1000]).unwrap();
        l.set_faults(
            Direction::HostToMcu,
            FaultConfig {
                drop_probability: 1.0,
                bit_flip_probability: 0.0,
            },
        )
        .unwrap();
        l.host().write(&[0x55; 1000]).unwrap();
        assert_eq!(mcu_read_at(&mut l, 1_000_000).len(), 1000);
        assert_eq!(l.stats(Direction::HostToMcu).bytes_dropped_on_line, 1000);
    }

    #[test]
    fn invalid_configs_are_refused() {
        let zero = SimLinkConfig {
            mcu_to_host: line(0, 0),
            ..SimLinkConfig::default()
        };
        assert_eq!(
            SimLink::new(zero).err(),
            Some(SimLinkConfigError::ZeroBaud(Direction::McuToHost))
        );
        for p in [-0.1, 1.5, f64::NAN] {
            let bad = LineConfig {
                faults: FaultConfig {
                    drop_probability: 0.0,
                    bit_flip_probability: p,
                },
                ..LineConfig::default()
            };
            let err = SimLink::new(SimLinkConfig::symmetric(bad, 0)).err();
            assert!(
                matches!(
                    err,
                    Some(SimLinkConfigError::BadProbability {
                        direction: Direction::HostToMcu,
                        field: "bit_flip_probability",
                        ..
                    })
                ),
                "{p}: {err:?}"
            );
        }
    }
}
