//! The protocol-facing layer a board (or the simulator) runs: bytes in, wheel commands and
//! frames out. It owns the frame decoder, the [`Controller`] and a small TX queue.
//!
//! A board calls [`Node::receive`] with whatever the UART delivered, [`Node::tick`] at
//! `tick_hz` (or [`Node::tick_with_odometry`] with the wheel travel its encoders measured) and
//! sends what [`Node::poll_tx`] writes. Session: `Hello` (answered by `HelloAck`
//! with [`PLAN_CAPACITY`] and where the controller is), `Configure`, `PlanFrom` and the
//! `Segment`s (the node asks for more with `NeedSegments`), `Start`, then `Measurement`s (and `Heartbeat`s when there is
//! nothing else). A `Hello` with a new session id (a restarted host) starts a new session
//! without touching the route: the host reads the state from `HelloAck` and resumes. The boot id
//! a board gives [`Node::with_boot_id`] is in `HelloAck` and every `Telemetry`, so a host sees
//! an MCU reset.

use heapless::Deque;
use vpf_protocol::frame::{decode_body, encode, MCU_TO_HOST_MAX_FRAME};
use vpf_protocol::measurement_wire::{decode_measurement, EMPTY_MEASUREMENT};
use vpf_protocol::{
    params_digest, DecodeStats, FaultCode, HelloAck, HostToMcu, HostToMcuDecoder, McuToHost,
    Measurement, Telemetry, PROTOCOL_VERSION,
};

use crate::controller::{Controller, MeasurementUse, WheelCommand};
use crate::odometry::WheelTravel;
use crate::plan::{PlanError, PLAN_CAPACITY};

/// Messages the TX queue holds (at most one `Telemetry` and one `NeedSegments` among them).
pub const TX_QUEUE_LEN: usize = 8;

/// Telemetry rate [Hz]: one `Telemetry` every `tick_hz / TELEMETRY_HZ` ticks, and one at each switch.
pub const TELEMETRY_HZ: u16 = 10;

/// Faults that are conditions (raised as a `Fault` message when they appear). `BadConfig` and
/// `VersionMismatch` are events: a `Fault` is sent for each offending message.
const CONDITION_FAULTS: u16 = FaultCode::LinkTimeout.bit()
    | FaultCode::MeasurementTimeout.bit()
    | FaultCode::PlanStarved.bit()
    | FaultCode::BadFrames.bit()
    | FaultCode::InvalidOutput.bit()
    | FaultCode::MeasurementLost.bit()
    | FaultCode::ClockBackwards.bit();

/// Any message but a measurement, decoded as a `HostToMcu`: the rarer frames, kept out of
/// line (its serde decoder is large).
#[inline(never)]
fn decode_host_message(message: &[u8]) -> Result<HostToMcu, vpf_protocol::FrameError> {
    decode_body::<HostToMcu>(message)
}

/// What became of the measurements the node decoded, by [`MeasurementUse`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeasurementStats {
    /// Held by the controller as its current measurement.
    pub used: u32,
    /// Arrived while the controller was not running.
    pub not_running: u32,
    /// Taken against another key image than the target.
    pub other_target: u32,
    /// Not newer than the newest one seen.
    pub old: u32,
    /// Captured before the last stop, or older than the measurement timeout.
    pub stale: u32,
    /// Flagged invalid, or carrying a value outside its plausible range (NaN and infinities
    /// included).
    pub invalid: u32,
}

impl MeasurementStats {
    /// Every measurement decoded.
    pub fn total(&self) -> u32 {
        self.used
            .saturating_add(self.not_running)
            .saturating_add(self.other_target)
            .saturating_add(self.old)
            .saturating_add(self.stale)
            .saturating_add(self.invalid)
    }

    fn count(&mut self, used: MeasurementUse) {
        let n = match used {
            MeasurementUse::Used => &mut self.used,
            MeasurementUse::NotRunning => &mut self.not_running,
            MeasurementUse::OtherTarget => &mut self.other_target,
            MeasurementUse::Old => &mut self.old,
            MeasurementUse::Stale => &mut self.stale,
            MeasurementUse::Invalid => &mut self.invalid,
        };
        *n = n.saturating_add(1);
    }
}

/// What became of the segments the node decoded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SegmentStats {
    /// Taken into the plan window.
    pub accepted: u32,
    /// Refused for a value that is not finite or outside its plausible range
    /// ([`PlanError::BadValue`], [`PlanError::OutOfRange`]).
    pub implausible: u32,
    /// Refused by the window's order or room (full, duplicate, gap, after the last).
    pub refused: u32,
}

