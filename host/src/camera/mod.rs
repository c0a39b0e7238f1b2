//! The unified camera model (method.md §2, paper eq. (2)) and the camera's mounting on the robot (method.md §1).
//!
//! Two frames matter here:
//! * the **sensor frame** of the camera, in which the intrinsics project and lift rays;
//! * the **canonical frame** (X lateral right, Y down, Z forward) in which all geometry is estimated.
//!
//! [`CameraIntrinsics`] works in the sensor frame only. [`Camera`] adds the image size and the mounting
//! rotation `R_mount` (sensor -> canonical), so [`Camera::project`] and [`Camera::lift`] take and return
//! canonical rays.

pub mod calib;
mod distortion;
mod error;
mod intrinsics;
mod mounting;
mod presets;
#[cfg(test)]
mod tests;

pub use distortion::RadTan;
pub use error::CameraError;
pub use intrinsics::{CameraIntrinsics, CameraKind};
pub use mounting::{CameraConfig, Mounting};

use nalgebra::{Matrix3, Vector3};

/// A calibrated, mounted camera: projects canonical rays to pixels inside its image and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    intrinsics: CameraIntrinsics,
    width_px: u32,
    height_px: u32,
    r_mount: Matrix3<f64>,
}

impl Camera {
    /// A camera from validated intrinsics, image size and mounting.
    pub fn new(
        intrinsics: CameraIntrinsics,
        width_px: u32,
        height_px: u32,
        mounting: Mounting,
    ) -> Result<Camera, CameraError> {
        intrinsics.validate()?;
        if width_px == 0 {
            return Err(CameraError::EmptyImage { field: "width_px" });
        }
        if height_px == 0 {
            return Err(CameraError::EmptyImage { field: "height_px" });
        }
        Ok(Camera {
            intrinsics,
            width_px,
            height_px,
            r_mount: mounting.rotation()?,
        })
    }

    /// A camera from its scenario description.
    pub fn from_config(config: &CameraConfig) -> Result<Camera, CameraError> {
        Camera::new(
            config.intrinsics,
            config.width_px,
            config.height_px,
            config.mounting,
        )
    }

    /// The intrinsics.
    pub fn intrinsics(&self) -> &CameraIntrinsics {
        &self.intrinsics
    }

    /// Image width (pixels).
    pub fn width_px(&self) -> u32 {
        self.width_px
    }

    /// Image height (pixels).
    pub fn height_px(&self) -> u32 {
        self.height_px
    }

    /// R_mount: canonical ray = R_mount * sensor ray.
    pub fn r_mount(&self) -> &Matrix3<f64> {
        &self.r_mount
    }

    /// Whether a pixel lies in the image, [0, width) x [0, height).
    pub fn in_image(&self, pixel: [f64; 2]) -> bool {
        (0.0..f64::from(self.width_px)).contains(&pixel[0])
            && (0.0..f64::from(self.height_px)).contains(&pixel[1])
    }

    /// Projects a canonical-frame ray to a pixel; `None` if invalid for the model or outside the image.
    pub fn project(&self, ray_canonical: &Vector3<f64>) -> Option<[f64; 2]> {
        let ray_sensor = self.r_mount.transpose() * ray_canonical;
        self.intrinsics
            .project(&ray_sensor)
            .filter(|p| self.in_image(*p))
    }

    /// Lifts a pixel of the image to the canonical-frame unit ray; `None` outside the image or the model.
    pub fn lift(&self, pixel: [f64; 2]) -> Option<Vector3<f64>> {
        if !self.in_image(pixel) {
            return None;
        }
        self.intrinsics
            .lift(pixel)
            .map(|ray_sensor| self.r_mount * ray_sensor)
    }
}
