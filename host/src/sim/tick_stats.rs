//! The tick figures of `metrics.json` computed online, one tick record at a time, so a run need
//! not keep its records: the means and maxima of the errors, the law's and the wheels' omega
//! steps (around the switches too) and the measurement-loss figures ([`LossStats`]). Each figure
//! is the same as over the whole list of records ([`super::metrics::summarise`] feeds them here).

use super::stop_metrics::{LossStats, MeasurementLossMetrics};
use super::trajectory::TickRecord;
use std::collections::VecDeque;

/// Count, sum and largest value of the finite values seen (largest 0 when none).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeanMax {
    n: u64,
    sum: f64,
    max: f64,
}

impl MeanMax {
    /// Adds `v` when finite.
    pub fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.n += 1;
            self.sum += v;
            self.max = self.max.max(v);
        }
    }

    /// Mean of the finite values (0 when none).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum / self.n as f64
        }
    }

    /// Largest finite value (0 when none, or when all are negative).
    pub fn max(&self) -> f64 {
        self.max
    }
}

/// The largest step within `half` ticks of a switch tick, online: the steps of the last `half`
/// ticks wait for a switch that would bring them into a window.
#[derive(Clone, Debug, Default)]
struct NearSwitch {
    half: usize,
    recent: VecDeque<(usize, f64)>,
    window_end: Option<usize>,
    max: f64,
}

impl NearSwitch {
    fn new(half: usize) -> Self {
        Self {
            half,
            ..Self::default()
        }
    }

    /// Tick `n` with the step into it (`None` into the first tick); `switch` when tick n is a
    /// switch tick.
    fn tick(&mut self, n: usize, step: Option<f64>, switch: bool) {
        let finite = |s: f64| if s.is_finite() { s } else { 0.0 };
        if switch {
            let lo = n.saturating_sub(self.half);
            for &(_, s) in self.recent.iter().filter(|(m, _)| *m >= lo) {
                self.max = self.max.max(finite(s));
            }
            self.window_end = Some(n + self.half);
        }
        let Some(step) = step else {
            return;
        };
        if self.window_end.is_some_and(|end| n <= end) {
            self.max = self.max.max(finite(step));
        }
        self.recent.push_back((n, step));
        while self.recent.front().is_some_and(|(m, _)| m + self.half <= n) {
            self.recent.pop_front();
        }
    }
}

/// One switch's window for the step where the RT term starts.
#[derive(Clone, Copy, Debug)]
struct RtStartWindow {
    start: usize,
    hi: usize,
    max: f64,
}

/// The online tick figures of one run.
#[derive(Clone, Debug)]
pub struct TickStats {
    tick_period_s: f64,
    half: usize,
    settled_from_key: u16,
    ticks: usize,
    first_t_s: Option<f64>,
    last_t_s: f64,
    position: MeanMax,
    angular: MeanMax,
    image: MeanMax,
    settled: MeanMax,
    prev_omega: Option<(f64, f64)>,
    law_steps: MeanMax,
    law_squares: MeanMax,
    wheel_steps: MeanMax,
    law_near: NearSwitch,
    wheel_near: NearSwitch,
    rt_windows: Vec<RtStartWindow>,
    rt_start_max: f64,
    loss: LossStats,
}

/// What [`TickStats::finish`] gives: the tick figures of `metrics.json`.
#[derive(Clone, Debug, PartialEq)]
pub struct TickFigures {
    /// Ticks recorded.
    pub ticks: u64,
    /// From the first record to the end of the last tick [s] (0 without records).
    pub duration_s: f64,
    /// Distance to the taught path [m].
    pub position_error_m: MeanMax,
    /// |heading - path tangent| [rad].
    pub angular_error_rad: MeanMax,
    /// Image error [px].
    pub image_error_px: MeanMax,
    /// Position error once the target is at least `settled_from_key` [m].
    pub settled_position_error_m: MeanMax,
    /// Largest step of the law's omega [rad/s].
    pub max_law_omega_step_radps: f64,
    /// The same within the switch window [rad/s].
    pub max_law_omega_step_at_switch_radps: f64,
    /// The step a switch leaves at the RT term's start [rad/s].
    pub max_law_omega_step_at_rt_start_radps: f64,
    /// RMS of the law's omega steps [rad/s].
    pub rms_law_omega_step_radps: f64,
    /// Largest step of the wheel-level omega [rad/s].
    pub max_wheel_omega_step_radps: f64,
    /// The same within the switch window [rad/s].
    pub max_wheel_omega_step_at_switch_radps: f64,
    /// The stops for lost measurements.
    pub measurement_loss: MeasurementLossMetrics,
}

