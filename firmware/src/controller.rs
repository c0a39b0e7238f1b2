//! The on-line part of Algorithm 1 (SPEC 4): per segment the reference (13), the RT law (14),
//! FF+RT (15), key-image switching, and the failsafes. Driven by an explicit clock (`now_us`).
//!
//! Segment timing: the segment time t counts running time since the switch (it pauses while
//! stopped, so a resumed segment continues where it was). The reference starts on the first
//! valid measurement for the target, at segment time t0, with m(0) = that measurement: it runs
//! m_d = (13) with time t - t0 over tau - t0, so it reaches 0 at t = tau as (13) does (t0 is one
//! camera frame plus the link latency, a few percent of tau). Until then omega_t = 0.
//!
//! omega_t is multiplied by two smooth weights: the singularity guard smoothstep(|f2|) between
//! `f2_guard` and `2 f2_guard`, the fade-out over the last `rt_fade_fraction` tau, which is
//! exactly 0 at t = tau, and the optional fade-in over `rt_fade_in_fraction` tau from the
//! reference start. In FF+RT the weight k_t of (15) is the paper's fixed k_t or, with
//! `k_t_recovery_deviation`, raised towards 1 while the robot is off the path: the deviation is
//! the larger of |m(0) - m_ki| at the reference start and |zeta| since ([`law::scheduled_k_t`]).
//! The weight is a continuous function of zeta and omega_t is 0 at both ends of a segment, so
//! omega stays continuous. `reference_fraction` < 1 makes (13) reach 0 before tau
//! ([`law::reference_duration_s`]). With `measurement_filter_s` > 0 the held m is predicted
//! every tick with (12) from the driven body speeds and corrected towards each new measurement
//! by 1 - exp(-dt / T) ([`law::filter_gain`]); the first measurement of a segment is taken
//! as is. For t > tau: m_d = 0 and omega_t = 0 (feedforward only). Switch when
//! the image error rose on two consecutive new measurements received at t > tau, or at
//! t > switch_timeout_factor tau (`SwitchTiming::Paper`) or once the distance driven exceeds
//! switch_timeout_factor s_i (`SwitchTiming::TaughtDistance`); never at t <= tau.
//!
//! v follows a smoothstep from its current value to each new segment's v (16) over
//! `v_transition_s` (from 0 at a start); in FF+RT omega_bar = c(t) v(t), with the feedforward
//! curvature c blended the same way from its value at the switch, so omega_bar has no step
//! either. With the paper's (17) c's target is k_m m_ki / d_min. With the taught forms
//! (`TaughtArc`, `KeyRotation`) c follows the distance driven instead ([`crate::feedforward`]).

use vpf_protocol::{
    ControlParams, ControllerState, FaultCode, Measurement, MeasurementKind, Segment, SwitchTiming,
};

use crate::config::{validate, ConfigError};
use crate::drive::{DiffDrive, WheelSpeeds};
use crate::feedforward::TaughtFeedforward;
use crate::law::{self, SegmentPlan};
use crate::plan::{PlanError, PlanWindow};
use crate::smooth::{rt_fade_in_weight, rt_fade_weight, smoothstep, us_to_seconds, Transition};

/// Number of consecutive image-error increases (after tau) that trigger a switch (Section 5.2).
pub const IMAGE_ERROR_RISES_TO_SWITCH: u8 = 2;

/// The wheel acceleration limit uses at most this many tick periods as its time step, so a late
/// tick cannot make the wheel command jump.
const MAX_LIMITER_TICKS: f32 = 4.0;

/// One tick's output: wheel speed commands and the body speeds they make.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelCommand {
    /// Left wheel speed command [rad/s].
    pub left_radps: f32,
    /// Right wheel speed command [rad/s].
    pub right_radps: f32,
    /// Translational speed of the wheel commands [m/s].
    pub v_mps: f32,
    /// Rotational speed of the wheel commands [rad/s].
    pub omega_radps: f32,
    /// The segment ended on this tick: a switch to the next key image, or the end of the route
    /// (then the state is no longer `Running`).
    pub switched: bool,
}

