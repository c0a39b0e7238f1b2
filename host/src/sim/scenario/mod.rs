//! Scenario files (TOML): every choice of a simulation run. Each field is documented in
//! `docs/scenarios.md`; the built-in scenarios are the files of `scenarios/`, embedded
//! ([`builtins`]).
//!
//! Each section builds its typed part ([`CameraSection::build`] a camera,
//! [`LinkSection::build`] a line, [`PlantSection::build`] the robot, the controller section the
//! firmware's [`ControlParams`] checked by the firmware's own validation, ...), and an error names
//! the file and the field. [`Scenario::from_toml`] refuses a file with a bad value;
//! [`crate::sim::world::World::build`] builds every part once.

mod base;
pub mod builtins;
pub(crate) mod checks;
pub mod controller;
pub mod geometry;
mod parse;
pub mod restarts;
pub mod sections;
pub mod textured_world;
pub mod vision_faults;
pub mod vision_source;

pub use builtins::BUILTINS;
pub use controller::{paper_k_m, ControllerSection, ScenarioName};
pub use geometry::{
    CameraPreset, CameraSection, KeysSection, PathSection, SceneSection, StartSection,
};
pub use sections::{
    EstimatorSection, LinkSection, MetricsSection, NoiseSection, PlantSection, RatesSection, Robot,
    SweepSection, TeachSection, DEFAULT_MIN_INLIERS, DEFAULT_MIN_PARALLAX_RAD,
};
pub use textured_world::{WorldPreset, WorldSection};
pub use vision_faults::VisionFaultsSection;
pub use vision_source::{VisionSection, VisionSource};

use super::error::{read_text, SimError};
use super::motor::MotorSection;
use super::teach::Memory;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use vpf_protocol::{ControlParams, Segment};

/// A whole scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The file, or the built-in scenario's name, it was read from (errors name it; not a
    /// field of the file).
    #[serde(skip)]
    pub origin: String,
    /// Short name (used in outputs).
    pub name: String,
    /// One line saying what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Seed of every random choice (key spacing, image noise, odometry, wheel noise, link faults).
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
    /// The teach drive's odometry (taught key spacings).
    #[serde(default)]
    pub teach: TeachSection,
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
    /// The wheel motors, their encoders and the board's wheel speed loop.
    #[serde(default)]
    pub motor: MotorSection,
    /// Start pose relative to the path.
    #[serde(default)]
    pub start: StartSection,
    /// Metric options.
    #[serde(default)]
    pub metrics: MetricsSection,
    /// Restarts of the host program or the MCU during the run.
    #[serde(default)]
    pub restarts: restarts::RestartsSection,
    /// What the camera stops seeing during the run (none by default).
    #[serde(default)]
    pub vision_faults: VisionFaultsSection,
    /// The textured world of rendered images (`vpf render`, pixels mode).
    #[serde(default)]
    pub world: WorldSection,
    /// Where the measurements come from: scene points or rendered pixels.
    #[serde(default)]
    pub vision: VisionSection,
    /// A noise sweep (Monte Carlo over several noise levels), if any.
    #[serde(default)]
    pub sweep: Option<SweepSection>,
}

fn default_seed() -> u64 {
    1
}

