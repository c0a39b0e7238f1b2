//! The host's side of the protocol session with the controller over any [`ByteLink`]: Hello,
//! Configure, the plan streamed on NeedSegments, Start; then measurements against the target the
//! controller reports in its telemetry. One implementation for the simulator, a
//! hardware-in-the-loop run and the live program.
//!
//! Resynchronisation (method.md §7.13):
//! * A host that starts while the controller already follows this route (its `HelloAck` reports
//!   the configuration digest of this host's parameters and a plan) resumes it: it streams the
//!   segments from the index the controller asks for next and numbers its measurements from 1 in
//!   its new session, without a Configure.
//! * An MCU reset (another boot id in the telemetry, or its tick counter going back) makes the
//!   host greet again, configure, upload the plan from the key image targeted before the reset
//!   and `Resume` at the segment time the last telemetry before the reset reported.
//! * A controller standing in `Stopped` that the host did not stop (a link loss, a starved plan)
//!   is given `Start` again, unless it holds for a reason the host cannot mend
//!   ([`HOLD_FAULTS`]: lost measurements resume by themselves, an invalid output or a clock
//!   going back need the operator).

use crate::link::{pump, write_frame, ByteLink};
use std::io;
use vpf_protocol::{
    params_digest, ControlParams, ControllerState, DecodeStats, FaultCode, HelloAck, HostToMcu,
    McuToHost, McuToHostDecoder, Measurement, Segment, Telemetry, PROTOCOL_VERSION,
};

/// Time after which an unanswered Hello, Configure or Start is sent again [us].
pub const RETRY_US: u64 = 200_000;

/// Longest silence of the host once configured: a Heartbeat keeps the controller's link timer
/// alive when no other message was sent for this long [us].
pub const HEARTBEAT_US: u64 = 50_000;

/// Faults under which a stopped controller is not given `Start` by the host.
pub const HOLD_FAULTS: u16 = FaultCode::MeasurementLost.bit()
    | FaultCode::InvalidOutput.bit()
    | FaultCode::ClockBackwards.bit();

/// Where the session is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Nothing sent yet.
    New,
    /// Hello sent, waiting for HelloAck.
    Greeting,
    /// Configure sent, waiting for the first NeedSegments.
    Configuring,
    /// Plan sent and Start given (or a running route adopted).
    Started,
}

/// A fault the controller reported, with the host's time of arrival.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaultEvent {
    /// When the `Fault` message arrived [us].
    pub t_us: u64,
    /// Which fault.
    pub code: FaultCode,
}

/// What the session did to stay in step with the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ResyncStats {
    /// `Start` sent again to a controller that stopped without being asked (link loss, plan).
    pub restarts: u32,
    /// MCU resets seen (boot id changed or tick counter went back).
    pub mcu_resets: u32,
    /// Routes adopted from a controller already configured with these parameters (a host restart).
    pub adopted: u32,
    /// Configures sent (the first one included).
    pub configures: u32,
}

/// The host end of a session.
pub struct HostSession {
    params: ControlParams,
    digest: u32,
    segments: Vec<Segment>,
    session_id: u32,
    phase: Phase,
    plan_capacity: u16,
    target_index: u16,
    /// No segment below this index is sent (the first key, or where an MCU reset left the route).
    resume_from: u16,
    /// After an MCU reset: the segment and segment time it had reached, for `Resume`.
    resume_at: Option<(u16, f32)>,
    decoder: McuToHostDecoder,
    seq: u32,
    telemetry: Option<Telemetry>,
    boot_id: Option<u32>,
    faults: Vec<FaultEvent>,
    version_ok: bool,
    stop_requested: bool,
    resync: ResyncStats,
    bytes_sent: u64,
    frames_sent: u64,
    /// When the message that opened the current phase was last sent [us].
    phase_sent_us: u64,
    /// When `Start` was last sent [us].
    start_sent_us: Option<u64>,
    /// When anything was last sent [us].
    last_sent_us: u64,
    now_us: u64,
}

impl HostSession {
    /// A session (id 1) that will configure `params` and stream `segments` (segment i ends at
    /// key i, the first has index 1).
    pub fn new(params: ControlParams, segments: Vec<Segment>) -> Self {
        let first = segments.first().map_or(1, |s| s.index);
        Self {
            params,
            digest: params_digest(&params),
            segments,
            session_id: 1,
            phase: Phase::New,
            plan_capacity: 0,
            target_index: first,
            resume_from: first,
            resume_at: None,
            decoder: McuToHostDecoder::new(),
            seq: 0,
            telemetry: None,
            boot_id: None,
            faults: Vec::new(),
            version_ok: false,
            stop_requested: false,
            resync: ResyncStats::default(),
            bytes_sent: 0,
            frames_sent: 0,
            phase_sent_us: 0,
            start_sent_us: None,
            last_sent_us: 0,
            now_us: 0,
        }
    }

    /// The same session with another id (0 is taken as 1). A host process draws a new one each
    /// time it starts ([`HostSession::fresh_session_id`]), so the controller tells a restarted
    /// host from the old one.
    pub fn with_session_id(mut self, session_id: u32) -> Self {
        self.session_id = session_id.max(1);
        self
    }