/// What the controller did on its last tick (for telemetry and the simulator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// State machine state.
    pub state: ControllerState,
    /// Key image currently targeted.
    pub target_index: u16,
    /// Segment time t since the switch [s].
    pub t_segment_s: f32,
    /// v of the law, before the drive limits [m/s].
    pub v_law_mps: f32,
    /// omega of the law (15), before the drive limits [rad/s].
    pub omega_law_radps: f32,
    /// RT term omega_t (14), weights applied [rad/s].
    pub omega_t_radps: f32,
    /// Reference m_d(t) (13) [-].
    pub m_d: f32,
    /// Wheel speed commands after saturation and acceleration limit.
    pub wheels: WheelSpeeds,
    /// Body speeds of the wheel commands: v [m/s].
    pub v_mps: f32,
    /// Body speeds of the wheel commands: omega [rad/s].
    pub omega_radps: f32,
    /// Active fault bits ([`FaultCode::bit`]) raised by the controller.
    pub faults: u16,
    /// Segments ended since `Configure` (key images reached or given up).
    pub switches: u32,
}

/// What happened to a measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasurementUse {
    /// Held as the current measurement.
    Used,
    /// Not running: ignored.
    NotRunning,
    /// Taken against another key image than the target: ignored.
    OtherTarget,
    /// Its `seq` is not newer than the newest seen: ignored.
    Old,
    /// Not valid (flags, or a non-finite value): ignored.
    Invalid,
}

/// Start of the reference of a segment.
#[derive(Clone, Copy, Debug)]
struct ReferenceStart {
    /// m(0) of (13).
    m0: f32,
    /// Segment time of that first measurement [s].
    t0_s: f32,
    /// Path deviation |m(0) - m_ki| at the start ([`law::scheduled_k_t`]).
    path_deviation: f32,
}

/// The last valid measurement, held between camera frames.
#[derive(Clone, Copy, Debug)]
struct Held {
    /// m as used by the law: the raw measurement, or the filter's estimate
    /// ([`law::MeasurementFilter`] with `measurement_filter_s` > 0).
    m: f32,
    f2: f32,
    f1_d: f32,
    /// When it was received [us].
    at_us: u64,
}

/// The RT part of one tick.
#[derive(Clone, Copy, Debug)]
struct RtTerm {
    /// omega_t (14) with the guard and fade weights [rad/s].
    omega_t_radps: f32,
    /// m_d (13) [-].
    m_d: f32,
    /// Weight of omega_t in (15) [-].
    k_t: f32,
}

/// Run-time state of the segment being followed.
#[derive(Clone, Copy, Debug)]
struct ActiveSegment {
    index: u16,
    last: bool,
    plan: SegmentPlan,
    /// Running time since the switch [us].
    t_us: u64,
    reference: Option<ReferenceStart>,
    held: Option<Held>,
    /// Distance driven since the switch, from the commanded v [m].
    driven_m: f32,
    last_image_error_px: Option<f32>,
    /// Consecutive image-error increases received at t > tau.
    rises: u8,
}

impl ActiveSegment {
    fn new(params: &ControlParams, segment: &Segment) -> Self {
        Self {
            index: segment.index,
            last: segment.last,
            plan: SegmentPlan::new(params, segment),
            t_us: 0,
            reference: None,
            held: None,
            driven_m: 0.0,
            last_image_error_px: None,
            rises: 0,
        }
    }

    fn t_s(&self) -> f32 {
        us_to_seconds(self.t_us)
    }

    /// Algorithm 1's exit of the segment loop: never at t <= tau.
    fn should_switch(&self, params: &ControlParams) -> bool {
        let t_s = self.t_s();
        let factor = params.switch_timeout_factor;
        let timed_out = match params.switch_timing {
            SwitchTiming::TaughtDistance if self.plan.taught_distance_m > 0.0 => {
                self.driven_m > factor * self.plan.taught_distance_m
            }
            _ => t_s > factor * self.plan.tau_s,
        };
        t_s > self.plan.tau_s && (self.rises >= IMAGE_ERROR_RISES_TO_SWITCH || timed_out)
    }

    /// f1 of (12): 0 for TT, f1_d / d_hat for EG ([`law::eg_distance_m`]).
    fn f1(&self, params: &ControlParams, held: &Held) -> f32 {
        match params.kind {
            MeasurementKind::Tt => 0.0,
            MeasurementKind::Eg => {
                let d_hat_m =
                    law::eg_distance_m(params.d_min_m, self.plan.taught_distance_m, self.driven_m);
                held.f1_d / d_hat_m
            }
        }
    }

