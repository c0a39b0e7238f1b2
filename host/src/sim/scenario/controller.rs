//! The controller section: the firmware's parameters as a scenario sets them, merged over
//! [`ControlParams::default`] and checked by the firmware's own validation, and method.md §3.3's rule
//! for k_m where the scenario gives none.

use crate::sim::error::SimError;
use serde::{Deserialize, Serialize};
use vpf_firmware::config::{validate, ConfigError};
use vpf_protocol::{ControlMode, ControlParams, Feedforward, MeasurementKind, SwitchTiming};

/// The name a scenario file and `metrics.json` give a protocol choice (its serde name).
pub trait ScenarioName {
    /// "rt", "ff+rt", "tt", "eg", "paper-km", ...
    fn name(self) -> &'static str;
}

impl ScenarioName for ControlMode {
    fn name(self) -> &'static str {
        match self {
            ControlMode::Rt => "rt",
            ControlMode::FfRt => "ff+rt",
        }
    }
}

impl ScenarioName for MeasurementKind {
    fn name(self) -> &'static str {
        match self {
            MeasurementKind::Tt => "tt",
            MeasurementKind::Eg => "eg",
        }
    }
}

impl ScenarioName for Feedforward {
    fn name(self) -> &'static str {
        match self {
            Feedforward::PaperKm => "paper-km",
            Feedforward::TaughtArc => "taught-arc",
            Feedforward::KeyRotation => "key-rotation",
            Feedforward::KeyRotationRamp => "key-rotation-ramp",
        }
    }
}

impl ScenarioName for SwitchTiming {
    fn name(self) -> &'static str {
        match self {
            SwitchTiming::Paper => "paper",
            SwitchTiming::TaughtDistance => "taught-distance",
            SwitchTiming::KeyCrossing => "key-crossing",
        }
    }
}

/// Controller parameters (method.md §4); unset fields take the firmware defaults
/// ([`ControlParams::default`], the paper's form), except k_m (see [`paper_k_m`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// "rt" or "ff+rt".
    pub mode: ControlMode,
    /// "tt" or "eg".
    pub measurement: MeasurementKind,
    /// v_min of (16) [m/s].
    pub v_min_mps: Option<f32>,
    /// v_max of (16) [m/s].
    pub v_max_mps: Option<f32>,
    /// d_min of (16)-(18) [m].
    pub d_min_m: Option<f32>,
    /// sigma of (16).
    pub sigma: Option<f32>,
    /// k_m < 0 of (17); absent: method.md §3.3's rule -2 d_min / s_mean over the taught spacings
    /// where the feedforward is the paper's, the firmware default otherwise.
    pub k_m: Option<f32>,
    /// Source of omega_bar in FF+RT (default "paper-km").
    pub feedforward: Option<Feedforward>,
    /// Blend the feedforward curvature at switches over `v_transition_s` (default false: the
    /// paper, omega_bar steps with m_ki).
    pub feedforward_blend: Option<bool>,
    /// k_t of (15) (FF+RT only).
    pub k_t: Option<f32>,
    /// FF+RT recovery: |m(0) - m_ki| at which the RT weight reaches 1 (0: off, the paper).
    pub k_t_recovery_deviation: Option<f32>,
    /// Fraction of the time to tau over which the reference (13) reaches 0 (1: the paper).
    pub reference_fraction: Option<f32>,
    /// Time constant of the firmware's measurement filter [s] (0: off, the paper).
    pub measurement_filter_s: Option<f32>,
    /// k * tau (paper: 12.5).
    pub k_times_tau: Option<f32>,
    /// TT singularity guard on |f2|.
    pub f2_guard: Option<f32>,
    /// Fraction of tau over which omega_t fades out.
    pub rt_fade_fraction: Option<f32>,
    /// Fraction of tau over which omega_t fades in after the reference starts (0: the paper).
    pub rt_fade_in_fraction: Option<f32>,
    /// What the switching timeout measures (default "paper").
    pub switch_timing: Option<SwitchTiming>,
    /// Switch at the latest at this multiple of tau (paper 1.1).
    pub switch_timeout_factor: Option<f32>,
    /// Hysteresis of the image-error switch [px] (0: the paper, every rise counts).
    pub switch_rise_px: Option<f32>,
    /// Duration of the v transition at a switch [s].
    pub v_transition_s: Option<f32>,
    /// Measurement timeout [ms].
    pub measurement_timeout_ms: Option<u32>,
    /// No valid measurement for this long: stop and hold until they return [ms].
    pub measurement_stop_ms: Option<u32>,
    /// Link timeout [ms].
    pub link_timeout_ms: Option<u32>,
}

