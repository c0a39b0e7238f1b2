//! Validation of `Configure` parameters: a controller only ever runs with a set that passes.

use vpf_protocol::{ControlMode, ControlParams};

/// Slowest and fastest accepted controller rate [Hz].
pub const TICK_HZ_RANGE: core::ops::RangeInclusive<u16> = 20..=1000;

/// Which parameter of a `Configure` is out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// A parameter is NaN or infinite.
    NotFinite,
    /// `tick_hz` outside [`TICK_HZ_RANGE`].
    TickRate,
    /// Needs 0 < v_min <= v_max.
    Speeds,
    /// Needs d_min > 0.
    DMin,
    /// Needs sigma > 0.
    Sigma,
    /// FF+RT needs k_m < 0 and k_t > 0.
    Feedforward,
    /// Needs gain_k_tau > 0.
    Gain,
    /// Needs f2_guard > 0.
    Guard,
    /// Needs 0 <= rt_fade_fraction <= 1, 0 <= rt_fade_in_fraction and their sum <= 1.
    Fade,
    /// Needs switch_timeout_factor >= 1 (never switch before tau).
    SwitchTimeout,
    /// Needs v_transition_s > 0 (v never steps).
    Transition,
    /// Needs k_t_recovery_deviation >= 0, 0 < reference_fraction <= 1 and
    /// measurement_filter_s >= 0.
    Recovery,
    /// Needs positive wheel radius, track width, wheel speed and acceleration limits.
    Drive,
    /// Needs positive measurement and link timeouts.
    Timeouts,
    /// `Configure` is only accepted while not running.
    WhileRunning,
}

/// Checks every parameter; `Ok` means the controller can run with `p`.
pub fn validate(p: &ControlParams) -> Result<(), ConfigError> {
    let floats = [
        p.v_min_mps,
        p.v_max_mps,
        p.d_min_m,
        p.sigma,
        p.k_m,
        p.k_t,
        p.k_t_recovery_deviation,
        p.reference_fraction,
        p.measurement_filter_s,
        p.gain_k_tau,
        p.f2_guard,
        p.rt_fade_fraction,
        p.rt_fade_in_fraction,
        p.switch_timeout_factor,
        p.v_transition_s,
        p.drive.wheel_radius_m,
        p.drive.track_width_m,
        p.drive.max_wheel_radps,
        p.drive.max_wheel_accel_radps2,
    ];
    check(floats.iter().all(|x| x.is_finite()), ConfigError::NotFinite)?;
    check(TICK_HZ_RANGE.contains(&p.tick_hz), ConfigError::TickRate)?;
    check(
        p.v_min_mps > 0.0 && p.v_min_mps <= p.v_max_mps,
        ConfigError::Speeds,
    )?;
    check(p.d_min_m > 0.0, ConfigError::DMin)?;
    check(p.sigma > 0.0, ConfigError::Sigma)?;
    if p.mode == ControlMode::FfRt {
        check(p.k_m < 0.0 && p.k_t > 0.0, ConfigError::Feedforward)?;
    }
    check(p.gain_k_tau > 0.0, ConfigError::Gain)?;
    check(p.f2_guard > 0.0, ConfigError::Guard)?;
    check(
        (0.0..=1.0).contains(&p.rt_fade_fraction)
            && p.rt_fade_in_fraction >= 0.0
            && p.rt_fade_fraction + p.rt_fade_in_fraction <= 1.0,
        ConfigError::Fade,
    )?;
    check(
        p.k_t_recovery_deviation >= 0.0
            && p.reference_fraction > 0.0
            && p.reference_fraction <= 1.0
            && p.measurement_filter_s >= 0.0,
        ConfigError::Recovery,
    )?;
    check(p.switch_timeout_factor >= 1.0, ConfigError::SwitchTimeout)?;
    check(p.v_transition_s > 0.0, ConfigError::Transition)?;
    let d = &p.drive;
    check(
        d.wheel_radius_m > 0.0
            && d.track_width_m > 0.0
            && d.max_wheel_radps > 0.0
            && d.max_wheel_accel_radps2 > 0.0,
        ConfigError::Drive,
    )?;
    check(
        p.measurement_timeout_ms > 0 && p.link_timeout_ms > 0,
        ConfigError::Timeouts,
    )
}

fn check(ok: bool, error: ConfigError) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_field_is_named() {
        let ok = ControlParams::default();
        assert_eq!(validate(&ok), Ok(()));
        type Edit = fn(&mut ControlParams);
        let cases: [(Edit, ConfigError); 19] = [
            (|p| p.tick_hz = 19, ConfigError::TickRate),
            (|p| p.tick_hz = 1001, ConfigError::TickRate),
            (|p| p.v_min_mps = 0.5, ConfigError::Speeds),
            (|p| p.v_min_mps = 0.0, ConfigError::Speeds),
            (|p| p.d_min_m = 0.0, ConfigError::DMin),
            (|p| p.sigma = -0.1, ConfigError::Sigma),
            (|p| p.sigma = f32::NAN, ConfigError::NotFinite),
            (
                |p| {
                    p.mode = ControlMode::FfRt;
                    p.k_m = 2.0;
                },
                ConfigError::Feedforward,
            ),
            (|p| p.rt_fade_fraction = 1.5, ConfigError::Fade),
            (|p| p.rt_fade_in_fraction = -0.1, ConfigError::Fade),
            (|p| p.rt_fade_in_fraction = 0.9, ConfigError::Fade),
            (
                |p| p.switch_timeout_factor = 0.9,
                ConfigError::SwitchTimeout,
            ),
            (|p| p.v_transition_s = 0.0, ConfigError::Transition),
            (|p| p.k_t_recovery_deviation = -0.1, ConfigError::Recovery),
            (|p| p.reference_fraction = 0.0, ConfigError::Recovery),
            (|p| p.measurement_filter_s = -1.0, ConfigError::Recovery),
            (
                |p| p.measurement_filter_s = f32::INFINITY,
                ConfigError::NotFinite,
            ),
            (|p| p.drive.track_width_m = 0.0, ConfigError::Drive),
            (|p| p.link_timeout_ms = 0, ConfigError::Timeouts),
        ];
        for (edit, expected) in cases {
            let mut p = ok;
            edit(&mut p);
            assert_eq!(validate(&p), Err(expected), "{p:?}");
        }
        // k_m >= 0 is fine in RT mode, where the feedforward is not used.
        let mut rt = ok;
        rt.k_m = 1.0;
        assert_eq!(validate(&rt), Ok(()));
    }
}