    /// Between measurements the filter predicts m with (12), m' = f1 v + f2 omega, from the
    /// body speeds driven (`measurement_filter_s` > 0; else m is held as received).
    fn predict(&mut self, params: &ControlParams, v_mps: f32, omega_radps: f32, dt_s: f32) {
        if !law::filter_enabled(params.measurement_filter_s) {
            return;
        }
        if let Some(held) = self.held {
            let f1 = self.f1(params, &held);
            let m = held.m + law::m_rate(f1, held.f2, v_mps, omega_radps) * dt_s;
            if m.is_finite() {
                self.held = Some(Held { m, ..held });
            }
        }
    }

    /// (13), (11), (14) with the guard and fade weights, and the weight k_t of (15).
    fn rt_term(&self, params: &ControlParams, v_mps: f32, fresh: bool) -> RtTerm {
        let idle = |m_d| RtTerm {
            omega_t_radps: 0.0,
            m_d,
            k_t: params.k_t,
        };
        let Some(start) = self.reference else {
            return idle(0.0);
        };
        let t_s = self.t_s();
        let tau_s = self.plan.tau_s;
        let reference_s = law::reference_duration_s(params, tau_s - start.t0_s);
        let reference = law::reference(start.m0, t_s - start.t0_s, reference_s);
        // Feedforward only without a fresh measurement, and for t >= tau.
        let held = match self.held {
            Some(held) if fresh && t_s < tau_s => held,
            _ => return idle(reference.m_d),
        };
        let guard = smoothstep(params.f2_guard, 2.0 * params.f2_guard, held.f2.abs());
        let weight = guard
            * rt_fade_in_weight(t_s, start.t0_s, tau_s, params.rt_fade_in_fraction)
            * rt_fade_weight(t_s, tau_s, params.rt_fade_fraction);
        if weight <= 0.0 {
            return idle(reference.m_d);
        }
        let f1 = self.f1(params, &held);
        let zeta = held.m - reference.m_d;
        let omega_t = law::omega_t_radps(f1, held.f2, v_mps, zeta, reference.m_d_dot, self.plan.k);
        RtTerm {
            omega_t_radps: weight * omega_t,
            m_d: reference.m_d,
            k_t: law::scheduled_k_t(params, start.path_deviation.max(zeta.abs())),
        }
    }
}

/// Law outputs of one tick, before the drive stage.
#[derive(Clone, Copy, Debug, Default)]
struct LawOutput {
    v_mps: f32,
    omega_radps: f32,
    omega_t_radps: f32,
    m_d: f32,
}

/// The path-following controller: plan window, segment state machine, law and drive stage.
#[derive(Clone, Debug)]
pub struct Controller {
    params: ControlParams,
    configured: bool,
    state: ControllerState,
    /// Where `Stopping` ends (`Stopped` or `Finished`).
    stop_into: ControllerState,
    plan: PlanWindow,
    segment: Option<ActiveSegment>,
    drive: DiffDrive,
    v: Transition,
    /// Feedforward curvature at the last switch, blended towards the segment's target [1/m].
    ff_from_per_m: f32,
    /// Blend weight 0 -> 1 from the last switch.
    ff_blend: Transition,
    /// Feedforward curvature of the last tick [1/m].
    ff_per_m: f32,
    /// Distance-indexed feedforward of the taught forms (`None`: the paper's (17)).
    taught_ff: Option<TaughtFeedforward>,
    last_tick_us: Option<u64>,
    last_link_us: u64,
    last_valid_us: u64,
    newest_seq: Option<u32>,
    faults: u16,
    status: Status,
}

impl Default for Controller {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller {
    /// An unconfigured controller (state `Idle`; `Configure` first).
    pub fn new() -> Self {
        let params = ControlParams::default();
        Self {
            params,
            configured: false,
            state: ControllerState::Idle,
            stop_into: ControllerState::Stopped,
            plan: PlanWindow::new(),
            segment: None,
            drive: DiffDrive::new(params.drive),
            v: Transition::constant(0.0),
            ff_from_per_m: 0.0,
            ff_blend: Transition::constant(1.0),
            ff_per_m: 0.0,
            taught_ff: None,
            last_tick_us: None,
            last_link_us: 0,
            last_valid_us: 0,
            newest_seq: None,
            faults: 0,
            status: Status {
                state: ControllerState::Idle,
                target_index: 0,
                t_segment_s: 0.0,
                v_law_mps: 0.0,
                omega_law_radps: 0.0,
                omega_t_radps: 0.0,
                m_d: 0.0,
                wheels: WheelSpeeds::ZERO,
                v_mps: 0.0,
                omega_radps: 0.0,
                faults: 0,
                switches: 0,
            },
        }
    }

