//! The set-up of a pixels-mode run: the teach drive rendered and taught
//! ([`super::teach_pixels`]), the estimator from pixels (RANSAC on), the live images' own noise
//! stream, and the initial localisation: the key image most similar to the first live frame
//! ([`crate::memory::replay::localise`]), where the replay starts.

use super::error::SimError;
use super::pixels::PixelSetup;
use super::run::{stream, World, STREAM_FRAME_NOISE, STREAM_KEY_NOISE, STREAM_ODOMETRY};
use super::teach::Memory;
use super::teach_pixels::{teach_from_pixels, PixelTeachDrive};
use crate::geometry::{EstimatorKind, MeasurementOptions};
use crate::memory::replay::{localise, ReplayOptions};
use crate::memory::teach::TeachOptions;
use crate::vision::frontend::pixel_estimator_config;
use crate::vision::render::ImageSettings;
use rand::RngCore;

/// Teach a new key image at the latest after this many frames when the spacing bound by
/// odometry does not come first.
const MAX_SPACING_FRAMES: usize = 1000;

/// The image effects of `world` with the seed drawn from the run's stream `s`.
fn settings_of(world: &World, seed: u64, s: u64) -> ImageSettings {
    ImageSettings {
        seed: stream(seed, s).next_u64(),
        ..world.scenario.world.image
    }
}

/// The memory (key poses, plan, odometry) and the pixels set-up of one run of `world` with
/// `seed`; `max_keys` keeps only the first keys; `eg` are the options of the key rotations' EG fit.
pub fn prepare(
    world: &World,
    seed: u64,
    max_keys: Option<usize>,
    eg: &MeasurementOptions,
) -> Result<(Memory, PixelSetup), SimError> {
    let sc = &world.scenario;
    let Some(pw) = world.pixels.as_ref() else {
        return Err(SimError::field(
            &sc.origin,
            "vision.source",
            ": the pixels set-up needs the rendered world",
        ));
    };
    let camera_height_m = sc.camera.height_m.unwrap_or(0.0);
    let drive = PixelTeachDrive {
        path: &world.path,
        world: pw,
        camera_height_m,
        frame_step_m: sc.world.frame_step_m,
        settings: settings_of(world, seed, STREAM_KEY_NOISE),
        options: TeachOptions {
            min_tracked_fraction: sc.vision.min_tracked_fraction,
            max_spacing_frames: MAX_SPACING_FRAMES,
            max_spacing_m: Some(sc.keys.max_spacing_m),
            ..TeachOptions::default()
        },
        odometry: world.odometry,
        max_keys,
    };
    let teach = teach_from_pixels(&drive, eg, &mut stream(seed, STREAM_ODOMETRY))?;
    let estimator_kind = if sc.estimator.full_tensor {
        EstimatorKind::Full
    } else {
        EstimatorKind::Planar
    };
    let mut estimator =
        pixel_estimator_config(&world.camera, world.base_params.kind, estimator_kind);
    estimator.min_inliers = sc.estimator.min_inliers;
    estimator.min_parallax_rad = sc.estimator.min_parallax_rad;
    let settings = settings_of(world, seed, STREAM_FRAME_NOISE);
    let first = pw.image(&world.start, camera_height_m, &settings, 0);
    let keys = teach.visual.keys.len();
    // The replay needs a segment ahead: the last key cannot be the start.
    let start_key = localise(&teach.visual, &first)
        .unwrap_or(0)
        .min(keys.saturating_sub(2));
    let replay = ReplayOptions {
        min_tracks: sc.vision.min_tracks,
        next_target: sc.vision.next_target,
        image_error: sc.vision.image_error,
        ..ReplayOptions::default()
    };
    let memory = teach.memory.clone();
    Ok((
        memory,
        PixelSetup {
            teach,
            estimator,
            replay,
            start_key,
            settings,
        },
    ))
}
