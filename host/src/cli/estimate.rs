//! `vpf estimate`: one measurement from three images (target key, previous key, current) and a
//! calibration, printed as one JSON object. Also the calibration and image loading that `vpf teach`
//! shares.

use super::BadInput;
use anyhow::Context;
use image::GrayImage;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vpf_host::camera::{calib, Camera, CameraConfig};
use vpf_host::geometry::EstimatorKind;
use vpf_host::vision::frontend::{
    match_three, measure_pixels, pixel_estimator_config, FrontEndOptions,
};
use vpf_host::vision::image_files::read_gray;
use vpf_host::vision::measure::EstimatedModel;
use vpf_protocol::MeasurementKind;

/// Arguments of `vpf estimate`.
#[derive(clap::Args, Debug)]
pub struct EstimateArgs {
    /// Camera calibration: Kalibr camchain, OpenCV omnidir or camodocal MEI YAML, or vpf's TOML.
    #[arg(long)]
    pub calib: PathBuf,
    /// The target key image I_i.
    #[arg(long)]
    pub target: PathBuf,
    /// The previous key image I_(i-1).
    #[arg(long)]
    pub previous: PathBuf,
    /// The current image.
    #[arg(long)]
    pub current: PathBuf,
    /// Trifocal tensor (tt) or epipolar geometry (eg).
    #[arg(long, value_enum, default_value = "tt")]
    pub method: Method,
    /// Planar (12 elements of T, 4 of E) or full estimator.
    #[arg(long, value_enum, default_value = "planar")]
    pub estimator: Estimator,
    /// Print the JSON object (the only output form; kept for scripts that pass it).
    #[arg(long)]
    pub json: bool,
}

/// The measurement method.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Trifocal tensor of (target, previous, current).
    Tt,
    /// Essential matrix of (current, target).
    Eg,
}

/// The estimator of the method.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Estimator {
    /// Only the elements planar motion leaves non-zero.
    Planar,
    /// All elements.
    Full,
}

/// The camera of a calibration file: Kalibr camchain, OpenCV omnidir, camodocal MEI YAML or the
/// project's TOML (`camera::calib`). Errors name the file and field.
pub fn load_camera(path: &Path) -> Result<(Camera, CameraConfig), BadInput> {
    let origin = path.display().to_string();
    let calibration = calib::read(path).map_err(BadInput::new)?;
    let camera = calibration.camera(&origin).map_err(BadInput::new)?;
    Ok((camera, calibration.config))
}

/// A grayscale image of the camera's size. Errors name the file.
pub fn load_image(path: &Path, camera: &Camera) -> Result<GrayImage, BadInput> {
    read_gray(path, (camera.width_px(), camera.height_px())).map_err(BadInput::new)
}

/// What `vpf estimate` prints.
#[derive(Serialize, Debug)]
pub struct EstimateReport {
    /// "tt" or "eg".
    pub method: &'static str,
    /// "planar" or "full".
    pub estimator: &'static str,
    /// Whether the measurement is valid.
    pub valid: bool,
    /// Protocol flags (reasons when invalid).
    pub flags: u8,
    /// m.
    pub m: f32,
    /// f2.
    pub f2: f32,
    /// f1 * d (EG; 0 for TT).
    pub f1_d: f32,
    /// RANSAC inliers.
    pub inliers: u16,
    /// Correspondences handed to the estimator.
    pub matches: usize,
    /// Image error (19) [px].
    pub image_error_px: f32,
    /// The tensor normalised by T232 (27 values, 0-based [i][j][k] row-major, views target,
    /// previous, current), TT only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tensor: Option<Vec<f64>>,
    /// The essential matrix (9 values, row-major), EG only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub essential: Option<Vec<f64>>,
    /// e_cx (EG only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e_cx: Option<f64>,
    /// e_tx (EG only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e_tx: Option<f64>,
    /// Time of tracking and estimation (images loaded) [ms].
    pub time_ms: f64,
}

