//! Ground-truth metrics of one run: the summary written to `metrics.json`, from the per-tick
//! figures (gathered online by [`super::tick_stats`], or from a list of records, see
//! [`super::trajectory`]) and what else the run knows.

use super::accounting::{ControllerRejections, FrameAccounting, LinkAccounting};
use super::error::SimError;
pub use super::estimator_figures::EstimatorFigures;
use super::link_faults::{stop_time_after_link_loss_s, FaultEvent, OutageReport};
use super::reach;
use super::recorder::SwitchEvent;
use super::resource_metrics::ResourceMetrics;
use super::restarts::SessionAccounting;
pub use super::stop_metrics::MeasurementLossMetrics;
use super::switch_metrics::{switch_metrics, SwitchMetrics};
use super::tick_stats::{tick_figures, MeanMax, TickFigures};
pub use super::trajectory::{trajectory_csv, TickRecord, TRAJECTORY_HEADER};
use serde::{Deserialize, Serialize};

/// Everything about a run that is not in the tick records.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummaryInput {
    /// Scenario name.
    pub scenario: String,
    /// "tt" or "eg".
    pub measurement: String,
    /// "rt" or "ff+rt".
    pub controller: String,
    /// Seed of the run.
    pub seed: u64,
    /// Pixel noise of the current images [px].
    pub pixel_noise_px: f64,
    /// True when the firmware reported Finished.
    pub finished: bool,
    /// Closest approach of the robot to each key image, key 0 first ([`super::reach`]) [m].
    pub key_closest_m: Vec<f64>,
    /// Distance from the robot's final pose to the last key image [m].
    pub final_distance_to_last_key_m: f64,
    /// A key image passed within this distance is reached [m].
    pub reach_radius_m: f64,
    /// Distance from the robot to each key image at the moment the controller left it [m].
    pub switch_distances_m: Vec<f64>,
    /// Tick indices at which the controller switched segment.
    pub switch_ticks: Vec<usize>,
    /// Every switch with its cause and the errors at it.
    pub switches: Vec<SwitchEvent>,
    /// Distance driven [m].
    pub distance_m: f64,
    /// The fate of the camera frames.
    pub frames: FrameAccounting,
    /// The serial link, per direction.
    pub link: LinkAccounting,
    /// Host sessions, MCU boots and how the host resynchronised.
    pub session: SessionAccounting,
    /// Controller tick period [s].
    pub tick_period_s: f64,
    /// Half width of the window around a switch for the switch omega steps [s].
    pub switch_window_s: f64,
    /// Key image from which the "settled" errors are taken (after the approach).
    pub settled_from_key: u16,
    /// What each outage of the link did.
    pub link_outages: Vec<OutageReport>,
    /// Every `Fault` the firmware sent, with the time it was written to the line.
    pub firmware_faults: Vec<FaultEvent>,
    /// Every `Fault` the host session received, with the time it read it.
    pub faults_received_by_host: Vec<FaultEvent>,
    /// The estimator's inliers, wall time and m error over the run's frames.
    pub estimator: EstimatorFigures,
}

