//! Run-time state of the segment being followed (method.md §4, Algorithm 1's segment loop): segment
//! time, the reference start, the held measurement and its filter, the RT term with its weights,
//! and the inputs of the switching rule.
//!
//! Segment time t counts running time since the switch (it pauses while stopped). From a stop
//! (its deceleration included) until the segment's speed is back after the resume, t runs by
//! distance instead, dt * v_driven / v of (16), so the stop and the ramp back to speed do not
//! cost the robot its place against the switching timeout (method.md §7.13). The reference
//! starts on the first valid measurement for the target, at segment time t0, with m(0) = that
//! measurement, and runs (13) with time t - t0 over tau - t0 ([`law::reference_duration_s`]), so
//! it reaches 0 at t = tau as (13) does. Until then omega_t = 0.
//!
//! The held measurement: in the paper's form (`measurement_filter_s` = 0) m is held as received
//! between camera frames. With the filter (an extension) m is predicted with (12) every tick from
//! the body speeds driven, each new measurement is first predicted forward by its age
//! (`age_us`, capture to send) with (12), and the estimate moves towards it by the filter gain
//! ([`law::filter_gain`]); a segment's first measurement is taken as it is (after the age
//! prediction).

use vpf_protocol::{ControlParams, Measurement, MeasurementKind, Segment};

use crate::drive::BodySpeeds;
use crate::failsafe::ms_to_us;
use crate::float::{f32_to_u64, max_f32, min_f32, u64_to_f32};
use crate::gain_memo::GainMemo;
use crate::law::{self, SegmentPlan};
use crate::smooth::{rt_fade_in_weight, rt_fade_weight, singularity_guard_weight, us_to_seconds};
use crate::switching::{
    final_approach_due, segment_end_cause, ImageErrorRises, KeyCrossings, SwitchCause,
};

/// The distance clock ends once the driven speed is back to this fraction of the segment's.
const DISTANCE_CLOCK_END: f32 = 0.99;

/// Whether segment time runs by distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DistanceClock {
    /// Segment time runs with the clock.
    Off,
    /// A stop: by distance.
    Stopping,
    /// The ramp back to speed after the resume: by distance until the speed is back.
    Resuming,
}

/// Start of the reference of a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ReferenceStart {
    /// m(0) of (13).
    m0: f32,
    /// Segment time of that first measurement [s].
    t0_s: f32,
    /// Path deviation |m(0) - m(0) on the path| at the start ([`on_path_m0`],
    /// [`law::scheduled_k_t`]).
    path_deviation: f32,
}

/// m(0) of a robot on the taught path at the start of a segment with curvature `m_ki` (method.md
/// §7.3): EG measures e_cx, which at the previous key image is m_ki itself; TT measures
/// T221 / T232 = m_ki f2, and f2 = -1 at the previous key image, so m(0) = -m_ki.
fn on_path_m0(kind: MeasurementKind, m_ki: f32) -> f32 {
    match kind {
        MeasurementKind::Eg => m_ki,
        MeasurementKind::Tt => -m_ki,
    }
}

/// The measurement the law uses, held between camera frames.
#[derive(Clone, Copy, Debug, PartialEq)]
struct HeldMeasurement {
    /// m as used by the law: the received m, or the filter's estimate.
    m: f32,
    /// f2 of (12) as received [-].
    f2: f32,
    /// f1 d (EG) as received [-].
    f1_times_d: f32,
    /// When it was received [us].
    received_us: u64,
    /// The instant `m` refers to [us]: the filter predicts it from there on, so no stretch of
    /// time is predicted twice.
    valid_at_us: u64,
}

/// The RT part of one tick.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RtTerm {
    /// omega_t (14) with the guard and fade weights [rad/s].
    pub omega_t_radps: f32,
    /// m_d (13) [-].
    pub m_d: f32,
    /// Weight of omega_t in (15) [-].
    pub k_t: f32,
}

/// Run-time state of the segment being followed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SegmentRuntime {
    /// Key image the segment ends at.
    pub index: u16,
    /// The route ends with this segment.
    pub is_last: bool,
    /// (16), (17), (18) and k of the segment.
    pub plan: SegmentPlan,
    /// Running time since the switch [us].
    t_us: u64,
    reference: Option<ReferenceStart>,
    held: Option<HeldMeasurement>,
    /// Distance driven since the switch, from the driven v [m].
    driven_m: f32,
    /// The driven v of the latest step [m/s].
    driven_v_mps: f32,
    /// The route's last segment has begun its final approach at v_min.
    final_approach: bool,
    image_error_rises: ImageErrorRises,
    /// Consecutive measurements at or past the key image (f2 >= 0).
    key_crossings: KeyCrossings,
    /// Segment time runs by distance (a stop, then the ramp back to the segment's speed).
    distance_clock: DistanceClock,
    /// The filter's gains by measurement interval (kept across segments).
    gains: GainMemo,
}

