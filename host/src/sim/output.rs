//! Writing a run's files: `metrics.json`, `trajectory.csv` and the SVG plots; and the files of a
//! Monte Carlo (per-run metrics, `summary.json`, the noise-sweep plot).

use super::error::SimError;
use super::frame_log::frames_csv;
use super::metrics::{to_json, trajectory_csv};
use super::montecarlo::{JobResult, Summary};
use super::plots::{plot_noise_sweep, plot_run};
use super::recorder::SwitchEvent;
use super::run::{RunOutput, World};
use super::switch_plot::{plot_switches, SWITCH_PLOT};
use super::teach::OdometryReading;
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

/// File name of the per-frame estimator rows of a pixels run.
pub const FRAMES_FILE: &str = "frames.csv";

/// File name of the per-tick records.
pub const TRAJECTORY_FILE: &str = "trajectory.csv";

/// Writes `metrics.json`, `trajectory.csv` (unless the run streamed it there already) and the
/// plots (from the run's decimated series) of one run into `dir`; returns the files.
pub fn write_run(dir: &Path, world: &World, out: &RunOutput) -> Result<Vec<PathBuf>, SimError> {
    ensure_dir(dir)?;
    let metrics = dir.join("metrics.json");
    write(&metrics, &to_json(&out.metrics)?)?;
    let traj = dir.join(TRAJECTORY_FILE);
    let streamed_here = matches!(&out.trajectory, Some(Ok(path)) if *path == traj);
    if !streamed_here {
        write(&traj, &trajectory_csv(&out.records))?;
    }
    let title = format!(
        "{}: taught path, replayed path ({} {}), key images",
        world.scenario.name, out.metrics.measurement, out.metrics.controller
    );
    plot_run(dir, &title, &world.path, &out.key_poses, &out.plot_series)?;
    let sw = dir.join("switches.csv");
    write(&sw, &switches_csv(&out.switches))?;
    let keys = dir.join("keys.csv");
    write(&keys, &keys_csv(out))?;
    let switch_plot = dir.join(SWITCH_PLOT);
    plot_switches(&switch_plot, &out.switches)?;
    let mut files = vec![metrics, traj, sw, keys];
    if !out.frames.is_empty() {
        let frames = dir.join(FRAMES_FILE);
        write(&frames, &frames_csv(&out.frames))?;
        files.push(frames);
    }
    files.extend(super::plots::RUN_PLOTS.iter().map(|f| dir.join(f)));
    files.push(switch_plot);
    Ok(files)
}

/// Header of `switches.csv`.
pub const SWITCHES_HEADER: &str = "t_s,key_index,key_s_m,robot_s_m,distance_m,cause,\
along_path_error_m,lateral_error_m,heading_error_rad,m0,m_ki";

/// `switches.csv`: one row per switch, with its cause (`image-error`, `timeout`, `route-end`, or
/// empty when the MCU did not tell), the errors at it and m(0), m_ki of the segment it starts
/// (empty where there is none).
pub fn switches_csv(switches: &[SwitchEvent]) -> String {
    let mut text = format!("{SWITCHES_HEADER}\n");
    let opt = |v: f64, digits: usize| {
        if v.is_finite() {
            format!("{v:.digits$}")
        } else {
            String::new()
        }
    };
    for e in switches {
        text.push_str(&format!(
            "{:.3},{},{:.4},{:.4},{:.4},{},{:.4},{:.4},{:.5},{},{}\n",
            e.t_s,
            e.key_index,
            e.key_s_m,
            e.robot_s_m,
            e.distance_m,
            e.cause.map_or("", |c| c.name()),
            e.along_path_error_m,
            e.lateral_error_m,
            e.heading_error_rad,
            opt(e.m0, 5),
            opt(e.m_ki, 5),
        ));
    }
    text
}

/// `keys.csv`: per key image where it was taught, the robot's closest approach, whether that is
/// within the reach radius, and the teach odometry's reading there (distance, pose).
pub fn keys_csv(out: &RunOutput) -> String {
    let mut text = String::from(
        "key_index,s_m,x_m,y_m,closest_m,reached,odometry_distance_m,odometry_x_m,odometry_y_m,odometry_phi_rad\n",
    );
    for (i, (pose, closest)) in out.key_poses.iter().zip(&out.key_closest_m).enumerate() {
        let odometry = out.key_odometry.get(i);
        let field = |f: fn(&OdometryReading) -> f64| odometry.map_or(f64::NAN, f);
        text.push_str(&format!(
            "{i},{:.4},{:.4},{:.4},{:.4},{},{:.4},{:.4},{:.4},{:.5}\n",
            out.key_s_m.get(i).copied().unwrap_or(f64::NAN),
            pose.x_m,
            pose.y_m,
            closest,
            *closest <= out.metrics.reach_radius_m,
            field(|r| r.distance_m),
            field(|r| r.pose.x_m),
            field(|r| r.pose.y_m),
            field(|r| r.pose.phi_rad),
        ));
    }
    text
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::run::{run, RunOptions};
    use crate::sim::scenario::Scenario;

    fn keys_rows(heading_drift_radpm: f64) -> Vec<Vec<String>> {
        let scenario = Scenario::builtin("paper-6.2-rt").unwrap().unwrap();
        let mut world = World::build(&scenario, Path::new(".")).unwrap();
        world.odometry.heading_drift_radpm = heading_drift_radpm;
        let opts = RunOptions {
            max_keys: Some(3),
            ..RunOptions::default()
        };
        let text = keys_csv(&run(&world, &opts).unwrap());
        text.lines()
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    }

    #[test]
    fn keys_csv_carries_the_teach_odometry_and_its_heading_drift() {
        let (exact, drifted) = (keys_rows(0.0), keys_rows(0.05));
        assert_eq!(
            exact[0][6..],
            [
                "odometry_distance_m",
                "odometry_x_m",
                "odometry_y_m",
                "odometry_phi_rad"
            ]
        );
        assert_eq!(exact.len(), 4);
        let num = |rows: &[Vec<String>], r: usize, c: usize| rows[r][c].parse::<f64>().unwrap();
        // Same odometry stream: the distance is unchanged, the heading turned by drift times it.
        let distance = num(&drifted, 3, 6);
        assert!(distance > 2.0 && (distance - num(&exact, 3, 6)).abs() < 1e-4);
        let turn = num(&drifted, 3, 9) - num(&exact, 3, 9);
        assert!(
            (turn - 0.05 * distance).abs() < 1e-3,
            "{turn} over {distance} m"
        );
    }
}
