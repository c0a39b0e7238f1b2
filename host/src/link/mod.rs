//! Byte links between the host and the MCU.
//!
//! [`ByteLink`] is the host's view of the serial line: write bytes, read what has arrived. The
//! same host code runs over [`SimLink`] (a deterministic in-memory line driven by a simulated
//! clock) and [`SerialLink`] (a real port). Framing is `vpf_protocol`'s: [`write_frame`] sends one
//! message, [`pump`] feeds whatever arrived into a stream decoder.

use std::io;

use serde::de::DeserializeOwned;
use serde::Serialize;
use vpf_protocol::Decoder;

pub mod serial_link;
pub mod sim_link;

pub use serial_link::{SerialLink, SerialLinkError};
pub use sim_link::{
    BurstConfig, Direction, FaultConfig, LineConfig, LineStats, Outage, OutageDirection,
    SimEndpoint, SimLink, SimLinkConfig, SimLinkConfigError,
};

/// A byte stream to the peer: a simulated line or a serial port.
pub trait ByteLink {
    /// Queues all of `bytes` for sending. A link that loses bytes by design (a simulated full
    /// queue) drops and counts them instead of failing.
    fn write(&mut self, bytes: &[u8]) -> io::Result<()>;

    /// Copies bytes that have arrived into `out` and returns how many; `Ok(0)` when nothing is
    /// available (after at most a short wait, see the implementation).
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize>;
}

impl<L: ByteLink + ?Sized> ByteLink for &mut L {
    fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        (**self).write(bytes)
    }
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        (**self).read(out)
    }
}

impl<L: ByteLink + ?Sized> ByteLink for Box<L> {
    fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        (**self).write(bytes)
    }
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        (**self).read(out)
    }
}

/// Frame buffer of [`write_frame`]: every vpf message fits (`vpf_protocol` asserts <= 256).
const FRAME_BUF_LEN: usize = 256;

/// Encodes `msg` as one frame and writes it, led by a `0x00` so that the receiver resynchronises
/// even if the line carried garbage before (the decoder skips the empty frame). Returns the bytes
/// written.
pub fn write_frame<L, T>(link: &mut L, msg: &T) -> io::Result<usize>
where
    L: ByteLink + ?Sized,
    T: Serialize,
{
    let mut buf = [0u8; FRAME_BUF_LEN];
    let (lead, frame) = buf.split_at_mut(1);
    lead[0] = vpf_protocol::frame::DELIMITER;
    let n = vpf_protocol::encode(msg, frame)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, format!("frame encoding: {e}")))?;
    let total = n + 1;
    link.write(&buf[..total])?;
    Ok(total)
}

/// Reads everything available on `link` and feeds it to `decoder`, calling `on_message` for each
/// valid message in order. Returns the number of bytes read (0 when nothing had arrived).
///
/// It reads until the link reports nothing, so over a [`SerialLink`] each call ends with one read
/// timeout (1 ms by default).
pub fn pump<L, T, const N: usize>(
    link: &mut L,
    decoder: &mut Decoder<T, N>,
    mut on_message: impl FnMut(T),
) -> io::Result<usize>
where
    L: ByteLink + ?Sized,
    T: DeserializeOwned + serde::Serialize,
{
    let mut buf = [0u8; 512];
    let mut total = 0;
    loop {
        let n = link.read(&mut buf)?.min(buf.len());
        if n == 0 {
            return Ok(total);
        }
        total += n;
        for msg in decoder.feed(&buf[..n]) {
            on_message(msg);
        }
    }
}