impl SegmentRuntime {
    /// Segment `segment` at its switch (t = 0, no measurement yet).
    pub fn new(params: &ControlParams, segment: &Segment) -> Self {
        Self {
            index: segment.index,
            is_last: segment.last,
            plan: SegmentPlan::new(params, segment),
            t_us: 0,
            reference: None,
            held: None,
            driven_m: 0.0,
            driven_v_mps: 0.0,
            final_approach: false,
            image_error_rises: ImageErrorRises::new(),
            key_crossings: KeyCrossings::new(),
            distance_clock: DistanceClock::Off,
            gains: GainMemo::new(),
        }
    }

    /// Becomes [`SegmentRuntime::new`] of `segment`, field by field in place (a switch: the
    /// runtime is large and a move would copy it whole).
    pub fn renew(&mut self, params: &ControlParams, segment: &Segment) {
        self.index = segment.index;
        self.is_last = segment.last;
        self.plan = SegmentPlan::new(params, segment);
        self.t_us = 0;
        self.reference = None;
        self.held = None;
        self.driven_m = 0.0;
        self.driven_v_mps = 0.0;
        self.final_approach = false;
        self.image_error_rises = ImageErrorRises::new();
        self.key_crossings = KeyCrossings::new();
        self.distance_clock = DistanceClock::Off;
    }

    /// Drops the held measurement and the reference start: the reference (13) restarts from the
    /// next valid measurement (m(0) = that m, t0 = the segment time then), with omega_t = 0 until
    /// then; segment time, distance driven and the switching rule's state are kept.
    pub fn restart_reference(&mut self) {
        self.reference = None;
        self.held = None;
        if self.distance_clock == DistanceClock::Stopping {
            self.distance_clock = DistanceClock::Resuming;
        }
    }

    /// Sets the segment time to `t_s` (a segment resumed after an MCU reset); a value that is not
    /// finite counts as 0, and it is taken at most up to `max_s`.
    pub fn set_time(&mut self, t_s: f32, max_s: f32) {
        let t_s = if t_s.is_finite() {
            t_s.clamp(0.0, max_s.max(0.0))
        } else {
            0.0
        };
        self.t_us = f32_to_u64(t_s * 1.0e6);
    }

    /// A stop begins: segment time runs by distance, through the stop and after the resume
    /// until the segment's speed is back.
    pub fn stopping(&mut self) {
        self.distance_clock = DistanceClock::Stopping;
    }

    /// The segment resumes from rest (a resume after an MCU reset): segment time runs by
    /// distance until the segment's speed is back.
    pub fn resuming(&mut self) {
        self.distance_clock = DistanceClock::Resuming;
    }

    /// Segment time t [s].
    pub fn t_s(&self) -> f32 {
        us_to_seconds(self.t_us)
    }

    /// m the law uses (held or filtered), `None` before the segment's first valid measurement.
    pub fn m(&self) -> Option<f32> {
        self.held.map(|held| held.m)
    }

    /// Advances the segment by `dt_us` of running up to `now_us` with the body speeds `driven`
    /// (the filter's prediction to `now_us`, the distance driven); returns the distance driven
    /// on this step [m].
    pub fn advance(
        &mut self,
        params: &ControlParams,
        dt_us: u64,
        now_us: u64,
        driven: BodySpeeds,
    ) -> f32 {
        let dt_s = us_to_seconds(dt_us);
        let clock_us = if self.distance_clock == DistanceClock::Off {
            dt_us
        } else {
            let v_mps = max_f32(self.plan.v_mps, f32::MIN_POSITIVE);
            let ratio = min_f32(driven.v_mps.abs() / v_mps, 1.0);
            if self.distance_clock == DistanceClock::Resuming && ratio >= DISTANCE_CLOCK_END {
                self.distance_clock = DistanceClock::Off;
            }
            f32_to_u64(u64_to_f32(dt_us) * ratio)
        };
        self.t_us = self.t_us.saturating_add(clock_us);
        if let Some(held) = self.held {
            self.held = Some(self.predicted_to(params, held, now_us, driven));
        }
        let ds_m = driven.v_mps * dt_s;
        self.driven_m += ds_m;
        self.driven_v_mps = driven.v_mps;
        ds_m
    }

