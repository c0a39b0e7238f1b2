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
//! the wire included) that drops and counts bytes written while it is full; and faults from
//! seeded ChaCha8 RNGs (streams per direction, so one direction's traffic does not change the
//! other's faults): a byte is lost on the line with `drop_probability` (it still takes line time),
//! and each bit of a byte is flipped with `bit_flip_probability`; burst errors ([`BurstConfig`], a
//! two-state chain per byte with its own stream) lose and flip bytes at their own rates while a
//! burst lasts. Faults are off by default and draw no random numbers then. Outages
//! ([`Outage`], one or both directions) lose every byte whose first bit goes onto the wire in
//! their window.

mod config;
#[cfg(test)]
mod fault_tests;
mod faults;
mod line;
#[cfg(test)]
mod tests;

pub use config::{
    BurstConfig, Direction, FaultConfig, LineConfig, Outage, OutageDirection, SimLinkConfig,
    SimLinkConfigError,
};
pub use line::LineStats;

use std::io;

use super::ByteLink;
use line::Line;

/// The simulated line: both directions and the clock. See the module docs.
#[derive(Clone, Debug)]
pub struct SimLink {
    now_us: u64,
    lines: [Line; 2],
}

impl SimLink {
    /// A link at time 0 with both directions idle.
    pub fn new(cfg: SimLinkConfig) -> Result<Self, SimLinkConfigError> {
        cfg.check_outages()?;
        let outages = &cfg.outages;
        Ok(Self {
            now_us: 0,
            lines: [
                Line::new(Direction::HostToMcu, &cfg.host_to_mcu, outages, cfg.seed)?,
                Line::new(Direction::McuToHost, &cfg.mcu_to_host, outages, cfg.seed)?,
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
        self.lines[direction.index()].pending()
    }

    /// The counters of `direction`.
    pub fn stats(&self, direction: Direction) -> LineStats {
        self.lines[direction.index()].stats()
    }

    /// Changes the random faults of `direction` from now on (e.g. a burst of noise mid-run). The
    /// RNG streams continue, so runs stay reproducible; the outages stay.
    pub fn set_faults(
        &mut self,
        direction: Direction,
        faults: FaultConfig,
    ) -> Result<(), SimLinkConfigError> {
        self.lines[direction.index()].set_faults(direction, &faults)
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