    /// Takes a parameter set (validated) and starts a new route: the plan is cleared.
    /// Rejected while running or stopping, and when a parameter is out of range; a rejection
    /// raises `BadConfig` until the next accepted `Configure`.
    pub fn configure(&mut self, params: ControlParams) -> Result<(), ConfigError> {
        let result = if self.is_moving_state() {
            Err(ConfigError::WhileRunning)
        } else {
            validate(&params)
        };
        if result.is_err() {
            self.set_fault(FaultCode::BadConfig, true);
            return result;
        }
        // Not moving (checked above), so the wheels are at rest: start from a fresh controller.
        let faults = self.faults & !(FaultCode::BadConfig.bit() | FaultCode::PlanStarved.bit());
        *self = Self::new();
        self.params = params;
        self.configured = true;
        self.drive = DiffDrive::new(params.drive);
        self.faults = faults;
        self.refresh_status();
        Ok(())
    }

    /// Appends one segment to the plan window.
    pub fn push_segment(&mut self, segment: Segment) -> Result<(), PlanError> {
        self.plan.push(segment)?;
        self.set_fault(FaultCode::PlanStarved, false);
        if self.configured && self.state == ControllerState::Idle {
            self.state = ControllerState::Ready;
        }
        self.refresh_status();
        Ok(())
    }

    /// Starts (from `Ready`) or resumes (from `Stopping`/`Stopped`) following the plan.
    /// Returns false when it cannot run: not configured, no plan, or `Finished`.
    pub fn start(&mut self, now_us: u64) -> bool {
        match self.state {
            ControllerState::Running => return true,
            ControllerState::Finished | ControllerState::Idle => return false,
            ControllerState::Ready | ControllerState::Stopping | ControllerState::Stopped => {}
        }
        if !self.configured {
            return false;
        }
        if self.segment.is_none() {
            let Some(front) = self.plan.front() else {
                return false;
            };
            let active = ActiveSegment::new(&self.params, front);
            self.taught_ff = TaughtFeedforward::start(&self.params, front);
            self.ff_from_per_m = active.plan.curvature_ff_per_m;
            self.ff_blend = Transition::constant(1.0);
            self.segment = Some(active);
        }
        let Some(target_v_mps) = self.segment.map(|s| s.plan.v_mps) else {
            return false;
        };
        // Ramp v from what the wheels do now (0 at rest).
        self.v = Transition::new(
            self.drive.body().v_mps,
            target_v_mps,
            now_us,
            self.params.v_transition_s,
        );
        self.state = ControllerState::Running;
        self.last_link_us = now_us;
        self.last_valid_us = now_us;
        self.refresh_status();
        true
    }

    /// Decelerates to a stop within the wheel acceleration limit (state `Stopping`, then `Stopped`).
    pub fn stop(&mut self) {
        if self.state == ControllerState::Running {
            self.begin_stop(ControllerState::Stopped);
        }
    }

    /// Any valid frame from the host: refreshes the link timer and clears `LinkTimeout`.
    pub fn link_activity(&mut self, now_us: u64) {
        self.last_link_us = now_us;
        self.set_fault(FaultCode::LinkTimeout, false);
    }