/// Messages shared by the link tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use vpf_protocol::{ControllerState, McuToHost, Telemetry};

    /// A telemetry frame numbered `tick`, its other fields varying with it.
    pub(crate) fn telemetry(tick: u32) -> McuToHost {
        McuToHost::Telemetry(Telemetry {
            tick,
            state: ControllerState::Running,
            target_index: (tick / 1000) as u16,
            t_segment_s: (tick % 1000) as f32 * 0.01,
            v_mps: 0.3,
            omega_radps: 0.001 * (tick % 97) as f32,
            v_law_mps: 0.33,
            omega_law_radps: 0.07,
            omega_t_radps: -0.01,
            m_d: 0.25,
            wheel_left_radps: 3.2,
            wheel_right_radps: 3.9,
            odometry_m: 1.5,
            left_duty: 0.2,
            right_duty: 0.25,
            faults: 0,
            boot_id: 7,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::telemetry;
    use super::*;
    use vpf_protocol::{
        ControlParams, HostToMcu, HostToMcuDecoder, McuToHost, McuToHostDecoder, Measurement,
        MeasurementFlags,
    };

    fn measurement(seq: u32) -> HostToMcu {
        HostToMcu::Measurement(Measurement {
            seq,
            target_index: (seq / 90) as u16,
            m: 0.001 * seq as f32,
            f2: 1.2,
            f1_times_d: 0.0,
            image_error_px: 3.5,
            inliers: 120,
            age_us: 30_000,
            flags: MeasurementFlags::valid(),
        })
    }

    #[test]
    fn a_frame_over_the_sim_link_arrives_after_its_line_time_and_latency() {
        let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
        let msg = HostToMcu::Configure(ControlParams::default());
        let n = write_frame(&mut link.host(), &msg).unwrap();
        // Lead 0x00 + the frame; 10 bits a byte at 115200 baud, then 1 ms latency.
        assert_eq!(
            n,
            1 + vpf_protocol::frame::encode(&msg, &mut [0u8; 128]).unwrap()
        );
        let arrival_us = (n as u64 * 10 * 1_000_000).div_ceil(115_200) + 1_000;
        let mut dec = HostToMcuDecoder::new();
        let mut got = Vec::new();
        link.advance(arrival_us - 1);
        pump(&mut link.mcu(), &mut dec, |m| got.push(m)).unwrap();
        assert!(got.is_empty());
        link.advance(arrival_us);
        pump(&mut link.mcu(), &mut dec, |m| got.push(m)).unwrap();
        assert_eq!(got, vec![msg]);
        assert_eq!(dec.dropped(), 0);
    }

    /// Five simulated minutes of 100 Hz telemetry and 30 Hz measurements, 1 ms ticks, on a line
    /// that flips bits: only sent messages arrive, in order; every lost frame is accounted for.
    #[test]
    fn five_minutes_of_noisy_traffic_yield_only_sent_messages_in_order() {
        let line = LineConfig {
            faults: FaultConfig {
                drop_probability: 1e-4,
                bit_flip_probability: 1e-4,
                burst: None,
            },
            ..LineConfig::default()
        };
        let mut link = SimLink::new(SimLinkConfig::symmetric(line, 2024)).unwrap();
        let mut host_dec = McuToHostDecoder::new();
        let mut mcu_dec = HostToMcuDecoder::new();
        let (mut tel_sent, mut meas_sent) = (0u32, 0u32);
        let (mut tel_got, mut meas_got) = (Vec::new(), Vec::new());
        let started = std::time::Instant::now();
        for tick in 0..300_000u32 {
            link.advance(u64::from(tick) * 1_000);
            if tick % 10 == 0 {
                write_frame(&mut link.mcu(), &telemetry(tel_sent)).unwrap();
                tel_sent += 1;
            }
            if tick % 33 == 0 {
                write_frame(&mut link.host(), &measurement(meas_sent)).unwrap();
                meas_sent += 1;
            }
            pump(&mut link.host(), &mut host_dec, |m| tel_got.push(m)).unwrap();
            pump(&mut link.mcu(), &mut mcu_dec, |m| meas_got.push(m)).unwrap();
        }
        let elapsed = started.elapsed();
        // Strictly increasing sequence numbers: nothing forged, duplicated or reordered.
        let ticks: Vec<u32> = tel_got
            .iter()
            .map(|m| match m {
                McuToHost::Telemetry(t) => t.tick,
                other => panic!("unexpected {other:?}"),
            })
            .collect();
        assert!(ticks.windows(2).all(|w| w[0] < w[1]));
        assert!(tel_got.iter().all(|m| *m
            == telemetry(match m {
                McuToHost::Telemetry(t) => t.tick,
                _ => u32::MAX,
            })));
        let seqs: Vec<u32> = meas_got
            .iter()
            .map(|m| match m {
                HostToMcu::Measurement(x) => x.seq,
                other => panic!("unexpected {other:?}"),
            })
            .collect();
        assert!(seqs.windows(2).all(|w| w[0] < w[1]));
        assert!(meas_got
            .iter()
            .zip(&seqs)
            .all(|(m, &s)| *m == measurement(s)));
        // Each frame goes out as [0x00, body, 0x00], so one hit cannot merge two frames: every
        // lost frame shows up as at least one dropped frame in the decoder (a flip that makes a
        // 0x00 splits a frame in two dropped fragments, so drops may exceed losses).
        let lost = tel_sent - tel_got.len() as u32;
        let s = link.stats(Direction::McuToHost);
        assert!(lost > 0, "the noise should cost some frames");
        assert!(u64::from(lost) <= s.bytes_corrupted + s.bytes_dropped());
        assert!(lost <= host_dec.dropped(), "{lost} {:?}", host_dec.stats());
        assert!(
            host_dec.dropped() <= 2 * lost,
            "{lost} {:?}",
            host_dec.stats()
        );
        // ~60 vulnerable bytes a frame (the lead 0x00 is not): P(hit) = 1 - exp(-60 * 9e-4) =
        // 5.3%, ~1580 of 30000 (sd 39).
        assert!((1_430..1_730).contains(&lost), "lost {lost} of {tel_sent}");
        eprintln!(
            "5 min sim: {tel_sent} telemetry ({lost} lost, {:?}), {meas_sent} measurements \
             ({} lost), {:?}",
            host_dec.stats(),
            meas_sent - meas_got.len() as u32,
            elapsed
        );
    }
}
