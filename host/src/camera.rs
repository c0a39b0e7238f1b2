//! The unified camera model (method.md §2, paper eq. (2)) and the camera's mounting on the robot (method.md §1).
//!
//! Two frames matter here:
//! * the **sensor frame** of the camera, in which the intrinsics project and lift rays;
//! * the **canonical frame** (X lateral right, Y down, Z forward) in which all geometry is estimated.
//!
//! [`CameraIntrinsics`] works in the sensor frame only. [`Camera`] adds the image size and the mounting
//! rotation `R_mount` (sensor -> canonical), so [`Camera::project`] and [`Camera::lift`] take and return
//! canonical rays.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Largest number of Newton steps spent undistorting one point.
const UNDISTORT_MAX_ITERATIONS: usize = 30;
/// Accepted residual of the undistortion on the normalised plane (dimensionless).
const UNDISTORT_TOLERANCE: f64 = 1e-13;
/// Accepted deviation of a mounting matrix from a rotation.
const ROTATION_TOLERANCE: f64 = 1e-9;

/// Why a camera description is rejected. Each variant names the field of the camera description
/// ([`CameraConfig`], as in a scenario's `[camera]` section) it is about: see [`CameraError::field`].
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

/// Radial-tangential distortion on the normalised plane (Kalibr `radtan`, OpenCV's first four coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RadTan {
    /// Radial coefficient of r^2.
    pub k1: f64,
    /// Radial coefficient of r^4.
    pub k2: f64,
    /// First tangential coefficient.
    pub p1: f64,
    /// Second tangential coefficient.
    pub p2: f64,
}

impl RadTan {
    /// Distorts a normalised point (x, y).
    pub fn distort(&self, m: [f64; 2]) -> [f64; 2] {
        let [x, y] = m;
        let r2 = x * x + y * y;
        let radial = 1.0 + self.k1 * r2 + self.k2 * r2 * r2;
        [
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        ]
    }

    /// Jacobian of [`RadTan::distort`] at (x, y), row-major.
    fn jacobian(&self, m: [f64; 2]) -> [[f64; 2]; 2] {
        let [x, y] = m;
        let r2 = x * x + y * y;
        let radial = 1.0 + self.k1 * r2 + self.k2 * r2 * r2;
        // d(radial)/dx = 2 x g, d(radial)/dy = 2 y g.
        let g = self.k1 + 2.0 * self.k2 * r2;
        let cross = 2.0 * x * y * g + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
        [
            [
                radial + 2.0 * x * x * g + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
                cross,
            ],
            [
                cross,
                radial + 2.0 * y * y * g + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
            ],
        ]
    }

