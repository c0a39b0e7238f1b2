//! The intrinsics of the unified model (method.md §2): validation, projection and lifting in the
//! sensor frame, and the kind of camera that xi describes.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{CameraError, RadTan};

/// The kind of central camera, determined by the mirror parameter xi (method.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraKind {
    /// xi = 0: pinhole.
    Perspective,
    /// 0 < xi < 1: hyperbolic mirror.
    Hypercatadioptric,
    /// xi = 1: parabolic mirror.
    Paracatadioptric,
    /// xi > 1: fisheye approximated by the unified model.
    Fisheye,
}

impl CameraKind {
    /// The kind a mirror parameter describes (exact comparisons with 0 and 1: these are calibration constants).
    pub fn from_xi(xi: f64) -> CameraKind {
        if xi == 0.0 {
            CameraKind::Perspective
        } else if xi < 1.0 {
            CameraKind::Hypercatadioptric
        } else if xi == 1.0 {
            CameraKind::Paracatadioptric
        } else {
            CameraKind::Fisheye
        }
    }
}

/// Intrinsics of the unified camera model (method.md §2), all in pixels except the dimensionless xi.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    /// Focal length along x (pixels).
    pub alpha_x: f64,
    /// Focal length along y (pixels).
    pub alpha_y: f64,
    /// Principal point x (pixels).
    pub u0: f64,
    /// Principal point y (pixels).
    pub v0: f64,
    /// Mirror parameter: 0 perspective, (0, 1) hypercatadioptric, 1 paracatadioptric, > 1 fisheye.
    pub xi: f64,
    /// Optional radial-tangential distortion on the normalised plane.
    #[serde(default)]
    pub distortion: Option<RadTan>,
}

impl CameraIntrinsics {
    /// Intrinsics without distortion.
    pub fn new(alpha_x: f64, alpha_y: f64, u0: f64, v0: f64, xi: f64) -> Self {
        CameraIntrinsics {
            alpha_x,
            alpha_y,
            u0,
            v0,
            xi,
            distortion: None,
        }
    }

    /// Checks that every parameter is finite, the focal lengths positive and xi >= 0.
    pub fn validate(&self) -> Result<(), CameraError> {
        let named = [
            ("intrinsics.alpha_x", self.alpha_x),
            ("intrinsics.alpha_y", self.alpha_y),
            ("intrinsics.u0", self.u0),
            ("intrinsics.v0", self.v0),
            ("intrinsics.xi", self.xi),
        ];
        let dist = self
            .distortion
            .map_or([0.0; 4], |d| [d.k1, d.k2, d.p1, d.p2]);
        for (name, value) in named.into_iter().chain(
            [
                "intrinsics.distortion.k1",
                "intrinsics.distortion.k2",
                "intrinsics.distortion.p1",
                "intrinsics.distortion.p2",
            ]
            .into_iter()
            .zip(dist),
        ) {
            if !value.is_finite() {
                return Err(CameraError::NonFinite { field: name });
            }
        }
        for (field, value) in [
            ("intrinsics.alpha_x", self.alpha_x),
            ("intrinsics.alpha_y", self.alpha_y),
        ] {
            if value <= 0.0 {
                return Err(CameraError::NonPositiveFocal { field, value });
            }
        }
        if self.xi < 0.0 {
            return Err(CameraError::NegativeXi { xi: self.xi });
        }
        Ok(())
    }

    /// The kind of camera these intrinsics describe.
    pub fn kind(&self) -> CameraKind {
        CameraKind::from_xi(self.xi)
    }

    /// Whether a unit ray (sensor frame) is inside the model's valid region (method.md §2):
    /// z > -xi for xi <= 1, z > -1/xi for xi > 1.
    pub fn is_valid_unit_ray(&self, ray: &Vector3<f64>) -> bool {
        let bound = if self.xi <= 1.0 {
            -self.xi
        } else {
            -1.0 / self.xi
        };
        ray.z > bound
    }

    /// Projects a sensor-frame ray of any length to a pixel; `None` if the ray is zero, non-finite or
    /// outside the valid region (behind a perspective camera, for instance).
    pub fn project(&self, ray: &Vector3<f64>) -> Option<[f64; 2]> {
        let norm = ray.norm();
        if !norm.is_finite() || norm == 0.0 {
            return None;
        }
        let xs = ray / norm;
        if !self.is_valid_unit_ray(&xs) {
            return None;
        }
        let denom = xs.z + self.xi;
        let m = [xs.x / denom, xs.y / denom];
        let md = self.distortion.map_or(m, |d| d.distort(m));
        let pixel = [
            self.alpha_x * md[0] + self.u0,
            self.alpha_y * md[1] + self.v0,
        ];
        (pixel[0].is_finite() && pixel[1].is_finite()).then_some(pixel)
    }

    /// Lifts a pixel to the sensor-frame unit ray (eq. (2) in the closed form of method.md §2); `None` if the
    /// pixel is outside the model (negative square root, undistortion failure, invalid ray).
    pub fn lift(&self, pixel: [f64; 2]) -> Option<Vector3<f64>> {
        if !(pixel[0].is_finite() && pixel[1].is_finite()) {
            return None;
        }
        let md = [
            (pixel[0] - self.u0) / self.alpha_x,
            (pixel[1] - self.v0) / self.alpha_y,
        ];
        let [u, v] = match self.distortion {
            Some(d) => d.undistort(md)?,
            None => md,
        };
        let r2 = u * u + v * v;
        let disc = 1.0 + (1.0 - self.xi * self.xi) * r2;
        if disc < 0.0 {
            return None;
        }
        let k = (self.xi + disc.sqrt()) / (1.0 + r2);
        let xs = Vector3::new(k * u, k * v, k - self.xi);
        self.is_valid_unit_ray(&xs).then_some(xs)
    }
}
