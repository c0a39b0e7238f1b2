//! Algorithm 1's exit of the segment loop (paper Section 5.2): the switch to the next key image.
//!
//! A segment ends when, at t > tau, the image error (19) rose on two consecutive new
//! measurements received at t > tau ([`ImageErrorRises`]; with `switch_rise_px` > 0 a rise
//! counts only at least that far above the segment's smallest image error), or when the segment timed out:
//! t > switch_timeout_factor tau (`SwitchTiming::Paper`), or a distance driven since the switch
//! above switch_timeout_factor s_i (`SwitchTiming::TaughtDistance`, where s_i is known). Never at
//! t <= tau ([`segment_ended`]). [`segment_end_cause`] tells which rule ended it
//! ([`SwitchCause`]). On the route's last segment the robot slows to v_min before its taught
//! spacing ([`final_approach_due`]), so the route's end by this rule comes at the lower speed.
//!
//! The key-crossing form (`SwitchTiming::KeyCrossing`, an extension, method.md §7.18): with TT
//! the segment ends at its key image, on [`KEY_CROSSINGS_TO_SWITCH`] consecutive measurements
//! whose f2 is at or above 0 ([`KeyCrossings`]), at any segment time; the timeout is the
//! taught-distance one, kept as a backstop. With EG the image-error rule stays.

use vpf_protocol::{ControlParams, MeasurementKind, SwitchTiming};

use crate::law::SegmentPlan;

/// Number of consecutive image-error increases (after tau) that trigger a switch (Section 5.2).
pub const IMAGE_ERROR_RISES_TO_SWITCH: u8 = 2;

/// Number of consecutive measurements with f2 >= 0 that end a segment in the key-crossing form.
pub const KEY_CROSSINGS_TO_SWITCH: u8 = 2;

/// Counts consecutive measurements of a segment whose f2 (TT: the remaining fraction of the
/// segment, -1 at the previous key image, 0 at the target) is at or above 0: the robot is at or
/// past the key image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KeyCrossings {
    count: u8,
}

impl KeyCrossings {
    /// No measurement seen yet.
    pub const fn new() -> Self {
        Self { count: 0 }
    }

    /// A new valid measurement with `f2`: at or above 0 adds one, below 0 (or NaN) resets.
    pub fn observe(&mut self, f2: f32) {
        self.count = if f2 >= 0.0 {
            self.count.saturating_add(1)
        } else {
            0
        };
    }

    /// Consecutive measurements at or past the key image so far.
    pub fn count(&self) -> u8 {
        self.count
    }
}

/// Why a segment ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchCause {
    /// The image error (19) rose on two consecutive measurements after tau (Algorithm 1's trigger).
    ImageError,
    /// The timeout: t > switch_timeout_factor tau, or in the taught-distance form the distance
    /// driven since the switch above switch_timeout_factor s_i.
    Timeout,
    /// The key-crossing form's TT rule: f2 reached 0 on two consecutive measurements, the robot
    /// is at its key image (method.md §7.18).
    KeyCrossing,
    /// The route's last segment ended (by any rule): the route is done.
    RouteEnd,
}

impl SwitchCause {
    /// Short lower-case name: `image-error`, `timeout`, `key-crossing` or `route-end`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::ImageError => "image-error",
            Self::Timeout => "timeout",
            Self::KeyCrossing => "key-crossing",
            Self::RouteEnd => "route-end",
        }
    }
}

/// Counts consecutive increases of the image error over the measurements of a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageErrorRises {
    last_image_error_px: Option<f32>,
    /// Smallest image error of the segment so far [px].
    min_image_error_px: f32,
    count: u8,
}

impl Default for ImageErrorRises {
    /// No measurement seen yet (the minimum starts at infinity, so the hysteresis holds).
    fn default() -> Self {
        Self::new()
    }
}

impl ImageErrorRises {
    /// No measurement seen yet.
    pub const fn new() -> Self {
        Self {
            last_image_error_px: None,
            min_image_error_px: f32::INFINITY,
            count: 0,
        }
    }

