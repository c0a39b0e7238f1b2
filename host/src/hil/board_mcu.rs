//! The emulated board as the closed loop's [`Mcu`]: host bytes go to UART0, each tick is a
//! `Go` on the plant port carrying the plant's encoder counts, answered by the board's `Tick`
//! with the duties its motor drivers then hold (lockstep), and what the board wrote to UART0 up
//! to that tick is read back. The closed loop's plant turns the duties into wheel motion with
//! the same motor model as in the simulator ([`crate::sim::motor`]). The board stamps every tick with its own clock (its
//! tick count at its tick rate); the rig checks the stamp against the loop's time.
//!
//! The [`Mcu`] trait cannot fail: the first error is kept in the [`BoardLog`] (the run is then
//! reported failed) and from then on the board is taken as stopped with its motors off.

use std::cell::RefCell;
use std::io::Read;
use std::rc::Rc;
use std::time::Duration;

use vpf_firmware::node::MeasurementStats;
use vpf_firmware::odometry::EncoderCounts;
use vpf_protocol::plant_port::{
    board_packet_len, state_from_code, BoardPacket, FaultPath, PlantPacket, RxAckReport,
    TickReport, MAX_LEN,
};
use vpf_protocol::{ControllerState, DecodeStats, McuToHost, McuToHostDecoder, Telemetry};

use super::error::HilError;
use super::qemu::{QemuBoard, QemuConfig};
use crate::sim::mcu::{ControllerProbe, Mcu, McuTick};

/// One tick as the board reported it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoardTick {
    /// The report.
    pub report: TickReport,
    /// The loop's time of the tick [us].
    pub loop_time_us: u64,
    /// Instructions of the node's tick.
    pub tick_instructions: u32,
    /// Instructions spent on host bytes (frames decoded) since the previous tick.
    pub rx_instructions: u32,
    /// Frames the node decoded since the previous tick.
    pub frames: u32,
    /// Measurement frames among them.
    pub measurement_frames: u32,
}

/// What the rig saw of the board.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoardLog {
    /// Every tick.
    pub ticks: Vec<BoardTick>,
    /// Instructions to decode each frame that ended alone in a host write: every write since
    /// the previous frame ended (a frame reaches the board in pieces at the line's rate).
    pub frame_instructions: Vec<u32>,
    /// The same, for the measurement frames.
    pub measurement_frame_instructions: Vec<u32>,
    /// Ticks whose board time differed from the loop's.
    pub clock_mismatches: u64,
    /// The first error (the board is then taken as stopped).
    pub error: Option<String>,
    /// A fault path the board reported (motors off), and QEMU's exit status.
    pub motors_off: Option<(FaultPath, Option<i32>)>,
    /// Every `Telemetry` frame the board wrote to the host link, with the loop's time of the
    /// tick after which it was written [us] (also those a cut link then lost).
    pub telemetry: Vec<(u64, Telemetry)>,
}

/// The emulated board behind the closed loop.
pub struct BoardMcu {
    board: QemuBoard,
    config: QemuConfig,
    log: Rc<RefCell<BoardLog>>,
    /// Bytes written to UART0.
    host_tx_total: u32,
    /// Bytes read from UART0.
    host_rx_total: u32,
    /// Read from UART0, not yet polled.
    from_board: Vec<u8>,
    /// Decodes a copy of what the board writes, for the telemetry log.
    tx_tap: McuToHostDecoder,
    ack: RxAckReport,
    /// Instructions on host bytes since the last frame ended.
    frame_acc: u32,
    pending_rx_counts: u32,
    pending_frames: u32,
    pending_measurements: u32,
    /// From this time on the host link is cut (nothing written or read).
    cut_host_link_at_us: Option<u64>,
    /// At the first tick from this time on, the board is made to take this fault path.
    inject_at: Option<(u64, FaultPath)>,
    failed: bool,
    /// Runs of the board's wheel speed loop per control period (`Run` packets between ticks).
    speed_loop_runs: u16,
}

impl BoardMcu {
    /// Starts the board of `config`.
    pub fn start(config: QemuConfig) -> Result<Self, HilError> {
        let board = QemuBoard::start(&config)?;
        Ok(Self {
            board,
            config,
            log: Rc::new(RefCell::new(BoardLog::default())),
            host_tx_total: 0,
            host_rx_total: 0,
            from_board: Vec::new(),
            tx_tap: McuToHostDecoder::new(),
            ack: RxAckReport::default(),
            frame_acc: 0,
            pending_rx_counts: 0,
            pending_frames: 0,
            pending_measurements: 0,
            cut_host_link_at_us: None,
            inject_at: None,
            failed: false,
            speed_loop_runs: 1,
        })
    }

