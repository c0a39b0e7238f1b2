//! The fixed part of a scenario, built once and shared by many runs: every section built into
//! its typed part (camera, scene, path, start pose, serial line, robot, teach odometry and the
//! controller parameters that do not depend on the teach phase).

use super::error::SimError;
use super::path::Path;
use super::pose::Pose;
use super::scenario::{Robot, Scenario};
use super::scene::Scene;
use super::teach::{Memory, OdometryModel};
use super::teach_pixels::PixelWorld;
use crate::camera::Camera;
use crate::link::SimLinkConfig;
use vpf_protocol::ControlParams;

/// A scenario with its parts built.
///
/// The parts are built from `scenario` by [`World::build`]; the controller parameters of a run
/// are [`World::control_params`], derived from `scenario.controller` once the spacings are
/// taught, so an edit of `scenario.controller` after the build still applies to the runs.
#[derive(Clone, Debug)]
pub struct World {
    /// The scenario.
    pub scenario: Scenario,
    /// The taught path.
    pub path: Path,
    /// The scene.
    pub scene: Scene,
    /// The camera.
    pub camera: Camera,
    /// The robot's start pose.
    pub start: Pose,
    /// The serial link: both directions and the outages (its seed is each run's own).
    pub link: SimLinkConfig,
    /// The simulated robot and the drive parameters of the firmware.
    pub robot: Robot,
    /// The teach drive's wheel odometry.
    pub odometry: OdometryModel,
    /// The controller parameters that do not depend on the teach phase
    /// ([`Scenario::base_control_params`]).
    pub base_params: ControlParams,
    /// The rendered world and its renderer, in the pixels mode (`vision.source = "pixels"`).
    pub pixels: Option<PixelWorld>,
}

impl World {
    /// Builds every part of `scenario` once; relative files are looked up in `base_dir`. An
    /// error names the scenario's file (or built-in name) and the field.
    pub fn build(scenario: &Scenario, base_dir: &std::path::Path) -> Result<Self, SimError> {
        let origin = scenario.origin.as_str();
        scenario.validate()?;
        let path = scenario.path.build(origin, base_dir)?;
        // Keys closer than the path's samples mean nothing, and a tiny spacing would place
        // keys without end.
        let min_spacing_m = scenario.keys.min_spacing_m;
        if min_spacing_m < path.step_m() {
            return Err(SimError::field(
                origin,
                "keys.min_spacing_m",
                format!(
                    "= {min_spacing_m} must be >= the path's sample step path.step_m = {}",
                    path.step_m()
                ),
            ));
        }
        let robot = scenario.plant.build(origin)?;
        let camera = scenario.camera.build(origin)?;
        let pixels = if scenario.vision.pixels() {
            Some(PixelWorld::build(scenario, &path, &camera)?)
        } else {
            None
        };
        Ok(Self {
            scenario: scenario.clone(),
            start: scenario.start.build(origin, &path)?,
            scene: scenario.scene.build(origin, base_dir)?,
            camera,
            pixels,
            link: scenario.link.build(origin)?,
            odometry: scenario.teach.build(origin, robot.wheels.track_width_m)?,
            base_params: scenario.base_control_params()?,
            robot,
            path,
        })
    }

    /// The controller parameters of a run whose teach phase gave `memory`
    /// ([`Scenario::control_params`]: k_m by method.md §3.3's rule where it applies).
    pub fn control_params(&self, memory: &Memory) -> Result<ControlParams, SimError> {
        self.scenario.control_params(memory)
    }
}