    /// Offers one measurement; it is held (used until the next one) if it is valid, newer than
    /// every one seen and taken against the current target.
    pub fn measurement(&mut self, m: &Measurement, now_us: u64) -> MeasurementUse {
        if self.state != ControllerState::Running {
            return MeasurementUse::NotRunning;
        }
        let Some(seg) = self.segment.as_mut() else {
            return MeasurementUse::NotRunning;
        };
        if m.target_index != seg.index {
            return MeasurementUse::OtherTarget;
        }
        if let Some(newest) = self.newest_seq {
            // Serial-number order: robust to the u32 wrapping.
            if (m.seq.wrapping_sub(newest) as i32) <= 0 {
                return MeasurementUse::Old;
            }
        }
        self.newest_seq = Some(m.seq);
        let finite = m.m.is_finite()
            && m.f2.is_finite()
            && m.f1_d.is_finite()
            && m.image_error_px.is_finite();
        if !m.flags.is_valid() || !finite {
            return MeasurementUse::Invalid;
        }
        self.last_valid_us = now_us;
        let t_s = seg.t_s();
        if seg.reference.is_none() {
            seg.reference = Some(ReferenceStart {
                m0: m.m,
                t0_s: t_s,
                path_deviation: (m.m - seg.plan.m_ki).abs(),
            });
        }
        // First measurement of the segment: taken as it is; then the filter's correction.
        let m_used = match seg.held {
            Some(previous) => {
                let dt_s = us_to_seconds(now_us.saturating_sub(previous.at_us));
                let g = law::filter_gain(dt_s, self.params.measurement_filter_s);
                previous.m + g * (m.m - previous.m)
            }
            None => m.m,
        };
        seg.held = Some(Held {
            m: m_used,
            f2: m.f2,
            f1_d: m.f1_d,
            at_us: now_us,
        });
        if let Some(previous_px) = seg.last_image_error_px {
            if m.image_error_px > previous_px && t_s > seg.plan.tau_s {
                seg.rises = seg.rises.saturating_add(1);
            } else {
                seg.rises = 0;
            }
        }
        seg.last_image_error_px = Some(m.image_error_px);
        MeasurementUse::Used
    }

    /// One control period at `now_us`: timers, failsafes, switching, law and drive stage.
    pub fn tick(&mut self, now_us: u64) -> WheelCommand {
        let period_us = 1_000_000 / u64::from(self.params.tick_hz.max(1));
        let dt_us = match self.last_tick_us {
            Some(last_us) => now_us.saturating_sub(last_us),
            None => period_us,
        };
        self.last_tick_us = Some(now_us);

        if self.state == ControllerState::Running
            && now_us.saturating_sub(self.last_link_us) > ms_to_us(self.params.link_timeout_ms)
        {
            self.set_fault(FaultCode::LinkTimeout, true);
            self.begin_stop(ControllerState::Stopped);
        }
        let fresh = now_us.saturating_sub(self.last_valid_us)
            <= ms_to_us(self.params.measurement_timeout_ms);
        self.set_fault(
            FaultCode::MeasurementTimeout,
            self.state == ControllerState::Running && !fresh,
        );

        let mut switched = false;
        let out = if self.state == ControllerState::Running {
            self.run(now_us, dt_us, fresh, &mut switched)
        } else {
            LawOutput::default()
        };

        let limiter_dt_s = us_to_seconds(dt_us).min(MAX_LIMITER_TICKS * us_to_seconds(period_us));
        let wheels = self.drive.command(out.v_mps, out.omega_radps, limiter_dt_s);
        if self.state == ControllerState::Stopping && self.drive.is_stopped() {
            self.state = self.stop_into;
        }

        self.status.v_law_mps = out.v_mps;
        self.status.omega_law_radps = out.omega_radps;
        self.status.omega_t_radps = out.omega_t_radps;
        self.status.m_d = out.m_d;
        self.refresh_status();
        WheelCommand {
            left_radps: wheels.left_radps,
            right_radps: wheels.right_radps,
            v_mps: self.status.v_mps,
            omega_radps: self.status.omega_radps,
            switched,
        }
    }

