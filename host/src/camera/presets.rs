//! Ready-made cameras: one constructor per kind of camera (checking xi) and the paper's cameras.

use super::mounting::up_rotation;
use super::{Camera, CameraError, CameraIntrinsics, CameraKind, Mounting};

impl Camera {
    /// Like [`Camera::new`], also checking that xi is that of `kind`.
    fn of_kind(
        kind: CameraKind,
        intrinsics: CameraIntrinsics,
        width_px: u32,
        height_px: u32,
        mounting: Mounting,
    ) -> Result<Camera, CameraError> {
        if intrinsics.xi.is_finite() && intrinsics.kind() != kind {
            return Err(CameraError::XiMismatch {
                kind,
                xi: intrinsics.xi,
            });
        }
        Camera::new(intrinsics, width_px, height_px, mounting)
    }

    /// A pinhole camera (xi = 0) looking forward.
    pub fn perspective_forward(
        intrinsics: CameraIntrinsics,
        width_px: u32,
        height_px: u32,
    ) -> Result<Camera, CameraError> {
        Camera::of_kind(
            CameraKind::Perspective,
            intrinsics,
            width_px,
            height_px,
            Mounting::Forward,
        )
    }

    /// A hypercatadioptric camera (0 < xi < 1) looking up.
    pub fn hypercatadioptric_up(
        intrinsics: CameraIntrinsics,
        width_px: u32,
        height_px: u32,
    ) -> Result<Camera, CameraError> {
        Camera::of_kind(
            CameraKind::Hypercatadioptric,
            intrinsics,
            width_px,
            height_px,
            Mounting::Up,
        )
    }

    /// A paracatadioptric camera (xi = 1) looking up.
    pub fn paracatadioptric_up(
        intrinsics: CameraIntrinsics,
        width_px: u32,
        height_px: u32,
    ) -> Result<Camera, CameraError> {
        Camera::of_kind(
            CameraKind::Paracatadioptric,
            intrinsics,
            width_px,
            height_px,
            Mounting::Up,
        )
    }

    /// A fisheye camera (xi > 1) looking forward (as on the paper's real robot, 6.5).
    pub fn fisheye_forward(
        intrinsics: CameraIntrinsics,
        width_px: u32,
        height_px: u32,
    ) -> Result<Camera, CameraError> {
        Camera::of_kind(
            CameraKind::Fisheye,
            intrinsics,
            width_px,
            height_px,
            Mounting::Forward,
        )
    }

    /// The paper's 6.1 camera: hypercatadioptric 800x600, alpha 742/745, centre 400/300, xi 0.9662, looking up.
    pub fn paper_hypercatadioptric_6_1() -> Camera {
        Camera {
            intrinsics: CameraIntrinsics::new(742.0, 745.0, 400.0, 300.0, 0.9662),
            width_px: 800,
            height_px: 600,
            r_mount: up_rotation(),
        }
    }

    /// The paper's 6.2 camera: paracatadioptric 1024x768, alpha 950/954, centre 512/384, xi 1, looking up.
    pub fn paper_paracatadioptric_6_2() -> Camera {
        Camera {
            intrinsics: CameraIntrinsics::new(950.0, 954.0, 512.0, 384.0, 1.0),
            width_px: 1024,
            height_px: 768,
            r_mount: up_rotation(),
        }
    }
}