    /// The board runs its wheel speed loop `runs` times per control period (the first with the
    /// tick): the rig sends a `Run` with the encoder counts for each of the others.
    pub fn set_speed_loop_runs(&mut self, runs: u16) {
        self.speed_loop_runs = runs.max(1);
    }

    /// One `Run` of the board's speed loop with the counts `encoders`: the duties it answers.
    fn try_speed_loop_run(&mut self, encoders: EncoderCounts) -> Result<(f64, f64), HilError> {
        self.send_plant(&PlantPacket::Run {
            left_count: encoders.left,
            right_count: encoders.right,
        })?;
        loop {
            match self.read_packet()? {
                BoardPacket::Duty {
                    left_duty,
                    right_duty,
                } => return Ok((f64::from(left_duty), f64::from(right_duty))),
                BoardPacket::RxAck(_) => {}
                BoardPacket::Tick(t) => {
                    return Err(HilError::Protocol(format!("tick {} without a Go", t.tick)))
                }
                BoardPacket::MotorsOff(f) => {
                    return Err(HilError::BoardExited {
                        fault: Some(f),
                        status: self.board.wait_exit(Duration::from_secs(10)),
                    })
                }
            }
        }
    }

    /// Cuts the host link (UART0, both ways) from `t_us` on: a failsafe test.
    pub fn cut_host_link_at(&mut self, t_us: u64) {
        self.cut_host_link_at_us = Some(t_us);
    }

    /// The rig's log, shared (it stays readable after the board moved into the loop).
    pub fn log(&self) -> Rc<RefCell<BoardLog>> {
        Rc::clone(&self.log)
    }

    /// At the first tick from `t_us` on, instead of letting the board tick, makes it take
    /// `fault`'s path (a malformed packet for [`FaultPath::PlantPortError`], an `Inject`
    /// otherwise); what it reported lands in the log. A test of the fault paths.
    pub fn inject_at(&mut self, t_us: u64, fault: FaultPath) {
        self.inject_at = Some((t_us, fault));
    }

    /// Makes the board take `fault`'s path; returns what it reported and QEMU's exit status.
    pub fn inject(&mut self, fault: FaultPath) -> Result<(FaultPath, Option<i32>), HilError> {
        if fault == FaultPath::PlantPortError {
            self.write_plant_raw(&[0x00, 0x00])?;
        } else {
            self.send_plant(&PlantPacket::Inject(fault))?;
        }
        self.await_motors_off()
    }

    /// Writes raw bytes to the plant port.
    fn write_plant_raw(&mut self, bytes: &[u8]) -> Result<(), HilError> {
        use std::io::Write;
        self.board
            .plant
            .write_all(bytes)
            .map_err(|source| HilError::Io {
                doing: "writing to the board's UART1",
                source,
            })
    }

    /// Reads packets until the board reports its motors off; QEMU's exit status.
    pub fn await_motors_off(&mut self) -> Result<(FaultPath, Option<i32>), HilError> {
        loop {
            if let BoardPacket::MotorsOff(f) = self.read_packet()? {
                return Ok((f, self.board.wait_exit(Duration::from_secs(10))));
            }
        }
    }

    fn send_plant(&mut self, p: &PlantPacket) -> Result<(), HilError> {
        if std::env::var_os("VPF_HIL_TRACE").is_some() {
            eprintln!("rig: {p:?}");
        }
        let mut buf = [0u8; MAX_LEN];
        let n = p.encode(&mut buf);
        self.write_plant_raw(&buf[..n])
    }

    /// The next packet from the board. A `MotorsOff` is logged with QEMU's exit status.
    fn read_packet(&mut self) -> Result<BoardPacket, HilError> {
        let io = |source| HilError::Io {
            doing: "reading the board's plant port (UART1)",
            source,
        };
        let mut buf = [0u8; MAX_LEN];
        self.board.plant.read_exact(&mut buf[..2]).map_err(io)?;
        let len =
            board_packet_len(buf[0], buf[1]).map_err(|e| HilError::Protocol(e.to_string()))?;
        self.board.plant.read_exact(&mut buf[2..len]).map_err(io)?;
        let p = BoardPacket::decode(&buf[..len]).map_err(|e| HilError::Protocol(e.to_string()))?;
        if std::env::var_os("VPF_HIL_TRACE").is_some() {
            eprintln!("board: {p:?}");
        }
        if let BoardPacket::MotorsOff(f) = p {
            let status = self.board.wait_exit(Duration::from_secs(10));
            self.log.borrow_mut().motors_off = Some((f, status));
        }
        Ok(p)
    }

