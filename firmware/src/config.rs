//! Validation of `Configure` parameters: a controller only ever runs with a set that passes
//! (the method's rules here, the plausibility ranges in [`crate::plausibility`]).

use vpf_protocol::{ControlMode, ControlParams};

use crate::plausibility::{check_config, CONFIG_RANGES};

/// Slowest and fastest accepted controller rate [Hz].
pub const TICK_HZ_RANGE: core::ops::RangeInclusive<u16> = 20..=1000;

/// Which parameter of a `Configure` is out of range, and by which rule. Each variant names the
/// field (as in [`ControlParams`], drive fields as `drive.<name>`) and carries its value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConfigError {
    /// The float parameter `field` is NaN or infinite.
    NotFinite {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f32,
    },
    /// `tick_hz` is outside [`TICK_HZ_RANGE`].
    TickRate {
        /// The rejected rate [Hz].
        tick_hz: u16,
    },
    /// `field` must be > 0.
    NotPositive {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f32,
    },
    /// `field` must be >= 0.
    Negative {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f32,
    },
    /// `field` must be <= `max`.
    AboveMaximum {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f32,
        /// The largest value accepted.
        max: f32,
    },
    /// `field` must be >= `min` (`switch_timeout_factor` >= 1: never switch before tau).
    BelowMinimum {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f32,
        /// The smallest value accepted.
        min: f32,
    },
    /// `v_min_mps` must be <= `v_max_mps` (16).
    SpeedOrder {
        /// The lower speed [m/s].
        v_min_mps: f32,
        /// The upper speed [m/s].
        v_max_mps: f32,
    },
    /// FF+RT needs `k_m` < 0 (17).
    FeedforwardSign {
        /// The rejected factor.
        k_m: f32,
    },
    /// `rt_fade_fraction` + `rt_fade_in_fraction` must be <= 1 (the fades must not overlap).
    FadeSum {
        /// `rt_fade_fraction`.
        fade_out: f32,
        /// `rt_fade_in_fraction`.
        fade_in: f32,
    },
    /// The timeout `field` [ms] must be > 0.
    ZeroTimeout {
        /// The parameter.
        field: &'static str,
    },
    /// `Configure` is only accepted while not running.
    WhileRunning,
}

impl ConfigError {
    /// The parameter the error is about (`None` for [`ConfigError::WhileRunning`]).
    pub fn field(&self) -> Option<&'static str> {
        match *self {
            ConfigError::NotFinite { field, .. }
            | ConfigError::NotPositive { field, .. }
            | ConfigError::Negative { field, .. }
            | ConfigError::AboveMaximum { field, .. }
            | ConfigError::BelowMinimum { field, .. }
            | ConfigError::ZeroTimeout { field } => Some(field),
            ConfigError::TickRate { .. } => Some("tick_hz"),
            ConfigError::SpeedOrder { .. } => Some("v_min_mps"),
            ConfigError::FeedforwardSign { .. } => Some("k_m"),
            ConfigError::FadeSum { .. } => Some("rt_fade_in_fraction"),
            ConfigError::WhileRunning => None,
        }
    }
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            ConfigError::NotFinite { field, value } => {
                write!(f, "{field} = {value} must be a finite number")
            }
            ConfigError::TickRate { tick_hz } => write!(
                f,
                "tick_hz = {tick_hz} must be in {}..={}",
                TICK_HZ_RANGE.start(),
                TICK_HZ_RANGE.end()
            ),
            ConfigError::NotPositive { field, value } => write!(f, "{field} = {value} must be > 0"),
            ConfigError::Negative { field, value } => write!(f, "{field} = {value} must be >= 0"),
            ConfigError::AboveMaximum { field, value, max } => {
                write!(f, "{field} = {value} must be <= {max}")
            }
            ConfigError::BelowMinimum { field, value, min } => {
                write!(f, "{field} = {value} must be >= {min}")
            }
            ConfigError::SpeedOrder {
                v_min_mps,
                v_max_mps,
            } => write!(
                f,
                "v_min_mps = {v_min_mps} must be <= v_max_mps = {v_max_mps}"
            ),
            ConfigError::FeedforwardSign { k_m } => {
                write!(f, "k_m = {k_m} must be < 0 in FF+RT")
            }
            ConfigError::FadeSum { fade_out, fade_in } => write!(
                f,
                "rt_fade_fraction + rt_fade_in_fraction = {fade_out} + {fade_in} must be <= 1"
            ),
            ConfigError::ZeroTimeout { field } => write!(f, "{field} = 0 must be > 0"),
            ConfigError::WhileRunning => {
                write!(f, "Configure is refused while running or stopping")
            }
        }
    }
}

