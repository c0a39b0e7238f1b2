//! The camera of the pixels mode (`vision.source = "pixels"`, method.md §11): each frame rendered
//! at the robot's true pose with the scenario's image effects (their own seeded stream), then the
//! replay front end ([`crate::memory::replay`]) shared with `vpf run`: the measurement against the
//! controller's target, and near the end of a segment one against the next target.

use super::pose::Pose;
use super::teach_pixels::{PixelTeach, PixelWorld};
use crate::memory::replay::{ReplayFrame, ReplayFrontEnd, ReplayOptions, TrackingFigures};
use crate::vision::measure::EstimatorConfig;
use crate::vision::render::ImageSettings;
use std::time::Instant;

/// What a pixels-mode run fixes before the loop: the taught memory, the estimator from pixels,
/// the front end's settings, where the replay starts and the live images' effects.
#[derive(Clone, Debug)]
pub struct PixelSetup {
    /// The teach drive from pixels (the visual memory and its plan).
    pub teach: PixelTeach,
    /// The estimator from pixels (RANSAC on).
    pub estimator: EstimatorConfig,
    /// The front end's settings.
    pub replay: ReplayOptions,
    /// The key image the first live frame is most similar to (the replay's first target is
    /// the next one).
    pub start_key: usize,
    /// Image effects of the live frames (their own seed).
    pub settings: ImageSettings,
}

/// One frame of the pixels camera.
#[derive(Clone, Copy, Debug)]
pub struct PixelFrame {
    /// The front end's output.
    pub replay: ReplayFrame,
    /// Wall time of rendering the image [ms].
    pub render_ms: f64,
    /// Wall time of the front end (tracking and measuring) [ms].
    pub measure_ms: f64,
}

/// The rendered camera and the replay front end of one run.
pub struct PixelCamera<'a> {
    world: &'a PixelWorld,
    settings: ImageSettings,
    camera_height_m: f64,
    front: ReplayFrontEnd<'a>,
    frame_k: u64,
}

impl<'a> PixelCamera<'a> {
    /// The camera of `setup` in `world`, the camera `camera_height_m` above the ground.
    pub fn new(
        world: &'a PixelWorld,
        setup: &'a PixelSetup,
        camera: crate::camera::Camera,
        camera_height_m: f64,
    ) -> Self {
        Self {
            world,
            settings: setup.settings,
            camera_height_m,
            front: ReplayFrontEnd::new(&setup.teach.visual, camera, setup.estimator, setup.replay),
            frame_k: 0,
        }
    }

    /// The camera of a run of `world` set up as `setup`; `None` in the points mode.
    pub fn of_run(world: &'a super::run::World, setup: &'a super::run::RunSetup) -> Option<Self> {
        let (w, p) = world.pixels.as_ref().zip(setup.pixels.as_ref())?;
        Some(Self::new(w, p, world.camera, setup.camera_height_m))
    }

    /// Renders the image at `pose` and measures it against key `target`.
    pub fn frame(&mut self, pose: &Pose, target: u16) -> PixelFrame {
        let started = Instant::now();
        let image = self
            .world
            .image(pose, self.camera_height_m, &self.settings, self.frame_k);
        self.frame_k += 1;
        let rendered = Instant::now();
        let replay = self.front.frame(target, &image);
        PixelFrame {
            replay,
            render_ms: (rendered - started).as_secs_f64() * 1e3,
            measure_ms: rendered.elapsed().as_secs_f64() * 1e3,
        }
    }

    /// The tracking figures so far.
    pub fn figures(&self) -> TrackingFigures {
        self.front.figures()
    }
}
