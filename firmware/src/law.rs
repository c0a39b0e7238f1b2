//! The formulas of the control law (method.md §4; paper (11)-(18)), in `f32`.

use core::f32::consts::{FRAC_PI_2, PI};

use libm::{atanf, expf, fabsf, tanhf};
use vpf_protocol::{ControlMode, ControlParams, Feedforward, Segment};

use crate::float::max_f32;
use crate::smooth::smoothstep;

/// (16): translational speed of a segment from its key-image curvature `m_ki`.
/// v = (v_max + v_min)/2 + (v_max - v_min)/2 tanh(pi/2 - |m_ki / d_min| / sigma).
pub fn speed_mps(v_min_mps: f32, v_max_mps: f32, d_min_m: f32, sigma: f32, m_ki: f32) -> f32 {
    let mid_mps = 0.5 * (v_max_mps + v_min_mps);
    let half_span_mps = 0.5 * (v_max_mps - v_min_mps);
    mid_mps + half_span_mps * tanhf(FRAC_PI_2 - fabsf(m_ki / d_min_m) / sigma)
}

/// (17): feedforward rotational speed omega_bar = k_m v m_ki / d_min (k_m < 0).
pub fn omega_bar_radps(k_m: f32, v_mps: f32, m_ki: f32, d_min_m: f32) -> f32 {
    k_m * v_mps * m_ki / d_min_m
}

/// Feedforward curvature omega_bar / v [1/m] of a segment.
/// `PaperKm`: k_m m_ki / d_min (17). `TaughtArc`: an arc through keys i-1 and i turns by
/// 2 atan(m_ki) (the chord's bearing is half the turn, method.md §3.3) over the taught distance s_i,
/// so the curvature is -2 atan(m_ki) / s_i (left turns have m_ki < 0). `KeyRotation`: the
/// estimated key-to-key heading change over s_i, dphi_i / s_i. Both fall back to (17) when s_i
/// is not a positive number.
pub fn curvature_ff_per_m(params: &ControlParams, segment: &Segment) -> f32 {
    curvature_from_rotation(params, segment, ff_rotation_rad(params, segment))
}

/// [`curvature_ff_per_m`] given the segment's [`ff_rotation_rad`] (computed once per segment).
fn curvature_from_rotation(
    params: &ControlParams,
    segment: &Segment,
    rotation_rad: Option<f32>,
) -> f32 {
    match rotation_rad {
        Some(rotation_rad) => rotation_rad / segment.taught_distance_m,
        None => params.k_m * segment.m_ki / params.d_min_m,
    }
}

/// The heading change the feedforward turns over a segment [rad] in the two taught forms
/// (`TaughtArc`: 2 atan(-m_ki); `KeyRotation`: the estimated dphi_i); `None` for the paper's
/// (17) or when the taught distance is unknown. The taught feedforward spends this rotation over
/// the taught distance ([`crate::feedforward`]), so its blending does not change the total turn.
pub fn ff_rotation_rad(params: &ControlParams, segment: &Segment) -> Option<f32> {
    if segment.taught_distance_m <= 0.0 {
        return None;
    }
    match params.feedforward {
        Feedforward::PaperKm => None,
        Feedforward::TaughtArc => Some(-2.0 * atanf(segment.m_ki)),
        Feedforward::KeyRotation | Feedforward::KeyRotationRamp => Some(segment.rotation_rad),
    }
}

/// The FF+RT weight of the RT term in (15) at a path `deviation` [-] (method.md §4).
///
/// The paper's k_t is fixed: a weak k_t (0.1) scales the whole of omega_t, the reference's own
/// turn m_d'/f2 as well as the feedback k zeta / f2, so a segment removes only a small part of a
/// deviation and, as the reference restarts at each switch (zeta = 0), the rest is carried over
/// as a heading error: the approach to the path is a slowly damped oscillation over segments.
/// With `k_t_recovery_deviation` = D > 0 the weight rises from k_t to 1 (full RT) as the
/// deviation goes from D/2 to D (a smoothstep); the controller passes the larger of
/// |m(0) - m_ki| (on the path m(0) is about m_ki, method.md §3.3) and |zeta|. 0 (or a non-finite D),
/// and RT mode, keep k_t.
pub fn scheduled_k_t(params: &ControlParams, deviation: f32) -> f32 {
    let full = params.k_t_recovery_deviation;
    let enabled = full > 0.0 && full.is_finite();
    if params.mode == ControlMode::Rt || !enabled {
        return params.k_t;
    }
    let w = smoothstep(0.5 * full, full, fabsf(deviation));
    params.k_t + (1.0 - params.k_t) * w
}