    /// A new valid measurement with `image_error_px`, received after tau or not: a rise after
    /// tau that is at least `hysteresis_px` above the segment's smallest image error adds one;
    /// anything else (a fall, an equal value, a rise before tau or within the hysteresis) resets
    /// the count. With `hysteresis_px` = 0 every rise after tau counts (the paper's rule).
    pub fn observe(&mut self, image_error_px: f32, after_tau: bool, hysteresis_px: f32) {
        self.min_image_error_px = self.min_image_error_px.min(image_error_px);
        let clear = image_error_px - self.min_image_error_px >= hysteresis_px;
        if let Some(previous_px) = self.last_image_error_px {
            if image_error_px > previous_px && after_tau && clear {
                self.count = self.count.saturating_add(1);
            } else {
                self.count = 0;
            }
        }
        self.last_image_error_px = Some(image_error_px);
    }

    /// Consecutive rises counted so far.
    pub fn count(&self) -> u8 {
        self.count
    }
}

/// The switching rule: true when the segment planned by `plan` ends at segment time `t_s`,
/// with `driven_m` driven since its switch and `rises` and `crossings` counted
/// ([`segment_end_cause`]).
pub fn segment_ended(
    params: &ControlParams,
    plan: &SegmentPlan,
    t_s: f32,
    driven_m: f32,
    rises: &ImageErrorRises,
    crossings: &KeyCrossings,
) -> bool {
    segment_end_cause(params, plan, t_s, driven_m, rises, crossings).is_some()
}

/// The switching rule with its cause: `Some(KeyCrossing)`, `Some(ImageError)` or
/// `Some(Timeout)` when the segment ends (in that order when several hold on the same tick),
/// `None` while it lasts; never `RouteEnd` (the segment does not know it is the last). Never at
/// t <= tau, except the key-crossing form's TT switch at the key image.
pub fn segment_end_cause(
    params: &ControlParams,
    plan: &SegmentPlan,
    t_s: f32,
    driven_m: f32,
    rises: &ImageErrorRises,
    crossings: &KeyCrossings,
) -> Option<SwitchCause> {
    let key_crossing = params.switch_timing == SwitchTiming::KeyCrossing;
    let by_f2 = key_crossing && params.kind == MeasurementKind::Tt;
    if by_f2 && crossings.count() >= KEY_CROSSINGS_TO_SWITCH {
        return Some(SwitchCause::KeyCrossing);
    }
    if t_s <= plan.tau_s {
        return None;
    }
    let factor = params.switch_timeout_factor;
    let by_distance = key_crossing || params.switch_timing == SwitchTiming::TaughtDistance;
    let timed_out = if by_distance && plan.taught_distance_m > 0.0 {
        driven_m > factor * plan.taught_distance_m
    } else {
        t_s > factor * plan.tau_s
    };
    if !by_f2 && rises.count() >= IMAGE_ERROR_RISES_TO_SWITCH {
        Some(SwitchCause::ImageError)
    } else if timed_out {
        Some(SwitchCause::Timeout)
    } else {
        None
    }
}

/// The route's final approach (method.md §7.16): true once the robot, `driven_m` into the last
/// segment at `v_mps`, is within the distance it needs to slow to `v_final_mps` of the
/// segment's taught distance `taught_distance_m`: the larger of the braking distance at
/// `decel_mps2`, (v^2 - v_final^2) / (2 a), and the distance of a blend over `blend_s`,
/// (v + v_final) / 2 * blend_s. False when the spacing is unknown (0) or the deceleration is not
/// positive.
pub fn final_approach_due(
    taught_distance_m: f32,
    driven_m: f32,
    v_mps: f32,
    v_final_mps: f32,
    blend_s: f32,
    decel_mps2: f32,
) -> bool {
    if !(taught_distance_m > 0.0 && decel_mps2 > 0.0) {
        return false;
    }
    let braking_m = (v_mps * v_mps - v_final_mps * v_final_mps) / (2.0 * decel_mps2);
    let blend_m = 0.5 * (v_mps + v_final_mps) * blend_s;
    let approach_m = if braking_m > blend_m {
        braking_m
    } else {
        blend_m
    };
    driven_m + approach_m >= taught_distance_m
}

