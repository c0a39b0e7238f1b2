//! The MCU step of the closed loop: whatever runs the controller behind the serial line and
//! drives the wheels. The simulator runs the firmware [`Node`] in process on a board with motor
//! drivers and encoders ([`super::sim_board::SimBoard`]); a hardware-in-the-loop run puts an
//! emulated board behind the same [`Mcu`] trait (its probe then filled from the board's
//! reports). Either way the MCU reads the plant's encoder counts and answers with duties.
//!
//! [`McuPort`] is the MCU's end of a [`SimLink`]: it hands the host's bytes to the MCU one frame at
//! a time (so the fate of each measurement frame is known), and sends what the MCU writes (noting
//! every `Fault` the MCU reports, before the line can lose it).

use crate::link::{Direction, SimLink};
use vpf_firmware::node::MeasurementStats;
use vpf_firmware::odometry::EncoderCounts;
use vpf_firmware::speed_loop::open_loop_duty;
use vpf_firmware::{Node, SwitchCause, WheelCommand};
use vpf_protocol::{
    ControllerState, DecodeStats, FaultCode, HostToMcu, HostToMcuDecoder, McuToHost,
    McuToHostDecoder, Measurement,
};

/// What the controller did on one tick, as the recorder needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerProbe {
    /// State after the tick.
    pub state: ControllerState,
    /// Key image targeted during the tick (the one left when `switched`).
    pub target_index: u16,
    /// The segment ended on this tick.
    pub switched: bool,
    /// Why it ended, on the tick of a switch (`None` on other ticks, or when the MCU does not
    /// tell).
    pub switch_cause: Option<SwitchCause>,
    /// v of the control law, before the drive limits [m/s].
    pub v_law_mps: f64,
    /// omega of the control law (omega_bar + k_t omega_t), before the drive limits [rad/s].
    pub omega_law_radps: f64,
    /// RT term omega_t [rad/s].
    pub omega_t_radps: f64,
    /// Reference m_d(t) (13).
    pub m_d: f64,
    /// Translational speed of the wheel commands [m/s].
    pub v_mps: f64,
    /// Rotational speed of the wheel commands [rad/s].
    pub omega_radps: f64,
    /// Active fault bits after the tick ([`vpf_protocol::FaultCode::bit`]).
    pub faults: u16,
    /// Distance driven since `Configure` by the controller's odometry [m] (`None` when the MCU
    /// does not tell).
    pub odometry_m: Option<f64>,
}

/// One tick of the MCU: the wheel speed commands, the duties of the motor drivers and the probe
/// of the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McuTick {
    /// Left wheel speed command [rad/s].
    pub left_radps: f64,
    /// Right wheel speed command [rad/s].
    pub right_radps: f64,
    /// Duty of the left motor driver until the next tick [-1, 1].
    pub left_duty: f64,
    /// Duty of the right motor driver until the next tick [-1, 1].
    pub right_duty: f64,
    /// The controller's internals on this tick.
    pub probe: ControllerProbe,
}

/// The controller behind the serial line.
pub trait Mcu {
    /// Bytes from the host that arrived at `now_us`.
    fn receive(&mut self, bytes: &[u8], now_us: u64);
    /// One control period at `now_us`, the wheel encoders reading `encoders`.
    fn tick(&mut self, now_us: u64, encoders: EncoderCounts) -> McuTick;
    /// Runs of the MCU's wheel speed loop in each control period, the first one with the tick
    /// (1: the loop runs with the tick only). The plant is sub-stepped at the runs.
    fn speed_loop_runs(&self) -> u16 {
        1
    }
    /// One run of the wheel speed loop between two ticks at `now_us`, the encoders reading
    /// `encoders`: the duties (left, right) the motor drivers hold from now on (`None`: no
    /// speed loop of its own, the tick's duties stay).
    fn speed_loop_run(&mut self, now_us: u64, encoders: EncoderCounts) -> Option<(f64, f64)> {
        let _ = (now_us, encoders);
        None
    }
    /// Writes the frames the MCU has queued into `out`; returns the bytes written.
    fn poll_tx(&mut self, out: &mut [u8]) -> usize;
    /// The counters of the MCU's frame decoder.
    fn decode_stats(&self) -> DecodeStats;
    /// What became of the measurements the MCU decoded.
    fn measurement_stats(&self) -> MeasurementStats;
    /// Resets the MCU: it forgets everything and boots with `boot_id`. False when this MCU
    /// cannot be reset from the host side (the scenario's MCU resets then fail the run).
    fn reset(&mut self, boot_id: u32) -> bool {
        let _ = boot_id;
        false
    }
}

