//! Calibration files: Kalibr camchain YAML (`omni` and `pinhole` with `radtan`), OpenCV omnidir
//! YAML (cv::FileStorage), camodocal / VINS `MEI` YAML, and the project's own TOML, each mapped to
//! the unified model's intrinsics (method.md §2) with radial-tangential distortion and the image
//! size. The formats are described, with examples, in `docs/calibration.md`.
//!
//! YAML is read with `serde_yaml_ng`: the maintained fork of the deprecated `serde_yaml` with the
//! same serde data model, so the fields are deserialized through `serde_path_to_error` and an error
//! names the field as the scenario files' errors do. OpenCV's FileStorage files are not plain YAML
//! (a `%YAML:1.0` directive and `!!opencv-matrix` tags): [`yaml::strip_opencv`] removes both before
//! parsing.

mod error;
mod formats;
#[cfg(test)]
mod tests;
mod yaml;

pub use error::CalibError;
pub use formats::CalibFormat;

use super::{Camera, CameraConfig, CameraIntrinsics, Mounting};

/// A calibration read from a file: the camera description and the format it came in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Intrinsics, image size and mounting. Third-party formats carry no mounting: it is
    /// [`Mounting::Forward`] for them (sensor frame = canonical frame).
    pub config: CameraConfig,
    /// The format of the file.
    pub format: CalibFormat,
}

impl Calibration {
    /// The camera (the intrinsics validated).
    pub fn camera(&self, origin: &str) -> Result<Camera, CalibError> {
        Camera::from_config(&self.config)
            .map_err(|e| CalibError::field(origin, e.field(), e.problem()))
    }

    /// The same calibration with another mounting.
    pub fn with_mounting(self, mounting: Mounting) -> Self {
        Self {
            config: CameraConfig {
                mounting,
                ..self.config
            },
            ..self
        }
    }
}

/// Reads a calibration file of any of the supported formats (told apart by their content).
pub fn read(path: &std::path::Path) -> Result<Calibration, CalibError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CalibError::Read {
        file: origin.clone(),
        problem: e.to_string(),
    })?;
    read_str(&text, &origin)
}

/// Reads calibration text; `origin` names it in errors.
pub fn read_str(text: &str, origin: &str) -> Result<Calibration, CalibError> {
    let format = CalibFormat::detect(text);
    let config = match format {
        CalibFormat::Kalibr => formats::kalibr(text, origin)?,
        CalibFormat::OpencvOmnidir => formats::opencv_omnidir(text, origin)?,
        CalibFormat::CamodocalMei => formats::camodocal_mei(text, origin)?,
        CalibFormat::VpfToml => formats::vpf_toml(text, origin)?,
    };
    let calibration = Calibration { config, format };
    // Validated here, so a file with a zero focal length is refused when read.
    calibration.camera(origin)?;
    Ok(calibration)
}

/// The project's TOML calibration of `camera` (what [`read_str`] reads back).
pub fn to_toml(camera: &Camera) -> Result<String, CalibError> {
    let r = camera.r_mount();
    let mounting = [Mounting::Forward, Mounting::Up]
        .into_iter()
        .find(|m| m.rotation().is_ok_and(|m| (m - r).abs().max() < 1e-12))
        .unwrap_or(Mounting::Matrix {
            rows: [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)])),
        });
    let config = CameraConfig {
        intrinsics: *camera.intrinsics(),
        width_px: camera.width_px(),
        height_px: camera.height_px(),
        mounting,
    };
    toml::to_string(&config).map_err(|e| CalibError::field("calibration.toml", "", e.to_string()))
}

/// Intrinsics from focal lengths, principal point, xi and the four radtan coefficients (a
/// distortion of zeros is none).
fn intrinsics(f: [f64; 2], c: [f64; 2], xi: f64, radtan: [f64; 4]) -> CameraIntrinsics {
    let mut k = CameraIntrinsics::new(f[0], f[1], c[0], c[1], xi);
    if radtan.iter().any(|v| *v != 0.0) {
        k.distortion = Some(super::RadTan {
            k1: radtan[0],
            k2: radtan[1],
            p1: radtan[2],
            p2: radtan[3],
        });
    }
    k
}
