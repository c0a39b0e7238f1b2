//! The online tick figures against the same figures computed over the whole list of records
//! (the list form the online one replaced, kept here as the reference).

use super::*;
use crate::sim::pose::Pose;
use crate::sim::stop_metrics::{MeasurementLossMetrics, WHEEL_SETTLE_S};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Tick-to-tick steps of one signal: `steps[n - 1]` is the step into tick n.
fn steps(records: &[TickRecord], signal: impl Fn(&TickRecord) -> f64) -> Vec<f64> {
    records
        .windows(2)
        .map(|w| (signal(&w[1]) - signal(&w[0])).abs())
        .collect()
}

/// Largest step within `half` ticks of a switch tick.
fn max_step_near(steps: &[f64], switch_ticks: &[usize], half: usize) -> f64 {
    let mut max = 0.0f64;
    for &k in switch_ticks {
        let lo = k.saturating_sub(half).max(1);
        let hi = (k + half).min(steps.len());
        for n in lo..=hi {
            if let Some(s) = steps.get(n - 1).filter(|s| s.is_finite()) {
                max = max.max(*s);
            }
        }
    }
    max
}

/// Per switch, the larger of the step into the switch tick and the step into the first tick
/// after it (within `half` ticks) on which the RT term is non-zero, where the new segment's
/// reference starts; the largest step of the window when the RT term does not start in it.
fn max_step_at_rt_start(
    records: &[TickRecord],
    steps: &[f64],
    switch_ticks: &[usize],
    half: usize,
) -> f64 {
    let finite_step = |n: usize| {
        n.checked_sub(1)
            .and_then(|i| steps.get(i))
            .copied()
            .filter(|s| s.is_finite())
            .unwrap_or(0.0)
    };
    let mut max = 0.0f64;
    for &k in switch_ticks {
        let hi = (k + half).min(records.len().saturating_sub(1));
        let window = k.max(1)..=hi;
        let at_rt_start = match window.clone().find(|&n| records[n].omega_t_radps != 0.0) {
            Some(n) => finite_step(n),
            None => window.map(finite_step).fold(0.0, f64::max),
        };
        max = max.max(finite_step(k)).max(at_rt_start);
    }
    max
}

/// One stop: the first held tick, the first at standstill, the resume tick (if any).
struct Episode {
    stop: usize,
    standstill: Option<usize>,
    resume: Option<usize>,
}

fn episodes(records: &[TickRecord]) -> Vec<Episode> {
    let mut out: Vec<Episode> = Vec::new();
    let mut open: Option<Episode> = None;
    for (k, r) in records.iter().enumerate() {
        match (&mut open, r.measurement_lost) {
            (None, true) => {
                open = Some(Episode {
                    stop: k,
                    standstill: None,
                    resume: None,
                })
            }
            (Some(e), true) => {
                if e.standstill.is_none() && r.v_mps == 0.0 && r.omega_radps == 0.0 {
                    e.standstill = Some(k);
                }
            }
            (Some(_), false) => {
                if let Some(mut e) = open.take() {
                    e.resume = Some(k);
                    out.push(e);
                }
            }
            (None, false) => {}
        }
    }
    out.extend(open);
    out
}

/// The law's omega with held ticks at 0 (what a standing controller commands).
fn law_or_held(r: &TickRecord) -> f64 {
    if r.measurement_lost {
        0.0
    } else {
        r.omega_law_radps
    }
}

/// The measurement-loss figures of `records` (ticks of `tick_period_s`); `window_s` is the
/// half width of the resume window and of the margin around the faults.
fn measurement_loss_listed(
    records: &[TickRecord],
    tick_period_s: f64,
    window_s: f64,
) -> MeasurementLossMetrics {
    let half = (window_s / tick_period_s).round() as usize;
    let t_end = records.last().map_or(0.0, |r| r.t_s + tick_period_s);
    let mut m = MeasurementLossMetrics::default();
    for e in episodes(records) {
        let t_stop = records[e.stop].t_s;
        let t_resume = e.resume.map_or(t_end, |k| records[k].t_s);
        m.stops += 1;
        m.stop_times_s.push(t_stop);
        m.time_stopped_s += t_resume - t_stop;
        let t_still = e.standstill.map_or(t_resume, |k| records[k].t_s);
        m.max_time_to_standstill_s = m.max_time_to_standstill_s.max(t_still - t_stop);
        if let Some(still) = e.standstill {
            let end = e.resume.unwrap_or(records.len());
            let settle = (WHEEL_SETTLE_S / tick_period_s).round() as usize;
            let from = (still + settle).min(end);
            m.distance_while_standing_m += records[from..end]
                .windows(2)
                .map(|w| (w[1].pose.x_m - w[0].pose.x_m).hypot(w[1].pose.y_m - w[0].pose.y_m))
                .sum::<f64>();
        }
        if let Some(k) = e.resume {
            m.resumes += 1;
            m.resume_times_s.push(t_resume);
            let hi = (k + half).min(records.len() - 1);
            for n in k..=hi {
                let step = (law_or_held(&records[n]) - law_or_held(&records[n - 1])).abs();
                if step.is_finite() {
                    m.max_law_omega_step_at_resume_radps =
                        m.max_law_omega_step_at_resume_radps.max(step);
                }
            }
        }
    }
    m.feedforward_only_s =
        records.iter().filter(|r| r.measurement_timeout).count() as f64 * tick_period_s;
    let faulty = |r: &TickRecord| r.measurement_timeout || r.measurement_lost;
    for n in 1..records.len() {
        let lo = n.saturating_sub(half + 1);
        let hi = (n + half).min(records.len() - 1);
        if records[lo..=hi].iter().any(faulty) {
            continue;
        }
        let step = (records[n].omega_law_radps - records[n - 1].omega_law_radps).abs();
        if step.is_finite() {
            m.max_law_omega_step_away_radps = m.max_law_omega_step_away_radps.max(step);
        }
    }
    m
}

