//! The set-up of a run from a visual memory and an image sequence ([`super::ImageLoop`]): the
//! scenario gives the controller, the estimator settings and the rates; the memory gives the
//! camera, the key images and the plan; the first image gives where the replay starts.

use super::image_loop::{start_key, ImageRunSetup};
use crate::geometry::EstimatorKind;
use crate::memory::plan::{plan_from, plan_segments};
use crate::memory::replay::ReplayOptions;
use crate::memory::VisualMemory;
use crate::sim::scenario::Scenario;
use crate::vision::frontend::pixel_estimator_config;
use crate::vision::image_files::check_header;
use std::path::PathBuf;

/// Time after the last image's due time the run may still take (the stop and its standstill) [s].
const END_MARGIN_S: f64 = 30.0;

/// The set-up of replaying `memory` on `images` (in order) at `fps` frames per second (default:
/// the scenario's `rates.camera_hz`) with the controller and estimator settings of `scenario`.
/// Every image's size is checked from its header; errors name the file or the field.
pub fn prepare_image_run<'a>(
    scenario: &Scenario,
    memory: &'a VisualMemory,
    images: Vec<PathBuf>,
    fps: Option<f64>,
) -> Result<ImageRunSetup<'a>, String> {
    let camera = memory
        .camera()
        .map_err(|e| format!("the memory's calibration: {e}"))?;
    let size = (camera.width_px(), camera.height_px());
    if images.is_empty() {
        return Err("no PNG/JPEG images to replay".into());
    }
    for path in &images {
        check_header(path, size)?;
    }
    let fps = fps.unwrap_or(scenario.rates.camera_hz);
    if !(fps.is_finite() && fps > 0.0) {
        return Err(format!(
            "--fps = {fps}: must be a positive number of frames per second"
        ));
    }
    let base = scenario.base_control_params().map_err(|e| e.to_string())?;
    let estimator_kind = if scenario.estimator.full_tensor {
        EstimatorKind::Full
    } else {
        EstimatorKind::Planar
    };
    let mut estimator = pixel_estimator_config(&camera, base.kind, estimator_kind);
    estimator.min_inliers = scenario.estimator.min_inliers;
    estimator.min_parallax_rad = scenario.estimator.min_parallax_rad;
    let plan = plan_segments(memory, &camera, &estimator.eg).map_err(|e| e.to_string())?;
    let params = scenario
        .control_params_for(&plan)
        .map_err(|e| e.to_string())?;
    let start = start_key(memory, &camera, &images)?;
    let period_us = (1e6 / fps).round().max(1.0) as u64;
    let images_s = images.len() as f64 * period_us as f64 * 1e-6;
    let limit_s = if scenario.time_limit_s > 0.0 {
        scenario.time_limit_s
    } else {
        images_s + END_MARGIN_S
    };
    Ok(ImageRunSetup {
        memory,
        camera,
        params,
        segments: plan_from(&plan, start),
        start_key: start,
        estimator,
        replay: ReplayOptions {
            min_tracks: scenario.vision.min_tracks,
            image_error: scenario.vision.image_error,
            ..ReplayOptions::default()
        },
        images,
        period_us,
        latency_us: (scenario.rates.processing_latency_ms * 1e3).round() as u64,
        limit_us: (limit_s * 1e6) as u64,
    })
}
