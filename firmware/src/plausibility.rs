//! Plausibility ranges of every value the host sends: the one place that says which finite
//! values a robot can mean. A `Configure` outside them is refused with a [`ConfigError`] naming
//! the field, a `Segment` outside is refused by the plan ([`PlanError::OutOfRange`]) and a
//! `Measurement` outside is [`crate::MeasurementUse::Invalid`]; NaN and infinities are outside
//! every range. Inside them the law's arithmetic stays finite in `f32` (the bounds multiply to
//! well below `f32::MAX`), and the controller's output check ([`crate::controller`]) is the
//! backstop for anything else.
//!
//! Integer fields need no range beyond what the protocol already enforces: `tick_hz` has
//! [`crate::config::TICK_HZ_RANGE`], the timeouts [`TIMEOUT_MS_MAX`]; sequence numbers, indices,
//! inlier counts and `age_us` are meaningful at any value (order, contiguity and the measurement
//! timeout are checked where they are used).
//!
//! The built-in scenarios stay far inside every bound: on the paper's routes the valid
//! measurements have |m| <= 1.3, |f2| <= 2, |f1 d| <= 1.4 and image errors <= 350 px, and the
//! segments |m_ki| <= 0.64, taught spacings 1.37-2.02 m and |rotation| <= 1 rad; only the noise
//! sweep up to 3 px produces rare valid estimates with |m| up to 80 and |f2| up to 270, which the
//! measurement bounds keep.

use core::f32::consts::PI;

use vpf_protocol::{ControlParams, Measurement, Segment};

use crate::config::ConfigError;
use crate::plan::PlanError;

/// A closed range [min, max] of one `f32` field (NaN is outside every range).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Smallest plausible value.
    pub min: f32,
    /// Largest plausible value.
    pub max: f32,
}

impl Range {
    /// [min, max].
    pub const fn new(min: f32, max: f32) -> Self {
        Self { min, max }
    }

    /// [-limit, limit].
    pub const fn symmetric(limit: f32) -> Self {
        Self {
            min: -limit,
            max: limit,
        }
    }

    /// True for a value within the range (false for NaN).
    pub fn contains(&self, value: f32) -> bool {
        self.min <= value && value <= self.max
    }
}

/// One checked `ControlParams` field: its name (drive fields as `drive.<name>`), how to read it
/// and its range.
#[derive(Clone, Copy, Debug)]
pub struct ConfigRange {
    /// The field as named in [`ConfigError`].
    pub field: &'static str,
    /// Reads the field.
    pub value: fn(&ControlParams) -> f32,
    /// Its plausible values.
    pub range: Range,
}

const fn config(
    field: &'static str,
    value: fn(&ControlParams) -> f32,
    min: f32,
    max: f32,
) -> ConfigRange {
    ConfigRange {
        field,
        value,
        range: Range::new(min, max),
    }
}