fn records(seed: u64, n: usize) -> (Vec<TickRecord>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut lost = false;
    let mut out = Vec::new();
    let mut switches = Vec::new();
    for k in 0..n {
        if rng.random_bool(0.02) {
            lost = !lost;
        }
        if rng.random_bool(0.03) || k == 0 && seed.is_multiple_of(2) {
            switches.push(k);
        }
        let standing = lost && rng.random_bool(0.5);
        let v = if standing {
            0.0
        } else {
            rng.random_range(0.0..0.4)
        };
        out.push(TickRecord {
            t_s: k as f64 * 0.01,
            pose: Pose::new(k as f64 * 0.003 + rng.random_range(0.0..0.001), 0.0, 0.0),
            s_m: 0.0,
            position_error_m: rng.random_range(0.0..0.1),
            lateral_error_m: 0.0,
            angular_error_rad: rng.random_range(-0.2..0.2),
            image_error_px: if rng.random_bool(0.05) {
                f64::NAN
            } else {
                rng.random_range(0.0..5.0)
            },
            v_mps: v,
            omega_radps: if standing {
                0.0
            } else {
                rng.random_range(-0.3..0.3)
            },
            v_law_mps: v,
            omega_law_radps: if rng.random_bool(0.05) {
                f64::NAN
            } else {
                rng.random_range(-0.3..0.3)
            },
            omega_t_radps: if rng.random_bool(0.7) {
                0.0
            } else {
                rng.random_range(-0.1..0.1)
            },
            m: 0.0,
            m_d: 0.0,
            target_index: (k / 50) as u16,
            measurement_timeout: rng.random_bool(0.02),
            measurement_lost: lost,
        });
    }
    (out, switches)
}

#[test]
fn online_figures_equal_the_figures_over_the_whole_list() {
    for seed in 0..40u64 {
        let n = [0usize, 1, 2, 7, 300, 2_000][seed as usize % 6];
        let (r, switches) = records(seed, n);
        let half = 5;
        let t = tick_figures(&r, &switches, 0.01, 0.05, 3);
        let law = steps(&r, |r| r.omega_law_radps);
        let wheel = steps(&r, |r| r.omega_radps);
        let max_finite = |v: &[f64]| {
            v.iter()
                .copied()
                .filter(|s| s.is_finite())
                .fold(0.0, f64::max)
        };
        assert_eq!(t.ticks, n as u64);
        assert_eq!(t.max_law_omega_step_radps, max_finite(&law), "seed {seed}");
        assert_eq!(t.max_wheel_omega_step_radps, max_finite(&wheel));
        assert_eq!(
            t.max_law_omega_step_at_switch_radps,
            max_step_near(&law, &switches, half),
            "seed {seed}"
        );
        assert_eq!(
            t.max_wheel_omega_step_at_switch_radps,
            max_step_near(&wheel, &switches, half)
        );
        assert_eq!(
            t.max_law_omega_step_at_rt_start_radps,
            max_step_at_rt_start(&r, &law, &switches, half),
            "seed {seed}"
        );
        let listed = measurement_loss_listed(&r, 0.01, 0.05);
        let online = &t.measurement_loss;
        assert_eq!(online.stops, listed.stops, "seed {seed}");
        assert_eq!(online.resumes, listed.resumes);
        assert_eq!(online.stop_times_s, listed.stop_times_s);
        assert_eq!(online.resume_times_s, listed.resume_times_s);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
        assert!(
            close(online.time_stopped_s, listed.time_stopped_s),
            "seed {seed}"
        );
        assert!(close(
            online.max_time_to_standstill_s,
            listed.max_time_to_standstill_s
        ));
        assert!(
            close(
                online.distance_while_standing_m,
                listed.distance_while_standing_m
            ),
            "seed {seed}: {} {}",
            online.distance_while_standing_m,
            listed.distance_while_standing_m
        );
        assert!(close(online.feedforward_only_s, listed.feedforward_only_s));
        assert_eq!(
            online.max_law_omega_step_at_resume_radps, listed.max_law_omega_step_at_resume_radps,
            "seed {seed}"
        );
        assert_eq!(
            online.max_law_omega_step_away_radps, listed.max_law_omega_step_away_radps,
            "seed {seed}"
        );
        let mean = |f: fn(&TickRecord) -> f64| {
            let v: Vec<f64> = r.iter().map(f).filter(|v| v.is_finite()).collect();
            if v.is_empty() {
                0.0
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        assert!(close(
            t.position_error_m.mean(),
            mean(|r| r.position_error_m)
        ));
        assert!(close(t.image_error_px.mean(), mean(|r| r.image_error_px)));
    }
}
