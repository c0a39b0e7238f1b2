//! The camera's mounting on the robot (method.md §1) and the camera description of a scenario file.

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use super::{CameraError, CameraIntrinsics};

/// Accepted deviation of a mounting matrix from a rotation.
const ROTATION_TOLERANCE: f64 = 1e-9;

/// R_mount of [`Mounting::Up`]: canonical = (x_s, -z_s, y_s).
pub(super) fn up_rotation() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
}

/// How the camera is mounted: the rotation from its sensor frame into the canonical frame (method.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mounting {
    /// Sensor frame = canonical frame (a camera looking forward, image y down).
    Forward,
    /// Looking up, sensor z up and sensor y along the heading: canonical = (x_s, -z_s, y_s).
    Up,
    /// Any other mounting: the row-major matrix R_mount with canonical = R_mount * sensor.
    Matrix {
        /// Rows of R_mount.
        rows: [[f64; 3]; 3],
    },
}

impl Mounting {
    /// R_mount (sensor -> canonical) after checking it is a proper rotation.
    pub fn rotation(&self) -> Result<Matrix3<f64>, CameraError> {
        let r = match self {
            Mounting::Forward => Matrix3::identity(),
            Mounting::Up => up_rotation(),
            Mounting::Matrix { rows } => Matrix3::from_fn(|i, j| rows[i][j]),
        };
        if r.iter().any(|x| !x.is_finite()) {
            return Err(CameraError::NonFinite { field: "mounting" });
        }
        let orthonormal =
            (r.transpose() * r - Matrix3::identity()).abs().max() < ROTATION_TOLERANCE;
        if !orthonormal || (r.determinant() - 1.0).abs() > ROTATION_TOLERANCE {
            return Err(CameraError::NotARotation);
        }
        Ok(r)
    }
}

/// A camera as a scenario file describes it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraConfig {
    /// Intrinsics of the unified model.
    pub intrinsics: CameraIntrinsics,
    /// Image width (pixels).
    pub width_px: u32,
    /// Image height (pixels).
    pub height_px: u32,
    /// Mounting on the robot.
    pub mounting: Mounting,
}