    fn fail(&mut self, e: HilError) {
        if !self.failed {
            self.failed = true;
            let mut log = self.log.borrow_mut();
            if let HilError::Io { .. } = e {
                // QEMU may have exited after reporting a fault; name that rather than the EOF.
                if let Some((f, status)) = log.motors_off {
                    log.error = Some(
                        HilError::BoardExited {
                            fault: Some(f),
                            status,
                        }
                        .to_string(),
                    );
                    return;
                }
            }
            log.error = Some(e.to_string());
        }
    }

    fn cut(&self, now_us: u64) -> bool {
        self.cut_host_link_at_us.is_some_and(|t| now_us >= t)
    }

    fn try_receive(&mut self, bytes: &[u8]) -> Result<(), HilError> {
        let total = self.host_tx_total.wrapping_add(bytes.len() as u32);
        self.send_plant(&PlantPacket::Expect {
            host_tx_total: total,
        })?;
        self.board.write_host(bytes)?;
        self.host_tx_total = total;
        loop {
            match self.read_packet()? {
                BoardPacket::RxAck(a) if a.host_rx_total == total => {
                    let frames = a.frames_ok.saturating_sub(self.ack.frames_ok)
                        + a.frames_dropped.saturating_sub(self.ack.frames_dropped);
                    // A frame's cost: every write since the previous frame ended.
                    self.frame_acc = self
                        .frame_acc
                        .saturating_add(self.config.instructions(a.systick_counts));
                    if frames > 0 {
                        let measurements =
                            a.used + a.not_running + a.other_target + a.old + a.stale + a.invalid;
                        let before = self.ack.used
                            + self.ack.not_running
                            + self.ack.other_target
                            + self.ack.old
                            + self.ack.stale
                            + self.ack.invalid;
                        let mut log = self.log.borrow_mut();
                        if frames == 1 {
                            log.frame_instructions.push(self.frame_acc);
                            if measurements == before + 1 {
                                log.measurement_frame_instructions.push(self.frame_acc);
                            }
                        }
                        self.frame_acc = 0;
                    }
                    self.pending_frames += frames;
                    self.pending_measurements +=
                        (a.used + a.not_running + a.other_target + a.old + a.stale + a.invalid)
                            .saturating_sub(
                                self.ack.used
                                    + self.ack.not_running
                                    + self.ack.other_target
                                    + self.ack.old
                                    + self.ack.stale
                                    + self.ack.invalid,
                            );
                    self.pending_rx_counts =
                        self.pending_rx_counts.saturating_add(a.systick_counts);
                    self.ack = a;
                    return Ok(());
                }
                BoardPacket::RxAck(_) => {}
                BoardPacket::Tick(t) => {
                    return Err(HilError::Protocol(format!("tick {} without a Go", t.tick)))
                }
                BoardPacket::Duty { .. } => {
                    return Err(HilError::Protocol("duties without a Run".into()))
                }
                BoardPacket::MotorsOff(f) => {
                    return Err(HilError::BoardExited {
                        fault: Some(f),
                        status: self.board.wait_exit(Duration::from_secs(10)),
                    })
                }
            }
        }
    }

