//! Monte Carlo: many seeds (and noise levels) of one scenario in parallel on all cores, and the
//! summary (mean / median / max of every numeric metric) per noise level.

use super::error::SimError;
use super::metrics::Metrics;
use super::run::{run, RunOptions, World};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// One run to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Job {
    /// Seed.
    pub seed: u64,
    /// Pixel noise level [px].
    pub pixel_sigma_px: f64,
}

/// The jobs of a scenario: `runs` seeds from its seed on, for each level of its sweep (or its one
/// noise level).
pub fn jobs(world: &World, runs: usize) -> Vec<Job> {
    let sc = &world.scenario;
    let levels = sc.sweep.as_ref().map_or_else(
        || vec![sc.noise.pixel_sigma_px],
        |s| s.pixel_sigma_px.clone(),
    );
    levels
        .iter()
        .flat_map(|&l| {
            (0..runs as u64).map(move |k| Job {
                seed: sc.seed.wrapping_add(k),
                pixel_sigma_px: l,
            })
        })
        .collect()
}

/// Runs the jobs in parallel; `on_done` is called after each (for a progress bar). The results
/// are in the order of `jobs`.
pub fn run_jobs(
    world: &World,
    jobs: &[Job],
    max_keys: Option<usize>,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<Metrics>, SimError> {
    jobs.par_iter()
        .map(|j| {
            let out = run(
                world,
                &RunOptions {
                    seed: Some(j.seed),
                    max_keys,
                    pixel_sigma_px: Some(j.pixel_sigma_px),
                },
            );
            on_done();
            out.map(|o| o.metrics)
        })
        .collect()
}

/// Mean, median and max of one metric over runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Largest value.
    pub max: f64,
}

/// Summary of the runs at one noise level.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LevelSummary {
    /// Pixel noise [px].
    pub pixel_noise_px: f64,
    /// Runs at this level.
    pub runs: usize,
    /// Runs that reached the last key image.
    pub completed_runs: usize,
    /// Every numeric metric: mean / median / max over the runs.
    pub metrics: BTreeMap<String, Stat>,
}

/// Summary of a Monte Carlo.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Total runs.
    pub runs: usize,
    /// Runs that reached the last key image.
    pub completed_runs: usize,
    /// Per noise level, in increasing noise.
    pub levels: Vec<LevelSummary>,
}

fn stat(mut v: Vec<f64>) -> Stat {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return Stat {
            mean: f64::NAN,
            median: f64::NAN,
            max: f64::NAN,
        };
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    Stat {
        mean: v.iter().sum::<f64>() / n as f64,
        median,
        max: v[n - 1],
    }
}

/// Numeric fields of a metrics record (booleans as 0/1), by name.
fn numeric_fields(m: &Metrics) -> Result<BTreeMap<String, f64>, SimError> {
    let v = serde_json::to_value(m).map_err(|e| SimError::Output(format!("JSON: {e}")))?;
    let mut out = BTreeMap::new();
    if let serde_json::Value::Object(map) = v {
        for (k, x) in map {
            let num = match x {
                serde_json::Value::Number(n) => n.as_f64(),
                serde_json::Value::Bool(b) => Some(if b { 1.0 } else { 0.0 }),
                _ => None,
            };
            if let Some(n) = num {
                if k != "seed" {
                    out.insert(k, n);
                }
            }
        }
    }
    Ok(out)
}

/// Summarises runs grouped by noise level.
pub fn summarise_runs(scenario: &str, runs: &[Metrics]) -> Result<Summary, SimError> {
    let mut levels: Vec<f64> = runs.iter().map(|m| m.pixel_noise_px).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let mut out = Vec::with_capacity(levels.len());
    for level in levels {
        let group: Vec<&Metrics> = runs.iter().filter(|m| m.pixel_noise_px == level).collect();
        let mut columns: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for m in &group {
            for (k, v) in numeric_fields(m)? {
                columns.entry(k).or_default().push(v);
            }
        }
        out.push(LevelSummary {
            pixel_noise_px: level,
            runs: group.len(),
            completed_runs: group.iter().filter(|m| m.completed).count(),
            metrics: columns.into_iter().map(|(k, v)| (k, stat(v))).collect(),
        });
    }
    Ok(Summary {
        scenario: scenario.into(),
        runs: runs.len(),
        completed_runs: runs.iter().filter(|m| m.completed).count(),
        levels: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_mean_median_max() {
        let s = stat(vec![3.0, 1.0, 2.0, f64::NAN, 10.0]);
        assert_eq!((s.mean, s.median, s.max), (4.0, 2.5, 10.0));
        let s = stat(vec![5.0, 1.0, 2.0]);
        assert_eq!(s.median, 2.0);
        assert!(stat(vec![]).mean.is_nan());
    }
}
