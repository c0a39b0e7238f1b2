//! The on-line part of Algorithm 1 (method.md §4): the path-following controller. It owns the plan
//! window, the segment being followed, the feedforward, the failsafes and the drive stage, and is
//! driven by an explicit clock (`now_us`): [`Controller::measurement`] for each camera frame,
//! [`Controller::tick`] at `tick_hz`.
//!
//! Where each step of Algorithm 1 and each formula is done:
//!
//! | Step or formula | Function |
//! |---|---|
//! | Off-line part, per segment: v, tau, k = `k_times_tau` / tau, omega_bar at v | [`law::SegmentPlan::new`](crate::law::SegmentPlan::new) |
//! | (16) v from m_ki | [`law::speed_mps`](crate::law::speed_mps) |
//! | v sigmoid: v blends to each segment's (16) over `v_transition_s` | [`crate::smooth::Transition`], set in [`Controller::start`] and at a switch |
//! | (18) tau = d_min / v | [`law::tau_s`](crate::law::tau_s) |
//! | Segment loop: segment time t, distance driven | `segment::SegmentRuntime::advance` |
//! | Receive a measurement, hold it between frames | [`Controller::measurement`], `segment::SegmentRuntime::take_measurement` |
//! | (12) m' = f1 v + f2 omega (filter prediction per tick and by the measurement's age) | [`law::m_rate`](crate::law::m_rate) in `segment::SegmentRuntime::predict` |
//! | f1 = f1_times_d / d for EG | [`law::eg_distance_m`](crate::law::eg_distance_m) |
//! | Measurement filter correction (extension) | [`law::filter_gain`](crate::law::filter_gain) |
//! | (13) reference m_d, m_d' from m(0) at the reference start | [`law::reference`](crate::law::reference), [`law::reference_duration_s`](crate::law::reference_duration_s) |
//! | (11) zeta = m - m_d | [`law::zeta`](crate::law::zeta) |
//! | (14) omega_t | [`law::omega_t_radps`](crate::law::omega_t_radps) in `segment::SegmentRuntime::rt_term` |
//! | Singularity guard on \|f2\| | [`crate::smooth::singularity_guard_weight`] |
//! | Fade-out of omega_t to 0 at tau (fade-in: extension) | [`crate::smooth::rt_fade_weight`] ([`crate::smooth::rt_fade_in_weight`]) |
//! | k_t of (15) (fixed, or the recovery extension) | [`law::scheduled_k_t`](crate::law::scheduled_k_t) |
//! | (17) omega_bar = k_m v m_ki / d_min, every tick at the smoothed v | [`law::omega_bar_radps`](crate::law::omega_bar_radps) in `omega_bar::OmegaBar::radps` |
//! | Taught feedforward forms (extensions) | [`law::curvature_ff_per_m`](crate::law::curvature_ff_per_m), [`crate::feedforward::TaughtFeedforward`] |
//! | (15) omega = k_t omega_t + omega_bar (RT: omega_t) | [`law::omega_radps`](crate::law::omega_radps) |
//! | Switching rule: two image-error rises after tau, or the timeout; never at t <= tau (in the key-crossing form, TT: f2 >= 0 on two consecutive measurements, at any time, method.md §7.18) | [`crate::switching::segment_ended`], [`crate::switching::ImageErrorRises`], [`crate::switching::KeyCrossings`] |
//! | Switch: next segment, or route end, or plan starved | `Controller::switch` (controller/segment_loop.rs) |
//! | Stop: the segment clock runs by distance through the stop and the ramp back to speed | `segment::SegmentRuntime::stopping`, `Controller::coast` |
//! | Link timeout: stop | [`crate::failsafe::LinkWatchdog`] in [`Controller::tick`] |
//! | Measurement timeout: omega_t = 0, feedforward only | [`crate::failsafe::MeasurementWatchdog`] in [`Controller::tick`] |
//! | Measurements lost: stop and hold, resume with the reference restarted | `Controller::lose_measurements`, [`Controller::measurement`] |
//! | Clock contract: monotonic `now_us`, else `ClockBackwards` and stop | [`crate::failsafe::MonotonicClock`] |
//! | Drive stage: wheel speeds, saturation, acceleration limit | [`crate::drive::DiffDrive::try_command`] |
//! | Output check: finite law outputs and wheel commands within the limits, else `InvalidOutput` and stop | `law_output_valid`, `Controller::drive_command` |
//!
//! Segment time t counts running time since the switch (it pauses while stopped, so a resumed
//! segment continues where it was). For t > tau: m_d = 0 and omega_t = 0 (feedforward only).
//! omega_t is 0 at both ends of a segment (reference start, fade-out), so in RT omega has no
//! step at a switch; in the paper's FF+RT omega_bar steps with m_ki there (see `omega_bar`),
//! unless `feedforward_blend` is on.

