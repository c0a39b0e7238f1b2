//! Ground-truth metrics of one run: per-tick records, the summary written to `metrics.json`
//! and the rows of `trajectory.csv`.

use super::error::SimError;
use super::pose::Pose;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One controller tick as seen by the simulator (ground truth and controller internals).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickRecord {
    /// Simulated time since the start command [s].
    pub t_s: f64,
    /// True pose.
    pub pose: Pose,
    /// Arc length of the closest path point [m].
    pub s_m: f64,
    /// Distance to the taught path [m].
    pub position_error_m: f64,
    /// Signed lateral offset, positive to the right of the path [m].
    pub lateral_error_m: f64,
    /// Heading minus the path tangent at the closest point, wrapped [rad].
    pub angular_error_rad: f64,
    /// Latest image error (19) against the current target [px] (NaN before the first frame).
    pub image_error_px: f64,
    /// Commanded translational speed [m/s].
    pub v_mps: f64,
    /// Commanded rotational speed [rad/s].
    pub omega_radps: f64,
    /// RT term omega_t [rad/s].
    pub omega_t_radps: f64,
    /// Latest measurement m sent to the controller (NaN before the first).
    pub m: f64,
    /// Reference m_d(t) (13).
    pub m_d: f64,
    /// Key image targeted by the controller.
    pub target_index: u16,
}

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
    /// Number of key images, key 0 (the start) included.
    pub key_images_total: usize,
    /// Key images reached: key 0, then one per switch, the last when Finished.
    pub key_images_reached: usize,
    /// Distance from the robot to each key image at the moment the controller left it [m].
    pub switch_distances_m: Vec<f64>,
    /// Tick indices at which the controller switched segment.
    pub switch_ticks: Vec<usize>,
    /// Distance driven [m].
    pub distance_m: f64,
    /// Camera frames taken.
    pub frames: u64,
    /// Frames whose measurement did not reach the controller as valid (invalid or dropped).
    pub frames_dropped: u64,
    /// Controller tick period [s].
    pub tick_period_s: f64,
    /// Half width of the window around a switch for the switch omega step [s].
    pub switch_window_s: f64,
    /// Key image from which the "settled" errors are taken (after the approach).
    pub settled_from_key: u16,
}

/// The contents of `metrics.json` (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// "tt" or "eg".
    pub measurement: String,
    /// "rt" or "ff+rt".
    pub controller: String,
    /// The last key image was reached.
    pub completed: bool,
    /// Key images of the route, key 0 (the start) included.
    pub key_images_total: usize,
    /// Key images reached (key 0 counts as reached at the start).
    pub key_images_reached: usize,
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
    /// Largest |omega(n) - omega(n-1)| between controller ticks [rad/s].
    pub max_omega_step_radps: f64,
    /// Largest tick-to-tick omega step within `switch_window_s` of a key-image switch [rad/s].
    pub max_omega_step_at_switch_radps: f64,
    /// Camera frames taken.
    pub frames: u64,
    /// Frames whose measurement did not reach the controller as valid.
    pub frames_dropped: u64,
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
    /// Half width of the switch window of `max_omega_step_at_switch_radps` [s].
    pub switch_window_s: f64,
}

/// Mean and max of an iterator of finite values (0, 0 when empty).
fn mean_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut n, mut sum, mut max) = (0usize, 0.0, 0.0f64);
    for v in values.filter(|v| v.is_finite()) {
        n += 1;
        sum += v;
        max = max.max(v);
    }
    if n == 0 {
        (0.0, 0.0)
    } else {
        (sum / n as f64, max)
    }
}