impl core::error::Error for ConfigError {}

/// Checks every parameter; `Ok` means the controller can run with `p`. The first rule broken
/// is reported: finiteness, the method's own rules (signs, order, fractions), then the
/// plausibility ranges of [`crate::plausibility::CONFIG_RANGES`].
pub fn validate(p: &ControlParams) -> Result<(), ConfigError> {
    let d = &p.drive;
    // Every float field, in the order of the plausibility table.
    for entry in &CONFIG_RANGES {
        let value = (entry.value)(p);
        if !value.is_finite() {
            let field = entry.field;
            return Err(ConfigError::NotFinite { field, value });
        }
    }
    if !TICK_HZ_RANGE.contains(&p.tick_hz) {
        return Err(ConfigError::TickRate { tick_hz: p.tick_hz });
    }
    positive("v_min_mps", p.v_min_mps)?;
    if p.v_min_mps > p.v_max_mps {
        return Err(ConfigError::SpeedOrder {
            v_min_mps: p.v_min_mps,
            v_max_mps: p.v_max_mps,
        });
    }
    positive("d_min_m", p.d_min_m)?;
    positive("sigma", p.sigma)?;
    if p.mode == ControlMode::FfRt {
        if p.k_m >= 0.0 {
            return Err(ConfigError::FeedforwardSign { k_m: p.k_m });
        }
        positive("k_t", p.k_t)?;
    }
    positive("k_times_tau", p.k_times_tau)?;
    positive("f2_guard", p.f2_guard)?;
    non_negative("rt_fade_fraction", p.rt_fade_fraction)?;
    at_most("rt_fade_fraction", p.rt_fade_fraction, 1.0)?;
    non_negative("rt_fade_in_fraction", p.rt_fade_in_fraction)?;
    if p.rt_fade_fraction + p.rt_fade_in_fraction > 1.0 {
        return Err(ConfigError::FadeSum {
            fade_out: p.rt_fade_fraction,
            fade_in: p.rt_fade_in_fraction,
        });
    }
    non_negative("k_t_recovery_deviation", p.k_t_recovery_deviation)?;
    positive("reference_fraction", p.reference_fraction)?;
    at_most("reference_fraction", p.reference_fraction, 1.0)?;
    non_negative("measurement_filter_s", p.measurement_filter_s)?;
    if p.switch_timeout_factor < 1.0 {
        return Err(ConfigError::BelowMinimum {
            field: "switch_timeout_factor",
            value: p.switch_timeout_factor,
            min: 1.0,
        });
    }
    non_negative("switch_rise_px", p.switch_rise_px)?;
    positive("v_transition_s", p.v_transition_s)?;
    positive("drive.wheel_radius_m", d.wheel_radius_m)?;
    positive("drive.track_width_m", d.track_width_m)?;
    positive("drive.max_wheel_radps", d.max_wheel_radps)?;
    positive("drive.max_wheel_accel_radps2", d.max_wheel_accel_radps2)?;
    positive("drive.link_loss_decel_radps2", d.link_loss_decel_radps2)?;
    if p.measurement_timeout_ms == 0 {
        return Err(ConfigError::ZeroTimeout {
            field: "measurement_timeout_ms",
        });
    }
    if p.link_timeout_ms == 0 {
        return Err(ConfigError::ZeroTimeout {
            field: "link_timeout_ms",
        });
    }
    check_config(p)?;
    // The stop for lost measurements comes at or after the switch to feedforward only.
    if p.measurement_stop_ms < p.measurement_timeout_ms {
        return Err(ConfigError::BelowMinimum {
            field: "measurement_stop_ms",
            value: p.measurement_stop_ms as f32,
            min: p.measurement_timeout_ms as f32,
        });
    }
    Ok(())
}

fn positive(field: &'static str, value: f32) -> Result<(), ConfigError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotPositive { field, value })
    }
}

fn non_negative(field: &'static str, value: f32) -> Result<(), ConfigError> {
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Negative { field, value })
    }
}

