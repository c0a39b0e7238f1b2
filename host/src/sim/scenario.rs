//! Scenario files (TOML): every choice of a simulation run. Each field is documented in
//! `docs/scenarios.md`; the built-in scenarios are the files of `scenarios/`, embedded.

use super::error::{read_text, SimError};
use super::path::{Path, Primitive};
use super::plant::{PlantConfig, Wheels};
use super::pose::Pose;
use super::scene::{Rectangle, Scene};
use crate::camera::{Camera, CameraConfig, CameraIntrinsics, Mounting};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use vpf_protocol::{
    ControlMode, ControlParams, DriveParams, Feedforward, MeasurementKind, SwitchTiming,
};

/// The built-in scenarios: (name, TOML text).
pub const BUILTINS: &[(&str, &str)] = &[
    (
        "paper-6.1-tt",
        include_str!("../../../scenarios/paper-6.1-tt.toml"),
    ),
    (
        "paper-6.1-eg",
        include_str!("../../../scenarios/paper-6.1-eg.toml"),
    ),
    (
        "paper-6.2-rt",
        include_str!("../../../scenarios/paper-6.2-rt.toml"),
    ),
    (
        "paper-6.2-ffrtw",
        include_str!("../../../scenarios/paper-6.2-ffrtw.toml"),
    ),
    (
        "paper-6.2-ffrtw-km",
        include_str!("../../../scenarios/paper-6.2-ffrtw-km.toml"),
    ),
    (
        "paper-6.3-ffrts",
        include_str!("../../../scenarios/paper-6.3-ffrts.toml"),
    ),
    (
        "paper-6.3-noise",
        include_str!("../../../scenarios/paper-6.3-noise.toml"),
    ),
];

/// A whole scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used in outputs).
    pub name: String,
    /// One line saying what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Seed of every random choice (key spacing, image noise, wheel noise, link faults).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Simulated-time limit [s]; 0 means twice the nominal duration of the route.
    #[serde(default)]
    pub time_limit_s: f64,
    /// The camera.
    pub camera: CameraSection,
    /// The 3D points.
    #[serde(default)]
    pub scene: SceneSection,
    /// The taught path.
    #[serde(default)]
    pub path: PathSection,
    /// Key images along the path.
    pub keys: KeysSection,
    /// Image noise.
    #[serde(default)]
    pub noise: NoiseSection,
    /// Host estimator choices.
    #[serde(default)]
    pub estimator: EstimatorSection,
    /// Controller (firmware) parameters.
    pub controller: ControllerSection,
    /// Camera and controller rates, processing latency.
    #[serde(default)]
    pub rates: RatesSection,
    /// The simulated serial line.
    #[serde(default)]
    pub link: LinkSection,
    /// The robot.
    #[serde(default)]
    pub plant: PlantSection,
    /// Start pose relative to the path.
    #[serde(default)]
    pub start: StartSection,
    /// Metric options.
    #[serde(default)]
    pub metrics: MetricsSection,
    /// A noise sweep (Monte Carlo over several noise levels), if any.
    #[serde(default)]
    pub sweep: Option<SweepSection>,
}

fn default_seed() -> u64 {
    1
}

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
    /// Unified-model intrinsics (SPEC 2).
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
    /// Builds the camera.
    pub fn build(&self) -> Result<Camera, SimError> {
        let custom =
            self.intrinsics.is_some() || self.width_px.is_some() || self.height_px.is_some();
        match (self.preset, custom) {
            (Some(_), true) => Err(SimError::Scenario(
                "camera: give either `preset` or `intrinsics`/`width_px`/`height_px`, not both"
                    .into(),
            )),
            (Some(CameraPreset::Hyper61), false) => Ok(Camera::paper_hypercatadioptric_6_1()),
            (Some(CameraPreset::Para62), false) => Ok(Camera::paper_paracatadioptric_6_2()),
            (None, _) => {
                let (Some(intrinsics), Some(width_px), Some(height_px)) =
                    (self.intrinsics, self.width_px, self.height_px)
                else {
                    return Err(SimError::Scenario(
                        "camera: needs `preset`, or all of `intrinsics`, `width_px`, `height_px`"
                            .into(),
                    ));
                };
                Camera::from_config(&CameraConfig {
                    intrinsics,
                    width_px,
                    height_px,
                    mounting: self.mounting.unwrap_or(Mounting::Up),
                })
                .map_err(|e| SimError::Scenario(format!("camera: {e}")))
            }
        }
    }
}