    /// True on the tick the route's last segment begins its final approach (method.md §7.16,
    /// [`final_approach_due`]): the robot is to slow to v_min, and segment time runs by distance
    /// from then on, so the switching timeout still falls where it would at the segment's speed.
    /// Only with the switch hysteresis on (`switch_rise_px > 0`, method.md §7.12), whose
    /// last switch comes late: the paper's form ends its route as Algorithm 1 does.
    pub fn begin_final_approach(&mut self, params: &ControlParams) -> bool {
        if !self.is_last || self.final_approach || params.switch_rise_px <= 0.0 {
            return false;
        }
        let decel_mps2 = params.drive.max_wheel_accel_radps2 * params.drive.wheel_radius_m;
        let due = final_approach_due(
            self.plan.taught_distance_m,
            self.driven_m,
            self.driven_v_mps,
            min_f32(params.v_min_mps, self.plan.v_mps),
            params.v_transition_s,
            decel_mps2,
        );
        if due {
            self.final_approach = true;
            self.distance_clock = DistanceClock::Stopping;
        }
        due
    }

    /// Algorithm 1's exit of the segment loop ([`segment_end_cause`]): why the segment ends on
    /// this tick, `None` while it lasts: the rule that ended it, or
    /// `RouteEnd` when it is the route's last segment.
    pub fn end_cause(&self, params: &ControlParams) -> Option<SwitchCause> {
        let cause = segment_end_cause(
            params,
            &self.plan,
            self.t_s(),
            self.driven_m,
            &self.image_error_rises,
            &self.key_crossings,
        )?;
        Some(if self.is_last {
            SwitchCause::RouteEnd
        } else {
            cause
        })
    }

    /// A valid measurement `m` for this segment's target, received at `now_us` while driving
    /// `driven`: starts the reference on the first one, updates the held measurement and counts
    /// image-error rises after tau.
    pub fn take_measurement(
        &mut self,
        params: &ControlParams,
        m: &Measurement,
        now_us: u64,
        driven: BodySpeeds,
    ) {
        let t_s = self.t_s();
        let m_now = if law::filter_enabled(params.measurement_filter_s) {
            // The filter extension: m at the capture, predicted to now with (12). The horizon
            // is bounded by the measurement timeout (an older frame is stale anyway).
            let age_us = u64::from(m.age_us).min(ms_to_us(params.measurement_timeout_ms));
            let age_s = us_to_seconds(age_us);
            self.predict(params, m.m, m.f1_times_d, m.f2, driven, age_s)
        } else {
            // The paper's form holds m as received: the law acts on the newest measurement as
            // it is, without a model between frames (predicting by the age is the filter's part).
            m.m
        };
        if self.reference.is_none() {
            self.reference = Some(ReferenceStart {
                m0: m_now,
                t0_s: t_s,
                path_deviation: (m_now - on_path_m0(params.kind, self.plan.m_ki)).abs(),
            });
        }
        let m_used = match self.held {
            Some(previous) => {
                // The estimate at the same instant as the new measurement, then the correction.
                let estimate_m = self.predicted_to(params, previous, now_us, driven).m;
                let dt_us = now_us.saturating_sub(previous.received_us);
                let g = self.gains.gain(dt_us, params.measurement_filter_s);
                estimate_m + g * (m_now - estimate_m)
            }
            None => m_now,
        };
        self.held = Some(HeldMeasurement {
            m: m_used,
            f2: m.f2,
            f1_times_d: m.f1_times_d,
            received_us: now_us,
            valid_at_us: now_us,
        });
        self.image_error_rises.observe(
            m.image_error_px,
            t_s > self.plan.tau_s,
            params.switch_rise_px,
        );
        self.key_crossings.observe(m.f2);
    }

    /// `held` predicted with (12) from the instant it refers to up to `now_us` when the filter
    /// is on; as it is otherwise (the paper's form holds m between frames).
    fn predicted_to(
        &self,
        params: &ControlParams,
        held: HeldMeasurement,
        now_us: u64,
        driven: BodySpeeds,
    ) -> HeldMeasurement {
        if !law::filter_enabled(params.measurement_filter_s) {
            return held;
        }
        let dt_s = us_to_seconds(now_us.saturating_sub(held.valid_at_us));
        HeldMeasurement {
            m: self.predict(params, held.m, held.f1_times_d, held.f2, driven, dt_s),
            valid_at_us: now_us.max(held.valid_at_us),
            ..held
        }
    }

    /// f1 of (12): 0 for TT, f1_times_d / d_hat for EG ([`law::eg_distance_m`]).
    fn f1(&self, params: &ControlParams, f1_times_d: f32) -> f32 {
        match params.kind {
            MeasurementKind::Tt => 0.0,
            MeasurementKind::Eg => {
                let d_hat_m =
                    law::eg_distance_m(params.d_min_m, self.plan.taught_distance_m, self.driven_m);
                f1_times_d / d_hat_m
            }
        }
    }