/// One tick of the firmware `node` by `tick` (its plain or odometry tick), with the
/// probe of its controller; the duties are 0 (the board running the node sets them).
pub fn node_tick(node: &mut Node, tick: impl FnOnce(&mut Node) -> WheelCommand) -> McuTick {
    let target_index = node.controller().target_index();
    let wc = tick(node);
    let st = node.controller().status();
    McuTick {
        left_radps: f64::from(wc.left_radps),
        right_radps: f64::from(wc.right_radps),
        left_duty: 0.0,
        right_duty: 0.0,
        probe: ControllerProbe {
            state: st.state,
            target_index,
            switched: wc.switched,
            switch_cause: st.last_switch_cause.filter(|_| wc.switched),
            v_law_mps: f64::from(st.v_law_mps),
            omega_law_radps: f64::from(st.omega_law_radps),
            omega_t_radps: f64::from(st.omega_t_radps),
            m_d: f64::from(st.m_d),
            v_mps: f64::from(wc.v_mps),
            omega_radps: f64::from(wc.omega_radps),
            faults: st.faults,
            odometry_m: Some(f64::from(st.odometry_m)),
        },
    }
}

/// The firmware node alone: a board without encoders (the controller's odometry comes from its
/// command) whose motor drivers run open loop, duty = speed / `max_wheel_radps`. Protocol tests
/// use it; a run uses [`super::sim_board::SimBoard`].
impl Mcu for Node {
    fn receive(&mut self, bytes: &[u8], now_us: u64) {
        Node::receive(self, bytes, now_us);
    }

    fn tick(&mut self, now_us: u64, _encoders: EncoderCounts) -> McuTick {
        let max_radps = self.controller().params().drive.max_wheel_radps;
        let mut tick = node_tick(self, |node| Node::tick(node, now_us));
        tick.left_duty = f64::from(open_loop_duty(tick.left_radps as f32, max_radps));
        tick.right_duty = f64::from(open_loop_duty(tick.right_radps as f32, max_radps));
        tick
    }

    fn poll_tx(&mut self, out: &mut [u8]) -> usize {
        Node::poll_tx(self, out)
    }

    fn decode_stats(&self) -> DecodeStats {
        Node::decode_stats(self)
    }

    fn measurement_stats(&self) -> MeasurementStats {
        Node::measurement_stats(self)
    }

    fn reset(&mut self, boot_id: u32) -> bool {
        *self = Node::with_boot_id(boot_id);
        true
    }
}

/// What the controller did with one measurement frame it decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasurementFate {
    /// Held as the current measurement.
    Used,
    /// Arrived while the controller was not running.
    NotRunning,
    /// Taken against another key image than the target.
    OtherTarget,
    /// Not newer than the newest one seen.
    Old,
    /// Captured before the controller's last stop, or older than the measurement timeout.
    Stale,
    /// Flagged invalid or carrying a non-finite value.
    Invalid,
}

impl MeasurementFate {
    /// The fate told by the counters before and after one measurement was handled.
    fn from_delta(before: &MeasurementStats, after: &MeasurementStats) -> Option<Self> {
        [
            (after.used, before.used, Self::Used),
            (after.not_running, before.not_running, Self::NotRunning),
            (after.other_target, before.other_target, Self::OtherTarget),
            (after.old, before.old, Self::Old),
            (after.stale, before.stale, Self::Stale),
            (after.invalid, before.invalid, Self::Invalid),
        ]
        .into_iter()
        .find(|(a, b, _)| a > b)
        .map(|(_, _, fate)| fate)
    }
}

/// Counts the frames in a byte stream: a frame is a non-empty run of bytes closed by a `0x00`
/// (so a leading `0x00` before a frame is not counted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCounter {
    in_frame: bool,
    frames: u64,
}

impl FrameCounter {
    /// Takes the next bytes of the stream.
    pub fn feed(&mut self, bytes: &[u8]) {
        for &b in bytes {
            if b == vpf_protocol::frame::DELIMITER {
                if self.in_frame {
                    self.frames += 1;
                }
                self.in_frame = false;
            } else {
                self.in_frame = true;
            }
        }
    }

    /// Frames closed so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }
}

