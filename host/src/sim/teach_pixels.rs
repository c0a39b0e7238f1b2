//! The teach phase from pixels: the teach drive rendered along the taught path every
//! `world.frame_step_m` with its true poses and its wheel odometry, the visual memory built from
//! those frames by [`crate::memory::teach::teach`] (the code of `vpf teach`), and the simulator's
//! plan from that memory: m_ki of each segment as the memory computed it, the taught spacings by
//! the odometry, the key rotations from the memory's matches. The true pose of each key image is
//! that of the frame teach picked (for reach, true m and the plots).

use super::error::SimError;
use super::path::Path;
use super::pose::Pose;
use super::render::Frame;
use super::scenario::Scenario;
use super::teach::{integrate_odometry, KeyImage, Memory, OdometryModel};
use crate::camera::{Camera, CameraConfig, Mounting};
use crate::geometry::MeasurementOptions;
use crate::memory::plan::{plan_segments, PlanError};
use crate::memory::teach::{teach, TeachFrame, TeachOptions};
use crate::memory::VisualMemory;
use crate::vision::render::{CameraPose, ImageSettings, Renderer, TexturedScene};
use image::GrayImage;
use rand::Rng;

/// The rendered world of a pixels-mode scenario, built once.
#[derive(Clone, Debug)]
pub struct PixelWorld {
    /// The textured world (`[world]`).
    pub scene: TexturedScene,
    /// The renderer of the scenario's camera.
    pub renderer: Renderer,
    /// The camera as a calibration (what the memory stores).
    pub calibration: CameraConfig,
}

impl PixelWorld {
    /// The world of `scenario` along `path` for `camera`.
    pub fn build(scenario: &Scenario, path: &Path, camera: &Camera) -> Result<Self, SimError> {
        Ok(Self {
            scene: scenario.world.build(&scenario.origin, path, camera)?,
            renderer: Renderer::new(camera),
            calibration: CameraConfig {
                intrinsics: *camera.intrinsics(),
                width_px: camera.width_px(),
                height_px: camera.height_px(),
                mounting: mounting_of(camera),
            },
        })
    }

    /// The image at planar pose `pose` (camera `height_m` above the ground), frame `frame` of the
    /// image effects' streams.
    pub fn image(
        &self,
        pose: &Pose,
        height_m: f64,
        settings: &ImageSettings,
        frame: u64,
    ) -> GrayImage {
        let p = CameraPose::planar(pose.x_m, pose.y_m, pose.phi_rad, height_m);
        self.renderer.render(&self.scene, &p, settings, frame)
    }
}

/// The mounting of `camera` as a calibration names it: `forward` or `up` where it is one of them.
fn mounting_of(camera: &Camera) -> Mounting {
    let r = camera.r_mount();
    [Mounting::Forward, Mounting::Up]
        .into_iter()
        .find(|m| m.rotation().is_ok_and(|m| (m - r).abs().max() < 1e-12))
        .unwrap_or(Mounting::Matrix {
            rows: [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)])),
        })
}

/// The teach drive from pixels: its rendering, the memory and the plan.
#[derive(Clone, Debug)]
pub struct PixelTeach {
    /// The visual memory teach built.
    pub visual: VisualMemory,
    /// The simulator's memory: key poses and arc lengths, plan, teach odometry (no point frames).
    pub memory: Memory,
    /// Frames of the teach drive.
    pub frames: usize,
    /// Wall time of rendering and teaching [s].
    pub wall_s: f64,
}

/// What the teach drive from pixels needs.
#[derive(Clone, Copy, Debug)]
pub struct PixelTeachDrive<'a> {
    /// The taught path.
    pub path: &'a Path,
    /// The rendered world.
    pub world: &'a PixelWorld,
    /// Camera height above the ground [m].
    pub camera_height_m: f64,
    /// Distance between two frames [m].
    pub frame_step_m: f64,
    /// Image effects of the teach frames (their own seed).
    pub settings: ImageSettings,
    /// Key selection.
    pub options: TeachOptions,
    /// The teach drive's wheel odometry.
    pub odometry: OdometryModel,
    /// Keep only the first keys.
    pub max_keys: Option<usize>,
}