/// Curvature ramp of a `KeyRotationRamp` span [1/m] (0 for the other forms): the change of a linear curvature profile
/// c(u) = c_i + r (u - 1/2) (u = distance fraction of s_i) from the span's start to its end.
/// It keeps the total turn dphi_i and matches the chord bearing b = atan(-m_ki) of key i from key
/// i-1 (method.md §3.3): to first order b = mean heading = dphi_i / 2 - r s_i / 12, so
/// r = 12 (dphi_i / 2 - b) / s_i. A turn that starts late in the span (a straight then an arc) has
/// b < dphi_i / 2 and ramps up. Limited to |r| <= 2 |c_i| so the profile never turns the other way.
pub fn ff_ramp_per_m(params: &ControlParams, segment: &Segment, mean_per_m: f32) -> f32 {
    let known = segment.taught_distance_m > 0.0;
    if params.feedforward != Feedforward::KeyRotationRamp || !known {
        return 0.0;
    }
    let bearing_rad = atanf(-segment.m_ki);
    let ramp = 12.0 * (0.5 * segment.rotation_rad - bearing_rad) / segment.taught_distance_m;
    let limit = 2.0 * fabsf(mean_per_m);
    if ramp.is_finite() {
        ramp.clamp(-limit, limit)
    } else {
        0.0
    }
}

/// (18): segment time tau = d_min / v.
pub fn tau_s(d_min_m: f32, v_mps: f32) -> f32 {
    d_min_m / v_mps
}

/// Lower bound of the EG distance estimate as a fraction of d_min ([`eg_distance_m`]).
pub const EG_DISTANCE_FLOOR_FRACTION: f32 = 0.2;

/// The firmware's estimate of the distance d to the target for EG (f1 = f1_times_d / d, method.md §3.1):
/// d_hat = max(d_seg - s, 0.2 d_min), with s the distance driven since the switch (integrated from
/// the commanded v) and d_seg the taught key-to-key distance when known, else d_min. At a switch
/// the robot is about one key spacing (>= d_min) from the target, so d_seg - s is the remaining
/// distance (conservative when d_seg = d_min); the floor keeps f1 bounded near the target.
pub fn eg_distance_m(d_min_m: f32, taught_distance_m: f32, driven_m: f32) -> f32 {
    let d_seg_m = if taught_distance_m > 0.0 {
        taught_distance_m
    } else {
        d_min_m
    };
    max_f32(d_seg_m - driven_m, EG_DISTANCE_FLOOR_FRACTION * d_min_m)
}

/// What a segment of the plan asks for, from the parameters and its `m_ki` (Algorithm 1, off-line part).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentPlan {
    /// Key-image curvature m_ki of the segment (method.md §3.3) [-].
    pub m_ki: f32,
    /// Translational speed (16) [m/s].
    pub v_mps: f32,
    /// Time to reach d_min (18) [s].
    pub tau_s: f32,
    /// RT gain k = k_times_tau / tau [1/s].
    pub k: f32,
    /// Feedforward rotational speed at the segment's v [rad/s]: (17) for `PaperKm`, the
    /// taught curvature times v for the taught forms (used in FF+RT only; the controller
    /// evaluates it every tick at the smoothed v).
    pub omega_bar_radps: f32,
    /// Taught key-to-key distance s_i [m] (0 when unknown).
    pub taught_distance_m: f32,
    /// Heading change the feedforward turns over the segment ([`ff_rotation_rad`]) [rad].
    pub ff_rotation_rad: Option<f32>,
    /// Feedforward curvature omega_bar / v [1/m] ([`curvature_ff_per_m`]): for the taught forms
    /// the controller multiplies it by the current v (and, with `feedforward_blend`, blends it
    /// between segments).
    pub curvature_ff_per_m: f32,
}