/// The MCU's end of a [`SimLink`].
pub struct McuPort {
    /// Decodes a copy of what the MCU receives, to tell which frame was a measurement.
    tap: HostToMcuDecoder,
    rx: Vec<u8>,
    tx: [u8; 1024],
    sent: FrameCounter,
    /// Decodes a copy of what the MCU sends, to note its faults.
    tx_tap: McuToHostDecoder,
    faults_sent: Vec<(u64, FaultCode)>,
}

impl Default for McuPort {
    fn default() -> Self {
        Self::new()
    }
}

impl McuPort {
    /// A port with nothing received yet.
    pub fn new() -> Self {
        Self {
            tap: HostToMcuDecoder::new(),
            rx: Vec::new(),
            tx: [0u8; 1024],
            sent: FrameCounter::default(),
            tx_tap: McuToHostDecoder::new(),
            faults_sent: Vec::new(),
        }
    }

    /// Hands every byte that has arrived at the MCU by `now_us` to `mcu`, one frame at a time,
    /// and calls `on_measurement` for each measurement frame the MCU decoded, with its fate.
    pub fn deliver<M: Mcu + ?Sized>(
        &mut self,
        link: &mut SimLink,
        mcu: &mut M,
        now_us: u64,
        mut on_measurement: impl FnMut(&Measurement, MeasurementFate),
    ) {
        let mut buf = [0u8; 1024];
        loop {
            let n = link.recv(Direction::HostToMcu, &mut buf);
            if n == 0 {
                break;
            }
            self.rx.extend_from_slice(&buf[..n]);
        }
        let mut rest = std::mem::take(&mut self.rx);
        let mut from = 0;
        while from < rest.len() {
            // One frame: up to and including the next delimiter (or the rest of the bytes).
            let to = rest[from..]
                .iter()
                .position(|&b| b == vpf_protocol::frame::DELIMITER)
                .map_or(rest.len(), |p| from + p + 1);
            let chunk = &rest[from..to];
            let before = mcu.measurement_stats();
            mcu.receive(chunk, now_us);
            for msg in self.tap.feed(chunk) {
                if let HostToMcu::Measurement(m) = msg {
                    let after = mcu.measurement_stats();
                    if let Some(fate) = MeasurementFate::from_delta(&before, &after) {
                        on_measurement(&m, fate);
                    }
                }
            }
            from = to;
        }
        rest.clear();
        self.rx = rest;
    }

    /// One tick of `mcu` at `now_us`; what it queued goes onto the link.
    pub fn tick<M: Mcu + ?Sized>(
        &mut self,
        link: &mut SimLink,
        mcu: &mut M,
        now_us: u64,
        encoders: EncoderCounts,
    ) -> McuTick {
        let tick = mcu.tick(now_us, encoders);
        let n = mcu.poll_tx(&mut self.tx);
        self.sent.feed(&self.tx[..n]);
        for msg in self.tx_tap.feed(&self.tx[..n]) {
            if let McuToHost::Fault { code } = msg {
                self.faults_sent.push((now_us, code));
            }
        }
        link.send(Direction::McuToHost, &self.tx[..n]);
        tick
    }

    /// The MCU lost power or reset: bytes it had not yet handled are gone, and so is every
    /// byte that arrives until [`McuPort::deliver`] is called again.
    pub fn discard_rx(&mut self, link: &mut SimLink) {
        let mut buf = [0u8; 1024];
        while link.recv(Direction::HostToMcu, &mut buf) > 0 {}
        self.rx.clear();
        self.tap = HostToMcuDecoder::new();
    }

    /// Frames the MCU sent.
    pub fn frames_sent(&self) -> u64 {
        self.sent.frames()
    }

    /// Every `Fault` the MCU sent, with the time it was written to the line [us], in order.
    pub fn faults_sent(&self) -> &[(u64, FaultCode)] {
        &self.faults_sent
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_counted_at_their_closing_delimiter() {
        let mut c = FrameCounter::default();
        c.feed(&[0, 1, 2]);
        assert_eq!(c.frames(), 0);
        c.feed(&[3, 0, 0, 0, 4, 0]);
        assert_eq!(c.frames(), 2);
    }

    #[test]
    fn the_fate_is_the_counter_that_moved() {
        let a = MeasurementStats::default();
        let b = MeasurementStats {
            old: 1,
            ..MeasurementStats::default()
        };
        assert_eq!(
            MeasurementFate::from_delta(&a, &b),
            Some(MeasurementFate::Old)
        );
        assert_eq!(MeasurementFate::from_delta(&b, &b), None);
    }
}
