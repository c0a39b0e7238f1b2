//! The host's side of the session with the controller over any [`ByteLink`]: Hello, Configure,
//! the plan streamed on NeedSegments, Start; then measurements against the target the controller
//! reports in its telemetry.

use crate::link::{pump, write_frame, ByteLink};
use std::io;
use vpf_protocol::{
    ControlParams, ControllerState, FaultCode, HostToMcu, McuToHost, McuToHostDecoder, Measurement,
    Segment, Telemetry, PROTOCOL_VERSION,
};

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
        }
    }

    fn send<L: ByteLink + ?Sized>(&mut self, link: &mut L, msg: &HostToMcu) -> io::Result<()> {
        self.bytes_sent += write_frame(link, msg)? as u64;
        Ok(())
    }

    /// Opens the session (sends Hello).
    pub fn open<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        self.send(
            link,
            &HostToMcu::Hello {
                protocol_version: PROTOCOL_VERSION,
            },
        )?;
        self.phase = Phase::Greeting;
        Ok(())
    }

    /// Reads what arrived and answers it.
    pub fn poll<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        let mut inbox = Vec::new();
        pump(link, &mut self.decoder, |m| inbox.push(m))?;
        for msg in inbox {
            self.handle(link, msg)?;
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

    /// Bytes written so far.
    pub fn bytes_sent(&self) -> u64 {
        self.bytes_sent
    }
}