#[cfg(test)]
mod tests {
    use super::*;
    use vpf_protocol::Segment;

    const NONE: KeyCrossings = KeyCrossings::new();

    fn plan(params: &ControlParams, taught_distance_m: f32) -> SegmentPlan {
        let segment = Segment {
            index: 1,
            m_ki: 0.0,
            taught_distance_m,
            rotation_rad: 0.0,
            last: false,
        };
        SegmentPlan::new(params, &segment)
    }

    #[test]
    fn rises_count_only_after_tau_and_reset_on_a_fall() {
        let mut rises = ImageErrorRises::new();
        rises.observe(10.0, true, 0.0);
        assert_eq!(rises.count(), 0, "the first measurement is no rise");
        rises.observe(11.0, false, 0.0);
        assert_eq!(rises.count(), 0, "a rise before tau does not count");
        rises.observe(12.0, true, 0.0);
        rises.observe(13.0, true, 0.0);
        assert_eq!(rises.count(), 2);
        rises.observe(13.0, true, 0.0);
        assert_eq!(rises.count(), 0, "an equal value resets");
        rises.observe(14.0, true, 0.0);
        rises.observe(12.0, true, 0.0);
        assert_eq!(rises.count(), 0, "a fall resets");
    }

    #[test]
    fn with_hysteresis_only_rises_clear_of_the_minimum_count() {
        // Noise of +-0.4 px around a falling error: with 1.5 px of hysteresis no rise counts;
        // without it two rises in a row switch.
        let noisy = [10.0, 9.2, 9.5, 9.8, 9.1, 9.4, 9.6];
        let count = |hysteresis_px: f32, values: &[f32]| {
            let mut rises = ImageErrorRises::new();
            let mut most = 0;
            for &e in values {
                rises.observe(e, true, hysteresis_px);
                most = most.max(rises.count());
            }
            most
        };
        assert_eq!(count(0.0, &noisy), 2);
        assert_eq!(count(1.5, &noisy), 0);
        // Past the key the error grows clear of its minimum (9.1): the rises count again.
        let passed = [noisy.as_slice(), &[10.0, 10.7, 11.3]].concat();
        assert_eq!(count(1.5, &passed), 2);
    }

    #[test]
    fn never_before_tau_then_rises_or_timeout() {
        let params = ControlParams::default();
        let plan = plan(&params, 0.0);
        let tau = plan.tau_s;
        let mut two = ImageErrorRises::new();
        for e in [1.0, 2.0, 3.0] {
            two.observe(e, true, 0.0);
        }
        let none = ImageErrorRises::new();
        assert!(!segment_ended(&params, &plan, tau, 0.0, &two, &NONE));
        assert!(segment_ended(&params, &plan, tau + 0.01, 0.0, &two, &NONE));
        assert!(!segment_ended(
            &params,
            &plan,
            1.09 * tau,
            0.0,
            &none,
            &NONE
        ));
        assert!(segment_ended(&params, &plan, 1.11 * tau, 0.0, &none, &NONE));
    }

    #[test]
    fn the_cause_is_the_rule_that_ended_the_segment() {
        let params = ControlParams::default();
        let straight = plan(&params, 0.0);
        let tau = straight.tau_s;
        let end = |t_s: f32, rises: &ImageErrorRises| {
            segment_end_cause(&params, &straight, t_s, 0.0, rises, &NONE)
        };
        let mut two = ImageErrorRises::new();
        for e in [1.0, 2.0, 3.0] {
            two.observe(e, true, 0.0);
        }
        let none = ImageErrorRises::new();
        assert_eq!(end(tau, &two), None, "never at t <= tau");
        assert_eq!(end(tau + 0.01, &two), Some(SwitchCause::ImageError));
        assert_eq!(end(1.05 * tau, &none), None);
        assert_eq!(end(1.11 * tau, &none), Some(SwitchCause::Timeout));
        // Both rules at once: the image error is told.
        assert_eq!(end(1.11 * tau, &two), Some(SwitchCause::ImageError));
        let taught = ControlParams {
            switch_timing: SwitchTiming::TaughtDistance,
            ..ControlParams::default()
        };
        let long = plan(&taught, 1.8);
        let by_distance = segment_end_cause(&taught, &long, 2.0 * long.tau_s, 1.99, &none, &NONE);
        assert_eq!(by_distance, Some(SwitchCause::Timeout));
        assert_eq!(SwitchCause::ImageError.name(), "image-error");
        assert_eq!(SwitchCause::RouteEnd.name(), "route-end");
    }