/// Arc lengths of the frames of a drive of `length_m`, every `step_m`, the end included.
pub fn frame_arc_lengths(length_m: f64, step_m: f64) -> Vec<f64> {
    let n = (length_m / step_m).floor() as usize;
    let mut s: Vec<f64> = (0..=n).map(|k| k as f64 * step_m).collect();
    if s.last().is_some_and(|l| length_m - l > 1e-6) {
        s.push(length_m);
    }
    s
}

/// Teach ends the route with a key at its last frame, however close to the key before: a last
/// segment shorter than half the median one (too little baseline for a measurement) is dropped,
/// and the route ends at the key before.
fn drop_short_last_segment(visual: &mut VisualMemory) {
    let mut frames: Vec<usize> = visual.segments.iter().map(|s| s.spacing_frames).collect();
    let Some(&last) = frames.last() else {
        return;
    };
    frames.sort_unstable();
    let median = frames[frames.len() / 2];
    if visual.segments.len() >= 2 && 2 * last < median {
        visual.keys.pop();
        visual.segments.pop();
    }
}

/// Renders the teach drive, teaches the memory from it and builds the plan. `odometry_noise` is
/// the odometry's own stream.
pub fn teach_from_pixels<O: Rng>(
    drive: &PixelTeachDrive<'_>,
    eg_options: &MeasurementOptions,
    odometry_noise: &mut O,
) -> Result<PixelTeach, SimError> {
    let started = std::time::Instant::now();
    let plan_err = |segment: usize, problem: String| SimError::Plan { segment, problem };
    let s_m = frame_arc_lengths(drive.path.length_m(), drive.frame_step_m);
    let readings = integrate_odometry(drive.path, &s_m, &drive.odometry, odometry_noise);
    let frames = s_m.iter().zip(&readings).enumerate().map(|(k, (s, r))| {
        let image = drive.world.image(
            &drive.path.pose_at(*s),
            drive.camera_height_m,
            &drive.settings,
            k as u64,
        );
        Ok::<_, String>(TeachFrame {
            name: format!("frame_{k:06}"),
            image,
            odometry_m: Some(r.distance_m),
        })
    });
    let mut visual = teach(drive.world.calibration, frames, &drive.options, |_| {})
        .map_err(|e| plan_err(0, format!("teach from the rendered drive: {e}")))?;
    drop_short_last_segment(&mut visual);
    if let Some(max) = drive.max_keys {
        let keep = max.max(2).min(visual.keys.len());
        visual.keys.truncate(keep);
        visual.segments.truncate(keep - 1);
    }
    let camera = visual
        .camera()
        .map_err(|e| plan_err(0, format!("calibration: {e}")))?;
    let key_frames: Vec<usize> = visual.keys.iter().map(|k| k.frame_index).collect();
    let keys: Vec<KeyImage> = key_frames
        .iter()
        .map(|&f| KeyImage {
            s_m: s_m[f],
            pose: drive.path.pose_at(s_m[f]),
            frame: Frame::default(),
        })
        .collect();
    let odometry: Vec<_> = key_frames.iter().map(|&f| readings[f]).collect();
    // The plan as `vpf run` builds it from a memory: the spacings are the teach odometry's.
    let segments = plan_segments(&visual, &camera, eg_options).map_err(|e| match e {
        PlanError::KeyRotation { target_key, .. } => plan_err(target_key, e.to_string()),
        _ => plan_err(0, e.to_string()),
    })?;
    Ok(PixelTeach {
        visual,
        memory: Memory {
            keys,
            segments,
            odometry,
        },
        frames: s_m.len(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}
