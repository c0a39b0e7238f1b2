//! Why a camera description is rejected: [`CameraError`], naming the field of the description.

use super::CameraKind;

/// Why a camera description is rejected. Each variant names the field of the camera description
/// ([`CameraConfig`](super::CameraConfig), as in a scenario's `[camera]` section) it is about: see [`CameraError::field`].
#[derive(Debug, Clone, PartialEq)]
pub enum CameraError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// The parameter: `intrinsics.alpha_x`, `intrinsics.distortion.k1`, `mounting`.
        field: &'static str,
    },
    /// A focal length (alpha_x or alpha_y) is not strictly positive.
    NonPositiveFocal {
        /// `intrinsics.alpha_x` or `intrinsics.alpha_y`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The mirror parameter xi is negative.
    NegativeXi {
        /// The value given.
        xi: f64,
    },
    /// xi does not match the kind of camera asked for (e.g. xi != 1 for a paracatadioptric camera).
    XiMismatch {
        /// The kind asked for.
        kind: CameraKind,
        /// The xi given.
        xi: f64,
    },
    /// Width or height is zero.
    EmptyImage {
        /// `width_px` or `height_px`.
        field: &'static str,
    },
    /// The mounting matrix is not a proper rotation (orthonormal, determinant +1).
    NotARotation,
}

impl CameraError {
    /// The field of the camera description the error is about (`intrinsics.xi`, `width_px`).
    pub fn field(&self) -> &'static str {
        match self {
            CameraError::NonFinite { field }
            | CameraError::NonPositiveFocal { field, .. }
            | CameraError::EmptyImage { field } => field,
            CameraError::NegativeXi { .. } | CameraError::XiMismatch { .. } => "intrinsics.xi",
            CameraError::NotARotation => "mounting",
        }
    }

    /// What is wrong with the field, worded to follow its name (`= -1 must be > 0`).
    pub fn problem(&self) -> String {
        match self {
            CameraError::NonFinite { .. } => "is not finite".into(),
            CameraError::NonPositiveFocal { value, .. } => format!("= {value} must be > 0"),
            CameraError::NegativeXi { xi } => format!("= {xi} must be >= 0"),
            CameraError::XiMismatch { kind, xi } => {
                format!("= {xi} does not describe a {kind:?} camera")
            }
            CameraError::EmptyImage { .. } => "= 0 must be > 0".into(),
            CameraError::NotARotation => "is not a proper rotation".into(),
        }
    }
}

impl core::fmt::Display for CameraError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "camera {} {}", self.field(), self.problem())
    }
}

impl std::error::Error for CameraError {}