    fn try_tick(&mut self, now_us: u64, encoders: EncoderCounts) -> Result<McuTick, HilError> {
        self.send_plant(&PlantPacket::Go {
            left_count: encoders.left,
            right_count: encoders.right,
            host_tx_total: self.host_tx_total,
        })?;
        let report = loop {
            match self.read_packet()? {
                BoardPacket::Tick(t) => break t,
                BoardPacket::RxAck(_) => {}
                BoardPacket::Duty { .. } => {
                    return Err(HilError::Protocol("duties without a Run".into()))
                }
                BoardPacket::MotorsOff(f) => {
                    return Err(HilError::BoardExited {
                        fault: Some(f),
                        status: self.board.wait_exit(Duration::from_secs(10)),
                    })
                }
            }
        };
        let n = report.host_tx_total.wrapping_sub(self.host_rx_total) as usize;
        let mut buf = vec![0u8; n];
        self.board.read_host(&mut buf)?;
        self.host_rx_total = report.host_tx_total;
        if !self.cut(now_us) {
            self.from_board.extend_from_slice(&buf);
        }
        let mut log = self.log.borrow_mut();
        for msg in self.tx_tap.feed(&buf) {
            if let McuToHost::Telemetry(t) = msg {
                log.telemetry.push((now_us, t));
            }
        }
        if report.time_us != now_us {
            log.clock_mismatches += 1;
        }
        log.ticks.push(BoardTick {
            report,
            loop_time_us: now_us,
            tick_instructions: self.config.instructions(report.tick_systick_counts),
            rx_instructions: self.config.instructions(self.pending_rx_counts),
            frames: self.pending_frames,
            measurement_frames: self.pending_measurements,
        });
        self.pending_rx_counts = 0;
        self.pending_frames = 0;
        self.pending_measurements = 0;
        let p = report.probe;
        let state = state_from_code(p.state)
            .ok_or_else(|| HilError::Protocol(format!("unknown controller state {}", p.state)))?;
        Ok(McuTick {
            left_radps: f64::from(report.left_radps),
            right_radps: f64::from(report.right_radps),
            left_duty: f64::from(report.left_duty),
            right_duty: f64::from(report.right_duty),
            probe: ControllerProbe {
                state,
                target_index: p.target_index,
                switched: p.switched,
                v_law_mps: f64::from(p.v_law_mps),
                omega_law_radps: f64::from(p.omega_law_radps),
                omega_t_radps: f64::from(p.omega_t_radps),
                m_d: f64::from(p.m_d),
                v_mps: f64::from(p.v_mps),
                omega_radps: f64::from(p.omega_radps),
                // The plant port carries no fault bits.
                faults: 0,
                // The plant port does not say why a segment ended.
                switch_cause: None,
                odometry_m: Some(f64::from(report.odometry_m)),
            },
        })
    }

    fn stopped_tick(&self) -> McuTick {
        McuTick {
            left_radps: 0.0,
            right_radps: 0.0,
            left_duty: 0.0,
            right_duty: 0.0,
            probe: ControllerProbe {
                state: ControllerState::Stopped,
                target_index: 0,
                switched: false,
                v_law_mps: 0.0,
                omega_law_radps: 0.0,
                omega_t_radps: 0.0,
                m_d: 0.0,
                v_mps: 0.0,
                omega_radps: 0.0,
                faults: 0,
                switch_cause: None,
                odometry_m: None,
            },
        }
    }
}

impl Mcu for BoardMcu {
    fn receive(&mut self, bytes: &[u8], now_us: u64) {
        if self.failed || bytes.is_empty() || self.cut(now_us) {
            return;
        }
        if let Err(e) = self.try_receive(bytes) {
            self.fail(e);
        }
    }

    fn tick(&mut self, now_us: u64, encoders: EncoderCounts) -> McuTick {
        if self.failed {
            return self.stopped_tick();
        }
        if let Some((t_us, fault)) = self.inject_at {
            if now_us >= t_us {
                self.inject_at = None;
                let e = match self.inject(fault) {
                    Ok((f, status)) => HilError::BoardExited {
                        fault: Some(f),
                        status,
                    },
                    Err(e) => e,
                };
                self.fail(e);
                return self.stopped_tick();
            }
        }
        match self.try_tick(now_us, encoders) {
            Ok(t) => t,
            Err(e) => {
                self.fail(e);
                self.stopped_tick()
            }
        }
    }

    fn speed_loop_runs(&self) -> u16 {
        self.speed_loop_runs
    }

    fn speed_loop_run(&mut self, _now_us: u64, encoders: EncoderCounts) -> Option<(f64, f64)> {
        if self.failed {
            return Some((0.0, 0.0));
        }
        match self.try_speed_loop_run(encoders) {
            Ok(duties) => Some(duties),
            Err(e) => {
                self.fail(e);
                Some((0.0, 0.0))
            }
        }
    }

    fn poll_tx(&mut self, out: &mut [u8]) -> usize {
        let n = out.len().min(self.from_board.len());
        out[..n].copy_from_slice(&self.from_board[..n]);
        self.from_board.drain(..n);
        n
    }

    fn decode_stats(&self) -> DecodeStats {
        let a = &self.ack;
        DecodeStats {
            frames_ok: a.frames_ok,
            crc_errors: a.crc_errors,
            cobs_errors: a.cobs_errors,
            unknown_message: a.unknown_message,
            oversize: a
                .frames_dropped
                .saturating_sub(a.crc_errors + a.cobs_errors + a.unknown_message),
        }
    }

    fn measurement_stats(&self) -> MeasurementStats {
        let a = &self.ack;
        MeasurementStats {
            used: a.used,
            not_running: a.not_running,
            other_target: a.other_target,
            old: a.old,
            stale: a.stale,
            invalid: a.invalid,
        }
    }
}