/// Plausible `ControlParams` (units in the field names; the reason beside each).
pub const CONFIG_RANGES: [ConfigRange; 21] = [
    // A wheeled robot following taught images: below 1 cm/s no key is reached within a
    // timeout, above 10 m/s the camera rate cannot follow the route.
    config("v_min_mps", |p| p.v_min_mps, 0.01, 10.0),
    config("v_max_mps", |p| p.v_max_mps, 0.01, 10.0),
    // Key-image spacing: 5 cm (a desk robot) to 100 m (an outdoor route).
    config("d_min_m", |p| p.d_min_m, 0.05, 100.0),
    // tanh spread of (16): below 1e-3 (16) is a step, above 100 v is constant.
    config("sigma", |p| p.sigma, 1.0e-3, 100.0),
    // Feedforward factor of (17): the rule -2 d_min / s gives -2 for s = d_min, -100 for s = d_min / 50.
    config("k_m", |p| p.k_m, -100.0, 100.0),
    // RT weight of (15): 0.003-1 in the paper; more than 10x the RT term is no weight.
    config("k_t", |p| p.k_t, 0.0, 10.0),
    // A path deviation in units of m: the measurement bound.
    config(
        "k_t_recovery_deviation",
        |p| p.k_t_recovery_deviation,
        0.0,
        MEASUREMENT_M_LIMIT,
    ),
    // A fraction of the time to tau.
    config("reference_fraction", |p| p.reference_fraction, 0.0, 1.0),
    // Filter time constant: up to a minute (longer is a filter that never follows).
    config(
        "measurement_filter_s",
        |p| p.measurement_filter_s,
        0.0,
        60.0,
    ),
    // k tau of (14): 12.5 in the paper; 1e3 makes k a thousand times 1/tau.
    config("k_times_tau", |p| p.k_times_tau, 1.0e-3, 1.0e3),
    // |f2| guard: below 1e-3 omega_t = .../f2 may grow 1000-fold; above 10 RT never acts.
    config("f2_guard", |p| p.f2_guard, 1.0e-3, 10.0),
    // Fractions of tau.
    config("rt_fade_fraction", |p| p.rt_fade_fraction, 0.0, 1.0),
    config("rt_fade_in_fraction", |p| p.rt_fade_in_fraction, 0.0, 1.0),
    // Timeout of a segment in units of tau or s_i: 1.1 in the paper.
    config(
        "switch_timeout_factor",
        |p| p.switch_timeout_factor,
        1.0,
        100.0,
    ),
    // An image error difference: the image error bound.
    config(
        "switch_rise_px",
        |p| p.switch_rise_px,
        0.0,
        IMAGE_ERROR_PX_MAX,
    ),
    // v sigmoid: 1 ms to a minute.
    config("v_transition_s", |p| p.v_transition_s, 1.0e-3, 60.0),
    // Wheels of 1 mm to 1 m radius.
    config(
        "drive.wheel_radius_m",
        |p| p.drive.wheel_radius_m,
        1.0e-3,
        1.0,
    ),
    // Track of 1 cm to 10 m.
    config("drive.track_width_m", |p| p.drive.track_width_m, 0.01, 10.0),
    // Wheel speed: 0.01 rad/s to 1e4 rad/s (about 95 000 rpm, a motor shaft, not a wheel).
    config(
        "drive.max_wheel_radps",
        |p| p.drive.max_wheel_radps,
        0.01,
        1.0e4,
    ),
    // Wheel acceleration: 0.01 rad/s^2 to 1e5 rad/s^2.
    config(
        "drive.max_wheel_accel_radps2",
        |p| p.drive.max_wheel_accel_radps2,
        0.01,
        1.0e5,
    ),
    // Emergency deceleration after a link loss: the same range.
    config(
        "drive.link_loss_decel_radps2",
        |p| p.drive.link_loss_decel_radps2,
        0.01,
        1.0e5,
    ),
];

/// Longest accepted `measurement_timeout_ms`, `measurement_stop_ms` and `link_timeout_ms` [ms]:
/// a minute; a robot that drives blind or unheard for longer is not supervised.
pub const TIMEOUT_MS_MAX: u32 = 60_000;

/// |m| of a measurement [-]: about 1 on the paper's routes (m is close to a tangent of the bearing
/// of the target for TT, the epipole for EG); the estimator's outliers under 3 px noise reach 80 and
/// are still taken, as the paper's law takes them. 1e3 is a bearing within 0.06 deg of 90 deg.
pub const MEASUREMENT_M_LIMIT: f32 = 1.0e3;

/// Largest image error (19) [px]: a mean pixel distance above 1e5 px is no camera's.
pub const IMAGE_ERROR_PX_MAX: f32 = 1.0e5;

