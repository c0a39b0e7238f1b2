//! Monte Carlo: many seeds (and noise levels) of one scenario in parallel on all cores, and the
//! summary (mean / median / max of every numeric metric) per noise level. Every run is reported:
//! a seed whose set-up or loop fails counts as a failed run, with its reason, and the batch goes
//! on.

use super::error::SimError;
use super::metrics::Metrics;
use super::run::{prepare, run_prepared, RunOptions, World};
use super::sim_board::SimBoard;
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

/// Where a run failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum FailedStage {
    /// Teaching the key images or building the plan.
    #[serde(rename = "set-up")]
    SetUp,
    /// The closed loop itself (link, session).
    #[serde(rename = "loop")]
    Loop,
}

/// A run that produced no metrics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunFailure {
    /// Seed of the run.
    pub seed: u64,
    /// Pixel noise level [px].
    pub pixel_noise_px: f64,
    /// Where it failed.
    pub stage: FailedStage,
    /// Why.
    pub reason: String,
}

/// The result of one job: its metrics, or why it has none.
pub type JobResult = Result<Metrics, RunFailure>;

/// Runs one job.
pub fn run_job(world: &World, job: &Job, max_keys: Option<usize>) -> JobResult {
    let fail = |stage, e: SimError| RunFailure {
        seed: job.seed,
        pixel_noise_px: job.pixel_sigma_px,
        stage,
        reason: e.to_string(),
    };
    let opts = RunOptions {
        seed: Some(job.seed),
        max_keys,
        pixel_sigma_px: Some(job.pixel_sigma_px),
    };
    let setup = prepare(world, &opts).map_err(|e| fail(FailedStage::SetUp, e))?;
    run_prepared(world, &setup, SimBoard::new(&world.scenario.motor))
        .map(|o| o.metrics)
        .map_err(|e| fail(FailedStage::Loop, e))
}

/// Runs the jobs in parallel; `on_done` is called after each (for a progress bar). The results
/// are in the order of `jobs`; a failed run does not stop the others.
pub fn run_jobs(
    world: &World,
    jobs: &[Job],
    max_keys: Option<usize>,
    on_done: &(dyn Fn() + Sync),
) -> Vec<JobResult> {
    jobs.par_iter()
        .map(|j| {
            let out = run_job(world, j, max_keys);
            on_done();
            out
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
    /// Runs at this level, failed ones included.
    pub runs: usize,
    /// Runs that completed the route (the `completed` rule of the metrics).
    pub completed_runs: usize,
    /// Runs that produced no metrics (set-up or loop failure).
    pub failed_runs: usize,
    /// Every numeric metric: mean / median / max over the runs that produced metrics.
    pub metrics: BTreeMap<String, Stat>,
}

/// Summary of a Monte Carlo.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Total runs, failed ones included.
    pub runs: usize,
    /// Runs that completed the route.
    pub completed_runs: usize,
    /// Runs that produced no metrics.
    pub failed_runs: usize,
    /// Every failed run with its reason.
    pub failures: Vec<RunFailure>,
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

/// Numeric fields of a JSON object (booleans as 0/1), nested objects as `outer.inner`.
fn collect_numbers(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, f64>) {
    let serde_json::Value::Object(map) = v else {
        return;
    };
    for (k, x) in map {
        let name = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match x {
            serde_json::Value::Number(n) => {
                if let Some(n) = n.as_f64() {
                    out.insert(name, n);
                }
            }
            serde_json::Value::Bool(b) => {
                out.insert(name, if *b { 1.0 } else { 0.0 });
            }
            serde_json::Value::Object(_) => collect_numbers(&name, x, out),
            _ => {}
        }
    }
}

/// Numeric fields of a metrics record (booleans as 0/1, nested as `link.host_to_mcu.bytes_sent`),
/// by name; the seed is not a metric.
fn numeric_fields(m: &Metrics) -> Result<BTreeMap<String, f64>, SimError> {
    let v = serde_json::to_value(m).map_err(SimError::Json)?;
    let mut out = BTreeMap::new();
    collect_numbers("", &v, &mut out);
    out.remove("seed");
    Ok(out)
}

fn noise_of(r: &JobResult) -> f64 {
    match r {
        Ok(m) => m.pixel_noise_px,
        Err(f) => f.pixel_noise_px,
    }
}

/// Summarises runs grouped by noise level.
pub fn summarise_runs(scenario: &str, runs: &[JobResult]) -> Result<Summary, SimError> {
    let mut levels: Vec<f64> = runs.iter().map(noise_of).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let mut out = Vec::with_capacity(levels.len());
    for level in levels {
        let group: Vec<&JobResult> = runs.iter().filter(|r| noise_of(r) == level).collect();
        let ran: Vec<&Metrics> = group.iter().filter_map(|r| r.as_ref().ok()).collect();
        let mut columns: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for m in &ran {
            for (k, v) in numeric_fields(m)? {
                columns.entry(k).or_default().push(v);
            }
        }
        out.push(LevelSummary {
            pixel_noise_px: level,
            runs: group.len(),
            completed_runs: ran.iter().filter(|m| m.completed).count(),
            failed_runs: group.len() - ran.len(),
            metrics: columns.into_iter().map(|(k, v)| (k, stat(v))).collect(),
        });
    }
    let failures: Vec<RunFailure> = runs.iter().filter_map(|r| r.clone().err()).collect();
    Ok(Summary {
        scenario: scenario.into(),
        runs: runs.len(),
        completed_runs: runs
            .iter()
            .filter(|r| r.as_ref().is_ok_and(|m| m.completed))
            .count(),
        failed_runs: failures.len(),
        failures,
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

    #[test]
    fn nested_numbers_are_flattened_by_path() {
        let v = serde_json::json!({"a": 1, "b": {"c": true, "d": {"e": 2.5}}, "s": "x", "l": [1]});
        let mut out = BTreeMap::new();
        collect_numbers("", &v, &mut out);
        let keys: Vec<&str> = out.keys().map(String::as_str).collect();
        assert_eq!(keys, vec!["a", "b.c", "b.d.e"]);
        assert_eq!(out["b.d.e"], 2.5);
    }
}