fn at_most(field: &'static str, value: f32, max: f32) -> Result<(), ConfigError> {
    if value <= max {
        Ok(())
    } else {
        Err(ConfigError::AboveMaximum { field, value, max })
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn defaults_pass_and_each_bad_field_is_named() {
        let ok = ControlParams::default();
        assert_eq!(validate(&ok), Ok(()));
        type Edit = fn(&mut ControlParams);
        // (edit, field named, message)
        let cases: [(Edit, &str, &str); 25] = [
            (
                |p| p.tick_hz = 19,
                "tick_hz",
                "tick_hz = 19 must be in 20..=1000",
            ),
            (
                |p| p.tick_hz = 1001,
                "tick_hz",
                "tick_hz = 1001 must be in 20..=1000",
            ),
            (
                |p| p.v_min_mps = 0.5,
                "v_min_mps",
                "v_min_mps = 0.5 must be <= v_max_mps = 0.4",
            ),
            (
                |p| p.v_min_mps = 0.0,
                "v_min_mps",
                "v_min_mps = 0 must be > 0",
            ),
            (|p| p.d_min_m = 0.0, "d_min_m", "d_min_m = 0 must be > 0"),
            (|p| p.sigma = -0.1, "sigma", "sigma = -0.1 must be > 0"),
            (
                |p| p.sigma = f32::NAN,
                "sigma",
                "sigma = NaN must be a finite number",
            ),
            (
                |p| {
                    p.mode = ControlMode::FfRt;
                    p.k_m = 2.0;
                },
                "k_m",
                "k_m = 2 must be < 0 in FF+RT",
            ),
            (
                |p| {
                    p.mode = ControlMode::FfRt;
                    p.k_t = 0.0;
                },
                "k_t",
                "k_t = 0 must be > 0",
            ),
            (
                |p| p.k_times_tau = 0.0,
                "k_times_tau",
                "k_times_tau = 0 must be > 0",
            ),
            (
                |p| p.f2_guard = -1.0,
                "f2_guard",
                "f2_guard = -1 must be > 0",
            ),
            (
                |p| p.rt_fade_fraction = 1.5,
                "rt_fade_fraction",
                "rt_fade_fraction = 1.5 must be <= 1",
            ),
            (
                |p| p.rt_fade_in_fraction = -0.1,
                "rt_fade_in_fraction",
                "rt_fade_in_fraction = -0.1 must be >= 0",
            ),
            (
                |p| p.rt_fade_in_fraction = 0.9,
                "rt_fade_in_fraction",
                "rt_fade_fraction + rt_fade_in_fraction = 0.2 + 0.9 must be <= 1",
            ),
            (
                |p| p.switch_timeout_factor = 0.9,
                "switch_timeout_factor",
                "switch_timeout_factor = 0.9 must be >= 1",
            ),
            (
                |p| p.v_transition_s = 0.0,
                "v_transition_s",
                "v_transition_s = 0 must be > 0",
            ),
            (
                |p| p.k_t_recovery_deviation = -0.1,
                "k_t_recovery_deviation",
                "k_t_recovery_deviation = -0.1 must be >= 0",
            ),
            (
                |p| p.reference_fraction = 0.0,
                "reference_fraction",
                "reference_fraction = 0 must be > 0",
            ),
            (
                |p| p.reference_fraction = 1.5,
                "reference_fraction",
                "reference_fraction = 1.5 must be <= 1",
            ),
            (
                |p| p.measurement_filter_s = -1.0,
                "measurement_filter_s",
                "measurement_filter_s = -1 must be >= 0",
            ),
            (
                |p| p.measurement_filter_s = f32::INFINITY,
                "measurement_filter_s",
                "measurement_filter_s = inf must be a finite number",
            ),
            (
                |p| p.drive.track_width_m = 0.0,
                "drive.track_width_m",
                "drive.track_width_m = 0 must be > 0",
            ),
            (
                |p| p.link_timeout_ms = 0,
                "link_timeout_ms",
                "link_timeout_ms = 0 must be > 0",
            ),
            (
                |p| p.measurement_timeout_ms = 0,
                "measurement_timeout_ms",
                "measurement_timeout_ms = 0 must be > 0",
            ),
            (
                |p| p.measurement_stop_ms = 249,
                "measurement_stop_ms",
                "measurement_stop_ms = 249 must be >= 250",
            ),
        ];
        for (edit, field, message) in cases {
            let mut p = ok;
            edit(&mut p);
            let Err(err) = validate(&p) else {
                unreachable!("{field}: {p:?} passed");
            };
            assert_eq!(err.field(), Some(field), "{p:?}");
            assert_eq!(err.to_string(), message);
        }
        // k_m >= 0 is fine in RT mode, where the feedforward is not used.
        let mut rt = ok;
        rt.k_m = 1.0;
        assert_eq!(validate(&rt), Ok(()));
        assert_eq!(ConfigError::WhileRunning.field(), None);
    }
}