/// The contents of `metrics.json` (SI units); every key is described in `docs/scenarios.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// "tt" or "eg".
    pub measurement: String,
    /// "rt" or "ff+rt".
    pub controller: String,
    /// Finished, every key image from `settled_from_key` on reached, and stopped within
    /// `reach_radius_m` of the last key image.
    pub completed: bool,
    /// The controller reported Finished (its own view: the end of its plan).
    pub controller_finished: bool,
    /// Key images of the route, key 0 (the start) included.
    pub key_images_total: usize,
    /// Key images the robot passed within `reach_radius_m` of.
    pub key_images_reached: usize,
    /// Key images not reached.
    pub key_images_missed: usize,
    /// Indices of the key images not reached.
    pub missed_key_images: Vec<u16>,
    /// Radius within which a key image counts as reached [m].
    pub reach_radius_m: f64,
    /// Distance from the robot's final pose to the last key image [m].
    pub final_distance_to_last_key_m: f64,
    /// Time from Start to Finished (or the time limit) [s].
    pub duration_s: f64,
    /// Distance driven [m].
    pub distance_m: f64,
    /// Mean distance to the taught path [m].
    pub mean_position_error_m: f64,
    /// Largest distance to the taught path [m].
    pub max_position_error_m: f64,
    /// Mean |heading - path tangent| [rad].
    pub mean_angular_error_rad: f64,
    /// Largest |heading - path tangent| [rad].
    pub max_angular_error_rad: f64,
    /// Mean image error (19) [px].
    pub mean_image_error_px: f64,
    /// Largest tick-to-tick step of the control law's omega [rad/s].
    pub max_law_omega_step_radps: f64,
    /// The same within `switch_window_s` of a key-image switch [rad/s].
    pub max_law_omega_step_at_switch_radps: f64,
    /// The discontinuity a switch leaves in the law's omega, apart from the measurement noise of
    /// the frames that follow (which `max_law_omega_step_at_switch_radps` includes) [rad/s]: per
    /// switch the larger of the step into the switch tick (the feedforward of the new segment)
    /// and the step on the tick where the new segment's RT term starts (its first measurement
    /// is used); where the RT term does not start within `switch_window_s`, the largest step of
    /// that window.
    pub max_law_omega_step_at_rt_start_radps: f64,
    /// Root mean square of the law's tick-to-tick omega steps [rad/s].
    pub rms_law_omega_step_radps: f64,
    /// Largest tick-to-tick step of the wheel-level omega (after the drive limits) [rad/s].
    pub max_wheel_omega_step_radps: f64,
    /// The same within `switch_window_s` of a key-image switch [rad/s].
    pub max_wheel_omega_step_at_switch_radps: f64,
    /// Camera frames taken while the controller had a key image to head for.
    pub frames: u64,
    /// Frames the controller held as its measurement.
    pub frames_used: u64,
    /// Frames that did not reach the controller as a valid measurement, whatever the cause:
    /// `frames_invalid + frames_not_sent + frames_lost_on_link + frames_rejected_by_controller`.
    pub frames_dropped: u64,
    /// Frames the host estimator flagged invalid.
    pub frames_invalid: u64,
    /// Valid frames still waiting for their processing latency when the run ended.
    pub frames_not_sent: u64,
    /// Valid frames sent but never decoded by the controller.
    pub frames_lost_on_link: u64,
    /// Valid frames decoded by the controller but not held (sum of `frames_rejected`).
    pub frames_rejected_by_controller: u64,
    /// `frames_rejected_by_controller` by reason.
    pub frames_rejected: ControllerRejections,
    /// Whether the frame counts add up (`frames = frames_used + frames_dropped`, and the
    /// controller decoded no more valid frames than were sent); false is a counting error.
    pub frames_accounting_consistent: bool,
    /// Bytes and frames of the serial link, per direction.
    pub link: LinkAccounting,
    /// Host sessions, MCU boots and how the host resynchronised.
    pub session: SessionAccounting,
    /// Controller ticks while running.
    pub ticks: u64,
    /// Seed of the run.
    pub seed: u64,
    /// Pixel noise of the current images [px].
    pub pixel_noise_px: f64,
    /// Key image from which the settled errors below are taken.
    pub settled_from_key: u16,
    /// Mean position error once the target is at least `settled_from_key` [m].
    pub settled_mean_position_error_m: f64,
    /// Largest position error once the target is at least `settled_from_key` [m].
    pub settled_max_position_error_m: f64,
    /// Largest distance between the robot and a key image when the controller left it [m].
    pub max_switch_distance_m: f64,
    /// Half width of the switch window of the `*_at_switch_radps` figures [s].
    pub switch_window_s: f64,
    /// The stops for lost measurements and the resumes after them.
    pub measurement_loss: MeasurementLossMetrics,
    /// Switches by cause and the along-path error at them.
    pub switches: SwitchMetrics,
    /// Each outage of the link: its window, whether the controller stopped, the time from the
    /// last byte the MCU received to the wheels at standstill, when it ran again.
    pub link_outages: Vec<OutageReport>,
    /// The largest `time_to_standstill_s` of the outages; `None` when the robot stopped in none [s].
    pub stop_time_after_link_loss_s: Option<f64>,
    /// Every fault the firmware reported (its `Fault` messages, noted at the MCU's end of the
    /// line, so a report the line lost is here too), by code and time sent.
    pub firmware_faults: Vec<FaultEvent>,
    /// The `Fault` messages the host session received, by code and time read.
    pub faults_received_by_host: Vec<FaultEvent>,
    /// The estimator: inliers, wall time per measurement and m against the true poses.
    pub estimator: EstimatorFigures,
    /// Wall time, host peak memory and the firmware's RAM state (filled in after the run).
    #[serde(default)]
    pub resources: ResourceMetrics,
}