/// Plausible m of a measurement [-].
pub const MEASUREMENT_M: Range = Range::symmetric(MEASUREMENT_M_LIMIT);
/// Plausible f2 [-]: TT's T223/T232 is about 1 on the path, EG's 1/cos^2 is 100 at 84 deg; the
/// noise sweep's outliers reach 270.
pub const MEASUREMENT_F2: Range = Range::symmetric(1.0e3);
/// Plausible f1 d [-]: EG's sin/cos^2 is 99 at 84 deg (0 for TT).
pub const MEASUREMENT_F1_TIMES_D: Range = Range::symmetric(1.0e3);
/// Plausible image error [px].
pub const MEASUREMENT_IMAGE_ERROR_PX: Range = Range::new(0.0, IMAGE_ERROR_PX_MAX);

/// Plausible m_ki of a segment [-]: the tangent of key i's bearing from key i-1; 10 is 84 deg,
/// sharper than a taught path turns between two keys (the paper's routes: |m_ki| <= 0.6).
pub const SEGMENT_M_KI: Range = Range::symmetric(10.0);
/// Plausible known taught distance [m] (0 means unknown): 1 cm to 1 km between two keys.
pub const SEGMENT_TAUGHT_DISTANCE_M: Range = Range::new(0.01, 1000.0);
/// Plausible heading change between two keys [rad]: a half turn either way.
pub const SEGMENT_ROTATION_RAD: Range = Range::symmetric(PI);

/// The first `ControlParams` field outside its plausible range, as a [`ConfigError`]
/// (`NotFinite`, `BelowMinimum` or `AboveMaximum`).
pub fn check_config(p: &ControlParams) -> Result<(), ConfigError> {
    for entry in &CONFIG_RANGES {
        let value = (entry.value)(p);
        let field = entry.field;
        if !value.is_finite() {
            return Err(ConfigError::NotFinite { field, value });
        }
        if value < entry.range.min {
            let min = entry.range.min;
            return Err(ConfigError::BelowMinimum { field, value, min });
        }
        if value > entry.range.max {
            let max = entry.range.max;
            return Err(ConfigError::AboveMaximum { field, value, max });
        }
    }
    for (field, timeout_ms) in [
        ("measurement_timeout_ms", p.measurement_timeout_ms),
        ("measurement_stop_ms", p.measurement_stop_ms),
        ("link_timeout_ms", p.link_timeout_ms),
    ] {
        if timeout_ms > TIMEOUT_MS_MAX {
            return Err(ConfigError::AboveMaximum {
                field,
                value: timeout_ms as f32,
                max: TIMEOUT_MS_MAX as f32,
            });
        }
    }
    Ok(())
}

/// The first `Segment` field outside its plausible range, as [`PlanError::OutOfRange`].
pub fn check_segment(s: &Segment) -> Result<(), PlanError> {
    let out = |field| Err(PlanError::OutOfRange { field });
    if !SEGMENT_M_KI.contains(s.m_ki) {
        return out("m_ki");
    }
    let unknown_distance = s.taught_distance_m == 0.0;
    if !unknown_distance && !SEGMENT_TAUGHT_DISTANCE_M.contains(s.taught_distance_m) {
        return out("taught_distance_m");
    }
    if !SEGMENT_ROTATION_RAD.contains(s.rotation_rad) {
        return out("rotation_rad");
    }
    Ok(())
}

/// True when every float of a measurement is within its plausible range.
pub fn measurement_plausible(m: &Measurement) -> bool {
    MEASUREMENT_M.contains(m.m)
        && MEASUREMENT_F2.contains(m.f2)
        && MEASUREMENT_F1_TIMES_D.contains(m.f1_times_d)
        && MEASUREMENT_IMAGE_ERROR_PX.contains(m.image_error_px)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_plausible_and_every_range_is_ordered() {
        assert_eq!(check_config(&ControlParams::default()), Ok(()));
        for entry in &CONFIG_RANGES {
            let default = (entry.value)(&ControlParams::default());
            assert!(entry.range.contains(default), "{}", entry.field);
            assert!(entry.range.min <= entry.range.max, "{}", entry.field);
        }
        assert!(!MEASUREMENT_M.contains(f32::NAN));
    }
}
