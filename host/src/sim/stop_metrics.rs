//! The stops for lost measurements in `metrics.json` (`measurement_loss`, method.md §7.11 and
//! §7.13): when the controller stopped, how long it took to stand still, how long it stood,
//! whether it moved while standing, the law's omega step when it resumed, and the same run's
//! largest step away from any measurement fault to compare it with.

use super::trajectory::TickRecord;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The stops for lost measurements of one run and the resumes after them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeasurementLossMetrics {
    /// Stops for lost measurements (`MeasurementLost` raised while running).
    pub stops: u64,
    /// Resumes after such a stop (valid measurements returned).
    pub resumes: u64,
    /// Time of each stop since Start [s].
    pub stop_times_s: Vec<f64>,
    /// Time of each resume since Start [s].
    pub resume_times_s: Vec<f64>,
    /// Largest time from a stop to wheel commands of zero [s] (a stop that never got there
    /// counts with its whole length).
    pub max_time_to_standstill_s: f64,
    /// Time from the stops to the resumes (or to the end of the run) [s].
    pub time_stopped_s: f64,
    /// Distance the robot moved between standing still and resuming, all stops together [m]:
    /// counted from [`WHEEL_SETTLE_S`] after the first tick commanded to stand (the wheels' own
    /// response to the last command, docs/method.md §10, is not a creep).
    pub distance_while_standing_m: f64,
    /// Time with `MeasurementTimeout` raised: the law on feedforward only [s].
    pub feedforward_only_s: f64,
    /// Largest tick-to-tick step of the law's omega within `switch_window_s` after a resume, the
    /// held ticks counting as omega = 0 (the controller standing) [rad/s].
    pub max_law_omega_step_at_resume_radps: f64,
    /// Largest tick-to-tick step of the law's omega more than `switch_window_s` from any tick
    /// with `MeasurementTimeout` or `MeasurementLost` [rad/s]: the run's normal steps.
    pub max_law_omega_step_away_radps: f64,
}

/// Time the wheels take to come to rest after the command does (the motor's response, several
/// time constants of the `[motor]` model) [s].
pub const WHEEL_SETTLE_S: f64 = 0.1;

/// The stop being followed: its first held tick and time, when it first stood still.
#[derive(Clone, Copy, Debug)]
struct OpenStop {
    t_stop_s: f64,
    standstill: Option<(usize, f64)>,
}

/// The law's omega with held ticks at 0 (what a standing controller commands).
fn law_or_held(r: &TickRecord) -> f64 {
    if r.measurement_lost {
        0.0
    } else {
        r.omega_law_radps
    }
}

/// The measurement-loss figures computed online, one tick record at a time.
#[derive(Clone, Debug)]
pub struct LossStats {
    tick_period_s: f64,
    half: usize,
    settle: usize,
    m: MeasurementLossMetrics,
    open: Option<OpenStop>,
    /// The previous record's pose, law omega (held ticks at 0) and law omega.
    prev: Option<(f64, f64, f64, f64)>,
    last_t_s: Option<f64>,
    /// Last tick of each resume window still open.
    resume_windows: Vec<usize>,
    timeout_ticks: u64,
    last_faulty: Option<usize>,
    /// Steps clear of faults so far, waiting for the `half` ticks after them.
    away: VecDeque<(usize, f64)>,
}

impl LossStats {
    /// Figures of ticks of `tick_period_s`; `window_s` is the half width of the resume window
    /// and of the margin around the faults.
    pub fn new(tick_period_s: f64, window_s: f64) -> Self {
        Self {
            tick_period_s,
            half: (window_s / tick_period_s).round() as usize,
            settle: (WHEEL_SETTLE_S / tick_period_s).round() as usize,
            m: MeasurementLossMetrics::default(),
            open: None,
            prev: None,
            last_t_s: None,
            resume_windows: Vec::new(),
            timeout_ticks: 0,
            last_faulty: None,
            away: VecDeque::new(),
        }
    }