    /// (12) over `dt_s`: m + (f1 v + f2 omega) dt with the body speeds `driven`; `m` itself when
    /// the result is not finite.
    fn predict(
        &self,
        params: &ControlParams,
        m: f32,
        f1_times_d: f32,
        f2: f32,
        driven: BodySpeeds,
        dt_s: f32,
    ) -> f32 {
        let f1 = self.f1(params, f1_times_d);
        let predicted = m + law::m_rate(f1, f2, driven.v_mps, driven.omega_radps) * dt_s;
        if predicted.is_finite() {
            predicted
        } else {
            m
        }
    }

    /// (13), (11), (14) with the guard and fade weights, and the weight k_t of (15), at the law's
    /// `v_mps`; `fresh`: a valid measurement within the measurement timeout.
    pub fn rt_term(&self, params: &ControlParams, v_mps: f32, fresh: bool) -> RtTerm {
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
        let guard = singularity_guard_weight(held.f2, params.f2_guard);
        let weight = guard
            * rt_fade_in_weight(t_s, start.t0_s, tau_s, params.rt_fade_in_fraction)
            * rt_fade_weight(t_s, tau_s, params.rt_fade_fraction);
        if weight <= 0.0 {
            return idle(reference.m_d);
        }
        let f1 = self.f1(params, held.f1_times_d);
        let zeta = law::zeta(held.m, reference.m_d);
        let omega_t = law::omega_t_radps(f1, held.f2, v_mps, zeta, reference.m_d_dot, self.plan.k);
        RtTerm {
            omega_t_radps: weight * omega_t,
            m_d: reference.m_d,
            k_t: law::scheduled_k_t(params, max_f32(start.path_deviation, zeta.abs())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vpf_protocol::{ControlMode, MeasurementFlags};

    /// k_t at the start of a segment of curvature `m_ki` whose first measurement is `m0`.
    fn k_t_after_first(kind: MeasurementKind, m_ki: f32, m0: f32) -> f32 {
        let params = ControlParams {
            mode: ControlMode::FfRt,
            kind,
            k_t: 0.1,
            k_t_recovery_deviation: 0.05,
            ..ControlParams::default()
        };
        let segment = Segment {
            index: 1,
            m_ki,
            taught_distance_m: 1.5,
            rotation_rad: 0.0,
            last: false,
        };
        let mut runtime = SegmentRuntime::new(&params, &segment);
        let measurement = Measurement {
            seq: 1,
            target_index: 1,
            m: m0,
            f2: -1.0,
            f1_times_d: 0.0,
            image_error_px: 5.0,
            inliers: 12,
            age_us: 0,
            flags: MeasurementFlags::valid(),
        };
        let driven = BodySpeeds {
            v_mps: 0.3,
            omega_radps: 0.0,
        };
        runtime.take_measurement(&params, &measurement, 0, driven);
        runtime.rt_term(&params, 0.3, true).k_t
    }

    #[test]
    fn on_a_bend_the_recovery_keeps_k_t_when_m0_is_what_the_path_gives() {
        // TT on the path: m(0) = -m_ki at the previous key image; EG: m(0) = m_ki.
        assert_eq!(k_t_after_first(MeasurementKind::Tt, 0.12, -0.12), 0.1);
        assert_eq!(k_t_after_first(MeasurementKind::Eg, 0.12, 0.12), 0.1);
        // The same m(0) with the other sign is 0.24 off the path: full RT.
        assert_eq!(k_t_after_first(MeasurementKind::Tt, 0.12, 0.12), 1.0);
        assert_eq!(k_t_after_first(MeasurementKind::Eg, 0.12, -0.12), 1.0);
    }

    #[test]
    fn a_renewed_runtime_is_a_new_one() {
        let params = ControlParams::default();
        let first = Segment {
            index: 3,
            m_ki: 0.1,
            taught_distance_m: 1.5,
            rotation_rad: 0.2,
            last: false,
        };
        let second = Segment {
            index: 4,
            m_ki: -0.3,
            taught_distance_m: 0.0,
            rotation_rad: 0.0,
            last: true,
        };
        let driven = BodySpeeds {
            v_mps: 0.3,
            omega_radps: 0.1,
        };
        let mut seg = SegmentRuntime::new(&params, &first);
        seg.advance(&params, 10_000, 10_000, driven);
        let m = Measurement {
            seq: 1,
            target_index: 3,
            m: 0.2,
            f2: -0.5,
            f1_times_d: 0.0,
            image_error_px: 3.0,
            inliers: 30,
            age_us: 0,
            flags: MeasurementFlags(0),
        };
        seg.take_measurement(&params, &m, 10_000, driven);
        seg.stopping();
        assert_ne!(seg, SegmentRuntime::new(&params, &second));
        seg.renew(&params, &second);
        assert_eq!(seg, SegmentRuntime::new(&params, &second));
    }
}