/// Computes the summary from the tick records.
pub fn summarise(records: &[TickRecord], info: &RunSummaryInput) -> Metrics {
    let (mean_pos, max_pos) = mean_max(records.iter().map(|r| r.position_error_m));
    let (mean_ang, max_ang) = mean_max(records.iter().map(|r| r.angular_error_rad.abs()));
    let (mean_img, _) = mean_max(records.iter().map(|r| r.image_error_px));
    let steps: Vec<f64> = records
        .windows(2)
        .map(|w| (w[1].omega_radps - w[0].omega_radps).abs())
        .collect();
    let (_, max_step) = mean_max(steps.iter().copied());
    // steps[n - 1] is the step into tick n.
    let half = (info.switch_window_s / info.tick_period_s).round() as usize;
    let mut max_switch_step = 0.0f64;
    for &k in &info.switch_ticks {
        let lo = k.saturating_sub(half).max(1);
        let hi = (k + half).min(records.len().saturating_sub(1));
        for n in lo..=hi {
            if let Some(s) = steps.get(n - 1) {
                if s.is_finite() {
                    max_switch_step = max_switch_step.max(*s);
                }
            }
        }
    }
    let settled = records
        .iter()
        .filter(|r| r.target_index >= info.settled_from_key)
        .map(|r| r.position_error_m);
    let (settled_mean, settled_max) = mean_max(settled);
    let (_, max_switch_dist) = mean_max(info.switch_distances_m.iter().copied());
    let duration_s = match (records.first(), records.last()) {
        (Some(a), Some(b)) => b.t_s - a.t_s + info.tick_period_s,
        _ => 0.0,
    };
    Metrics {
        scenario: info.scenario.clone(),
        measurement: info.measurement.clone(),
        controller: info.controller.clone(),
        completed: info.finished && info.key_images_reached >= info.key_images_total,
        key_images_total: info.key_images_total,
        key_images_reached: info.key_images_reached,
        duration_s,
        distance_m: info.distance_m,
        mean_position_error_m: mean_pos,
        max_position_error_m: max_pos,
        mean_angular_error_rad: mean_ang,
        max_angular_error_rad: max_ang,
        mean_image_error_px: mean_img,
        max_omega_step_radps: max_step,
        max_omega_step_at_switch_radps: max_switch_step,
        frames: info.frames,
        frames_dropped: info.frames_dropped,
        ticks: records.len() as u64,
        seed: info.seed,
        pixel_noise_px: info.pixel_noise_px,
        settled_from_key: info.settled_from_key,
        settled_mean_position_error_m: settled_mean,
        settled_max_position_error_m: settled_max,
        max_switch_distance_m: max_switch_dist,
        switch_window_s: info.switch_window_s,
    }
}

/// Header of `trajectory.csv`.
pub const TRAJECTORY_HEADER: &str = "t_s,x_m,y_m,phi_rad,s_m,position_error_m,lateral_error_m,\
angular_error_rad,image_error_px,v_mps,omega_radps,omega_t_radps,m,m_d,target";

/// `trajectory.csv`: one line per tick.
pub fn trajectory_csv(records: &[TickRecord]) -> String {
    let mut out = String::with_capacity(records.len() * 160);
    out.push_str(TRAJECTORY_HEADER);
    out.push('\n');
    for r in records {
        // Writing to a String cannot fail.
        let _ = writeln!(
            out,
            "{:.4},{:.5},{:.5},{:.6},{:.4},{:.5},{:.5},{:.6},{:.3},{:.5},{:.6},{:.6},{:.6},{:.6},{}",
            r.t_s,
            r.pose.x_m,
            r.pose.y_m,
            r.pose.phi_rad,
            r.s_m,
            r.position_error_m,
            r.lateral_error_m,
            r.angular_error_rad,
            r.image_error_px,
            r.v_mps,
            r.omega_radps,
            r.omega_t_radps,
            r.m,
            r.m_d,
            r.target_index
        );
    }
    out
}