/// Computes the summary from the tick records (the switches on `info.switch_ticks`).
pub fn summarise(records: &[TickRecord], info: &RunSummaryInput) -> Metrics {
    let figures = tick_figures(
        records,
        &info.switch_ticks,
        info.tick_period_s,
        info.switch_window_s,
        info.settled_from_key,
    );
    summarise_figures(figures, info)
}

/// Computes the summary from the tick figures gathered online ([`super::tick_stats`]).
pub fn summarise_figures(t: TickFigures, info: &RunSummaryInput) -> Metrics {
    let mut switch_distances = MeanMax::default();
    for &d in &info.switch_distances_m {
        switch_distances.add(d);
    }
    let reached = reach::reached(&info.key_closest_m, info.reach_radius_m);
    let missed: Vec<u16> = (0u16..)
        .zip(&reached)
        .filter(|(_, r)| !**r)
        .map(|(i, _)| i)
        .collect();
    let f = &info.frames;
    Metrics {
        scenario: info.scenario.clone(),
        measurement: info.measurement.clone(),
        controller: info.controller.clone(),
        completed: reach::completed(
            info.finished,
            &reached,
            info.settled_from_key,
            info.final_distance_to_last_key_m,
            info.reach_radius_m,
        ),
        controller_finished: info.finished,
        key_images_total: reached.len(),
        key_images_reached: reached.len() - missed.len(),
        key_images_missed: missed.len(),
        missed_key_images: missed,
        reach_radius_m: info.reach_radius_m,
        final_distance_to_last_key_m: info.final_distance_to_last_key_m,
        duration_s: t.duration_s,
        distance_m: info.distance_m,
        mean_position_error_m: t.position_error_m.mean(),
        max_position_error_m: t.position_error_m.max(),
        mean_angular_error_rad: t.angular_error_rad.mean(),
        max_angular_error_rad: t.angular_error_rad.max(),
        mean_image_error_px: t.image_error_px.mean(),
        max_law_omega_step_radps: t.max_law_omega_step_radps,
        max_law_omega_step_at_switch_radps: t.max_law_omega_step_at_switch_radps,
        max_law_omega_step_at_rt_start_radps: t.max_law_omega_step_at_rt_start_radps,
        rms_law_omega_step_radps: t.rms_law_omega_step_radps,
        max_wheel_omega_step_radps: t.max_wheel_omega_step_radps,
        max_wheel_omega_step_at_switch_radps: t.max_wheel_omega_step_at_switch_radps,
        frames: f.frames,
        frames_used: f.used,
        frames_dropped: f.dropped(),
        frames_invalid: f.invalid_at_host,
        frames_not_sent: f.not_sent,
        frames_lost_on_link: f.lost_on_link(),
        frames_rejected_by_controller: f.rejected.total(),
        frames_rejected: f.rejected,
        frames_accounting_consistent: f.consistent(),
        link: info.link,
        session: info.session,
        ticks: t.ticks,
        seed: info.seed,
        pixel_noise_px: info.pixel_noise_px,
        settled_from_key: info.settled_from_key,
        settled_mean_position_error_m: t.settled_position_error_m.mean(),
        settled_max_position_error_m: t.settled_position_error_m.max(),
        max_switch_distance_m: switch_distances.max(),
        switch_window_s: info.switch_window_s,
        measurement_loss: t.measurement_loss,
        switches: switch_metrics(&info.switches),
        stop_time_after_link_loss_s: stop_time_after_link_loss_s(&info.link_outages),
        link_outages: info.link_outages.clone(),
        firmware_faults: info.firmware_faults.clone(),
        faults_received_by_host: info.faults_received_by_host.clone(),
        estimator: info.estimator,
        resources: ResourceMetrics::firmware(),
    }
}

/// Pretty JSON of any serialisable value.
pub fn to_json<T: Serialize>(value: &T) -> Result<String, SimError> {
    serde_json::to_string_pretty(value).map_err(SimError::Json)
}

#[cfg(test)]
#[path = "metrics_tests.rs"]
mod tests;