    #[test]
    fn taught_distance_timing_uses_the_taught_spacing() {
        let params = ControlParams {
            switch_timing: SwitchTiming::TaughtDistance,
            ..ControlParams::default()
        };
        let none = ImageErrorRises::new();
        let long = plan(&params, 1.8);
        let late_s = 2.0 * long.tau_s;
        assert!(!segment_ended(&params, &long, late_s, 1.97, &none, &NONE));
        assert!(segment_ended(&params, &long, late_s, 1.99, &none, &NONE));
        // Even far beyond the taught distance: never at t <= tau.
        assert!(!segment_ended(
            &params, &long, long.tau_s, 5.0, &none, &NONE
        ));
        // Unknown spacing: the paper's timer.
        let unknown = plan(&params, 0.0);
        assert!(segment_ended(
            &params,
            &unknown,
            1.11 * unknown.tau_s,
            0.0,
            &none,
            &NONE
        ));
    }

    fn key_crossing(kind: MeasurementKind) -> ControlParams {
        ControlParams {
            kind,
            switch_timing: SwitchTiming::KeyCrossing,
            ..ControlParams::default()
        }
    }

    /// The index and cause of the first of `measurements` `(image_error_px, f2)`, one every
    /// 0.1 s from t = 0.1 s at 1 m/s (so the distance driven is t), at which the segment ends.
    fn first_switch(
        params: &ControlParams,
        plan: &SegmentPlan,
        measurements: &[(f32, f32)],
    ) -> Option<(usize, SwitchCause)> {
        let (mut rises, mut crossings) = (ImageErrorRises::new(), KeyCrossings::new());
        for (i, &(image_error_px, f2)) in measurements.iter().enumerate() {
            let t_s = 0.1 * (i + 1) as f32;
            rises.observe(image_error_px, t_s > plan.tau_s, params.switch_rise_px);
            crossings.observe(f2);
            if let Some(cause) = segment_end_cause(params, plan, t_s, t_s, &rises, &crossings) {
                return Some((i, cause));
            }
        }
        None
    }

    /// A segment of 1.5 m at 1 m/s seen every 0.1 s: f2 from -1 to 0 at the key image (sample
    /// 14) with +-0.03 of noise (none within 0.05 m of it), and an image error that is flat and
    /// noisy (2-2.7 px) all along, as near its minimum before the key image.
    fn approach() -> [(f32, f32); 20] {
        let noise = [
            0.03, -0.02, 0.01, -0.03, 0.02, -0.01, 0.03, -0.03, 0.0, 0.02,
        ];
        let flat = [2.0, 2.4, 2.1, 2.3, 2.6, 2.0, 2.4, 2.7, 2.2, 2.5];
        let mut out = [(0.0, 0.0); 20];
        let repeated = noise.iter().zip(flat.iter()).cycle();
        for (i, (slot, (&n, &e))) in out.iter_mut().zip(repeated).enumerate() {
            let remaining_m = 1.5 - 0.1 * (i + 1) as f32;
            let f2 = -remaining_m / 1.5 + n * f32::from(u8::from(remaining_m.abs() > 0.05));
            *slot = (e, f2);
        }
        out
    }