    /// Record `k` (the ticks in order from 0).
    pub fn push(&mut self, k: usize, r: &TickRecord) {
        let prev = self
            .prev
            .replace((r.pose.x_m, r.pose.y_m, law_or_held(r), r.omega_law_radps));
        self.last_t_s = Some(r.t_s);
        match (&mut self.open, r.measurement_lost) {
            (None, true) => {
                self.m.stops += 1;
                self.m.stop_times_s.push(r.t_s);
                self.open = Some(OpenStop {
                    t_stop_s: r.t_s,
                    standstill: None,
                });
            }
            (Some(stop), true) => {
                if stop.standstill.is_none() && r.v_mps == 0.0 && r.omega_radps == 0.0 {
                    stop.standstill = Some((k, r.t_s));
                }
                if let (Some((still, _)), Some((x0, y0, _, _))) = (stop.standstill, prev) {
                    if k > still + self.settle {
                        self.m.distance_while_standing_m +=
                            (r.pose.x_m - x0).hypot(r.pose.y_m - y0);
                    }
                }
            }
            (Some(_), false) => {
                if let Some(stop) = self.open.take() {
                    self.close(stop, r.t_s);
                    self.m.resumes += 1;
                    self.m.resume_times_s.push(r.t_s);
                    self.resume_windows.push(k + self.half);
                }
            }
            (None, false) => {}
        }
        if let Some((_, _, held0, law0)) = prev {
            let step = (law_or_held(r) - held0).abs();
            if !self.resume_windows.is_empty() && step.is_finite() {
                self.m.max_law_omega_step_at_resume_radps =
                    self.m.max_law_omega_step_at_resume_radps.max(step);
            }
            self.away_step(k, (r.omega_law_radps - law0).abs(), r);
        } else if r.measurement_timeout || r.measurement_lost {
            self.last_faulty = Some(k);
        }
        self.resume_windows.retain(|&hi| k < hi);
        if r.measurement_timeout {
            self.timeout_ticks += 1;
        }
    }

    /// The step into tick `k` of a run's normal steps: counted once no tick within `half` of it
    /// (`half + 1` before) has a measurement fault.
    fn away_step(&mut self, k: usize, step: f64, r: &TickRecord) {
        if r.measurement_timeout || r.measurement_lost {
            self.last_faulty = Some(k);
            self.away.clear();
        }
        let lo = k.saturating_sub(self.half + 1);
        if self.last_faulty.is_none_or(|f| f < lo) {
            self.away.push_back((k, step));
        }
        while self.away.front().is_some_and(|(n, _)| n + self.half <= k) {
            if let Some((_, s)) = self.away.pop_front() {
                self.count_away(s);
            }
        }
    }

    fn count_away(&mut self, step: f64) {
        if step.is_finite() {
            self.m.max_law_omega_step_away_radps = self.m.max_law_omega_step_away_radps.max(step);
        }
    }

    /// A stop ends (a resume, or the end of the run) at `t_end_s`.
    fn close(&mut self, stop: OpenStop, t_end_s: f64) {
        self.m.time_stopped_s += t_end_s - stop.t_stop_s;
        let t_still = stop.standstill.map_or(t_end_s, |(_, t)| t);
        self.m.max_time_to_standstill_s =
            self.m.max_time_to_standstill_s.max(t_still - stop.t_stop_s);
    }

    /// The figures of the records pushed.
    pub fn finish(mut self) -> MeasurementLossMetrics {
        let t_end = self.last_t_s.map_or(0.0, |t| t + self.tick_period_s);
        if let Some(stop) = self.open.take() {
            self.close(stop, t_end);
        }
        while let Some((_, s)) = self.away.pop_front() {
            self.count_away(s);
        }
        self.m.feedforward_only_s = self.timeout_ticks as f64 * self.tick_period_s;
        self.m
    }
}