/// The scene: exactly one of `preset`, `points`, `rectangles`, `csv`.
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
}

impl SceneSection {
    /// Builds the scene; relative files are looked up in `base_dir`.
    pub fn build(&self, base_dir: &std::path::Path) -> Result<Scene, SimError> {
        at_most_one(
            "scene",
            &[
                ("preset", self.preset.is_some()),
                ("points", self.points.is_some()),
                ("rectangles", self.rectangles.is_some()),
                ("csv", self.csv.is_some()),
            ],
        )?;
        if let Some(p) = &self.points {
            return Scene::from_points(p.clone());
        }
        if let Some(r) = &self.rectangles {
            return Scene::from_rectangles(r);
        }
        if let Some(f) = &self.csv {
            return Scene::from_csv(&read_text(&base_dir.join(f))?);
        }
        match self.preset.as_deref() {
            None | Some("paper") => Ok(Scene::paper()),
            Some(other) => Err(SimError::Scenario(format!(
                "scene: unknown preset {other:?} (known: \"paper\")"
            ))),
        }
    }
}

/// Fails naming the keys when more than one of the alternatives of `section` is given.
fn at_most_one(section: &str, alternatives: &[(&str, bool)]) -> Result<(), SimError> {
    if alternatives.iter().filter(|(_, given)| *given).count() > 1 {
        let names: Vec<String> = alternatives.iter().map(|(n, _)| format!("`{n}`")).collect();
        return Err(SimError::Scenario(format!(
            "{section}: give only one of {}",
            names.join(", ")
        )));
    }
    Ok(())
}

/// The path: exactly one of `preset`, `primitives` (with `start`), `csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PathSection {
    /// "paper-loop": the paper's 54 m loop (the default when nothing is given).
    pub preset: Option<String>,
    /// Start pose of a primitive chain (default: the origin, heading +y).
    pub start: Option<Pose>,
    /// A chain of primitives.
    pub primitives: Option<Vec<Primitive>>,
    /// A CSV file of `x,y` lines, relative to the scenario file.
    pub csv: Option<String>,
    /// Sampling step [m] (default 0.01).
    pub step_m: Option<f64>,
    /// Heading smoothing half-window of a CSV path [m] (default 0.05).
    pub smooth_m: Option<f64>,
}

impl PathSection {
    /// Builds the path; relative files are looked up in `base_dir`.
    pub fn build(&self, base_dir: &std::path::Path) -> Result<Path, SimError> {
        at_most_one(
            "path",
            &[
                ("preset", self.preset.is_some()),
                ("primitives", self.primitives.is_some()),
                ("csv", self.csv.is_some()),
            ],
        )?;
        let step = self.step_m.unwrap_or(Path::DEFAULT_STEP_M);
        if let Some(p) = &self.primitives {
            return Path::from_primitives(self.start.unwrap_or_default(), p, step);
        }
        if self.start.is_some() {
            return Err(SimError::Scenario(
                "path: `start` only applies to `primitives`".into(),
            ));
        }
        if let Some(f) = &self.csv {
            let rows = super::error::parse_csv_rows(&read_text(&base_dir.join(f))?, 2, "path CSV")?;
            let pts: Vec<[f64; 2]> = rows.into_iter().map(|r| [r[0], r[1]]).collect();
            return Path::from_points(&pts, step, self.smooth_m.unwrap_or(0.05));
        }
        match self.preset.as_deref() {
            None | Some("paper-loop") => {
                if self.step_m.is_some() {
                    Path::from_primitives(
                        super::path::PAPER_LOOP_START,
                        &super::path::paper_loop_primitives(),
                        step,
                    )
                } else {
                    Ok(Path::paper_loop())
                }
            }
            Some(other) => Err(SimError::Scenario(format!(
                "path: unknown preset {other:?} (known: \"paper-loop\")"
            ))),
        }
    }
}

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

/// Gaussian pixel noise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSection {
    /// Standard deviation on each coordinate of the current images [px].
    pub pixel_sigma_px: f64,
    /// Standard deviation on the key images (rendered once at teach time) [px]; default: as above.
    pub key_pixel_sigma_px: Option<f64>,
}