    #[test]
    fn key_crossing_ignores_a_flat_noisy_image_error_and_switches_where_f2_reaches_0() {
        // 1 m/s and d_min 0.6 m: tau = 0.6 s, 0.9 m before the key image; the timeout far off.
        let paper = ControlParams {
            v_min_mps: 1.0,
            v_max_mps: 1.0,
            d_min_m: 0.6,
            switch_timeout_factor: 2.0,
            ..ControlParams::default()
        };
        let tt = ControlParams {
            kind: MeasurementKind::Tt,
            switch_timing: SwitchTiming::KeyCrossing,
            ..paper
        };
        let seen = approach();
        // The paper's rule: two rises of the flat error after tau end the segment well before
        // the key image (sample 14, at 1.5 m).
        let short = plan(&paper, 1.5);
        let (i_paper, cause) =
            first_switch(&paper, &short, &seen).unwrap_or((99, SwitchCause::RouteEnd));
        assert_eq!(cause, SwitchCause::ImageError);
        assert!(
            i_paper < 12,
            "the paper's rule ends early, at sample {i_paper}"
        );
        // Key crossing: the noise never brings f2 to 0 before the key; the second sample at or
        // past it ends the segment.
        let plan_tt = plan(&tt, 1.5);
        assert_eq!(
            first_switch(&tt, &plan_tt, &seen),
            Some((15, SwitchCause::KeyCrossing))
        );
    }

    #[test]
    fn key_crossing_needs_two_measurements_at_the_key_and_keeps_a_distance_backstop() {
        let tt = key_crossing(MeasurementKind::Tt);
        let long = plan(&tt, 1.8);
        let mut crossings = KeyCrossings::new();
        let none = ImageErrorRises::new();
        crossings.observe(0.01);
        assert_eq!(
            segment_end_cause(&tt, &long, 0.1, 0.1, &none, &crossings),
            None
        );
        crossings.observe(f32::NAN);
        crossings.observe(0.02);
        assert_eq!(crossings.count(), 1, "a NaN resets");
        crossings.observe(0.0);
        // At the key image, even before tau.
        assert_eq!(
            segment_end_cause(&tt, &long, 0.1, 0.1, &none, &crossings),
            Some(SwitchCause::KeyCrossing)
        );
        // Without crossings: the taught-distance timeout, after tau.
        let fresh = KeyCrossings::new();
        let late_s = 2.0 * long.tau_s;
        assert_eq!(
            segment_end_cause(&tt, &long, late_s, 1.97, &none, &fresh),
            None
        );
        assert_eq!(
            segment_end_cause(&tt, &long, late_s, 1.99, &none, &fresh),
            Some(SwitchCause::Timeout)
        );
        // TT ignores the image-error rises in this form.
        let mut two = ImageErrorRises::new();
        for e in [1.0, 2.0, 3.0] {
            two.observe(e, true, 0.0);
        }
        assert_eq!(
            segment_end_cause(&tt, &long, late_s, 1.0, &two, &fresh),
            None
        );
        // EG has no f2: the image-error rule stays, and f2 is not looked at.
        let eg = key_crossing(MeasurementKind::Eg);
        let plan_eg = plan(&eg, 1.8);
        assert_eq!(
            segment_end_cause(&eg, &plan_eg, late_s, 1.0, &two, &fresh),
            Some(SwitchCause::ImageError)
        );
        assert_eq!(
            segment_end_cause(&eg, &plan_eg, 0.1, 0.1, &none, &crossings),
            None
        );
        assert_eq!(SwitchCause::KeyCrossing.name(), "key-crossing");
    }

    #[test]
    fn the_final_approach_begins_where_the_robot_needs_the_rest_of_the_span_to_slow_down() {
        // 0.4 to 0.2 m/s: braking at 0.8 m/s^2 takes 0.075 m, a blend over 1 s 0.3 m.
        assert!(!final_approach_due(1.5, 1.19, 0.4, 0.2, 1.0, 0.8));
        assert!(final_approach_due(1.5, 1.21, 0.4, 0.2, 1.0, 0.8));
        // Without a blend the braking distance counts.
        assert!(!final_approach_due(1.5, 1.42, 0.4, 0.2, 0.0, 0.8));
        assert!(final_approach_due(1.5, 1.43, 0.4, 0.2, 0.0, 0.8));
        // Unknown spacing or no deceleration: never.
        assert!(!final_approach_due(0.0, 5.0, 0.4, 0.2, 1.0, 0.8));
        assert!(!final_approach_due(1.5, 5.0, 0.4, 0.2, 1.0, 0.0));
        assert!(!final_approach_due(f32::NAN, 5.0, 0.4, 0.2, 1.0, 0.8));
    }
}
