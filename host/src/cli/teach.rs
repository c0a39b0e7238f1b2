//! `vpf teach`: builds a visual memory from an image sequence (PNG or JPEG, sorted by name) and a
//! calibration, with optional wheel odometry; prints a summary.

use super::estimate::{load_camera, load_image};
use super::BadInput;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use vpf_host::memory::teach::{teach, TeachFrame, TeachOptions};

/// Arguments of `vpf teach`.
#[derive(clap::Args, Debug)]
pub struct TeachArgs {
    /// Directory of the teach drive's images (PNG or JPEG, taken in name order).
    #[arg(long)]
    pub images: PathBuf,
    /// Camera calibration: Kalibr camchain, OpenCV omnidir or camodocal MEI YAML, or vpf's TOML.
    #[arg(long)]
    pub calib: PathBuf,
    /// Output directory of the memory.
    #[arg(long)]
    pub out: PathBuf,
    /// Wheel odometry CSV `t_s,left_m,right_m` (cumulative wheel distances); the frames' times are
    /// their file names' stems in seconds (e.g. 12.250.png).
    #[arg(long)]
    pub odometry: Option<PathBuf>,
    /// A new key image when fewer than this fraction of the last key's features are still tracked.
    #[arg(long, default_value_t = 0.6)]
    pub min_tracked_fraction: f64,
    /// A new key image at the latest after this many frames.
    #[arg(long, default_value_t = 100)]
    pub max_spacing_frames: usize,
    /// A new key image at the latest after this distance by odometry [m].
    #[arg(long)]
    pub max_spacing_m: Option<f64>,
}

/// The image files of `dir`, sorted by name: at least two.
fn image_files(dir: &Path) -> Result<Vec<PathBuf>, BadInput> {
    let files = vpf_host::vision::image_files::image_files(dir).map_err(BadInput::new)?;
    if files.len() < 2 {
        return Err(BadInput::new(format!(
            "{}: {} PNG/JPEG images; a teach drive needs at least 2",
            dir.display(),
            files.len()
        )));
    }
    Ok(files)
}

/// Distance driven (mean of the wheels) at each of `times_s`, interpolated in the odometry CSV.
fn odometry_at(path: &Path, times_s: &[f64]) -> Result<Vec<f64>, BadInput> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| BadInput::new(format!("{}: cannot read: {e}", path.display())))?;
    let mut rows: Vec<(f64, f64)> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || (n == 0 && line.starts_with('t')) {
            continue;
        }
        let v: Result<Vec<f64>, _> = line.split(',').map(|c| c.trim().parse::<f64>()).collect();
        match v.as_deref() {
            Ok([t, l, r]) if t.is_finite() && l.is_finite() && r.is_finite() => {
                if rows.last().is_some_and(|p| p.0 >= *t) {
                    return Err(BadInput::new(format!(
                        "{}: line {}: field `t_s`: times must increase",
                        path.display(),
                        n + 1
                    )));
                }
                rows.push((*t, (l + r) / 2.0));
            }
            _ => {
                return Err(BadInput::new(format!(
                    "{}: line {}: expected `t_s,left_m,right_m` (three finite numbers)",
                    path.display(),
                    n + 1
                )))
            }
        }
    }
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Err(BadInput::new(format!(
            "{}: no odometry rows",
            path.display()
        )));
    };
    let base = {
        let t0 = times_s.first().copied().unwrap_or(first.0);
        interpolate(&rows, t0)
    };
    times_s
        .iter()
        .map(|&t| {
            if t < first.0 || t > last.0 {
                Err(BadInput::new(format!(
                    "{}: a frame at t = {t} s lies outside the odometry's {}..{} s",
                    path.display(),
                    first.0,
                    last.0
                )))
            } else {
                Ok(interpolate(&rows, t) - base)
            }
        })
        .collect()
}

fn interpolate(rows: &[(f64, f64)], t: f64) -> f64 {
    let i = rows.partition_point(|r| r.0 <= t);
    match (i.checked_sub(1).and_then(|j| rows.get(j)), rows.get(i)) {
        (Some(a), Some(b)) => a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0),
        (Some(a), None) => a.1,
        (None, Some(b)) => b.1,
        (None, None) => 0.0,
    }
}

/// Runs `vpf teach`.
pub fn run(args: &TeachArgs) -> anyhow::Result<()> {
    let (camera, calibration) = load_camera(&args.calib)?;
    let files = image_files(&args.images)?;
    let odometry = match &args.odometry {
        None => None,
        Some(path) => {
            let times: Result<Vec<f64>, BadInput> = files
                .iter()
                .map(|f| {
                    f.file_stem()
                        .and_then(|s| s.to_str())
                        .and_then(|s| s.parse::<f64>().ok())
                        .ok_or_else(|| {
                            BadInput::new(format!(
                                "{}: with --odometry a frame's name must be its time in seconds",
                                f.display()
                            ))
                        })
                })
                .collect();
            Some(odometry_at(path, &times?)?)
        }
    };
    if !(0.0..=1.0).contains(&args.min_tracked_fraction) {
        return Err(BadInput::new("--min-tracked-fraction must be in [0, 1]").into());
    }
    let options = TeachOptions {
        min_tracked_fraction: args.min_tracked_fraction,
        max_spacing_frames: args.max_spacing_frames.max(1),
        max_spacing_m: args.max_spacing_m,
        ..TeachOptions::default()
    };
    let bar = ProgressBar::new(files.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("teach {bar:40} {pos}/{len} frames {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let frames = files.iter().enumerate().map(|(i, f)| {
        load_image(f, &camera).map(|image| TeachFrame {
            name: f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            image,
            odometry_m: odometry.as_ref().and_then(|o| o.get(i).copied()),
        })
    });
    let memory = teach(calibration, frames, &options, |_| bar.inc(1)).map_err(BadInput::new)?;
    bar.finish_and_clear();
    memory.save(&args.out)?;
    let spacing: Vec<usize> = memory.segments.iter().map(|s| s.spacing_frames).collect();
    let features: Vec<usize> = memory
        .keys
        .iter()
        .map(|k| k.matches.len())
        .skip(1)
        .collect();
    let mean = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len().max(1) as f64;
    println!(
        "{} frames, {} key images -> {}",
        files.len(),
        memory.keys.len(),
        args.out.display()
    );
    println!(
        "spacing: {:.1} frames mean ({}..{})",
        mean(&spacing),
        spacing.iter().min().unwrap_or(&0),
        spacing.iter().max().unwrap_or(&0)
    );
    let metres: Vec<f64> = memory.segments.iter().filter_map(|s| s.spacing_m).collect();
    if !metres.is_empty() {
        println!(
            "spacing by odometry: {:.3} m mean",
            metres.iter().sum::<f64>() / metres.len() as f64
        );
    }
    println!(
        "features tracked key to key: {:.0} mean, {} min",
        mean(&features),
        features.iter().min().unwrap_or(&0)
    );
    Ok(())
}