/// The measurement-loss figures of `records` (ticks of `tick_period_s`); `window_s` is the
/// half width of the resume window and of the margin around the faults.
pub fn measurement_loss(
    records: &[TickRecord],
    tick_period_s: f64,
    window_s: f64,
) -> MeasurementLossMetrics {
    let mut stats = LossStats::new(tick_period_s, window_s);
    for (k, r) in records.iter().enumerate() {
        stats.push(k, r);
    }
    stats.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::pose::Pose;

    fn rec(k: usize, v: f64, omega_law: f64, lost: bool, timeout: bool) -> TickRecord {
        TickRecord {
            t_s: k as f64 * 0.01,
            pose: Pose::new(k as f64 * v * 0.01, 0.0, 0.0),
            s_m: 0.0,
            position_error_m: 0.0,
            lateral_error_m: 0.0,
            angular_error_rad: 0.0,
            image_error_px: 1.0,
            v_mps: v,
            omega_radps: 0.0,
            v_law_mps: v,
            omega_law_radps: if lost { f64::NAN } else { omega_law },
            omega_t_radps: 0.0,
            m: 0.0,
            m_d: 0.0,
            target_index: 1,
            measurement_timeout: timeout,
            measurement_lost: lost,
        }
    }

    #[test]
    fn one_stop_its_standstill_hold_and_resume() {
        // Ticks 0-19 normal (a step of 0.3 at tick 5), 20-29 feedforward only, 30-34 stopping,
        // 35-59 standing, 60 on running again with omega 0.05, 0.1.
        let records: Vec<TickRecord> = (0..80)
            .map(|k| match k {
                0..=19 => rec(k, 0.3, if k >= 5 { 0.3 } else { 0.0 }, false, false),
                20..=29 => rec(k, 0.3, 0.2, false, true),
                30..=34 => rec(k, 0.3 - 0.05 * (k - 29) as f64, 0.0, true, false),
                35..=59 => TickRecord {
                    pose: Pose::new(1.0, 0.0, 0.0),
                    ..rec(k, 0.0, 0.0, true, false)
                },
                _ => rec(k, 0.1, if k == 60 { 0.05 } else { 0.1 }, false, false),
            })
            .collect();
        let m = measurement_loss(&records, 0.01, 0.05);
        assert_eq!((m.stops, m.resumes), (1, 1));
        assert!((m.stop_times_s[0] - 0.30).abs() < 1e-9, "{m:?}");
        assert!((m.resume_times_s[0] - 0.60).abs() < 1e-9, "{m:?}");
        assert!((m.max_time_to_standstill_s - 0.05).abs() < 1e-9, "{m:?}");
        assert!((m.time_stopped_s - 0.30).abs() < 1e-9, "{m:?}");
        assert_eq!(m.distance_while_standing_m, 0.0);
        assert!((m.feedforward_only_s - 0.10).abs() < 1e-9, "{m:?}");
        // Into tick 60 from a standing 0: 0.05; then 0.05 into tick 61.
        assert!(
            (m.max_law_omega_step_at_resume_radps - 0.05).abs() < 1e-12,
            "{m:?}"
        );
        // Away from ticks 20-59 (and 5 ticks around): the 0.3 step at tick 5.
        assert!(
            (m.max_law_omega_step_away_radps - 0.3).abs() < 1e-12,
            "{m:?}"
        );
    }

    #[test]
    fn a_stop_that_never_resumes_and_a_robot_that_creeps() {
        let records: Vec<TickRecord> = (0..40)
            .map(|k| match k {
                0..=9 => rec(k, 0.3, 0.0, false, false),
                10..=14 => rec(k, 0.1, 0.0, true, false),
                // Standing commands, but the pose moves (a plant that creeps).
                _ => TickRecord {
                    pose: Pose::new(k as f64 * 0.001, 0.0, 0.0),
                    ..rec(k, 0.0, 0.0, true, false)
                },
            })
            .collect();
        let m = measurement_loss(&records, 0.01, 0.05);
        assert_eq!((m.stops, m.resumes), (1, 0));
        assert!(m.resume_times_s.is_empty());
        assert!((m.time_stopped_s - 0.30).abs() < 1e-9, "{m:?}");
        // From 0.1 s (10 ticks) after the first standing command, tick 25, to the end.
        assert!((m.distance_while_standing_m - 0.014).abs() < 1e-9, "{m:?}");
        assert_eq!(m.max_law_omega_step_at_resume_radps, 0.0);
        assert_eq!(
            measurement_loss(&[], 0.01, 0.05),
            MeasurementLossMetrics::default()
        );
    }
}