/// method.md §3.3: on an arc of radius R with chord s between keys, m_ki ~ s / 2R, so the
/// feedforward (17) reproduces the arc with k_m = -2 d_min / s. With s the mean taught key
/// spacing [m]; d_min [m].
pub fn paper_k_m(d_min_m: f32, mean_spacing_m: f32) -> f32 {
    -2.0 * d_min_m / mean_spacing_m
}

impl ControllerSection {
    /// Whether k_m comes from [`paper_k_m`]: FF+RT with the paper's feedforward (17) and no
    /// `k_m` in the scenario.
    pub fn k_m_by_rule(&self) -> bool {
        self.mode == ControlMode::FfRt
            && self
                .feedforward
                .unwrap_or(ControlParams::default().feedforward)
                == Feedforward::PaperKm
            && self.k_m.is_none()
    }

    /// The section over the firmware defaults, with the controller rate and the drive; k_m is
    /// the scenario's or the default (the rule needs the taught spacings). Not validated.
    pub fn merge(&self, tick_hz: u16, drive: vpf_protocol::DriveParams) -> ControlParams {
        let d = ControlParams::default();
        ControlParams {
            mode: self.mode,
            kind: self.measurement,
            v_min_mps: self.v_min_mps.unwrap_or(d.v_min_mps),
            v_max_mps: self.v_max_mps.unwrap_or(d.v_max_mps),
            d_min_m: self.d_min_m.unwrap_or(d.d_min_m),
            sigma: self.sigma.unwrap_or(d.sigma),
            k_m: self.k_m.unwrap_or(d.k_m),
            feedforward: self.feedforward.unwrap_or(d.feedforward),
            feedforward_blend: self.feedforward_blend.unwrap_or(d.feedforward_blend),
            k_t: match self.mode {
                ControlMode::Rt => 1.0,
                ControlMode::FfRt => self.k_t.unwrap_or(d.k_t),
            },
            k_t_recovery_deviation: self
                .k_t_recovery_deviation
                .unwrap_or(d.k_t_recovery_deviation),
            reference_fraction: self.reference_fraction.unwrap_or(d.reference_fraction),
            measurement_filter_s: self.measurement_filter_s.unwrap_or(d.measurement_filter_s),
            k_times_tau: self.k_times_tau.unwrap_or(d.k_times_tau),
            f2_guard: self.f2_guard.unwrap_or(d.f2_guard),
            rt_fade_fraction: self.rt_fade_fraction.unwrap_or(d.rt_fade_fraction),
            rt_fade_in_fraction: self.rt_fade_in_fraction.unwrap_or(d.rt_fade_in_fraction),
            switch_timing: self.switch_timing.unwrap_or(d.switch_timing),
            switch_rise_px: self.switch_rise_px.unwrap_or(d.switch_rise_px),
            switch_timeout_factor: self
                .switch_timeout_factor
                .unwrap_or(d.switch_timeout_factor),
            v_transition_s: self.v_transition_s.unwrap_or(d.v_transition_s),
            tick_hz,
            drive,
            measurement_timeout_ms: self
                .measurement_timeout_ms
                .unwrap_or(d.measurement_timeout_ms),
            measurement_stop_ms: self.measurement_stop_ms.unwrap_or(d.measurement_stop_ms),
            link_timeout_ms: self.link_timeout_ms.unwrap_or(d.link_timeout_ms),
        }
    }
}

/// Checks `params` with the firmware's validation; a refusal names the scenario field.
pub fn checked(origin: &str, params: ControlParams) -> Result<ControlParams, SimError> {
    match validate(&params) {
        Ok(()) => Ok(params),
        Err(e) => {
            let (field, problem) = explain(e);
            Err(SimError::field(origin, &field, problem))
        }
    }
}

/// The scenario field a firmware refusal is about, and what is wrong with it: the firmware's
/// message names its parameter (`d_min_m = 0 must be > 0`); drive parameters are the scenario's
/// `plant.*` fields and the tick rate is `rates.controller_hz`.
fn explain(e: ConfigError) -> (String, String) {
    let message = e.to_string();
    let Some(param) = e.field() else {
        return ("controller".into(), format!(": {message}"));
    };
    let field = if let Some(drive) = param.strip_prefix("drive.") {
        format!("plant.{drive}")
    } else if param == "tick_hz" {
        "rates.controller_hz".into()
    } else {
        format!("controller.{param}")
    };
    let problem = message.strip_prefix(param).map_or_else(
        || format!(": {message}"),
        |rest| rest.trim_start().to_string(),
    );
    (field, problem)
}