impl Default for NoiseSection {
    fn default() -> Self {
        Self {
            pixel_sigma_px: 1.0,
            key_pixel_sigma_px: None,
        }
    }
}

/// Host estimator options.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorSection {
    /// Estimate all 27 tensor elements instead of the 12 of planar motion (SPEC 3.2).
    pub full_tensor: bool,
    /// Estimate all 9 essential elements instead of the 4 of planar motion (SPEC 3.1).
    pub full_essential: bool,
    /// Fit with RANSAC (the simulator's matches have no outliers, so it is off by default).
    pub ransac: bool,
}

/// Control law: "rt" or "ff+rt".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControllerMode {
    /// Reference tracking alone (14).
    #[serde(rename = "rt")]
    Rt,
    /// Feedforward plus reference tracking (15).
    #[serde(rename = "ff+rt")]
    FfRt,
}

/// Measurement: "tt" or "eg".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MeasurementChoice {
    /// Trifocal tensor (SPEC 3.2).
    #[serde(rename = "tt")]
    Tt,
    /// Epipolar geometry (SPEC 3.1).
    #[serde(rename = "eg")]
    Eg,
}

impl ControllerMode {
    /// The name written in metrics.json.
    pub fn name(self) -> &'static str {
        match self {
            ControllerMode::Rt => "rt",
            ControllerMode::FfRt => "ff+rt",
        }
    }
}

impl MeasurementChoice {
    /// The name written in metrics.json.
    pub fn name(self) -> &'static str {
        match self {
            MeasurementChoice::Tt => "tt",
            MeasurementChoice::Eg => "eg",
        }
    }
}

/// Source of the feedforward omega_bar: "paper-km" (17), "taught-arc", "key-rotation" or
/// "key-rotation-ramp".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FeedforwardChoice {
    /// The paper's (17): omega_bar = k_m v m_ki / d_min.
    #[serde(rename = "paper-km")]
    PaperKm,
    /// The arc through keys i-1 and i over the taught key spacing: -2 atan(m_ki) v / s_i.
    #[serde(rename = "taught-arc")]
    TaughtArc,
    /// The key-to-key rotation from the key images over the taught spacing: dphi_i v / s_i.
    #[serde(rename = "key-rotation")]
    KeyRotation,
    /// The key-to-key rotation with a linear curvature ramp that also matches the chord bearing.
    #[serde(rename = "key-rotation-ramp")]
    KeyRotationRamp,
}

/// What bounds a segment's duration: "paper" (t > factor tau) or "taught-distance".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SwitchTimingChoice {
    /// The paper's timeout: t > switch_timeout_factor tau.
    #[serde(rename = "paper")]
    Paper,
    /// Distance driven since the switch > switch_timeout_factor s_i (taught key spacing).
    #[serde(rename = "taught-distance")]
    TaughtDistance,
}

/// Controller parameters (SPEC 4); unset fields take the firmware defaults
/// ([`ControlParams::default`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// "rt" or "ff+rt".
    pub mode: ControllerMode,
    /// "tt" or "eg".
    pub measurement: MeasurementChoice,
    /// v_min of (16) [m/s].
    pub v_min_mps: Option<f32>,
    /// v_max of (16) [m/s].
    pub v_max_mps: Option<f32>,
    /// d_min of (16)-(18) [m].
    pub d_min_m: Option<f32>,
    /// sigma of (16).
    pub sigma: Option<f32>,
    /// k_m < 0 of (17).
    pub k_m: Option<f32>,
    /// Source of omega_bar in FF+RT (default "paper-km").
    pub feedforward: Option<FeedforwardChoice>,
    /// Blend the feedforward curvature at switches over `v_transition_s` (default false: the
    /// paper, omega_bar steps with m_ki).
    pub feedforward_blend: Option<bool>,
    /// k_t of (15) (FF+RT only).
    pub k_t: Option<f32>,
    /// FF+RT recovery: |m(0) - m_ki| at which the RT weight reaches 1 (0: off, the paper).
    pub k_t_recovery_deviation: Option<f32>,
    /// Fraction of the time to tau over which the reference (13) reaches 0 (1: the paper).
    pub reference_fraction: Option<f32>,
    /// Time constant of the firmware's measurement filter [s] (0: off).
    pub measurement_filter_s: Option<f32>,
    /// k * tau (paper: 12.5).
    pub gain_k_tau: Option<f32>,
    /// TT singularity guard on |f2|.
    pub f2_guard: Option<f32>,
    /// Fraction of tau over which omega_t fades out.
    pub rt_fade_fraction: Option<f32>,
    /// Fraction of tau over which omega_t fades in after the reference starts.
    pub rt_fade_in_fraction: Option<f32>,
    /// What the switching timeout measures (default "paper").
    pub switch_timing: Option<SwitchTimingChoice>,
    /// Switch at the latest at this multiple of tau (paper 1.1).
    pub switch_timeout_factor: Option<f32>,
    /// Duration of the v transition at a switch [s].
    pub v_transition_s: Option<f32>,
    /// Measurement timeout [ms].
    pub measurement_timeout_ms: Option<u32>,
    /// Link timeout [ms].
    pub link_timeout_ms: Option<u32>,
}