    /// The running part of a tick.
    fn run(&mut self, now_us: u64, dt_us: u64, fresh: bool, switched: &mut bool) -> LawOutput {
        let body = self.drive.body();
        let driven_v_mps = body.v_mps;
        let params = self.params;
        let Some(seg) = self.segment.as_mut() else {
            self.begin_stop(ControllerState::Stopped);
            return LawOutput::default();
        };
        seg.t_us = seg.t_us.saturating_add(dt_us);
        seg.predict(
            &params,
            driven_v_mps,
            body.omega_radps,
            us_to_seconds(dt_us),
        );
        let ds_m = driven_v_mps * us_to_seconds(dt_us);
        seg.driven_m += ds_m;
        if let Some(ff) = self.taught_ff.as_mut() {
            ff.advance(ds_m, &params, &self.plan);
        }
        if seg.should_switch(&params) {
            *switched = true;
            self.switch(now_us);
        }
        let Some(seg) = self
            .segment
            .filter(|_| self.state == ControllerState::Running)
        else {
            return LawOutput::default();
        };
        let v_mps = self.v.value(now_us);
        self.ff_per_m = match self.taught_ff {
            Some(ff) => {
                let blend_m = self.params.v_transition_s * self.params.v_max_mps;
                ff.curvature_per_m(&self.params, &self.plan, blend_m)
            }
            None => {
                let w = self.ff_blend.value(now_us);
                let target_per_m = seg.plan.curvature_ff_per_m;
                self.ff_from_per_m + (target_per_m - self.ff_from_per_m) * w
            }
        };
        let omega_bar_radps = self.ff_per_m * v_mps;
        let RtTerm {
            omega_t_radps,
            m_d,
            k_t,
        } = seg.rt_term(&self.params, v_mps, fresh);
        let omega_radps = law::omega_radps(self.params.mode, k_t, omega_t_radps, omega_bar_radps);
        LawOutput {
            v_mps,
            omega_radps,
            omega_t_radps,
            m_d,
        }
    }

    /// Ends the current segment: the next one starts, or the route finishes, or the plan starved.
    fn switch(&mut self, now_us: u64) {
        let ended_last = self.segment.is_some_and(|s| s.last);
        let _ended = self.plan.pop();
        self.status.switches = self.status.switches.saturating_add(1);
        self.segment = None;
        if ended_last {
            self.begin_stop(ControllerState::Finished);
            return;
        }
        let Some(next) = self.plan.front() else {
            self.set_fault(FaultCode::PlanStarved, true);
            self.begin_stop(ControllerState::Stopped);
            return;
        };
        let next = ActiveSegment::new(&self.params, next);
        let blend_s = self.params.v_transition_s;
        self.v = Transition::new(self.v.value(now_us), next.plan.v_mps, now_us, blend_s);
        self.ff_from_per_m = self.ff_per_m;
        self.ff_blend = Transition::new(0.0, 1.0, now_us, blend_s);
        self.segment = Some(next);
    }

    fn begin_stop(&mut self, into: ControllerState) {
        self.state = ControllerState::Stopping;
        self.stop_into = into;
    }

    fn is_moving_state(&self) -> bool {
        matches!(
            self.state,
            ControllerState::Running | ControllerState::Stopping
        )
    }

    fn set_fault(&mut self, code: FaultCode, active: bool) {
        if active {
            self.faults |= code.bit();
        } else {
            self.faults &= !code.bit();
        }
    }

    fn refresh_status(&mut self) {
        let body = self.drive.body();
        self.status.state = self.state;
        self.status.target_index = self.target_index();
        self.status.t_segment_s = self.segment.map_or(0.0, |s| s.t_s());
        self.status.wheels = self.drive.wheels();
        self.status.v_mps = body.v_mps;
        self.status.omega_radps = body.omega_radps;
        self.status.faults = self.faults;
    }

    /// The key image currently targeted (the next expected one when the plan is empty).
    pub fn target_index(&self) -> u16 {
        if let Some(seg) = self.segment {
            seg.index
        } else if let Some(front) = self.plan.front() {
            front.index
        } else {
            self.plan.next_index().unwrap_or(0)
        }
    }

    /// State machine state.
    pub fn state(&self) -> ControllerState {
        self.state
    }

    /// Active fault bits raised by the controller ([`FaultCode::bit`]).
    pub fn faults(&self) -> u16 {
        self.faults
    }

    /// What the last tick did.
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// The parameters in use.
    pub fn params(&self) -> &ControlParams {
        &self.params
    }

    /// True once a `Configure` was accepted.
    pub fn is_configured(&self) -> bool {
        self.configured
    }

    /// The plan window.
    pub fn plan(&self) -> &PlanWindow {
        &self.plan
    }

    /// v, tau, k, omega_bar of the segment being followed.
    pub fn segment_plan(&self) -> Option<SegmentPlan> {
        self.segment.map(|s| s.plan)
    }

    /// `Some(from_index)` when the plan window has room for more segments of the route.
    pub fn need_segments(&self) -> Option<u16> {
        if self.configured {
            self.plan.need()
        } else {
            None
        }
    }
}

/// Milliseconds to microseconds.
fn ms_to_us(t_ms: u32) -> u64 {
    u64::from(t_ms) * 1000
}
