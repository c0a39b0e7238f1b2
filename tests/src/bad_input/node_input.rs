//! The firmware node driven by any byte string: raw bytes, well-formed messages with any field
//! values and ticks at any monotonic times, with the node's output checked on every tick.
//!
//! [`run_node`] reads the input as a prelude (optionally a configured, started route) and then
//! operations until the input ends ([`ByteCursor`] turns every input into some sequence). After
//! every tick it checks the invariant of the node's output:
//! * both wheel commands are finite and within `max_wheel_radps` (with the output check's
//!   slack), and speed up by at most `max_wheel_accel_radps2` times the limiter's time step
//!   (slowing down is not bounded here: a stop may use a deceleration of its own);
//! * the law's outputs in the status and every telemetry float are finite;
//! * no `InvalidOutput` fault: inside the plausibility ranges the law stays finite, so the
//!   output check never has to act on what the decoder let through;
//! * only known fault bits; every frame the node sends decodes on the host side.

use vpf_firmware::{Node, PLAN_CAPACITY};
use vpf_protocol::{
    ControlMode, ControlParams, FaultCode, Feedforward, HostToMcu, McuToHost, McuToHostDecoder,
    Measurement, MeasurementFlags, MeasurementKind, Segment, SwitchTiming, MCU_TO_HOST_MAX_FRAME,
    PROTOCOL_VERSION,
};

use super::bytes::ByteCursor;
use super::frames::{body_of, frame_body, frame_of};
use super::Violation;

/// Relative slack of the speed limit (the controller's output check allows 1e-4).
const SPEED_SLACK: f32 = 1.0e-4;
/// Relative and absolute slack of the acceleration check (f32 rounding of the limiter).
const ACCEL_SLACK: f32 = 1.0e-3;
const ACCEL_SLACK_RADPS: f32 = 1.0e-4;
/// The limiter's time step is at most this many tick periods (the controller's bound).
const MAX_LIMITER_TICKS: u64 = 4;

/// What one input exercised.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeOutcome {
    /// Ticks run (every one checked).
    pub ticks: u64,
    /// Ticks that ended with the controller running.
    pub running_ticks: u64,
    /// Frames the node decoded.
    pub frames_ok: u32,
    /// Frames the node's decoder dropped.
    pub frames_dropped: u32,
    /// Measurements refused as invalid (flags, NaN, infinities, implausible values).
    pub invalid_measurements: u32,
    /// Segments refused for an implausible value.
    pub implausible_segments: u32,
    /// Largest |wheel command| seen [rad/s].
    pub max_wheel_abs_radps: f32,
}

/// The parameter sets a `Configure` starts from: the paper's RT, FF+RT with the taught forms and
/// the filter, EG, and the fade-in and taught-distance timing.
pub fn template_params(which: u8) -> ControlParams {
    let ff = ControlParams {
        mode: ControlMode::FfRt,
        k_t: 0.1,
        measurement_filter_s: 0.2,
        feedforward_blend: true,
        ..ControlParams::default()
    };
    match which % 6 {
        0 => ControlParams::default(),
        1 => ControlParams {
            feedforward: Feedforward::TaughtArc,
            ..ff
        },
        2 => ControlParams {
            feedforward: Feedforward::KeyRotationRamp,
            switch_timing: SwitchTiming::TaughtDistance,
            ..ff
        },
        3 => ControlParams {
            kind: MeasurementKind::Eg,
            measurement_filter_s: 0.1,
            ..ControlParams::default()
        },
        4 => ControlParams {
            rt_fade_in_fraction: 0.2,
            k_t_recovery_deviation: 0.3,
            reference_fraction: 0.5,
            tick_hz: 1000,
            ..ff
        },
        _ => ControlParams {
            tick_hz: 20,
            drive: vpf_protocol::DriveParams {
                max_wheel_radps: 0.5,
                max_wheel_accel_radps2: 0.05,
                ..vpf_protocol::DriveParams::default()
            },
            ..ControlParams::default()
        },
    }
}

/// The node, the clock and what the checks remember between ticks.
struct Harness<'a> {
    c: ByteCursor<'a>,
    node: Node,
    now_us: u64,
    seq: u32,
    last_tick_us: Option<u64>,
    wheels: (f32, f32),
    host: McuToHostDecoder,
    outcome: NodeOutcome,
}