impl TickStats {
    /// Figures of ticks of `tick_period_s`, with switch windows of `switch_window_s` either side
    /// and the settled errors from target `settled_from_key` on.
    pub fn new(tick_period_s: f64, switch_window_s: f64, settled_from_key: u16) -> Self {
        let half = (switch_window_s / tick_period_s).round() as usize;
        Self {
            tick_period_s,
            half,
            settled_from_key,
            ticks: 0,
            first_t_s: None,
            last_t_s: 0.0,
            position: MeanMax::default(),
            angular: MeanMax::default(),
            image: MeanMax::default(),
            settled: MeanMax::default(),
            prev_omega: None,
            law_steps: MeanMax::default(),
            law_squares: MeanMax::default(),
            wheel_steps: MeanMax::default(),
            law_near: NearSwitch::new(half),
            wheel_near: NearSwitch::new(half),
            rt_windows: Vec::new(),
            rt_start_max: 0.0,
            loss: LossStats::new(tick_period_s, switch_window_s),
        }
    }

    /// The next tick record; `switch` when the controller switched segment on it.
    pub fn push(&mut self, r: &TickRecord, switch: bool) {
        let n = self.ticks;
        self.ticks += 1;
        self.first_t_s.get_or_insert(r.t_s);
        self.last_t_s = r.t_s;
        self.position.add(r.position_error_m);
        self.angular.add(r.angular_error_rad.abs());
        self.image.add(r.image_error_px);
        if r.target_index >= self.settled_from_key {
            self.settled.add(r.position_error_m);
        }
        let omega = (r.omega_radps, r.omega_law_radps);
        // The step into this tick (none into the first): 0 where it is not finite.
        let steps = self
            .prev_omega
            .replace(omega)
            .map(|(wheel0, law0)| ((omega.0 - wheel0).abs(), (omega.1 - law0).abs()));
        if let Some((wheel, law)) = steps {
            self.wheel_steps.add(wheel);
            self.law_steps.add(law);
            self.law_squares.add(law * law);
        }
        self.wheel_near.tick(n, steps.map(|s| s.0), switch);
        self.law_near.tick(n, steps.map(|s| s.1), switch);
        let law_step_finite = steps.map_or(0.0, |s| if s.1.is_finite() { s.1 } else { 0.0 });
        if switch {
            self.rt_start_max = self.rt_start_max.max(law_step_finite);
            self.rt_windows.push(RtStartWindow {
                start: n.max(1),
                hi: n + self.half,
                max: 0.0,
            });
        }
        let rt_started = r.omega_t_radps != 0.0;
        let mut closed = 0.0f64;
        self.rt_windows.retain_mut(|w| {
            if n < w.start {
                return true;
            }
            if rt_started {
                closed = closed.max(law_step_finite);
                return false;
            }
            w.max = w.max.max(law_step_finite);
            if n >= w.hi {
                closed = closed.max(w.max);
                return false;
            }
            true
        });
        self.rt_start_max = self.rt_start_max.max(closed);
        self.loss.push(n, r);
    }

    /// The figures of the ticks pushed.
    pub fn finish(self) -> TickFigures {
        let rt_start = self
            .rt_windows
            .iter()
            .fold(self.rt_start_max, |m, w| m.max(w.max));
        let duration_s = self
            .first_t_s
            .map_or(0.0, |t0| self.last_t_s - t0 + self.tick_period_s);
        TickFigures {
            ticks: self.ticks as u64,
            duration_s,
            position_error_m: self.position,
            angular_error_rad: self.angular,
            image_error_px: self.image,
            settled_position_error_m: self.settled,
            max_law_omega_step_radps: self.law_steps.max(),
            max_law_omega_step_at_switch_radps: self.law_near.max,
            max_law_omega_step_at_rt_start_radps: rt_start,
            rms_law_omega_step_radps: self.law_squares.mean().sqrt(),
            max_wheel_omega_step_radps: self.wheel_steps.max(),
            max_wheel_omega_step_at_switch_radps: self.wheel_near.max,
            measurement_loss: self.loss.finish(),
        }
    }
}

/// The figures of a whole list of records, with the switches on the ticks `switch_ticks`.
pub fn tick_figures(
    records: &[TickRecord],
    switch_ticks: &[usize],
    tick_period_s: f64,
    switch_window_s: f64,
    settled_from_key: u16,
) -> TickFigures {
    let mut stats = TickStats::new(tick_period_s, switch_window_s, settled_from_key);
    let mut switches = switch_ticks.to_vec();
    switches.sort_unstable();
    let mut next = switches.iter().peekable();
    for (k, r) in records.iter().enumerate() {
        let mut switch = false;
        while next.peek().is_some_and(|&&s| s <= k) {
            switch |= next.next() == Some(&k);
        }
        stats.push(r, switch);
    }
    stats.finish()
}

#[cfg(test)]
#[path = "tick_stats_tests.rs"]
mod tests;