use vpf_protocol::{ControlParams, ControllerState, FaultCode, Measurement, Segment};

use crate::config::{validate, ConfigError};
use crate::drive::DiffDrive;
use crate::failsafe::{LinkWatchdog, MeasurementWatchdog, MonotonicClock};
use crate::float::min_f32;
use crate::law::SegmentPlan;
use crate::omega_bar::OmegaBar;
use crate::plan::{PlanError, PlanWindow};
use crate::segment::SegmentRuntime;
use crate::smooth::{us_to_seconds, Transition};

use crate::status::MeasurementGate;
pub use crate::status::{MeasurementUse, Status, WheelCommand};
pub use crate::switching::IMAGE_ERROR_RISES_TO_SWITCH;
use law_output::{law_output_valid, LawOutput};

/// The wheel acceleration limit uses at most this many tick periods as its time step, so a late
/// tick cannot make the wheel command jump.
const MAX_LIMITER_TICKS: f32 = 4.0;

/// The path-following controller: plan window, segment state machine, law and drive stage.
#[derive(Clone, Debug)]
pub struct Controller {
    params: ControlParams,
    configured: bool,
    state: ControllerState,
    /// Where `Stopping` ends (`Stopped` or `Finished`).
    stop_into: ControllerState,
    plan: PlanWindow,
    segment: Option<SegmentRuntime>,
    drive: DiffDrive,
    /// v of the law: (16) of the segment, reached by the v sigmoid.
    v: Transition,
    omega_bar: OmegaBar,
    last_tick_us: Option<u64>,
    link: LinkWatchdog,
    measurement_watchdog: MeasurementWatchdog,
    /// Stopped for lost measurements: the next valid one for the target resumes.
    held_for_measurements: bool,
    clock: MonotonicClock,
    /// When the latest stop began [us]: measurements captured before it are stale.
    stop_began_us: Option<u64>,
    gate: MeasurementGate,
    faults: u16,
    status: Status,
    odometry: odometry_input::OdometryInput,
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
            omega_bar: OmegaBar::new(),
            last_tick_us: None,
            link: LinkWatchdog::new(0),
            measurement_watchdog: MeasurementWatchdog::new(0),
            held_for_measurements: false,
            clock: MonotonicClock::new(),
            stop_began_us: None,
            gate: MeasurementGate::new(),
            faults: 0,
            status: Status::idle(),
            odometry: odometry_input::OdometryInput::default(),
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
        let cleared = FaultCode::BadConfig.bit()
            | FaultCode::PlanStarved.bit()
            | FaultCode::InvalidOutput.bit()
            | FaultCode::ClockBackwards.bit();
        let faults = self.faults & !cleared;
        *self = Self::new();
        self.params = params;
        self.configured = true;
        self.drive = DiffDrive::new(params.drive);
        self.faults = faults;
        self.refresh_status();
        Ok(())
    }

    /// The plan starts at segment `first_index` (`PlanFrom`; ignored once a segment is taken).
    pub fn plan_from(&mut self, first_index: u16) {
        self.plan.expect_first(first_index);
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
    /// Returns false when it cannot run: not configured, no plan, or `Finished`. A resumed
    /// segment keeps its time and switching state but drops the measurement held from before the
    /// stop: the reference (13) restarts from the next valid measurement.
    pub fn start(&mut self, now_us: u64) -> bool {
        if !self.observe_clock(now_us) {
            return false;
        }
        match self.state {
            ControllerState::Running => return true,
            ControllerState::Finished | ControllerState::Idle => return false,
            ControllerState::Ready | ControllerState::Stopping | ControllerState::Stopped => {}
        }
        if !self.configured {
            return false;
        }
        if let Some(seg) = self.segment.as_mut() {
            seg.restart_reference();
        } else {
            let Some(front) = self.plan.front() else {
                return false;
            };
            let first = SegmentRuntime::new(&self.params, front);
            self.omega_bar = OmegaBar::start(&self.params, front, &first.plan);
            self.segment = Some(first);
        }
        let Some(target_v_mps) = self.segment.as_ref().map(|s| s.plan.v_mps) else {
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
        self.held_for_measurements = false;
        self.drive.set_link_loss_stop(false);
        // A new attempt: the output check raises `InvalidOutput` again if the cause remains.
        self.set_fault(FaultCode::InvalidOutput, false);
        self.set_fault(FaultCode::ClockBackwards, false);
        self.set_fault(FaultCode::MeasurementLost, false);
        self.link = LinkWatchdog::new(now_us);
        self.measurement_watchdog = MeasurementWatchdog::new(now_us);
        self.refresh_status();
        true
    }

    /// [`Controller::start`] in the middle of segment `index`, at segment time `t_segment_s` (at
    /// most its switching timeout: `switch_timeout_factor` tau): the resume after an MCU reset.
    /// The time is set only when the segment followed is `index`, else this is a plain start.
    pub fn resume(&mut self, now_us: u64, index: u16, t_segment_s: f32) -> bool {
        let fresh = self.segment.is_none();
        if !self.start(now_us) {
            return false;
        }
        let factor = self.params.switch_timeout_factor;
        if let Some(seg) = self.segment.as_mut().filter(|s| fresh && s.index == index) {
            seg.set_time(t_segment_s, factor * seg.plan.tau_s);
            seg.resuming();
        }
        self.refresh_status();
        true
    }

    /// Decelerates to a stop within the wheel acceleration limit (state `Stopping`, then `Stopped`).
    pub fn stop(&mut self) {
        self.held_for_measurements = false;
        if self.state == ControllerState::Running {
            self.begin_stop(ControllerState::Stopped);
        }
    }

    /// A new host session: measurement sequence numbers start again (a restarted host numbers
    /// from 1), while configuration, plan, segment and state are kept for the host to resume.
    pub fn new_session(&mut self) {
        self.gate = MeasurementGate::new();
    }

    /// Any valid frame from the host: refreshes the link timer and clears `LinkTimeout`.
    pub fn link_activity(&mut self, now_us: u64) {
        self.observe_clock(now_us);
        self.link.frame(now_us);
        self.set_fault(FaultCode::LinkTimeout, false);
    }

    /// Offers one measurement; it is held (used until the next one) if it is valid, newer than
    /// every one seen, taken against the current target, captured after the latest stop began
    /// and at most `measurement_timeout_ms` old. Its capture time (`now_us` minus `age_us`)
    /// refreshes the measurement timeout. While stopped for lost measurements, one
    /// that would be held resumes following the segment, with the reference restarted at it.
    pub fn measurement(&mut self, m: &Measurement, now_us: u64) -> MeasurementUse {
        if !self.observe_clock(now_us) {
            return MeasurementUse::NotRunning;
        }
        let resumes = self.held_for_measurements && self.state != ControllerState::Running;
        if self.state != ControllerState::Running && !resumes {
            return MeasurementUse::NotRunning;
        }
        let Some(index) = self.segment.as_ref().map(|s| s.index) else {
            return MeasurementUse::NotRunning;
        };
        if m.target_index != index {
            return MeasurementUse::OtherTarget;
        }
        if let Err(ignored) = self.gate.admit(m) {
            return ignored;
        }
        if self.is_stale(m, now_us) {
            return MeasurementUse::Stale;
        }
        if resumes && !self.start(now_us) {
            return MeasurementUse::NotRunning;
        }
        let driven = self.driven();
        let Some(seg) = self.segment.as_mut() else {
            return MeasurementUse::NotRunning;
        };
        self.measurement_watchdog
            .valid_measurement(now_us, m.age_us);
        seg.take_measurement(&self.params, m, now_us, driven);
        MeasurementUse::Used
    }

    /// One control period at `now_us`: timers, failsafes, switching, law and drive stage.
    ///
    /// Clock contract: `now_us` of every tick and every message ([`Controller::measurement`],
    /// [`Controller::link_activity`], [`Controller::start`]) is one monotonic clock in
    /// microseconds (it may stand still, never go back; it does not wrap in u64). A time earlier
    /// than the latest one seen raises `ClockBackwards` and stops within the deceleration limit
    /// (the timeouts could not expire on such a clock); the stop holds until `Start` or `Configure`.
    pub fn tick(&mut self, now_us: u64) -> WheelCommand {
        self.observe_clock(now_us);
        // A u32 division (the M4F has no 64-bit divide instruction).
        let period_us = u64::from(1_000_000 / u32::from(self.params.tick_hz.max(1)));
        let dt_us = match self.last_tick_us {
            Some(last_us) => now_us.saturating_sub(last_us),
            None => period_us,
        };
        self.last_tick_us = Some(
            self.last_tick_us
                .map_or(now_us, |last_us| last_us.max(now_us)),
        );
        self.count_distance(dt_us);

        let running = self.state == ControllerState::Running;
        if running && self.link.expired(now_us, self.params.link_timeout_ms) {
            self.set_fault(FaultCode::LinkTimeout, true);
            self.begin_stop(ControllerState::Stopped);
            self.drive.set_link_loss_stop(true);
        }
        let fresh = self
            .measurement_watchdog
            .is_fresh(now_us, self.params.measurement_timeout_ms);
        self.set_fault(
            FaultCode::MeasurementTimeout,
            self.state == ControllerState::Running && !fresh,
        );
        self.lose_measurements(now_us);

        let out = match self.state {
            ControllerState::Running => self.run(now_us, dt_us, fresh),
            ControllerState::Stopping => {
                self.coast(now_us, dt_us);
                LawOutput::default()
            }
            _ => LawOutput::default(),
        };
        let limiter_dt_s = min_f32(
            us_to_seconds(dt_us),
            MAX_LIMITER_TICKS * us_to_seconds(period_us),
        );
        self.output(out, limiter_dt_s)
    }

    /// The end of a tick: the output check on the law's `out` (a failed one raises
    /// `InvalidOutput`, stops, and the drive gets (0, 0)), the drive stage and the status.
    fn output(&mut self, out: LawOutput, limiter_dt_s: f32) -> WheelCommand {
        let out = if law_output_valid(&out, &self.params) {
            out
        } else {
            self.invalid_output();
            LawOutput {
                switched: out.switched,
                ..LawOutput::default()
            }
        };
        let wheels = self.drive_command(&out, limiter_dt_s);
        if self.state == ControllerState::Stopping && self.drive.is_stopped() {
            self.state = self.stop_into;
        }

        self.status.v_law_mps = out.v_mps;
        self.status.omega_law_radps = out.omega_radps;
        self.status.omega_t_radps = out.omega_t_radps;
        self.status.omega_bar_radps = out.omega_bar_radps;
        self.status.m_d = out.m_d;
        self.refresh_status();
        WheelCommand {
            left_radps: wheels.left_radps,
            right_radps: wheels.right_radps,
            v_mps: self.status.v_mps,
            omega_radps: self.status.omega_radps,
            switched: out.switched,
        }
    }

    fn begin_stop(&mut self, into: ControllerState) {
        self.held_for_measurements = false;
        if self.state != ControllerState::Stopping {
            self.stop_began_us = Some(self.clock.latest_us());
        }
        if let Some(seg) = self.segment.as_mut() {
            seg.stopping();
        }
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
        let segment = self.segment.as_ref();
        self.status.t_segment_s = segment.map_or(0.0, |s| s.t_s());
        self.status.m_law = segment.and_then(|s| s.m()).unwrap_or(0.0);
        self.status.wheels = self.drive.wheels();
        self.status.v_mps = body.v_mps;
        self.status.omega_radps = body.omega_radps;
        self.status.faults = self.faults;
    }

    /// The key image currently targeted (the next expected one when the plan is empty).
    pub fn target_index(&self) -> u16 {
        if let Some(seg) = self.segment.as_ref() {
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
        self.segment.as_ref().map(|s| s.plan)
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

mod failsafes;
mod law_output;
mod odometry_input;
#[cfg(test)]
mod output_check_tests;
mod segment_loop;