/// Runs the node on one input (see the module doc); `Err` names the first broken invariant.
pub fn run_node(data: &[u8]) -> Result<NodeOutcome, Violation> {
    let mut h = Harness {
        c: ByteCursor::new(data),
        node: Node::new(),
        now_us: 0,
        seq: 0,
        last_tick_us: None,
        wheels: (0.0, 0.0),
        host: McuToHostDecoder::new(),
        outcome: NodeOutcome::default(),
    };
    let prelude = h.c.u8();
    if prelude & 1 == 1 {
        h.start_route(template_params(prelude >> 1))?;
    }
    while !h.c.is_empty() {
        h.op()?;
    }
    let stats = h.node.decode_stats();
    h.outcome.frames_ok = stats.frames_ok;
    h.outcome.frames_dropped = stats.dropped();
    h.outcome.invalid_measurements = h.node.measurement_stats().invalid;
    h.outcome.implausible_segments = h.node.segment_stats().implausible;
    Ok(h.outcome)
}

impl Harness<'_> {
    /// Configure, a full plan window of ordinary segments, Start (whole frames: no input read).
    fn start_route(&mut self, params: ControlParams) -> Result<(), Violation> {
        self.send_whole(&HostToMcu::Configure(params))?;
        self.send_whole(&HostToMcu::PlanFrom { first_index: 1 })?;
        for index in 1..=PLAN_CAPACITY as u16 {
            let segment = Segment {
                index,
                m_ki: 0.05 * f32::from(index % 5) - 0.1,
                taught_distance_m: 1.5,
                rotation_rad: 0.02,
                last: false,
            };
            self.send_whole(&HostToMcu::Segment(segment))?;
        }
        self.send_whole(&HostToMcu::Start)
    }

    fn op(&mut self) -> Result<(), Violation> {
        match self.c.u8() % 12 {
            0 => {
                let n = usize::from(self.c.u8());
                let bytes = self.c.take(n);
                self.node.receive(bytes, self.now_us);
            }
            1 => {
                let n = usize::from(self.c.u8());
                if let Ok((msg, _)) = postcard::take_from_bytes::<HostToMcu>(self.c.take(n)) {
                    self.send(&msg)?;
                }
            }
            2 => self.configure()?,
            3 => self.segment()?,
            4 => {
                let m = self.measurement();
                self.send(&HostToMcu::Measurement(m))?;
            }
            5 => self.send(&HostToMcu::Start)?,
            6 => self.send(&HostToMcu::Stop)?,
            7 => self.send(&HostToMcu::Heartbeat)?,
            8 => {
                let protocol_version = if self.c.u8() < 200 {
                    PROTOCOL_VERSION
                } else {
                    self.c.u16()
                };
                let session_id = u32::from(self.c.u8() % 3);
                self.send(&HostToMcu::Hello {
                    protocol_version,
                    session_id,
                })?;
            }
            9 | 10 => {
                let dt_us = self.tick_step_us();
                self.tick(dt_us)?;
            }
            _ => self.drive()?,
        }
        Ok(())
    }

    fn period_us(&self) -> u64 {
        1_000_000 / u64::from(self.node.controller().params().tick_hz.max(1))
    }

    /// The time to the next tick: one period mostly, sometimes 0 or a fraction, a late tick of
    /// up to 6 s, or any u32 of microseconds.
    fn tick_step_us(&mut self) -> u64 {
        let period = self.period_us();
        match self.c.u8() {
            0..=127 => period,
            s @ 128..=191 => u64::from(s - 128) * period / 8,
            s @ 192..=251 => u64::from(s - 191) * 100_000,
            _ => u64::from(self.c.u32()),
        }
    }

    /// A `Configure` from a template with up to three 4-byte patches of its postcard bytes, sent
    /// framed whether or not the patched bytes are still a message.
    fn configure(&mut self) -> Result<(), Violation> {
        let params = template_params(self.c.u8());
        let mut body = body_of(&HostToMcu::Configure(params))?;
        for _ in 0..self.c.u8() % 4 {
            let at = usize::from(self.c.u8()) % body.len();
            for (i, b) in self.c.array::<4>().into_iter().enumerate() {
                if let Some(slot) = body.get_mut(at + i) {
                    *slot = b;
                }
            }
        }
        self.receive(&frame_body(&body))
    }

    fn segment(&mut self) -> Result<(), Violation> {
        if !self.node.controller().plan().has_start() {
            let first_index = self.c.u16() % 4;
            self.send(&HostToMcu::PlanFrom { first_index })?;
        }
        let next = self.node.controller().plan().next_index().unwrap_or(1);
        let index = match self.c.u8() % 4 {
            0 | 1 => next,
            2 => next.wrapping_sub(1),
            _ => self.c.u16(),
        };
        let segment = Segment {
            index,
            m_ki: self.c.f32(),
            taught_distance_m: self.c.f32(),
            rotation_rad: self.c.f32(),
            last: self.c.u8() < 16,
        };
        self.send(&HostToMcu::Segment(segment))
    }

    /// A measurement: mostly the next sequence number for the current target, any floats.
    fn measurement(&mut self) -> Measurement {
        let step = match self.c.u8() {
            0..=199 => 1,
            _ => self.c.u32(),
        };
        self.seq = self.seq.wrapping_add(step);
        let target = self.node.controller().target_index();
        let target_index = match self.c.u8() % 8 {
            0 => target.wrapping_add(1),
            1 => self.c.u16(),
            _ => target,
        };
        let age_us = match self.c.u8() {
            s @ 0..=199 => u32::from(s) * 500,
            _ => self.c.u32(),
        };
        Measurement {
            seq: self.seq,
            target_index,
            m: self.c.f32(),
            f2: self.c.f32(),
            f1_times_d: self.c.f32(),
            image_error_px: self.c.f32(),
            inliers: self.c.u16(),
            age_us,
            flags: if self.c.u8().is_multiple_of(8) {
                MeasurementFlags::invalid(MeasurementFlags::DEGENERATE)
            } else {
                MeasurementFlags::valid()
            },
        }
    }

    /// Up to 64 ticks of one period, with an ordinary valid measurement every third one and
    /// a falling image error (so that segments switch).
    fn drive(&mut self) -> Result<(), Violation> {
        let ticks = 1 + self.c.u8() % 64;
        let m = f32::from(self.c.u8() as i8) / 256.0;
        for k in 0..ticks {
            if k.is_multiple_of(3) {
                self.seq = self.seq.wrapping_add(1);
                let measurement = Measurement {
                    seq: self.seq,
                    target_index: self.node.controller().target_index(),
                    m,
                    f2: -0.8,
                    f1_times_d: 0.1,
                    image_error_px: 50.0 + f32::from(k),
                    inliers: 80,
                    age_us: 20_000,
                    flags: MeasurementFlags::valid(),
                };
                self.send_whole(&HostToMcu::Measurement(measurement))?;
            }
            let period = self.period_us();
            self.tick(period)?;
        }
        Ok(())
    }

    /// Sends `msg` framed, in one piece.
    fn send_whole(&mut self, msg: &HostToMcu) -> Result<(), Violation> {
        let frame = frame_of(msg)?;
        self.node.receive(&frame, self.now_us);
        Ok(())
    }

    /// Sends `msg` framed, in two pieces split where the input says.
    fn send(&mut self, msg: &HostToMcu) -> Result<(), Violation> {
        let frame = frame_of(msg)?;
        self.receive(&frame)
    }

    fn receive(&mut self, frame: &[u8]) -> Result<(), Violation> {
        let split = usize::from(self.c.u8()) % (frame.len() + 1);
        let (a, b) = frame.split_at(split);
        self.node.receive(a, self.now_us);
        self.node.receive(b, self.now_us);
        Ok(())
    }

    /// Advances the clock by `dt_us`, ticks and checks the invariant.
    fn tick(&mut self, dt_us: u64) -> Result<(), Violation> {
        self.now_us = self.now_us.saturating_add(dt_us);
        let cmd = self.node.tick(self.now_us);
        self.outcome.ticks += 1;
        let controller = self.node.controller();
        let params = *controller.params();
        let status = *controller.status();
        if status.state == vpf_protocol::ControllerState::Running {
            self.outcome.running_ticks += 1;
        }
        let fail = |what: &str| {
            Err(Violation::new(format!(
                "tick {} at {} us: {what}: {cmd:?}, {status:?}",
                self.outcome.ticks, self.now_us
            )))
        };
        let (left, right) = (cmd.left_radps, cmd.right_radps);
        if !(left.is_finite() && right.is_finite()) {
            return fail("non-finite wheel command");
        }
        let limit = params.drive.max_wheel_radps * (1.0 + SPEED_SLACK);
        if left.abs() > limit || right.abs() > limit {
            return fail(&format!("wheel command beyond {limit} rad/s"));
        }
        // The limiter's step: the time since the last tick (one period after a Configure or
        // the first tick), at most MAX_LIMITER_TICKS periods.
        let period = self.period_us();
        let since = self.last_tick_us.map_or(period, |t| self.now_us - t);
        let step_us = since.max(period).min(MAX_LIMITER_TICKS * period);
        let allowed =
            params.drive.max_wheel_accel_radps2 * step_us as f32 * 1.0e-6 * (1.0 + ACCEL_SLACK)
                + ACCEL_SLACK_RADPS;
        let (dl, dr) = (
            speed_up(self.wheels.0, left),
            speed_up(self.wheels.1, right),
        );
        if dl > allowed || dr > allowed {
            return fail(&format!(
                "wheels sped up by {dl}/{dr} rad/s, beyond {allowed} rad/s in {step_us} us"
            ));
        }
        self.last_tick_us = Some(self.now_us);
        self.wheels = (left, right);
        self.outcome.max_wheel_abs_radps = self
            .outcome
            .max_wheel_abs_radps
            .max(left.abs())
            .max(right.abs());

        let law = [
            status.v_law_mps,
            status.omega_law_radps,
            status.omega_t_radps,
            status.omega_bar_radps,
            status.m_law,
            status.m_d,
            status.v_mps,
            status.omega_radps,
            status.t_segment_s,
        ];
        if law.iter().any(|x| !x.is_finite()) {
            return fail("non-finite law output");
        }
        let t = self.node.telemetry();
        let telemetry = [
            t.t_segment_s,
            t.v_mps,
            t.omega_radps,
            t.v_law_mps,
            t.omega_law_radps,
            t.omega_t_radps,
            t.m_d,
            t.wheel_left_radps,
            t.wheel_right_radps,
        ];
        if telemetry.iter().any(|x| !x.is_finite()) {
            return fail("non-finite telemetry");
        }
        let faults = self.node.faults();
        if faults & FaultCode::InvalidOutput.bit() != 0 {
            return fail("InvalidOutput raised on plausible inputs");
        }
        let known = FaultCode::ALL.iter().fold(0u16, |bits, c| bits | c.bit());
        if faults & !known != 0 {
            return fail(&format!("unknown fault bits {faults:#x}"));
        }
        self.drain_tx()
    }

    /// Everything the node sends decodes on the host side.
    fn drain_tx(&mut self) -> Result<(), Violation> {
        let mut out = [0u8; 4 * MCU_TO_HOST_MAX_FRAME];
        loop {
            let n = self.node.poll_tx(&mut out);
            if n == 0 {
                break;
            }
            let sent: Vec<McuToHost> = self.host.feed(&out[..n]).collect();
            if sent.is_empty() || self.host.dropped() != 0 {
                return Err(Violation::new(format!(
                    "the node sent frames the host cannot decode: {:02x?}",
                    &out[..n]
                )));
            }
        }
        Ok(())
    }
}