    /// A session id for a new host process: from the wall clock and the process id.
    pub fn fresh_session_id() -> u32 {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos() ^ (d.as_secs() as u32));
        (nanos ^ std::process::id().rotate_left(16)).max(1)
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
        self.greet(link)
    }

    /// Sends Hello, enters `Greeting` and restarts the retry timer.
    fn greet<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        self.phase = Phase::Greeting;
        self.phase_sent_us = self.now_us;
        self.send(
            link,
            &HostToMcu::Hello {
                protocol_version: PROTOCOL_VERSION,
                session_id: self.session_id,
            },
        )
    }

    fn configure<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        self.phase = Phase::Configuring;
        self.phase_sent_us = self.now_us;
        self.resync.configures += 1;
        self.send(link, &HostToMcu::Configure(self.params))
    }

    /// `Start`, or `Resume` at the segment time reached before an MCU reset.
    fn start<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        self.start_sent_us = Some(self.now_us);
        let msg = match self.resume_at {
            Some((target_index, t_segment_s)) => HostToMcu::Resume {
                target_index,
                t_segment_s,
            },
            None => HostToMcu::Start,
        };
        self.send(link, &msg)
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
                Phase::Greeting => self.greet(link)?,
                Phase::Configuring => self.configure(link)?,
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
            McuToHost::HelloAck(ack) => self.hello_ack(link, &ack)?,
            McuToHost::NeedSegments { from_index } => {
                if self.phase == Phase::Greeting {
                    return Ok(());
                }
                self.send_segments(link, from_index)?;
                if self.phase == Phase::Configuring {
                    self.start(link)?;
                    self.phase = Phase::Started;
                }
            }
            McuToHost::Telemetry(t) => self.telemetry_in(link, t)?,
            McuToHost::Fault { code } => self.faults.push(FaultEvent {
                t_us: self.now_us,
                code,
            }),
        }
        Ok(())
    }

    /// A `HelloAck` while greeting: resume the route the controller holds, or stop another
    /// configuration that is moving, or configure.
    fn hello_ack<L: ByteLink + ?Sized>(&mut self, link: &mut L, ack: &HelloAck) -> io::Result<()> {
        self.version_ok = ack.protocol_version == PROTOCOL_VERSION;
        if !self.version_ok || self.phase != Phase::Greeting || ack.session_id != self.session_id {
            return Ok(());
        }
        self.plan_capacity = ack.plan_capacity.max(1);
        self.boot_id = Some(ack.boot_id);
        let ours = ack.configured && ack.params_digest == self.digest;
        let has_plan = ack.next_segment_index != 0 && ack.state != ControllerState::Idle;
        let moving = matches!(
            ack.state,
            ControllerState::Running | ControllerState::Stopping
        );
        if ours && has_plan {
            self.resync.adopted += 1;
            self.phase = Phase::Started;
            // The rest of the plan follows the controller's next NeedSegments (with its
            // telemetry), from the index it expects: nothing it holds is sent again.
            self.target_index = ack.target_index;
            if matches!(ack.state, ControllerState::Ready | ControllerState::Stopped) {
                self.start(link)?;
            }
        } else if moving {
            // Another configuration is moving: stop it; the Hello retry greets again.
            self.send(link, &HostToMcu::Stop)?;
        } else {
            self.configure(link)?;
        }
        Ok(())
    }

    fn telemetry_in<L: ByteLink + ?Sized>(&mut self, link: &mut L, t: Telemetry) -> io::Result<()> {
        let rebooted = self.boot_id.is_some_and(|b| b != t.boot_id)
            || self.telemetry.is_some_and(|last| t.tick < last.tick);
        let before = self.telemetry.replace(t);
        if rebooted && self.phase != Phase::Greeting {
            // The route goes on from the key image targeted before the reset, at the segment
            // time it had reached.
            self.resync.mcu_resets += 1;
            self.resume_from = self.target_index;
            self.resume_at = before
                .filter(|b| b.target_index == self.target_index)
                .map(|b| (b.target_index, b.t_segment_s));
            self.boot_id = None;
            return self.greet(link);
        }
        if t.state == ControllerState::Running {
            self.resume_at = None;
        }
        if self.phase != Phase::Started {
            return Ok(());
        }
        self.target_index = t.target_index;
        let stopped_unasked = match t.state {
            // Start arrived before the plan was complete.
            ControllerState::Ready => true,
            ControllerState::Stopped => !self.stop_requested && t.faults & HOLD_FAULTS == 0,
            _ => false,
        };
        let retry_due = self
            .start_sent_us
            .is_none_or(|sent| self.now_us.saturating_sub(sent) >= RETRY_US);
        if stopped_unasked && retry_due {
            if t.state == ControllerState::Stopped {
                self.resync.restarts += 1;
            }
            self.start(link)?;
        }
        Ok(())
    }

    /// Sends the segments from `from_index` (0: the start of the route, which is where the
    /// session resumes from) that fit the window (capacity minus the segments the controller
    /// still holds ahead of it).
    fn send_segments<L: ByteLink + ?Sized>(
        &mut self,
        link: &mut L,
        from_index: u16,
    ) -> io::Result<()> {
        let from_index = from_index.max(self.resume_from);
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

    /// Asks the controller to stop; the session does not start it again.
    pub fn stop<L: ByteLink + ?Sized>(&mut self, link: &mut L) -> io::Result<()> {
        self.stop_requested = true;
        self.send(link, &HostToMcu::Stop)
    }

    /// The session phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The session id sent in Hello.
    pub fn session_id(&self) -> u32 {
        self.session_id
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

    /// Faults reported so far, with their time of arrival.
    pub fn faults(&self) -> &[FaultEvent] {
        &self.faults
    }

    /// What the session did to stay in step with the controller.
    pub fn resync_stats(&self) -> ResyncStats {
        self.resync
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
mod tests;