impl SegmentPlan {
    /// The plan of `segment` ((16), (17), (18), k = k_times_tau / tau).
    pub fn new(params: &ControlParams, segment: &Segment) -> Self {
        let m_ki = segment.m_ki;
        let v_mps = speed_mps(
            params.v_min_mps,
            params.v_max_mps,
            params.d_min_m,
            params.sigma,
            m_ki,
        );
        let tau_s = tau_s(params.d_min_m, v_mps);
        let rotation_rad = ff_rotation_rad(params, segment);
        let curvature = curvature_from_rotation(params, segment, rotation_rad);
        let omega_bar_radps = match rotation_rad {
            Some(_) => curvature * v_mps,
            None => omega_bar_radps(params.k_m, v_mps, m_ki, params.d_min_m),
        };
        Self {
            m_ki,
            v_mps,
            tau_s,
            k: params.k_times_tau / tau_s,
            omega_bar_radps,
            taught_distance_m: segment.taught_distance_m,
            ff_rotation_rad: rotation_rad,
            curvature_ff_per_m: curvature,
        }
    }
}

/// The reference (13) and its time derivative at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// m_d(t) [-].
    pub m_d: f32,
    /// m_d'(t) [1/s].
    pub m_d_dot: f32,
}

/// Duration of the reference (13) over the `span_s` from its start to tau: the paper's full span,
/// or `reference_fraction` of it (values outside (0, 1] or non-finite give the paper's span).
pub fn reference_duration_s(params: &ControlParams, span_s: f32) -> f32 {
    let a = params.reference_fraction;
    if a > 0.0 && a < 1.0 {
        a * span_s
    } else {
        span_s
    }
}

/// (12): the rate of the measurement, m' = f1 v + f2 omega (TT: f1 = 0, (10)).
pub fn m_rate(f1: f32, f2: f32, v_mps: f32, omega_radps: f32) -> f32 {
    f1 * v_mps + f2 * omega_radps
}

/// True when `measurement_filter_s` turns the measurement filter on (a positive finite time).
pub fn filter_enabled(filter_s: f32) -> bool {
    filter_s > 0.0 && filter_s.is_finite()
}

/// Correction gain of the measurement filter for a measurement `dt_s` after the previous one:
/// 1 - exp(-dt / T), T = `filter_s` (1 when the filter is off: the raw measurement).
///
/// The filter predicts m between measurements with (12) and moves the prediction towards each
/// new measurement by this gain: for white noise and a fixed frame period its error follows the
/// measurement with time constant T, while the model-driven part of m' has no lag.
pub fn filter_gain(dt_s: f32, filter_s: f32) -> f32 {
    if !filter_enabled(filter_s) {
        return 1.0;
    }
    let g = 1.0 - expf(-max_f32(dt_s, 0.0) / filter_s);
    if g.is_finite() {
        g
    } else {
        1.0
    }
}

/// (13): m_d(t) = m(0)/2 (1 + cos(pi t / tau)) and m_d'(t) = -(pi m(0) / (2 tau)) sin(pi t / tau)
/// for 0 <= t <= tau, both 0 after tau (and for tau <= 0). t < 0 is taken as 0. Sine and cosine
/// in f32 ([`crate::trig`], within 3e-7).
pub fn reference(m0: f32, t_s: f32, tau_s: f32) -> Reference {
    if tau_s <= 0.0 || t_s > tau_s {
        return Reference {
            m_d: 0.0,
            m_d_dot: 0.0,
        };
    }
    let phase = PI * max_f32(t_s, 0.0) / tau_s;
    let (sin_phase, cos_phase) = crate::trig::sin_cos(phase);
    Reference {
        m_d: 0.5 * m0 * (1.0 + cos_phase),
        m_d_dot: -(PI * m0 / (2.0 * tau_s)) * sin_phase,
    }
}

/// (11): the tracking error zeta = m - m_d.
pub fn zeta(m: f32, m_d: f32) -> f32 {
    m - m_d
}

/// (14): omega_t = -(f1/f2) v + (m_d' - k zeta)/f2, with zeta = m - m_d (11).
/// The caller keeps f2 away from 0 (singularity guard); a non-finite result is returned as 0.
pub fn omega_t_radps(f1: f32, f2: f32, v_mps: f32, zeta: f32, m_d_dot: f32, k: f32) -> f32 {
    let omega = (-f1 * v_mps + m_d_dot - k * zeta) / f2;
    if omega.is_finite() {
        omega
    } else {
        0.0
    }
}