/// How much faster a wheel turns from `before` to `after` [rad/s]: the rise of |speed| in the
/// same direction, or the whole new speed after a reversal (0 when it slows down).
fn speed_up(before: f32, after: f32) -> f32 {
    if before == 0.0 || before.signum() == after.signum() {
        (after.abs() - before.abs()).max(0.0)
    } else {
        after.abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_started_route_runs_and_is_checked() {
        // Prelude 1: the default parameters, started; then 5 "drive" ops of 64 ticks.
        let mut input = vec![1u8];
        for _ in 0..5 {
            input.extend_from_slice(&[11, 63, 8]);
        }
        let outcome = run_node(&input).unwrap();
        assert_eq!(outcome.ticks, 5 * 64);
        assert!(outcome.running_ticks >= 300, "{outcome:?}");
        assert!(outcome.max_wheel_abs_radps > 1.0, "{outcome:?}");
    }

    #[test]
    fn speeding_up_counts_the_rise_of_the_magnitude_and_reversals() {
        assert_eq!(speed_up(1.0, 1.5), 0.5);
        assert_eq!(speed_up(-1.0, -1.5), 0.5);
        assert_eq!(speed_up(2.0, 0.5), 0.0);
        assert_eq!(speed_up(0.5, -0.25), 0.25);
        assert_eq!(speed_up(0.0, -0.75), 0.75);
    }
}