/// Rates and latency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RatesSection {
    /// Camera frame rate [Hz].
    pub camera_hz: f64,
    /// Controller (firmware) tick rate [Hz], 20 to 1000.
    pub controller_hz: u16,
    /// Time from image capture to the measurement being written to the link [ms].
    pub processing_latency_ms: f64,
    /// Plant integration step [us].
    pub plant_step_us: u64,
}

impl Default for RatesSection {
    fn default() -> Self {
        Self {
            camera_hz: 30.0,
            controller_hz: 100,
            processing_latency_ms: 10.0,
            plant_step_us: 1000,
        }
    }
}

/// The simulated serial line (both directions alike).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkSection {
    /// Line rate [bit/s].
    pub baud: u32,
    /// Delay after a byte's last bit [us].
    pub latency_us: u64,
    /// Transmit queue capacity [bytes]; none: unbounded.
    pub tx_queue_bytes: Option<usize>,
    /// Probability that a byte is lost.
    pub drop_probability: f64,
    /// Probability that a bit is flipped.
    pub bit_flip_probability: f64,
}

impl Default for LinkSection {
    fn default() -> Self {
        Self {
            baud: 115_200,
            latency_us: 1_000,
            tx_queue_bytes: Some(4096),
            drop_probability: 0.0,
            bit_flip_probability: 0.0,
        }
    }
}

/// The robot: drive geometry and limits (also sent to the firmware) and actuator imperfections.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSection {
    /// Wheel radius [m].
    pub wheel_radius_m: f64,
    /// Track width [m].
    pub track_width_m: f64,
    /// Wheel speed limit [rad/s].
    pub max_wheel_radps: f64,
    /// Wheel acceleration limit [rad/s^2].
    pub max_wheel_accel_radps2: f64,
    /// First-order motor time constant [s] (0: none).
    pub motor_tau_s: f64,
    /// Wheel speed noise [rad/s] (0: none).
    pub wheel_noise_radps: f64,
}

impl Default for PlantSection {
    fn default() -> Self {
        let d = DriveParams::default();
        Self {
            wheel_radius_m: f64::from(d.wheel_radius_m),
            track_width_m: f64::from(d.track_width_m),
            max_wheel_radps: f64::from(d.max_wheel_radps),
            max_wheel_accel_radps2: f64::from(d.max_wheel_accel_radps2),
            motor_tau_s: 0.0,
            wheel_noise_radps: 0.0,
        }
    }
}

impl PlantSection {
    /// Drive parameters for the firmware.
    pub fn drive(&self) -> DriveParams {
        DriveParams {
            wheel_radius_m: self.wheel_radius_m as f32,
            track_width_m: self.track_width_m as f32,
            max_wheel_radps: self.max_wheel_radps as f32,
            max_wheel_accel_radps2: self.max_wheel_accel_radps2 as f32,
        }
    }

    /// Geometry of the simulated wheels.
    pub fn wheels(&self) -> Wheels {
        Wheels {
            wheel_radius_m: self.wheel_radius_m,
            track_width_m: self.track_width_m,
        }
    }