/// Pretty JSON of any serialisable value.
pub fn to_json<T: Serialize>(value: &T) -> Result<String, SimError> {
    serde_json::to_string_pretty(value).map_err(|e| SimError::Output(format!("JSON: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(t: f64, err: f64, omega: f64, target: u16) -> TickRecord {
        TickRecord {
            t_s: t,
            pose: Pose::default(),
            s_m: 0.0,
            position_error_m: err,
            lateral_error_m: err,
            angular_error_rad: -err,
            image_error_px: 2.0,
            v_mps: 0.3,
            omega_radps: omega,
            omega_t_radps: 0.0,
            m: f64::NAN,
            m_d: 0.0,
            target_index: target,
        }
    }

    fn info(switch_ticks: Vec<usize>) -> RunSummaryInput {
        RunSummaryInput {
            scenario: "t".into(),
            measurement: "tt".into(),
            controller: "rt".into(),
            seed: 1,
            pixel_noise_px: 1.0,
            finished: true,
            key_images_total: 3,
            key_images_reached: 3,
            switch_distances_m: vec![0.1, 0.2],
            switch_ticks,
            distance_m: 1.0,
            frames: 10,
            frames_dropped: 1,
            tick_period_s: 0.01,
            switch_window_s: 0.02,
            settled_from_key: 2,
        }
    }

    #[test]
    fn summary_means_maxima_and_switch_steps() {
        // omega: 0, 0, 0.5 (step 0.5 at tick 2), 0.5, ..., 0.6 at tick 8 (step 0.1).
        let mut r: Vec<TickRecord> = (0..10)
            .map(|k| {
                let omega = if k >= 8 {
                    0.6
                } else if k >= 2 {
                    0.5
                } else {
                    0.0
                };
                rec(
                    k as f64 * 0.01,
                    k as f64 * 0.01,
                    omega,
                    if k >= 5 { 2 } else { 1 },
                )
            })
            .collect();
        r[3].image_error_px = f64::NAN; // not counted
        let m = summarise(&r, &info(vec![8]));
        assert!((m.mean_position_error_m - 0.045).abs() < 1e-12);
        assert!((m.max_position_error_m - 0.09).abs() < 1e-12);
        assert!((m.max_angular_error_rad - 0.09).abs() < 1e-12);
        assert!((m.max_omega_step_radps - 0.5).abs() < 1e-12);
        // Only the step at tick 8 is within 2 ticks of the switch.
        assert!((m.max_omega_step_at_switch_radps - 0.1).abs() < 1e-12);
        // Settled: targets >= 2, ticks 5..9.
        assert!((m.settled_mean_position_error_m - 0.07).abs() < 1e-12);
        assert!((m.duration_s - 0.1).abs() < 1e-12);
        assert!(m.completed);
        assert_eq!(m.ticks, 10);
        assert!((m.max_switch_distance_m - 0.2).abs() < 1e-12);
        // A switch at tick 2 sees the large step.
        let m2 = summarise(&r, &info(vec![2]));
        assert!((m2.max_omega_step_at_switch_radps - 0.5).abs() < 1e-12);
    }

    #[test]
    fn not_finished_is_not_completed() {
        let r = vec![rec(0.0, 0.0, 0.0, 1)];
        let mut i = info(vec![]);
        i.finished = false;
        assert!(!summarise(&r, &i).completed);
        i.finished = true;
        i.key_images_reached = 2;
        assert!(!summarise(&r, &i).completed);
    }

    #[test]
    fn metrics_json_has_every_required_key() {
        let m = summarise(&[rec(0.0, 0.0, 0.0, 1)], &info(vec![]));
        let v: serde_json::Value = serde_json::from_str(&to_json(&m).unwrap()).unwrap();
        for key in [
            "scenario",
            "measurement",
            "controller",
            "completed",
            "key_images_total",
            "key_images_reached",
            "duration_s",
            "distance_m",
            "mean_position_error_m",
            "max_position_error_m",
            "mean_angular_error_rad",
            "max_angular_error_rad",
            "mean_image_error_px",
            "max_omega_step_radps",
            "max_omega_step_at_switch_radps",
            "frames",
            "frames_dropped",
            "ticks",
        ] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
    }

    #[test]
    fn trajectory_has_header_and_one_line_per_tick() {
        let csv = trajectory_csv(&[rec(0.0, 0.1, 0.2, 1), rec(0.01, 0.1, 0.2, 1)]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], TRAJECTORY_HEADER);
        assert_eq!(
            lines[1].split(',').count(),
            TRAJECTORY_HEADER.split(',').count()
        );
    }
}
