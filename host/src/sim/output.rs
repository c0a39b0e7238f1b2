//! Writing a run's files: `metrics.json`, `trajectory.csv` and the SVG plots; and the files of a
//! Monte Carlo (per-run metrics, `summary.json`, the noise-sweep plot).

use super::error::SimError;
use super::metrics::{to_json, trajectory_csv};
use super::montecarlo::{JobResult, Summary};
use super::plots::{plot_noise_sweep, plot_run};
use super::run::{RunOutput, World};
use std::path::{Path, PathBuf};

fn write(path: &Path, text: &str) -> Result<(), SimError> {
    std::fs::write(path, text).map_err(|source| SimError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Creates `dir` (and its parents).
pub fn ensure_dir(dir: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Io {
        path: dir.display().to_string(),
        source,
    })
}

/// Writes `metrics.json`, `trajectory.csv` and the plots of one run into `dir`; returns the files.
pub fn write_run(dir: &Path, world: &World, out: &RunOutput) -> Result<Vec<PathBuf>, SimError> {
    ensure_dir(dir)?;
    let metrics = dir.join("metrics.json");
    write(&metrics, &to_json(&out.metrics)?)?;
    let traj = dir.join("trajectory.csv");
    write(&traj, &trajectory_csv(&out.records))?;
    let title = format!(
        "{}: taught path, replayed path ({} {}), key images",
        world.scenario.name, out.metrics.measurement, out.metrics.controller
    );
    plot_run(dir, &title, &world.path, &out.key_poses, &out.records)?;
    let sw = dir.join("switches.csv");
    let mut text = String::from("t_s,key_index,key_s_m,robot_s_m,distance_m\n");
    for e in &out.switches {
        text.push_str(&format!(
            "{:.3},{},{:.4},{:.4},{:.4}\n",
            e.t_s, e.key_index, e.key_s_m, e.robot_s_m, e.distance_m
        ));
    }
    write(&sw, &text)?;
    let keys = dir.join("keys.csv");
    let mut text = String::from("key_index,s_m,x_m,y_m,closest_m,reached\n");
    for (i, (pose, closest)) in out.key_poses.iter().zip(&out.key_closest_m).enumerate() {
        text.push_str(&format!(
            "{i},{:.4},{:.4},{:.4},{:.4},{}\n",
            out.key_s_m.get(i).copied().unwrap_or(f64::NAN),
            pose.x_m,
            pose.y_m,
            closest,
            *closest <= out.metrics.reach_radius_m
        ));
    }
    write(&keys, &text)?;
    let mut files = vec![metrics, traj, sw, keys];
    files.extend(super::plots::RUN_PLOTS.iter().map(|f| dir.join(f)));
    Ok(files)
}

/// Writes `runs/noise<level>-seed<seed>.json` for every run (the metrics, or for a failed run
/// `...-failed.json` with its reason), `summary.json`, and for a sweep with more than one level
/// `noise_sweep.svg`; returns the summary file.
pub fn write_monte_carlo(
    dir: &Path,
    runs: &[JobResult],
    summary: &Summary,
) -> Result<PathBuf, SimError> {
    let run_dir = dir.join("runs");
    ensure_dir(&run_dir)?;
    for r in runs {
        let (name, text) = match r {
            Ok(m) => (
                format!("noise{:.2}-seed{}.json", m.pixel_noise_px, m.seed),
                to_json(m)?,
            ),
            Err(f) => (
                format!("noise{:.2}-seed{}-failed.json", f.pixel_noise_px, f.seed),
                to_json(f)?,
            ),
        };
        write(&run_dir.join(name), &text)?;
    }
    let file = dir.join("summary.json");
    write(&file, &to_json(summary)?)?;
    if summary.levels.len() > 1 {
        let rows: Vec<(f64, f64, f64)> = summary
            .levels
            .iter()
            .map(|l| {
                let get = |k: &str| l.metrics.get(k).map_or(f64::NAN, |s| s.mean);
                (
                    l.pixel_noise_px,
                    get("mean_position_error_m"),
                    get("mean_angular_error_rad"),
                )
            })
            .collect();
        plot_noise_sweep(&dir.join("noise_sweep.svg"), &rows)?;
    }
    Ok(file)
}