/// The report of `args` (everything but printing).
pub fn estimate(args: &EstimateArgs) -> anyhow::Result<EstimateReport> {
    let (camera, _) = load_camera(&args.calib)?;
    let target = load_image(&args.target, &camera)?;
    let previous = load_image(&args.previous, &camera)?;
    let current = load_image(&args.current, &camera)?;
    let kind = match args.method {
        Method::Tt => MeasurementKind::Tt,
        Method::Eg => MeasurementKind::Eg,
    };
    let estimator = match args.estimator {
        Estimator::Planar => EstimatorKind::Planar,
        Estimator::Full => EstimatorKind::Full,
    };
    let t0 = Instant::now();
    let pixels = match_three(&target, &previous, &current, &FrontEndOptions::default())
        .context("tracking")?;
    let cfg = pixel_estimator_config(&camera, kind, estimator);
    let est = measure_pixels(&camera, &cfg, 1, &pixels);
    let time_ms = t0.elapsed().as_secs_f64() * 1e3;
    let m = est.measurement;
    let mut report = EstimateReport {
        method: if kind == MeasurementKind::Tt {
            "tt"
        } else {
            "eg"
        },
        estimator: if estimator == EstimatorKind::Planar {
            "planar"
        } else {
            "full"
        },
        valid: m.flags.is_valid(),
        flags: m.flags.0,
        m: m.m,
        f2: m.f2,
        f1_d: m.f1_times_d,
        inliers: m.inliers,
        matches: est.matches,
        image_error_px: m.image_error_px,
        tensor: None,
        essential: None,
        e_cx: None,
        e_tx: None,
        time_ms,
    };
    match est.model {
        Some(EstimatedModel::Tensor(t)) => report.tensor = Some(t.elements().to_vec()),
        Some(EstimatedModel::Essential { matrix, e_cx, e_tx }) => {
            report.essential = Some(matrix.transpose().iter().copied().collect());
            report.e_cx = Some(e_cx);
            report.e_tx = Some(e_tx);
        }
        None => {}
    }
    Ok(report)
}

/// Runs `vpf estimate`: prints the JSON object.
pub fn run(args: &EstimateArgs) -> anyhow::Result<()> {
    let report = estimate(args)?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use vpf_host::sim::estimator_figures::true_m;
    use vpf_host::sim::pose::Pose;
    use vpf_host::vision::render::BoxRoom;
    use vpf_protocol::MeasurementKind;

    const CALIB: &str = "width_px = 320\nheight_px = 240\nmounting = \"forward\"\n\
        [intrinsics]\nalpha_x = 200.0\nalpha_y = 200.0\nu0 = 159.5\nv0 = 119.5\nxi = 0.0\n";

    #[test]
    fn estimate_on_a_rendered_triplet_prints_m_near_the_truth_and_bad_input_is_named() {
        let dir = std::env::temp_dir().join(format!("vpf-estimate-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let calib = dir.join("camera.toml");
        std::fs::write(&calib, CALIB).unwrap();
        let (camera, _) = load_camera(&calib).unwrap();
        let poses = [
            Pose {
                x_m: 0.0,
                y_m: 0.0,
                phi_rad: 0.0,
            },
            Pose {
                x_m: 0.0,
                y_m: -0.3,
                phi_rad: 0.0,
            },
            Pose {
                x_m: 0.08,
                y_m: -0.15,
                phi_rad: 0.03,
            },
        ];
        let names = ["target.png", "previous.png", "current.png"];
        let room = BoxRoom::default();
        let view = room.view(&camera);
        for (p, n) in poses.iter().zip(names) {
            view.render(p).save(dir.join(n)).unwrap();
        }
        let mut args = EstimateArgs {
            calib: calib.clone(),
            target: dir.join(names[0]),
            previous: dir.join(names[1]),
            current: dir.join(names[2]),
            method: Method::Tt,
            estimator: Estimator::Planar,
            json: true,
        };
        let r = estimate(&args).unwrap();
        let m_true = true_m(MeasurementKind::Tt, &poses[1], &poses[0], &poses[2]).unwrap();
        assert!(r.valid, "{r:?}");
        assert!(
            (f64::from(r.m) - m_true).abs() < 0.02,
            "m {} vs {m_true}",
            r.m
        );
        assert_eq!(r.tensor.as_ref().map(Vec::len), Some(27));
        // Normalised by T232 (0-based [1][2][1] = index 9 + 6 + 1).
        assert!((r.tensor.as_ref().unwrap()[16] - 1.0).abs() < 1e-9);
        assert!(r.matches >= 50 && usize::from(r.inliers) <= r.matches);
        args.method = Method::Eg;
        let r = estimate(&args).unwrap();
        assert_eq!(r.essential.as_ref().map(Vec::len), Some(9));
        assert!(r.e_cx.is_some() && r.e_tx.is_some() && r.tensor.is_none());
        // Bad input: exit status 2, the file and field named.
        std::fs::write(
            &calib,
            CALIB.replace("alpha_x = 200.0", "alpha_x = \"big\""),
        )
        .unwrap();
        let e = estimate(&args).unwrap_err();
        assert_eq!(crate::cli::exit_code(&e), crate::cli::EXIT_BAD_INPUT);
        assert!(
            e.to_string().contains("camera.toml") && e.to_string().contains("alpha_x"),
            "{e}"
        );
        std::fs::write(&calib, CALIB).unwrap();
        args.current = dir.join("absent.png");
        let e = estimate(&args).unwrap_err();
        assert_eq!(crate::cli::exit_code(&e), crate::cli::EXIT_BAD_INPUT);
        assert!(e.to_string().contains("absent.png"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