    /// Actuator imperfections.
    pub fn config(&self) -> PlantConfig {
        PlantConfig {
            motor_tau_s: self.motor_tau_s,
            wheel_noise_radps: self.wheel_noise_radps,
        }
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

/// Metric options.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Half width of the window around a switch for `max_omega_step_at_switch_radps` [s]
    /// (default 0.1: the last ticks of the old segment and the new segment's first measurements).
    pub switch_window_s: f64,
    /// Settled errors are taken once the target key image is at least this one.
    pub settled_from_key: u16,
    /// A key image is reached when the robot passes within this distance of its taught
    /// position [m].
    pub reach_radius_m: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            switch_window_s: 0.1,
            settled_from_key: 6,
            reach_radius_m: 0.3,
        }
    }
}

/// A Monte Carlo sweep over pixel noise levels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// Pixel noise levels [px].
    pub pixel_sigma_px: Vec<f64>,
    /// Runs (seeds) per level; `vpf sim --runs N` overrides it.
    pub runs_per_level: usize,
}

impl Scenario {
    /// Parses a scenario from TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SimError> {
        let s: Scenario =
            toml::from_str(text).map_err(|e| SimError::Scenario(format!("{origin}: {e}")))?;
        s.validate()
            .map_err(|e| SimError::Scenario(format!("{origin}: {e}")))?;
        Ok(s)
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Option<Result<Self, SimError>> {
        BUILTINS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| Self::from_toml(text, n))
    }

    /// Names and descriptions of the built-ins.
    pub fn list_builtins() -> Vec<(String, String)> {
        BUILTINS
            .iter()
            .map(|(n, text)| {
                let d = Self::from_toml(text, n)
                    .map(|s| s.description)
                    .unwrap_or_else(|e| format!("(invalid: {e})"));
                (n.to_string(), d)
            })
            .collect()
    }

    /// A built-in name or a path to a TOML file. Returns the scenario and the directory relative
    /// files are resolved against.
    pub fn load(name_or_file: &str) -> Result<(Self, PathBuf), SimError> {
        if let Some(s) = Self::builtin(name_or_file) {
            return Ok((s?, PathBuf::from(".")));
        }
        let p = std::path::Path::new(name_or_file);
        if !p.exists() {
            let names: Vec<&str> = BUILTINS.iter().map(|(n, _)| *n).collect();
            return Err(SimError::Scenario(format!(
                "{name_or_file:?} is neither a built-in scenario ({}) nor a file",
                names.join(", ")
            )));
        }
        let text = read_text(p)?;
        let s = Self::from_toml(&text, name_or_file)?;
        let base = p
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Ok((s, base))
    }

    /// Checks value ranges that serde cannot.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v} must be > 0"))
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v} must be >= 0"))
            }
        };
        nonneg("time_limit_s", self.time_limit_s)?;
        if self.keys.count < 2 {
            return Err(format!("keys.count = {} must be >= 2", self.keys.count));
        }
        pos("keys.min_spacing_m", self.keys.min_spacing_m)?;
        pos("keys.max_spacing_m", self.keys.max_spacing_m)?;
        if self.keys.max_spacing_m < self.keys.min_spacing_m {
            return Err("keys.max_spacing_m must be >= keys.min_spacing_m".into());
        }
        nonneg("noise.pixel_sigma_px", self.noise.pixel_sigma_px)?;
        if let Some(k) = self.noise.key_pixel_sigma_px {
            nonneg("noise.key_pixel_sigma_px", k)?;
        }
        pos("rates.camera_hz", self.rates.camera_hz)?;
        if self.rates.camera_hz > 1000.0 {
            return Err("rates.camera_hz must be <= 1000".into());
        }
        nonneg(
            "rates.processing_latency_ms",
            self.rates.processing_latency_ms,
        )?;
        if self.rates.plant_step_us == 0 || self.rates.plant_step_us > 10_000 {
            return Err("rates.plant_step_us must be in 1..=10000".into());
        }
        if self.link.baud == 0 {
            return Err("link.baud must be >= 1".into());
        }
        for (n, p) in [
            ("link.drop_probability", self.link.drop_probability),
            ("link.bit_flip_probability", self.link.bit_flip_probability),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{n} = {p} must be in [0, 1]"));
            }
        }
        pos("plant.wheel_radius_m", self.plant.wheel_radius_m)?;
        pos("plant.track_width_m", self.plant.track_width_m)?;
        pos("plant.max_wheel_radps", self.plant.max_wheel_radps)?;
        pos(
            "plant.max_wheel_accel_radps2",
            self.plant.max_wheel_accel_radps2,
        )?;
        nonneg("plant.motor_tau_s", self.plant.motor_tau_s)?;
        nonneg("plant.wheel_noise_radps", self.plant.wheel_noise_radps)?;
        for (n, v) in [
            ("start.s_m", self.start.s_m),
            ("start.lateral_m", self.start.lateral_m),
            ("start.forward_m", self.start.forward_m),
            ("start.heading_rad", self.start.heading_rad),
        ] {
            if !v.is_finite() {
                return Err(format!("{n} must be finite"));
            }
        }
        nonneg("metrics.switch_window_s", self.metrics.switch_window_s)?;
        if let Some(sw) = &self.sweep {
            if sw.pixel_sigma_px.is_empty() {
                return Err("sweep.pixel_sigma_px is empty".into());
            }
            for v in &sw.pixel_sigma_px {
                nonneg("sweep.pixel_sigma_px", *v)?;
            }
            if sw.runs_per_level == 0 {
                return Err("sweep.runs_per_level must be >= 1".into());
            }
        }
        Ok(())
    }

    /// The firmware parameters of this scenario (defaults overridden by the controller section).
    pub fn control_params(&self) -> ControlParams {
        let d = ControlParams::default();
        let c = &self.controller;
        ControlParams {
            mode: match c.mode {
                ControllerMode::Rt => ControlMode::Rt,
                ControllerMode::FfRt => ControlMode::FfRt,
            },
            kind: match c.measurement {
                MeasurementChoice::Tt => MeasurementKind::Tt,
                MeasurementChoice::Eg => MeasurementKind::Eg,
            },
            v_min_mps: c.v_min_mps.unwrap_or(d.v_min_mps),
            v_max_mps: c.v_max_mps.unwrap_or(d.v_max_mps),
            d_min_m: c.d_min_m.unwrap_or(d.d_min_m),
            sigma: c.sigma.unwrap_or(d.sigma),
            k_m: c.k_m.unwrap_or(d.k_m),
            feedforward: match c.feedforward {
                None => d.feedforward,
                Some(FeedforwardChoice::PaperKm) => Feedforward::PaperKm,
                Some(FeedforwardChoice::TaughtArc) => Feedforward::TaughtArc,
                Some(FeedforwardChoice::KeyRotation) => Feedforward::KeyRotation,
                Some(FeedforwardChoice::KeyRotationRamp) => Feedforward::KeyRotationRamp,
            },
            feedforward_blend: c.feedforward_blend.unwrap_or(d.feedforward_blend),
            k_t: match c.mode {
                ControllerMode::Rt => 1.0,
                ControllerMode::FfRt => c.k_t.unwrap_or(d.k_t),
            },
            k_t_recovery_deviation: c.k_t_recovery_deviation.unwrap_or(d.k_t_recovery_deviation),
            reference_fraction: c.reference_fraction.unwrap_or(d.reference_fraction),
            measurement_filter_s: c.measurement_filter_s.unwrap_or(d.measurement_filter_s),
            gain_k_tau: c.gain_k_tau.unwrap_or(d.gain_k_tau),
            f2_guard: c.f2_guard.unwrap_or(d.f2_guard),
            rt_fade_fraction: c.rt_fade_fraction.unwrap_or(d.rt_fade_fraction),
            rt_fade_in_fraction: c.rt_fade_in_fraction.unwrap_or(d.rt_fade_in_fraction),
            switch_timing: match c.switch_timing {
                None => d.switch_timing,
                Some(SwitchTimingChoice::Paper) => SwitchTiming::Paper,
                Some(SwitchTimingChoice::TaughtDistance) => SwitchTiming::TaughtDistance,
            },
            switch_timeout_factor: c.switch_timeout_factor.unwrap_or(d.switch_timeout_factor),
            v_transition_s: c.v_transition_s.unwrap_or(d.v_transition_s),
            tick_hz: self.rates.controller_hz,
            drive: self.plant.drive(),
            measurement_timeout_ms: c.measurement_timeout_ms.unwrap_or(d.measurement_timeout_ms),
            link_timeout_ms: c.link_timeout_ms.unwrap_or(d.link_timeout_ms),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_section_with_two_alternatives_is_refused_by_name() {
        let scene = SceneSection {
            preset: Some("paper".into()),
            points: Some(vec![[0.0, 0.0, 3.0]]),
            ..SceneSection::default()
        };
        let err = scene
            .build(std::path::Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("scene: give only one of `preset`, `points`"),
            "{err}"
        );
        let path = PathSection {
            preset: Some("paper-loop".into()),
            csv: Some("p.csv".into()),
            ..PathSection::default()
        };
        let err = path
            .build(std::path::Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(err.contains("path: give only one of"), "{err}");
    }

    #[test]
    fn every_builtin_parses_and_builds() {
        for (name, _) in BUILTINS {
            let s = Scenario::builtin(name).unwrap().unwrap();
            assert_eq!(&s.name, name);
            assert!(!s.description.is_empty());
            s.camera.build().unwrap();
            s.scene.build(std::path::Path::new(".")).unwrap();
            let p = s.path.build(std::path::Path::new(".")).unwrap();
            assert!((p.length_m() - 54.0).abs() < 0.01);
        }
        assert!(Scenario::builtin("nope").is_none());
    }

    #[test]
    fn paper_parameters_of_the_builtins() {
        let s = Scenario::builtin("paper-6.2-ffrtw").unwrap().unwrap();
        let c = s.control_params();
        assert_eq!(c.mode, ControlMode::FfRt);
        assert_eq!(c.kind, MeasurementKind::Tt);
        assert_eq!(
            (c.d_min_m, c.k_t, c.v_min_mps, c.v_max_mps),
            (1.4, 0.003, 0.2, 0.4)
        );
        assert_eq!(s.keys.count, 36);
        let s = Scenario::builtin("paper-6.1-eg").unwrap().unwrap();
        assert_eq!(s.control_params().kind, MeasurementKind::Eg);
        assert_eq!(s.control_params().k_t, 1.0);
        assert_eq!(s.keys.count, 28);
        assert_eq!(s.camera.preset, Some(CameraPreset::Hyper61));
        let s = Scenario::builtin("paper-6.3-noise").unwrap().unwrap();
        assert!(s.sweep.unwrap().pixel_sigma_px.len() >= 4);
    }

    #[test]
    fn errors_name_the_problem() {
        let base = BUILTINS[0].1;
        let bad = base.replace("[keys]", "[keys]\nbogus = 1");
        let e = Scenario::from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("bogus") && e.contains("x.toml"), "{e}");
        let bad = base.replace("mode = \"rt\"", "mode = \"pid\"");
        let e = Scenario::from_toml(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("pid"), "{e}");
        let e = Scenario::load("/no/such/file.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("neither a built-in"), "{e}");
        let mut s = Scenario::builtin("paper-6.2-rt").unwrap().unwrap();
        s.keys.max_spacing_m = 0.5;
        assert!(s.validate().unwrap_err().contains("max_spacing"));
    }

    #[test]
    fn custom_camera_scene_and_path() {
        let text = r#"
name = "custom"
[camera]
intrinsics = { alpha_x = 300.0, alpha_y = 300.0, u0 = 320.0, v0 = 240.0, xi = 0.0 }
width_px = 640
height_px = 480
mounting = "forward"
[scene]
points = [[0.0, 5.0, 1.0], [1.0, 6.0, 0.5]]
[path]
start = { x_m = 0.0, y_m = 0.0, phi_rad = 0.0 }
primitives = [{ kind = "straight", length_m = 3.0 }, { kind = "arc", radius_m = 2.0, angle_rad = 0.5 }]
[keys]
count = 3
min_spacing_m = 1.0
max_spacing_m = 1.2
[controller]
mode = "ff+rt"
measurement = "tt"
k_t = 0.2
"#;
        let s = Scenario::from_toml(text, "t").unwrap();
        let cam = s.camera.build().unwrap();
        assert_eq!(cam.width_px(), 640);
        assert_eq!(s.scene.build(std::path::Path::new(".")).unwrap().len(), 2);
        let p = s.path.build(std::path::Path::new(".")).unwrap();
        assert!((p.length_m() - 4.0).abs() < 1e-9);
        assert_eq!(s.control_params().k_t, 0.2);
        // Both a preset and intrinsics: rejected.
        let both = text.replace(
            "[camera]",
            "[camera]\npreset = \"paper-6.2-paracatadioptric\"",
        );
        let s = Scenario::from_toml(&both, "t").unwrap();
        assert!(s.camera.build().is_err());
    }
}