impl Scenario {
    /// Parses a scenario from TOML text and checks every value that needs no file (scene and
    /// path files are read by [`crate::sim::world::World::build`]); `origin` names it in errors.
    /// A file with `base = "NAME"` holds the changes to that built-in scenario.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SimError> {
        let mut s = if text.lines().any(|l| l.trim_start().starts_with("base")) {
            parse::parse_table(base::resolve(text, origin)?, origin)?
        } else {
            // Parsed from the text, so errors carry the line and column of the file.
            parse::parse(text, origin)?
        };
        s.origin = origin.to_string();
        s.validate()?;
        s.camera.build(origin)?;
        s.link.build(origin)?;
        s.restarts.build(origin)?;
        let robot = s.plant.build(origin)?;
        s.teach.build(origin, robot.wheels.track_width_m)?;
        s.base_control_params()?;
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
            return Err(SimError::UnknownScenario {
                name: name_or_file.to_string(),
                builtins: BUILTINS.iter().map(|(n, _)| n.to_string()).collect(),
            });
        }
        let text = read_text(p)?;
        let s = Self::from_toml(&text, name_or_file)?;
        let base = p
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Ok((s, base))
    }

    /// Checks the values no section builder covers: the time limit, the key count and spacing,
    /// the noise levels, the camera rate, latency and plant step, the metric options, the
    /// vision faults, the estimator's parallax rule and the sweep.
    pub fn validate(&self) -> Result<(), SimError> {
        let origin = &self.origin;
        checks::non_negative(origin, "time_limit_s", self.time_limit_s)?;
        self.keys.check(origin)?;
        self.noise.check(origin)?;
        self.rates.check(origin)?;
        self.motor.check(origin)?;
        self.motor
            .check_speed_loop(origin, self.rates.controller_hz)?;
        self.metrics.check(origin)?;
        self.vision_faults.check(origin)?;
        checks::non_negative(
            origin,
            "estimator.min_parallax_rad",
            self.estimator.min_parallax_rad,
        )?;
        self.world.check(origin)?;
        self.vision.check(origin)?;
        if self.vision.pixels() && !self.vision_faults.is_empty() {
            return Err(SimError::field(
                origin,
                "vision_faults",
                ": vision faults hide scene points, which the pixels mode (vision.source = \"pixels\") does not have; remove one of them",
            ));
        }
        if let Some(sw) = &self.sweep {
            sw.check(origin)?;
        }
        Ok(())
    }

    /// The firmware parameters that do not depend on the teach phase, checked by the firmware's
    /// validation: the controller section over the defaults, the controller rate, the drive.
    /// Where k_m follows method.md §3.3's rule ([`ControllerSection::k_m_by_rule`]) it holds the
    /// default here; [`Scenario::control_params`] applies the rule once the spacings are taught.
    pub fn base_control_params(&self) -> Result<ControlParams, SimError> {
        let robot = self.plant.build(&self.origin)?;
        controller::checked(
            &self.origin,
            self.controller.merge(self.rates.controller_hz, robot.drive),
        )
    }

    /// The firmware parameters of a run whose teach phase gave `memory`: the base parameters
    /// ([`Scenario::base_control_params`]) with, for FF+RT with the paper's feedforward and no
    /// `controller.k_m`, k_m = -2 d_min / s_mean, s_mean the mean taught key spacing (teach
    /// odometry, [`paper_k_m`]).
    pub fn control_params(&self, memory: &Memory) -> Result<ControlParams, SimError> {
        self.control_params_for(&memory.segments)
    }

    /// The controller parameters for the plan `segments` (a taught route's or a visual
    /// memory's): k_m by method.md §3.3's rule from the mean of the known taught spacings (0 is
    /// "not known", a memory taught without odometry).
    pub fn control_params_for(&self, segments: &[Segment]) -> Result<ControlParams, SimError> {
        let mut params = self.base_control_params()?;
        if self.controller.k_m_by_rule() {
            let known: Vec<f64> = segments
                .iter()
                .map(|s| f64::from(s.taught_distance_m))
                .filter(|d| *d != 0.0)
                .collect();
            let mean = (!known.is_empty()).then(|| known.iter().sum::<f64>() / known.len() as f64);
            let Some(mean_m) = mean else {
                return Err(SimError::Plan {
                    segment: 0,
                    problem: "k_m by method.md §3.3's rule needs at least one taught spacing"
                        .into(),
                });
            };
            params.k_m = paper_k_m(params.d_min_m, mean_m as f32);
            let d_min_m = params.d_min_m;
            params = controller::checked(&self.origin, params).map_err(|e| match e {
                SimError::Field {
                    origin,
                    field,
                    problem,
                } if field == "controller.k_m" => SimError::Field {
                    origin,
                    field: format!(
                        "controller.k_m (by the rule -2 d_min / s_mean = -2 * {d_min_m} m / \
                         {mean_m} m, s_mean the mean taught key spacing)"
                    ),
                    problem,
                },
                other => other,
            })?;
        }
        Ok(params)
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod k_m_rule_tests {
    use super::*;
    use vpf_protocol::Segment;

    #[test]
    fn a_refused_k_m_of_the_rule_names_the_rule_and_the_mean_spacing() {
        let s = Scenario::builtin("paper-6.2-ffrtw").unwrap().unwrap();
        let segment = |index: u16, taught_distance_m: f32| Segment {
            index,
            m_ki: 0.0,
            taught_distance_m,
            rotation_rad: 0.0,
            last: index == 2,
        };
        // A taught spacing of -1 m (the unknown 0 left out of the mean) gives k_m > 0, which
        // the firmware refuses.
        let memory = Memory {
            keys: Vec::new(),
            segments: vec![segment(1, -1.0), segment(2, 0.0)],
            odometry: Vec::new(),
        };
        let e = s.control_params(&memory).unwrap_err().to_string();
        assert!(
            e.contains("controller.k_m (by the rule -2 d_min / s_mean = -2 * 1.4 m / -1 m"),
            "{e}"
        );
        assert!(e.ends_with("must be < 0 in FF+RT"), "{e}");
    }
}
