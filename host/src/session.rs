//! The host's side of the protocol session with the controller over any [`ByteLink`]: Hello,
//! Configure, the plan streamed on NeedSegments, Start; then measurements against the target the
//! controller reports in its telemetry. One implementation for the simulator, a
//! hardware-in-the-loop run and the live program.

use crate::link::{pump, write_frame, ByteLink};
use std::io;
use vpf_protocol::{
    ControlParams, ControllerState, DecodeStats, FaultCode, HostToMcu, McuToHost, McuToHostDecoder,
    Measurement, Segment, Telemetry, PROTOCOL_VERSION,
};

/// Time after which an unanswered Hello or Configure is sent again [us].
pub const RETRY_US: u64 = 200_000;

/// Longest silence of the host once configured: a Heartbeat keeps the controller's link timer
/// alive when no other message was sent for this long [us].
pub const HEARTBEAT_US: u64 = 50_000;

/// Where the session is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Nothing sent yet.
    New,
    /// Hello sent, waiting for HelloAck.
    Greeting,
    /// Configure sent, waiting for the first NeedSegments.
    Configuring,
    /// Plan sent and Start given.
    Started,
}

/// The host end of a session.
pub struct HostSession {
    params: ControlParams,
    segments: Vec<Segment>,
    phase: Phase,
    plan_capacity: u16,
    target_index: u16,
    decoder: McuToHostDecoder,
    seq: u32,
    telemetry: Option<Telemetry>,
    faults: Vec<FaultCode>,
    version_ok: bool,
    bytes_sent: u64,
    frames_sent: u64,
    /// When the message that opened the current phase was last sent [us].
    phase_sent_us: u64,
    /// When anything was last sent [us].
    last_sent_us: u64,
    now_us: u64,
}

impl HostSession {
    /// A session that will configure `params` and stream `segments` (segment i ends at key i,
    /// the first has index 1).
    pub fn new(params: ControlParams, segments: Vec<Segment>) -> Self {
        let first = segments.first().map_or(1, |s| s.index);
        Self {
            params,
            segments,
            phase: Phase::New,
            plan_capacity: 0,
            target_index: first,
            decoder: McuToHostDecoder::new(),
            seq: 0,
            telemetry: None,
            faults: Vec::new(),
            version_ok: false,
            bytes_sent: 0,
            frames_sent: 0,
            phase_sent_us: 0,
            last_sent_us: 0,
            now_us: 0,
        }
    }

    fn send<L: ByteLink + ?Sized>(&mut self, link: &mut L, msg: &HostToMcu) -> io::Result<()> {
        self.bytes_sent += write_frame(link, msg)? as u64;
        self.frames_sent += 1;
        self.last_sent_us = self.now_us;
        Ok(())
    }

    /// Opens the session (sends Hello) at `now_us`.
    pub fn open<L: ByteLink + ?Sized>(&mut self, link: &mut L, now_us: u64) -> io::Result<()> {
        self.now_us = now_us;
        self.send_hello(link)?;
        self.phase = Phase::Greeting;
        Ok(())
    }