impl SegmentStats {
    fn count(&mut self, result: Result<(), PlanError>) {
        let n = match result {
            Ok(()) => &mut self.accepted,
            Err(PlanError::BadValue | PlanError::OutOfRange { .. }) => &mut self.implausible,
            Err(_) => &mut self.refused,
        };
        *n = n.saturating_add(1);
    }
}

/// The MCU side of the link.
pub struct Node {
    decoder: HostToMcuDecoder,
    controller: Controller,
    tx: Deque<McuToHost, TX_QUEUE_LEN>,
    ticks: u32,
    ticks_since_telemetry: u32,
    /// `VersionMismatch` while the last `Hello` carried another version.
    node_faults: u16,
    /// Decoder drops already covered by a telemetry frame.
    dropped_reported: u32,
    /// Condition faults active on the previous tick.
    conditions_seen: u16,
    tx_dropped: u32,
    measurements: MeasurementStats,
    segments: SegmentStats,
    boot_id: u32,
    /// The current host session (0: none yet).
    session_id: u32,
    /// Signed duties the board's motor drivers held over the last period (left, right).
    wheel_duties: (f32, f32),
    sessions: u32,
}

impl Default for Node {
    fn default() -> Self {
        Self::new()
    }
}

impl Node {
    /// A node with an unconfigured controller and boot id 0 (a board that cannot tell its boots
    /// apart; the host then sees a reset only from the state and tick counter).
    pub fn new() -> Self {
        Self::with_boot_id(0)
    }

    /// A node with an unconfigured controller that reports `boot_id` (a value that changes at
    /// every start of the MCU: a boot counter kept in backup registers, or a hardware random
    /// number).
    pub fn with_boot_id(boot_id: u32) -> Self {
        Self {
            decoder: HostToMcuDecoder::new(),
            controller: Controller::new(),
            tx: Deque::new(),
            ticks: 0,
            ticks_since_telemetry: 0,
            node_faults: 0,
            dropped_reported: 0,
            conditions_seen: 0,
            tx_dropped: 0,
            measurements: MeasurementStats::default(),
            segments: SegmentStats::default(),
            boot_id,
            session_id: 0,
            sessions: 0,
            wheel_duties: (0.0, 0.0),
        }
    }

    /// Bytes received at `now_us`, in any chunking; every complete valid frame is handled.
    pub fn receive(&mut self, mut bytes: &[u8], now_us: u64) {
        while !bytes.is_empty() {
            bytes = self.receive_frame(bytes, now_us);
        }
    }

