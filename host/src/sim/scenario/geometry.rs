//! The sections that describe the world: the camera, the scene, the taught path, the key images
//! and the start pose. Each section builds its typed part and names the file and field it
//! refuses.

use super::checks::{at_most_one, finite, positive};
use crate::camera::{Camera, CameraConfig, CameraIntrinsics, Mounting};
use crate::sim::error::{parse_csv_rows, read_text, SimError};
use crate::sim::path::{paper_loop_primitives, Path, Primitive, PAPER_LOOP_START};
use crate::sim::pose::Pose;
use crate::sim::scene::{PointField, Rectangle, Scene};
use serde::{Deserialize, Serialize};

/// Built-in cameras.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CameraPreset {
    /// Hypercatadioptric 800x600, alpha 742/745, centre 400/300, xi 0.9662, looking up (6.1).
    #[serde(rename = "paper-6.1-hypercatadioptric")]
    Hyper61,
    /// Paracatadioptric 1024x768, alpha 950/954, centre 512/384, xi 1, looking up (6.2, 6.3).
    #[serde(rename = "paper-6.2-paracatadioptric")]
    Para62,
}

/// The camera: a preset, or intrinsics + image size + mounting.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    /// A built-in camera (exclusive with the fields below).
    pub preset: Option<CameraPreset>,
    /// Unified-model intrinsics (method.md §2).
    pub intrinsics: Option<CameraIntrinsics>,
    /// Image width [px].
    pub width_px: Option<u32>,
    /// Image height [px].
    pub height_px: Option<u32>,
    /// Mounting ("up", "forward" or a matrix); default "up".
    pub mounting: Option<Mounting>,
    /// Height of the camera centre above the ground [m] (default 0; the scene heights are
    /// relative to the ground).
    pub height_m: Option<f64>,
}

impl CameraSection {
    /// Builds the camera; `origin` (the file or built-in name) names it in errors.
    pub fn build(&self, origin: &str) -> Result<Camera, SimError> {
        if let Some(h) = self.height_m {
            finite(origin, "camera.height_m", h)?;
        }
        let custom =
            self.intrinsics.is_some() || self.width_px.is_some() || self.height_px.is_some();
        match (self.preset, custom) {
            (Some(_), true) => Err(SimError::field(
                origin,
                "camera",
                ": give either `preset` or `intrinsics`/`width_px`/`height_px`, not both",
            )),
            (Some(CameraPreset::Hyper61), false) => Ok(Camera::paper_hypercatadioptric_6_1()),
            (Some(CameraPreset::Para62), false) => Ok(Camera::paper_paracatadioptric_6_2()),
            (None, _) => {
                let (Some(intrinsics), Some(width_px), Some(height_px)) =
                    (self.intrinsics, self.width_px, self.height_px)
                else {
                    return Err(SimError::field(
                        origin,
                        "camera",
                        ": needs `preset`, or all of `intrinsics`, `width_px`, `height_px`",
                    ));
                };
                Camera::from_config(&CameraConfig {
                    intrinsics,
                    width_px,
                    height_px,
                    mounting: self.mounting.unwrap_or(Mounting::Up),
                })
                .map_err(|e| SimError::field(origin, &format!("camera.{}", e.field()), e.problem()))
            }
        }
    }
}

/// The scene: exactly one of `preset`, `points`, `rectangles`, `csv`, `field`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SceneSection {
    /// "paper": the 12 corners of the paper's 3 rectangles (the default when nothing is given).
    pub preset: Option<String>,
    /// Explicit world points [[x, y, z], ...] [m].
    pub points: Option<Vec<[f64; 3]>>,
    /// Horizontal rectangles whose corners are the points.
    pub rectangles: Option<Vec<Rectangle>>,
    /// A CSV file of `x,y,z` lines, relative to the scenario file.
    pub csv: Option<String>,
    /// A field of points over the whole plane, generated where the camera looks (long routes).
    pub field: Option<PointField>,
}

impl SceneSection {
    /// Builds the scene; relative files are looked up in `base_dir`.
    pub fn build(&self, origin: &str, base_dir: &std::path::Path) -> Result<Scene, SimError> {
        at_most_one(
            origin,
            "scene",
            &[
                ("preset", self.preset.is_some()),
                ("points", self.points.is_some()),
                ("rectangles", self.rectangles.is_some()),
                ("csv", self.csv.is_some()),
                ("field", self.field.is_some()),
            ],
        )?;
        if let Some(f) = self.field {
            return Scene::from_field(f).map_err(|e| e.in_field(origin, "scene.field"));
        }
        if let Some(p) = &self.points {
            return Scene::from_points(p.clone()).map_err(|e| e.in_field(origin, "scene.points"));
        }
        if let Some(r) = &self.rectangles {
            return Scene::from_rectangles(r).map_err(|e| e.in_field(origin, "scene.rectangles"));
        }
        if let Some(f) = &self.csv {
            let file = base_dir.join(f);
            return Scene::from_csv(&read_text(&file)?, &file.display().to_string())
                .map_err(|e| e.in_field(origin, "scene.csv"));
        }
        match self.preset.as_deref() {
            None | Some("paper") => Ok(Scene::paper()),
            Some(other) => Err(SimError::field(
                origin,
                "scene.preset",
                format!("= {other:?} is unknown (known: \"paper\")"),
            )),
        }
    }
}