/// (15): omega = k_t omega_t + omega_bar in FF+RT; RT is omega_t alone (k_t = 1, omega_bar = 0).
pub fn omega_radps(mode: ControlMode, k_t: f32, omega_t_radps: f32, omega_bar_radps: f32) -> f32 {
    match mode {
        ControlMode::Rt => omega_t_radps,
        ControlMode::FfRt => k_t * omega_t_radps + omega_bar_radps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segment(m_ki: f32, taught_distance_m: f32, rotation_rad: f32) -> Segment {
        Segment {
            index: 1,
            m_ki,
            taught_distance_m,
            rotation_rad,
            last: false,
        }
    }

    #[test]
    fn straight_segment_drives_near_v_max() {
        let p = ControlParams::default();
        let plan = SegmentPlan::new(&p, &segment(0.0, 0.0, 0.0));
        // tanh(pi/2) = 0.917: v = 0.3 + 0.1 * 0.917.
        assert!((plan.v_mps - 0.391_715_2).abs() < 1e-6);
        assert_eq!(plan.omega_bar_radps, 0.0);
        assert!((plan.tau_s * plan.v_mps - p.d_min_m).abs() < 1e-6);
        assert!((plan.k * plan.tau_s - 12.5).abs() < 1e-5);
    }

    #[test]
    fn taught_arc_feedforward_reproduces_the_arc_curvature() {
        // Keys 1.5 m of arc apart on a left turn of radius 4 m: the heading turns by L/R, the
        // chord's bearing in key i-1's frame is half of it, to the left (t_x < 0).
        let (radius_m, arc_m) = (4.0_f32, 1.5_f32);
        let m_ki = -libm::tanf(0.5 * arc_m / radius_m);
        let p = ControlParams {
            feedforward: Feedforward::TaughtArc,
            ..ControlParams::default()
        };
        let plan = SegmentPlan::new(&p, &segment(m_ki, arc_m, 0.0));
        assert!((plan.curvature_ff_per_m - 1.0 / radius_m).abs() < 1e-6);
        assert!((plan.omega_bar_radps - plan.v_mps / radius_m).abs() < 1e-6);
        // The key rotation form gives the same on an arc.
        let p_rot = ControlParams {
            feedforward: Feedforward::KeyRotation,
            ..p
        };
        let turn_rad = arc_m / radius_m;
        let rot = SegmentPlan::new(&p_rot, &segment(m_ki, arc_m, turn_rad));
        assert!((rot.curvature_ff_per_m - 1.0 / radius_m).abs() < 1e-6);
        // Unknown taught distance: the paper's (17).
        let fallback = SegmentPlan::new(&p, &segment(m_ki, 0.0, turn_rad));
        assert!((fallback.curvature_ff_per_m - p.k_m * m_ki / p.d_min_m).abs() < 1e-7);
    }

    #[test]
    fn eg_distance_uses_the_taught_spacing_and_a_floor() {
        assert!((eg_distance_m(1.4, 1.6, 0.5) - 1.1).abs() < 1e-6);
        assert!((eg_distance_m(1.4, 0.0, 0.5) - 0.9).abs() < 1e-6);
        assert!((eg_distance_m(1.4, 1.6, 5.0) - 0.28).abs() < 1e-6);
    }

    #[test]
    fn omega_t_gives_first_order_error_dynamics() {
        // (12) with (14): zeta' = f1 v + f2 omega_t - m_d' = -k zeta.
        let (f1, f2, v, zeta, m_d_dot, k) = (0.3, -0.7, 0.35, 0.02, -0.01, 3.5);
        let w = omega_t_radps(f1, f2, v, zeta, m_d_dot, k);
        let zeta_dot = f1 * v + f2 * w - m_d_dot;
        assert!((zeta_dot + k * zeta).abs() < 1e-6);
        assert_eq!(omega_t_radps(0.0, 0.0, 0.3, 0.0, 0.0, 1.0), 0.0);
    }

    #[test]
    fn k_t_rises_to_one_with_the_path_deviation() {
        let p = ControlParams {
            mode: ControlMode::FfRt,
            k_t: 0.1,
            k_t_recovery_deviation: 0.2,
            ..ControlParams::default()
        };
        // On the path and below D/2: the paper's k_t.
        assert_eq!(scheduled_k_t(&p, 0.0), 0.1);
        assert_eq!(scheduled_k_t(&p, 0.09), 0.1);
        // At 0.75 D: halfway to 1, either sign.
        assert!((scheduled_k_t(&p, 0.15) - 0.55).abs() < 1e-6);
        assert!((scheduled_k_t(&p, -0.15) - 0.55).abs() < 1e-6);
        // At and beyond D: full RT.
        assert_eq!(scheduled_k_t(&p, 0.5), 1.0);
        // Off (0 or NaN), and RT mode: unchanged.
        for off in [0.0, f32::NAN] {
            let q = ControlParams {
                k_t_recovery_deviation: off,
                ..p
            };
            assert_eq!(scheduled_k_t(&q, 0.5), 0.1);
        }
        let rt = ControlParams {
            mode: ControlMode::Rt,
            k_t: 1.0,
            ..p
        };
        assert_eq!(scheduled_k_t(&rt, 0.5), 1.0);
    }

    #[test]
    fn ramp_matches_the_chord_bearing_of_a_late_turn() {
        let p = ControlParams {
            feedforward: Feedforward::KeyRotationRamp,
            ..ControlParams::default()
        };
        // An arc (bearing = half the turn): no ramp.
        let (radius_m, arc_m) = (4.0_f32, 1.5_f32);
        let turn_rad = arc_m / radius_m;
        let arc = segment(-libm::tanf(0.5 * turn_rad), arc_m, turn_rad);
        assert!(ff_ramp_per_m(&p, &arc, turn_rad / arc_m).abs() < 1e-5);
        // 0.55 m straight then 0.93 m of a 2 m arc (the paper loop's U-turn entry): the chord
        // bearing is below half the turn, so the curvature ramps up; the exact profile (0 then
        // 0.5 1/m) has the same mean and a ramp of about 0.7 1/m, within the 2 |c| limit.
        let (straight_m, arc2_m, r2_m) = (0.55_f32, 0.93_f32, 2.0_f32);
        let turn2_rad = arc2_m / r2_m;
        let x_m = straight_m + r2_m * libm::sinf(turn2_rad);
        let y_m = r2_m * (1.0 - libm::cosf(turn2_rad));
        let late = segment(-y_m / x_m, straight_m + arc2_m, turn2_rad);
        let mean = turn2_rad / (straight_m + arc2_m);
        let ramp = ff_ramp_per_m(&p, &late, mean);
        assert!(ramp > 0.6 && ramp < 0.8, "{ramp}");
        assert!(ramp <= 2.0 * mean);
        // Other forms and an unknown distance: no ramp.
        let plain = ControlParams {
            feedforward: Feedforward::KeyRotation,
            ..p
        };
        assert_eq!(ff_ramp_per_m(&plain, &late, mean), 0.0);
        assert_eq!(ff_ramp_per_m(&p, &segment(-0.1, 0.0, 0.5), mean), 0.0);
    }

    #[test]
    fn filter_gain_is_one_minus_exp_and_one_when_off() {
        assert!((filter_gain(0.1, 0.1) - (1.0 - (-1.0f32).exp())).abs() < 1e-6);
        assert!((filter_gain(1.0 / 30.0, 0.1) - 0.283_469).abs() < 1e-5);
        assert_eq!(filter_gain(0.0, 0.1), 0.0);
        for off in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert_eq!(filter_gain(0.03, off), 1.0);
        }
        assert!((m_rate(0.5, -0.8, 0.3, 0.2) - (0.15 - 0.16)).abs() < 1e-7);
    }

    #[test]
    fn reference_fraction_shortens_the_reference() {
        let p = ControlParams::default();
        assert_eq!(reference_duration_s(&p, 4.0), 4.0);
        let short = ControlParams {
            reference_fraction: 0.6,
            ..p
        };
        assert!((reference_duration_s(&short, 4.0) - 2.4).abs() < 1e-6);
        for bad in [0.0, -1.0, 1.5, f32::NAN] {
            let q = ControlParams {
                reference_fraction: bad,
                ..p
            };
            assert_eq!(reference_duration_s(&q, 4.0), 4.0);
        }
    }

    #[test]
    fn rt_mode_ignores_feedforward() {
        assert_eq!(omega_radps(ControlMode::Rt, 0.1, 0.5, 2.0), 0.5);
        assert!((omega_radps(ControlMode::FfRt, 0.1, 0.5, 2.0) - 2.05).abs() < 1e-6);
    }
}