    /// Sends Hello and restarts the retry timer.
    fn send_hello<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        self.phase_sent_us = self.now_us;
        self.send(
            link,
            &HostToMcu::Hello {
                protocol_version: PROTOCOL_VERSION,
            },
        )
    }

    /// Reads what arrived at `now_us` and answers it; repeats a Hello or Configure left
    /// unanswered for [`RETRY_US`] (a lossy line).
    pub fn poll<L: ByteLink + ?Sized>(&mut self, link: &mut L, now_us: u64) -> io::Result<()> {
        self.now_us = now_us;
        let mut inbox = Vec::new();
        pump(link, &mut self.decoder, |m| inbox.push(m))?;
        for msg in inbox {
            self.handle(link, msg)?;
        }
        if now_us.saturating_sub(self.phase_sent_us) >= RETRY_US {
            match self.phase {
                Phase::Greeting => self.send_hello(link)?,
                Phase::Configuring => {
                    self.phase_sent_us = now_us;
                    self.send(link, &HostToMcu::Configure(self.params))?;
                }
                Phase::New | Phase::Started => {}
            }
        }
        let configured = matches!(self.phase, Phase::Configuring | Phase::Started);
        if configured && now_us.saturating_sub(self.last_sent_us) >= HEARTBEAT_US {
            self.send(link, &HostToMcu::Heartbeat)?;
        }
        Ok(())
    }

    fn handle<L: ByteLink + ?Sized>(&mut self, link: &mut L, msg: McuToHost) -> io::Result<()> {
        match msg {
            McuToHost::HelloAck {
                protocol_version,
                plan_capacity,
            } => {
                self.version_ok = protocol_version == PROTOCOL_VERSION;
                self.plan_capacity = plan_capacity.max(1);
                if self.version_ok && self.phase == Phase::Greeting {
                    self.send(link, &HostToMcu::Configure(self.params))?;
                    self.phase = Phase::Configuring;
                    self.phase_sent_us = self.now_us;
                }
            }
            McuToHost::NeedSegments { from_index } => {
                self.send_segments(link, from_index)?;
                if self.phase == Phase::Configuring {
                    self.send(link, &HostToMcu::Start)?;
                    self.phase = Phase::Started;
                }
            }
            McuToHost::Telemetry(t) => {
                if self.phase == Phase::Started && t.state == ControllerState::Ready {
                    // Start arrived before the plan was complete: give it again.
                    self.send(link, &HostToMcu::Start)?;
                }
                self.target_index = t.target_index;
                self.telemetry = Some(t);
            }
            McuToHost::Fault { code } => self.faults.push(code),
        }
        Ok(())
    }

    /// Sends the segments from `from_index` that fit the window (capacity minus the segments the
    /// controller still holds ahead of it).
    fn send_segments<L: ByteLink + ?Sized>(
        &mut self,
        link: &mut L,
        from_index: u16,
    ) -> io::Result<()> {
        let held = from_index.saturating_sub(self.target_index);
        let room = usize::from(self.plan_capacity.saturating_sub(held).max(1));
        let batch: Vec<Segment> = self
            .segments
            .iter()
            .filter(|s| s.index >= from_index)
            .take(room)
            .copied()
            .collect();
        for s in batch {
            self.send(link, &HostToMcu::Segment(s))?;
        }
        Ok(())
    }

    /// Sends a measurement, numbering it.
    pub fn send_measurement<L: ByteLink + ?Sized>(
        &mut self,
        link: &mut L,
        mut m: Measurement,
    ) -> io::Result<()> {
        self.seq = self.seq.wrapping_add(1);
        m.seq = self.seq;
        self.send(link, &HostToMcu::Measurement(m))
    }

    /// Asks the controller to stop.
    pub fn stop<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        self.send(link, &HostToMcu::Stop)
    }

    /// The session phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Key image the controller targets (from its telemetry; the first segment before any).
    pub fn target_index(&self) -> u16 {
        self.target_index
    }

    /// The latest telemetry.
    pub fn telemetry(&self) -> Option<&Telemetry> {
        self.telemetry.as_ref()
    }

    /// Controller state from the latest telemetry.
    pub fn controller_state(&self) -> Option<ControllerState> {
        self.telemetry.map(|t| t.state)
    }

    /// Faults reported so far.
    pub fn faults(&self) -> &[FaultCode] {
        &self.faults
    }

    /// Frames the host's decoder dropped.
    pub fn frames_dropped(&self) -> u32 {
        self.decoder.dropped()
    }

    /// The counters of the host's decoder (frames decoded and rejected by reason).
    pub fn decode_stats(&self) -> DecodeStats {
        self.decoder.stats()
    }

    /// Bytes written so far.
    pub fn bytes_sent(&self) -> u64 {
        self.bytes_sent
    }

    /// Frames written so far.
    pub fn frames_sent(&self) -> u64 {
        self.frames_sent
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::{Direction, SimLink, SimLinkConfig};
    use crate::sim::mcu::McuPort;
    use vpf_firmware::Node;

    fn segments(n: u16) -> Vec<Segment> {
        (1..=n)
            .map(|index| Segment {
                index,
                m_ki: 0.0,
                taught_distance_m: 1.5,
                rotation_rad: 0.0,
                last: index == n,
            })
            .collect()
    }

    /// Runs host and node over a SimLink for `ms` milliseconds, 1 ms per step, 100 Hz ticks.
    fn exchange(
        host: &mut HostSession,
        node: &mut Node,
        link: &mut SimLink,
        from_ms: u64,
        ms: u64,
    ) {
        let mut port = McuPort::new();
        for k in from_ms..from_ms + ms {
            let t = k * 1000;
            link.advance(t);
            port.deliver(link, node, t, |_, _| {});
            if k % 10 == 0 {
                port.tick(link, node, t);
            }
            host.poll(&mut link.host(), t).unwrap();
        }
    }

    #[test]
    fn session_configures_streams_the_plan_and_starts() {
        let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
        let mut node = Node::new();
        // More segments than the window holds: the rest follow on NeedSegments.
        let mut host = HostSession::new(ControlParams::default(), segments(40));
        host.open(&mut link.host(), 0).unwrap();
        exchange(&mut host, &mut node, &mut link, 0, 300);
        assert_eq!(host.phase(), Phase::Started);
        assert_eq!(node.controller().state(), ControllerState::Running);
        assert_eq!(host.controller_state(), Some(ControllerState::Running));
        assert_eq!(host.target_index(), 1);
        assert!(host.faults().is_empty());
        // Hello, Configure, the first window of segments, Start: each a frame the node decoded;
        // the host decoded everything the node sent.
        let decoded = u64::from(node.decode_stats().frames_ok);
        assert!(host.frames_sent() > 4, "{}", host.frames_sent());
        assert_eq!(host.frames_sent(), decoded);
        assert!(host.decode_stats().frames_ok > 0);
        assert_eq!(host.decode_stats().dropped(), 0);
    }

    #[test]
    fn a_lost_hello_is_repeated() {
        let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
        let mut node = Node::new();
        let mut host = HostSession::new(ControlParams::default(), segments(3));
        host.open(&mut link.host(), 0).unwrap();
        // The Hello is lost: read it away before the node sees it.
        link.advance(50_000);
        let mut sink = [0u8; 256];
        while link.recv(Direction::HostToMcu, &mut sink) > 0 {}
        exchange(&mut host, &mut node, &mut link, 50, 150);
        assert_eq!(host.phase(), Phase::Greeting);
        // After RETRY_US the Hello goes out again and the session completes.
        exchange(&mut host, &mut node, &mut link, 200, 400);
        assert_eq!(host.phase(), Phase::Started);
        assert_eq!(node.controller().state(), ControllerState::Running);
    }
}