    /// Inverts [`RadTan::distort`] by Newton's method; `None` if it does not converge (e.g. far outside
    /// the region where the polynomial is invertible).
    pub fn undistort(&self, distorted: [f64; 2]) -> Option<[f64; 2]> {
        let mut m = distorted;
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let d = self.distort(m);
            let rx = d[0] - distorted[0];
            let ry = d[1] - distorted[1];
            if rx.abs().max(ry.abs()) < UNDISTORT_TOLERANCE {
                return Some(m);
            }
            let [[a, b], [c, e]] = self.jacobian(m);
            let det = a * e - b * c;
            if !det.is_finite() || det.abs() < 1e-12 {
                return None;
            }
            m = [
                m[0] - (e * rx - b * ry) / det,
                m[1] - (a * ry - c * rx) / det,
            ];
            if !(m[0].is_finite() && m[1].is_finite()) {
                return None;
            }
        }
        let d = self.distort(m);
        ((d[0] - distorted[0]).abs().max((d[1] - distorted[1]).abs()) < UNDISTORT_TOLERANCE)
            .then_some(m)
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
            Mounting::Up => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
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
            r_mount: Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
        }
    }

    /// The paper's 6.2 camera: paracatadioptric 1024x768, alpha 950/954, centre 512/384, xi 1, looking up.
    pub fn paper_paracatadioptric_6_2() -> Camera {
        Camera {
            intrinsics: CameraIntrinsics::new(950.0, 954.0, 512.0, 384.0, 1.0),
            width_px: 1024,
            height_px: 768,
            r_mount: Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[derive(Deserialize)]
    struct VectorParams {
        ax: f64,
        ay: f64,
        u0: f64,
        v0: f64,
        xi: f64,
    }

    #[derive(Deserialize)]
    struct CameraVector {
        camera: String,
        params: VectorParams,
        pixel: [f64; 2],
        sphere: [f64; 3],
    }

    fn camera_vectors() -> Vec<CameraVector> {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/data/vectors/unified_camera.json"
        );
        let text = std::fs::read_to_string(path).expect("vectors/unified_camera.json is readable");
        serde_json::from_str(&text).expect("unified_camera.json parses")
    }

    #[test]
    fn reference_vectors_both_ways() {
        let vectors = camera_vectors();
        assert_eq!(vectors.len(), 24);
        let mut kinds = std::collections::BTreeSet::new();
        for v in &vectors {
            let p = &v.params;
            let intr = CameraIntrinsics::new(p.ax, p.ay, p.u0, p.v0, p.xi);
            intr.validate().unwrap();
            let expected_kind = match v.camera.as_str() {
                "perspective" => CameraKind::Perspective,
                "hypercatadioptric" => CameraKind::Hypercatadioptric,
                "paracatadioptric" => CameraKind::Paracatadioptric,
                "fisheye" => CameraKind::Fisheye,
                other => panic!("unknown camera {other}"),
            };
            assert_eq!(intr.kind(), expected_kind);
            kinds.insert(v.camera.clone());
            let sphere = Vector3::from(v.sphere);
            let px = intr.project(&sphere).expect("reference ray projects");
            assert!(
                (px[0] - v.pixel[0]).abs() < 1e-9 && (px[1] - v.pixel[1]).abs() < 1e-9,
                "{px:?} vs {:?}",
                v.pixel
            );
            // Projection takes rays of any length.
            let px_scaled = intr.project(&(sphere * 3.7)).unwrap();
            assert!((px_scaled[0] - px[0]).abs() < 1e-9);
            let ray = intr.lift(v.pixel).expect("reference pixel lifts");
            assert!(
                (ray - sphere).norm() < 1e-9,
                "{} {ray:?} vs {sphere:?}",
                v.camera
            );
            assert!((ray.norm() - 1.0).abs() < 1e-12);
        }
        assert_eq!(kinds.len(), 4);
    }

    #[test]
    fn validity_region() {
        let persp = CameraIntrinsics::new(742.0, 745.0, 400.0, 300.0, 0.0);
        assert!(
            persp.project(&Vector3::new(0.1, 0.0, -1.0)).is_none(),
            "behind a pinhole"
        );
        assert!(
            persp.project(&Vector3::new(1.0, 0.0, 0.0)).is_none(),
            "at 90 degrees"
        );
        let hyper = CameraIntrinsics::new(742.0, 745.0, 400.0, 300.0, 0.9662);
        assert!(hyper.project(&Vector3::new(0.5, 0.0, -0.5)).is_some()); // z = -0.707 > -0.9662
        assert!(hyper.project(&Vector3::new(0.1, 0.0, -1.0)).is_none()); // z = -0.995
        let fish = CameraIntrinsics::new(300.0, 300.0, 320.0, 240.0, 1.6);
        assert!(fish.project(&Vector3::new(1.0, 0.0, -0.5)).is_some()); // z = -0.447 > -0.625
        assert!(fish.project(&Vector3::new(1.0, 0.0, -1.0)).is_none()); // z = -0.707
        assert!(persp.project(&Vector3::zeros()).is_none());
        assert!(persp.project(&Vector3::new(f64::NAN, 0.0, 1.0)).is_none());
        // Fisheye: far normalised points have a negative square root (1 + (1 - xi^2) r^2 < 0).
        assert!(fish.lift([320.0 + 300.0 * 1.0, 240.0]).is_none());
        assert!(fish.lift([320.0 + 300.0 * 0.5, 240.0]).is_some());
        assert!(persp.lift([f64::INFINITY, 0.0]).is_none());
    }

    fn random_valid_ray(
        rng: &mut ChaCha8Rng,
        intr: &CameraIntrinsics,
        max_angle_rad: f64,
    ) -> Vector3<f64> {
        loop {
            let theta = rng.random_range(0.0..max_angle_rad);
            let az = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let ray = Vector3::new(theta.sin() * az.cos(), theta.sin() * az.sin(), theta.cos());
            if intr.is_valid_unit_ray(&ray) {
                return ray;
            }
        }
    }

    #[test]
    fn distortion_round_trips() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let dist = RadTan {
            k1: -0.28,
            k2: 0.07,
            p1: 1.8e-4,
            p2: -2.3e-4,
        };
        for (xi, max_angle) in [(0.0, 0.9), (0.9662, 1.6), (1.0, 1.6), (1.6, 1.9)] {
            let mut intr = CameraIntrinsics::new(500.0, 505.0, 320.0, 240.0, xi);
            intr.distortion = Some(dist);
            intr.validate().unwrap();
            let mut checked = 0;
            for _ in 0..500 {
                let ray = random_valid_ray(&mut rng, &intr, max_angle);
                // Keep to the region where this radial polynomial is monotone (|m| < 1).
                let m = ray.xy().norm() / (ray.z + xi);
                if m > 1.0 {
                    continue;
                }
                let px = intr.project(&ray).unwrap();
                let back = intr.lift(px).expect("distorted pixel lifts");
                assert!(
                    (back - ray).norm() < 1e-9,
                    "xi {xi}: {ray:?} -> {px:?} -> {back:?}"
                );
                checked += 1;
            }
            assert!(checked > 200);
            // Distortion really moved the pixels.
            let undist = CameraIntrinsics {
                distortion: None,
                ..intr
            };
            let ray = Vector3::new(0.3, 0.2, 1.0).normalize();
            let a = intr.project(&ray).unwrap();
            let b = undist.project(&ray).unwrap();
            assert!(
                (a[0] - b[0]).hypot(a[1] - b[1]) > 0.1,
                "xi {xi}: {a:?} vs {b:?}"
            );
        }
    }

    #[test]
    fn undistort_inverts_distort() {
        let dist = RadTan {
            k1: 0.1,
            k2: -0.02,
            p1: 1e-3,
            p2: 2e-3,
        };
        for m in [[0.0, 0.0], [0.3, -0.2], [-0.6, 0.5], [0.9, 0.1]] {
            let back = dist.undistort(dist.distort(m)).unwrap();
            assert!((back[0] - m[0]).abs() < 1e-12 && (back[1] - m[1]).abs() < 1e-12);
        }
        assert!(dist.undistort([f64::NAN, 0.0]).is_none());
    }

    #[test]
    fn mounting_up_maps_sensor_axes() {
        let r = Mounting::Up.rotation().unwrap();
        // canonical = (x_s, -z_s, y_s): sensor z (up) is canonical -Y (up), sensor y is forward.
        assert_eq!(
            r * Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, -1.0, 0.0)
        );
        assert_eq!(r * Vector3::new(0.0, 1.0, 0.0), Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(r * Vector3::new(1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
        let bad = Mounting::Matrix {
            rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
        };
        assert_eq!(bad.rotation(), Err(CameraError::NotARotation));
    }

    #[test]
    fn paper_cameras_and_image_bounds() {
        let cam = Camera::paper_paracatadioptric_6_2();
        let same = Camera::paracatadioptric_up(
            CameraIntrinsics::new(950.0, 954.0, 512.0, 384.0, 1.0),
            1024,
            768,
        );
        assert_eq!(Ok(cam), same);
        let hyper = Camera::hypercatadioptric_up(
            CameraIntrinsics::new(742.0, 745.0, 400.0, 300.0, 0.9662),
            800,
            600,
        );
        assert_eq!(Ok(Camera::paper_hypercatadioptric_6_1()), hyper);
        // Straight up (canonical -Y) lands on the principal point.
        let up = cam.project(&Vector3::new(0.0, -1.0, 0.0)).unwrap();
        assert!((up[0] - 512.0).abs() < 1e-12 && (up[1] - 384.0).abs() < 1e-12);
        // A point ahead and above, at 60 degrees elevation, is in the image, in front of the centre (+y_s).
        let ahead = Vector3::new(0.0, -(60f64.to_radians().sin()), 60f64.to_radians().cos());
        let px = cam.project(&ahead).unwrap();
        assert!(px[1] > 384.0);
        let back = cam.lift(px).unwrap();
        assert!((back - ahead).norm() < 1e-12);
        // The horizon is valid for the model but outside a 1024x768 image.
        assert!(cam
            .intrinsics()
            .project(&(cam.r_mount().transpose() * Vector3::z()))
            .is_some());
        assert!(cam.project(&Vector3::z()).is_none());
        assert!(cam.lift([-1.0, 10.0]).is_none());
        assert!(cam.lift([1024.0, 10.0]).is_none());
    }

    #[test]
    fn kind_constructors_check_xi() {
        let intr = CameraIntrinsics::new(300.0, 300.0, 320.0, 240.0, 1.6);
        assert!(Camera::fisheye_forward(intr, 640, 480).is_ok());
        assert!(matches!(
            Camera::perspective_forward(intr, 640, 480),
            Err(CameraError::XiMismatch { .. })
        ));
        assert!(matches!(
            Camera::paracatadioptric_up(intr, 640, 480),
            Err(CameraError::XiMismatch { .. })
        ));
        assert_eq!(
            Camera::fisheye_forward(intr, 0, 480),
            Err(CameraError::EmptyImage { field: "width_px" })
        );
        let bad = CameraIntrinsics {
            alpha_x: -1.0,
            ..intr
        };
        assert_eq!(
            Camera::fisheye_forward(bad, 640, 480),
            Err(CameraError::NonPositiveFocal {
                field: "intrinsics.alpha_x",
                value: -1.0
            })
        );
        assert_eq!(
            CameraError::NonPositiveFocal {
                field: "intrinsics.alpha_x",
                value: -1.0
            }
            .to_string(),
            "camera intrinsics.alpha_x = -1 must be > 0"
        );
        let nan = CameraIntrinsics {
            distortion: Some(RadTan {
                k1: f64::NAN,
                k2: 0.0,
                p1: 0.0,
                p2: 0.0,
            }),
            ..intr
        };
        assert_eq!(
            nan.validate(),
            Err(CameraError::NonFinite {
                field: "intrinsics.distortion.k1"
            })
        );
    }

    #[test]
    fn config_round_trips_through_toml() {
        let cfg = CameraConfig {
            intrinsics: CameraIntrinsics {
                distortion: Some(RadTan {
                    k1: -0.1,
                    k2: 0.01,
                    p1: 0.0,
                    p2: 1e-4,
                }),
                ..CameraIntrinsics::new(950.0, 954.0, 512.0, 384.0, 1.0)
            },
            width_px: 1024,
            height_px: 768,
            mounting: Mounting::Up,
        };
        let text = toml::to_string(&cfg).unwrap();
        let back: CameraConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, cfg);
        let minimal: CameraConfig = toml::from_str(
            "width_px = 640\nheight_px = 480\nmounting = \"forward\"\n[intrinsics]\nalpha_x = 300.0\nalpha_y = 300.0\nu0 = 320.0\nv0 = 240.0\nxi = 1.6\n",
        )
        .unwrap();
        assert_eq!(minimal.intrinsics.distortion, None);
        assert!(Camera::from_config(&minimal).is_ok());
    }
}