    /// Bytes received at `now_us`, up to the end of the first valid frame among them: that
    /// frame is handled and the bytes after it are returned (empty when none was complete;
    /// a partial frame is kept for the next call). A board that calls this in its main loop
    /// and checks its tick between calls delays a due tick by one frame's handling at most.
    ///
    /// A measurement (the frequent frame) is read straight into a local
    /// ([`vpf_protocol::measurement_wire`]) and handled by reference; any other message is
    /// decoded as a `HostToMcu` (docs/method.md §9).
    pub fn receive_frame<'b>(&mut self, mut bytes: &'b [u8], now_us: u64) -> &'b [u8] {
        loop {
            let Some(rest) = self.decoder.take_frame(bytes) else {
                return &[];
            };
            bytes = rest;
            let message = self.decoder.message();
            let mut m = EMPTY_MEASUREMENT;
            if let Some(result) = decode_measurement(message, &mut m) {
                self.decoder.count_message(result.is_ok());
                if result.is_ok() {
                    self.handle_measurement(&m, now_us);
                    return rest;
                }
            } else {
                let result = decode_host_message(message);
                self.decoder.count_message(result.is_ok());
                if let Ok(msg) = result {
                    self.handle(msg, now_us);
                    return rest;
                }
            }
        }
    }

    /// One decoded measurement (what [`Node::handle`] does with a `Measurement`).
    pub fn handle_measurement(&mut self, m: &Measurement, now_us: u64) {
        self.controller.link_activity(now_us);
        let used = self.controller.measurement(m, now_us);
        self.measurements.count(used);
    }

    /// One decoded message (what [`Node::receive`] does per frame; the simulator may call it
    /// directly). Every message refreshes the link timer.
    pub fn handle(&mut self, msg: HostToMcu, now_us: u64) {
        if let HostToMcu::Measurement(m) = msg {
            return self.handle_measurement(&m, now_us);
        }
        self.controller.link_activity(now_us);
        match msg {
            HostToMcu::Hello {
                protocol_version,
                session_id,
            } => {
                if protocol_version == PROTOCOL_VERSION {
                    self.node_faults &= !FaultCode::VersionMismatch.bit();
                    if session_id != self.session_id {
                        self.session_id = session_id;
                        self.sessions = self.sessions.saturating_add(1);
                        self.controller.new_session();
                    }
                    self.queue(McuToHost::HelloAck(self.hello_ack()));
                } else {
                    self.queue(McuToHost::HelloAck(self.hello_ack()));
                    self.node_faults |= FaultCode::VersionMismatch.bit();
                    self.queue_fault(FaultCode::VersionMismatch);
                }
            }
            HostToMcu::Configure(params) => match self.controller.configure(params) {
                Ok(()) => self.queue_need_segments(),
                Err(_) => self.queue_fault(FaultCode::BadConfig),
            },
            HostToMcu::PlanFrom { first_index } => self.controller.plan_from(first_index),
            HostToMcu::Segment(segment) => {
                // Duplicates and gaps are dropped; the next NeedSegments asks again. Nothing is
                // taken before the plan's first index is known.
                let result = if self.controller.plan().has_start() {
                    self.controller.push_segment(segment)
                } else {
                    Err(PlanError::NoStart)
                };
                self.segments.count(result);
            }
            // Handled above.
            HostToMcu::Measurement(_) => {}
            HostToMcu::Start => {
                let _ = self.controller.start(now_us);
            }
            HostToMcu::Resume {
                target_index,
                t_segment_s,
            } => {
                let _ = self.controller.resume(now_us, target_index, t_segment_s);
            }
            HostToMcu::Stop => self.controller.stop(),
            HostToMcu::Heartbeat => {}
        }
    }

    /// One control period at `now_us`: the controller's tick, then `Fault`s for new conditions,
    /// `Telemetry` every `tick_hz / TELEMETRY_HZ` ticks and at each switch, and `NeedSegments`
    /// with the telemetry while the plan window has room.
    /// The controller's odometry comes from its own wheel command: a board without wheel
    /// encoders (see [`Node::tick_with_odometry`]).
    pub fn tick(&mut self, now_us: u64) -> WheelCommand {
        let cmd = self.controller.tick(now_us);
        self.after_tick(cmd)
    }

    /// [`Node::tick`] for a board with wheel encoders: `travel` is how far each wheel turned
    /// since the previous tick ([`crate::odometry::WheelOdometry::update`] of the counts read
    /// just before this tick); the controller's odometry then comes from it
    /// ([`Controller::tick_with_odometry`]).
    ///
    /// Never inlined: a board built for size calls it, and the tick keeps this crate's
    /// optimisation for speed (docs/method.md §9).
    #[inline(never)]
    pub fn tick_with_odometry(&mut self, now_us: u64, travel: WheelTravel) -> WheelCommand {
        let cmd = self.controller.tick_with_odometry(now_us, travel);
        self.after_tick(cmd)
    }

    /// The node's part of a tick after the controller's: faults, telemetry, `NeedSegments`.
    fn after_tick(&mut self, cmd: WheelCommand) -> WheelCommand {
        self.ticks = self.ticks.wrapping_add(1);

        let conditions = self.faults() & CONDITION_FAULTS;
        let appeared = conditions & !self.conditions_seen;
        self.conditions_seen = conditions;
        if appeared != 0 {
            for code in FaultCode::ALL {
                if appeared & code.bit() != 0 {
                    self.queue_fault(code);
                }
            }
        }

        // The periodic schedule is not shifted by the extra telemetry at a switch.
        self.ticks_since_telemetry = self.ticks_since_telemetry.saturating_add(1);
        let every = u32::from((self.controller.params().tick_hz / TELEMETRY_HZ).max(1));
        let periodic = self.ticks_since_telemetry >= every;
        if periodic {
            self.ticks_since_telemetry = 0;
        }
        if cmd.switched || periodic {
            let telemetry = self.telemetry();
            self.queue(McuToHost::Telemetry(telemetry));
            self.dropped_reported = self.decoder.dropped();
            self.queue_need_segments();
        }
        cmd
    }

    /// Writes as many whole queued frames as fit into `out` and returns the bytes written.
    /// `out` of [`MCU_TO_HOST_MAX_FRAME`] bytes always takes at least one frame.
    pub fn poll_tx(&mut self, out: &mut [u8]) -> usize {
        let mut written: usize = 0;
        let mut frame = [0u8; MCU_TO_HOST_MAX_FRAME];
        while let Some(msg) = self.tx.front() {
            let Ok(len) = encode(msg, &mut frame) else {
                // Cannot happen for our own messages; never block the queue on one.
                let _ = self.tx.pop_front();
                self.tx_dropped = self.tx_dropped.saturating_add(1);
                continue;
            };
            let (Some(dst), Some(src)) = (
                out.get_mut(written..written.saturating_add(len)),
                frame.get(..len),
            ) else {
                break;
            };
            dst.copy_from_slice(src);
            written += len;
            let _ = self.tx.pop_front();
        }
        written
    }

    /// Takes the next queued message unencoded (for an in-process host).
    pub fn pop_message(&mut self) -> Option<McuToHost> {
        self.tx.pop_front()
    }

    /// The telemetry the node would send now.
    pub fn telemetry(&self) -> Telemetry {
        let s = self.controller.status();
        Telemetry {
            tick: self.ticks,
            state: s.state,
            target_index: s.target_index,
            t_segment_s: s.t_segment_s,
            v_mps: s.v_mps,
            omega_radps: s.omega_radps,
            v_law_mps: s.v_law_mps,
            omega_law_radps: s.omega_law_radps,
            omega_t_radps: s.omega_t_radps,
            m_d: s.m_d,
            wheel_left_radps: s.wheels.left_radps,
            wheel_right_radps: s.wheels.right_radps,
            odometry_m: s.odometry_m,
            left_duty: self.wheel_duties.0,
            right_duty: self.wheel_duties.1,
            faults: self.faults(),
            boot_id: self.boot_id,
        }
    }

    /// The answer to a `Hello` now: identity, configuration digest and where the route is.
    pub fn hello_ack(&self) -> HelloAck {
        let c = &self.controller;
        let configured = c.is_configured();
        HelloAck {
            protocol_version: PROTOCOL_VERSION,
            plan_capacity: PLAN_CAPACITY as u16,
            boot_id: self.boot_id,
            session_id: self.session_id,
            configured,
            params_digest: if configured {
                params_digest(c.params())
            } else {
                0
            },
            state: c.state(),
            target_index: c.target_index(),
            next_segment_index: c.plan().next_index().unwrap_or(0),
            last_segment_received: c.plan().last_received(),
        }
    }

    /// The signed duties (forward positive, in [-1, 1]) the board's motor drivers hold from now
    /// on: reported in the next `Telemetry`. A board with a wheel speed loop calls it after
    /// each update of the loop; without it the telemetry reports 0.
    pub fn set_wheel_duties(&mut self, left: f32, right: f32) {
        self.wheel_duties = (left, right);
    }

    /// The boot id this node reports.
    pub fn boot_id(&self) -> u32 {
        self.boot_id
    }

    /// Host sessions opened since the MCU started (a `Hello` with a new session id).
    pub fn sessions(&self) -> u32 {
        self.sessions
    }

    /// Active fault bits: the controller's, `VersionMismatch`, and `BadFrames` while frames were
    /// dropped since the last telemetry.
    pub fn faults(&self) -> u16 {
        let bad_frames = if self.decoder.dropped() > self.dropped_reported {
            FaultCode::BadFrames.bit()
        } else {
            0
        };
        self.controller.faults() | self.node_faults | bad_frames
    }

    /// The controller (state, target index, status, plan).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The decoder's counters (frames decoded and dropped).
    pub fn decode_stats(&self) -> DecodeStats {
        self.decoder.stats()
    }

    /// What became of the measurements decoded so far.
    pub fn measurement_stats(&self) -> MeasurementStats {
        self.measurements
    }

    /// What became of the segments decoded so far.
    pub fn segment_stats(&self) -> SegmentStats {
        self.segments
    }

    /// Messages dropped because the TX queue was full.
    pub fn tx_dropped(&self) -> u32 {
        self.tx_dropped
    }

    fn queue_fault(&mut self, code: FaultCode) {
        self.queue(McuToHost::Fault { code });
    }

    fn queue_need_segments(&mut self) {
        if let Some(from_index) = self.controller.need_segments() {
            self.queue(McuToHost::NeedSegments { from_index });
        }
    }

    /// Queues `msg`; a `Telemetry` or `NeedSegments` replaces a queued one of its kind (only
    /// the newest matters), so these never crowd out acks and faults.
    fn queue(&mut self, msg: McuToHost) {
        let same_kind = |queued: &McuToHost| {
            matches!(
                (queued, &msg),
                (McuToHost::Telemetry(_), McuToHost::Telemetry(_))
                    | (
                        McuToHost::NeedSegments { .. },
                        McuToHost::NeedSegments { .. }
                    )
            )
        };
        if let Some(slot) = self.tx.iter_mut().find(|queued| same_kind(queued)) {
            *slot = msg;
        } else if self.tx.push_back(msg).is_err() {
            self.tx_dropped = self.tx_dropped.saturating_add(1);
        }
    }
}