/// The path: exactly one of `preset`, `primitives` (with `start` and `repeat`), `csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PathSection {
    /// "paper-loop": the paper's 54 m loop (the default when nothing is given).
    pub preset: Option<String>,
    /// Start pose of a primitive chain (default: the origin, heading +y).
    pub start: Option<Pose>,
    /// A chain of primitives.
    pub primitives: Option<Vec<Primitive>>,
    /// How many times the chain of `primitives` is driven, one copy after the other (default 1).
    pub repeat: Option<usize>,
    /// A CSV file of `x,y` lines, relative to the scenario file.
    pub csv: Option<String>,
    /// Sampling step [m] (default 0.01).
    pub step_m: Option<f64>,
    /// Heading smoothing half-window of a CSV path [m] (default 0.05).
    pub smooth_m: Option<f64>,
}

impl PathSection {
    /// Builds the path; relative files are looked up in `base_dir`.
    pub fn build(&self, origin: &str, base_dir: &std::path::Path) -> Result<Path, SimError> {
        at_most_one(
            origin,
            "path",
            &[
                ("preset", self.preset.is_some()),
                ("primitives", self.primitives.is_some()),
                ("csv", self.csv.is_some()),
            ],
        )?;
        let step = self.step_m.unwrap_or(Path::DEFAULT_STEP_M);
        positive(origin, "path.step_m", step)?;
        if let Some(p) = &self.primitives {
            let repeat = self.repeat.unwrap_or(1);
            if !(1..=MAX_REPEAT).contains(&repeat) {
                return Err(SimError::field(
                    origin,
                    "path.repeat",
                    format!("= {repeat} must be in 1..={MAX_REPEAT}"),
                ));
            }
            let chain = p.repeat(repeat);
            return Path::from_primitives(self.start.unwrap_or_default(), &chain, step)
                .map_err(|e| e.in_field(origin, "path.primitives"));
        }
        if self.repeat.is_some() {
            return Err(SimError::field(
                origin,
                "path.repeat",
                ": only applies to `primitives`",
            ));
        }
        if self.start.is_some() {
            return Err(SimError::field(
                origin,
                "path.start",
                ": only applies to `primitives`",
            ));
        }
        if let Some(f) = &self.csv {
            let smooth = self.smooth_m.unwrap_or(0.05);
            positive(origin, "path.smooth_m", smooth)?;
            let file = base_dir.join(f);
            let rows = parse_csv_rows(&read_text(&file)?, 2, &file.display().to_string())?;
            let pts: Vec<[f64; 2]> = rows.into_iter().map(|r| [r[0], r[1]]).collect();
            return Path::from_points(&pts, step, smooth)
                .map_err(|e| e.in_field(origin, "path.csv"));
        }
        match self.preset.as_deref() {
            None | Some("paper-loop") => {
                if self.step_m.is_some() {
                    Path::from_primitives(PAPER_LOOP_START, &paper_loop_primitives(), step)
                        .map_err(|e| e.in_field(origin, "path.step_m"))
                } else {
                    Ok(Path::paper_loop())
                }
            }
            Some(other) => Err(SimError::field(
                origin,
                "path.preset",
                format!("= {other:?} is unknown (known: \"paper-loop\")"),
            )),
        }
    }
}

/// Largest `path.repeat`.
pub const MAX_REPEAT: usize = 10_000;

/// Key images.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeysSection {
    /// How many key images (key 0 at the start of the path), while they fit.
    pub count: usize,
    /// Smallest spacing along the path [m].
    pub min_spacing_m: f64,
    /// Largest spacing along the path [m].
    pub max_spacing_m: f64,
}

impl KeysSection {
    /// Checks the count and the spacing range (the positions themselves are drawn per run).
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        if self.count < 2 {
            return Err(SimError::field(
                origin,
                "keys.count",
                format!("= {} must be >= 2", self.count),
            ));
        }
        positive(origin, "keys.min_spacing_m", self.min_spacing_m)?;
        positive(origin, "keys.max_spacing_m", self.max_spacing_m)?;
        if self.max_spacing_m < self.min_spacing_m {
            return Err(SimError::field(
                origin,
                "keys.max_spacing_m",
                format!(
                    "= {} must be >= keys.min_spacing_m = {}",
                    self.max_spacing_m, self.min_spacing_m
                ),
            ));
        }
        Ok(())
    }
}

/// Start pose: the path pose at `s_m`, moved and turned.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct StartSection {
    /// Arc length of the reference pose [m].
    pub s_m: f64,
    /// Offset to the right of the path [m].
    pub lateral_m: f64,
    /// Offset along the path [m].
    pub forward_m: f64,
    /// Heading offset, positive to the left [rad].
    pub heading_rad: f64,
}

impl StartSection {
    /// The start pose on `path`.
    pub fn build(&self, origin: &str, path: &Path) -> Result<Pose, SimError> {
        for (n, v) in [
            ("start.lateral_m", self.lateral_m),
            ("start.forward_m", self.forward_m),
            ("start.heading_rad", self.heading_rad),
        ] {
            finite(origin, n, v)?;
        }
        if !(self.s_m.is_finite() && (0.0..=path.length_m()).contains(&self.s_m)) {
            return Err(SimError::field(
                origin,
                "start.s_m",
                format!(
                    "= {} must be in [0, {:.3}] (the path's length)",
                    self.s_m,
                    path.length_m()
                ),
            ));
        }
        Ok(path
            .pose_at(self.s_m)
            .offset(self.lateral_m, self.forward_m, self.heading_rad))
    }
}
