//! How well m is measured from rendered images: for a camera and its world, a short replay beside
//! a taught segment with known poses is rendered, its frames matched against the two key images
//! (Shi-Tomasi + LK with the forward-backward check), and the TT and the EG measurement taken on
//! the same correspondences. Their m is compared with the true m of the poses
//! ([`crate::geometry::planar_pose::true_m`], method.md §3.1, 3.2).

use super::frontend::{match_three, measure_pixels, pixel_estimator_config, FrontEndOptions};
use super::render::{CameraPose, ImageSettings, Renderer, Texture, TexturedScene};
use crate::camera::{Camera, CameraError, CameraIntrinsics};
use crate::geometry::planar_pose::true_m;
use crate::geometry::planar_pose::Pose;
use crate::geometry::EstimatorKind;
use serde::Serialize;
use vpf_protocol::MeasurementKind;

/// Length of the taught segment: the previous key image at its start, the target at its end [m].
pub const SEGMENT_M: f64 = 0.5;
/// Lateral offset of the replay from the taught path at its start [m] (to the right).
pub const START_OFFSET_M: f64 = 0.06;
/// Heading error of the replay at its start [rad] (towards the path).
pub const START_HEADING_RAD: f64 = 0.04;

/// A camera and the world it is rendered in.
#[derive(Clone, Debug)]
pub struct AccuracyCase {
    /// Name of the camera kind.
    pub name: &'static str,
    /// The camera.
    pub camera: Camera,
    /// Its world.
    pub scene: TexturedScene,
    /// Height of the camera centre above the ground [m].
    pub height_m: f64,
    /// Image effects of the frames (the key images are rendered the same way).
    pub settings: ImageSettings,
}

/// The built-in cases: a perspective camera looking forward between textured walls, a
/// paracatadioptric one looking up at a textured ceiling, a fisheye (xi = 1.6, about 185
/// degrees) looking forward in a textured room; 640x480, sensor noise of 1.5 grey levels.
pub fn builtin_cases() -> Result<Vec<AccuracyCase>, CameraError> {
    let k = |f: f64, xi: f64| CameraIntrinsics::new(f, f, 319.5, 239.5, xi);
    let route = [[0.0, -1.0], [0.0, 3.0]];
    let settings = ImageSettings {
        noise_sigma: 1.5,
        ..ImageSettings::default()
    };
    let texture = Texture::default();
    Ok(vec![
        AccuracyCase {
            name: "perspective",
            camera: Camera::perspective_forward(k(500.0, 0.0), 640, 480)?,
            scene: TexturedScene::walls_along(&route, 1.2, 2.0, 0.5, texture),
            height_m: 0.3,
            settings,
        },
        AccuracyCase {
            name: "paracatadioptric",
            camera: Camera::paracatadioptric_up(k(300.0, 1.0), 640, 480)?,
            scene: TexturedScene::ceiling(&route, 2.5, 3.0, texture),
            height_m: 0.3,
            settings,
        },
        AccuracyCase {
            name: "fisheye",
            camera: Camera::fisheye_forward(k(374.0, 1.6), 640, 480)?,
            scene: TexturedScene::room(&route, 1.5, 2.5, &[], texture),
            height_m: 0.4,
            settings,
        },
    ])
}

/// RMS and largest |error| of m over the frames where both the measurement was valid and the
/// true m defined.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MError {
    /// Frames compared.
    pub frames: usize,
    /// Root mean square of (estimated m - true m).
    pub rms: f64,
    /// Largest |estimated m - true m|.
    pub max_abs: f64,
}

impl MError {
    fn from_errors(errors: &[f64]) -> Self {
        let n = errors.len();
        MError {
            frames: n,
            rms: if n == 0 {
                f64::NAN
            } else {
                (errors.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt()
            },
            max_abs: errors.iter().fold(0.0, |a, e| a.max(e.abs())),
        }
    }
}

/// One case's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AccuracyFigures {
    /// The camera kind.
    pub camera: String,
    /// Replay frames rendered.
    pub frames: usize,
    /// Median of the correspondences per frame (triplets found in all three images).
    pub median_matches: usize,
    /// m error of the TT measurement.
    pub tt: MError,
    /// m error of the EG measurement on the same correspondences.
    pub eg: MError,
    /// RMS of the true m (TT and EG definitions) over the frames: the error of an estimator that
    /// always said 0, the scale against which the errors above read.
    pub true_m_rms: [f64; 2],
}

/// The poses of the taught segment's previous and target key images and of replay frame `i` of
/// `frames`: from 10% to 90% of the segment, converging from the start offset to the path.
pub fn replay_poses(i: usize, frames: usize) -> (Pose, Pose, Pose) {
    let previous = Pose::new(0.0, 0.0, 0.0);
    let target = previous.offset(0.0, SEGMENT_M, 0.0);
    let f = if frames <= 1 {
        0.0
    } else {
        i as f64 / (frames - 1) as f64
    };
    let along = SEGMENT_M * (0.1 + 0.8 * f);
    let fade = 1.0 - 0.7 * f;
    let current = previous.offset(START_OFFSET_M * fade, along, START_HEADING_RAD * fade);
    (previous, target, current)
}

/// Renders the case's key images and `frames` replay frames, and measures each frame by TT and
/// by EG with `estimator` on the same correspondences (the default front end).
pub fn measure_accuracy(
    case: &AccuracyCase,
    frames: usize,
    estimator: EstimatorKind,
) -> AccuracyFigures {
    measure_accuracy_with(case, frames, estimator, &FrontEndOptions::default())
}

/// [`measure_accuracy`] with the front end's settings given.
pub fn measure_accuracy_with(
    case: &AccuracyCase,
    frames: usize,
    estimator: EstimatorKind,
    options: &FrontEndOptions,
) -> AccuracyFigures {
    let renderer = Renderer::new(&case.camera);
    let image = |pose: &Pose, frame: u64| {
        let at = CameraPose::planar(pose.x_m, pose.y_m, pose.phi_rad, case.height_m);
        renderer.render(&case.scene, &at, &case.settings, frame)
    };
    let (previous, target, _) = replay_poses(0, frames);
    let (previous_img, target_img) = (image(&previous, 0), image(&target, 1));
    let cfg_tt = pixel_estimator_config(&case.camera, MeasurementKind::Tt, estimator);
    let cfg_eg = pixel_estimator_config(&case.camera, MeasurementKind::Eg, estimator);
    let (mut tt, mut eg, mut matches) = (Vec::new(), Vec::new(), Vec::new());
    let mut truths: [Vec<f64>; 2] = Default::default();
    for i in 0..frames {
        let (_, _, current) = replay_poses(i, frames);
        for (k, kind) in [MeasurementKind::Tt, MeasurementKind::Eg]
            .into_iter()
            .enumerate()
        {
            truths[k].extend(true_m(kind, &previous, &target, &current));
        }
        let current_img = image(&current, 2 + i as u64);
        let Ok(px) = match_three(&target_img, &previous_img, &current_img, options) else {
            continue;
        };
        matches.push(px.len());
        for (cfg, kind, errors) in [
            (&cfg_tt, MeasurementKind::Tt, &mut tt),
            (&cfg_eg, MeasurementKind::Eg, &mut eg),
        ] {
            let m = measure_pixels(&case.camera, cfg, 1, &px).measurement;
            if let (true, Some(truth)) = (
                m.flags.is_valid(),
                true_m(kind, &previous, &target, &current),
            ) {
                errors.push(f64::from(m.m) - truth);
            }
        }
    }
    matches.sort_unstable();
    AccuracyFigures {
        camera: case.name.into(),
        frames,
        median_matches: matches.get(matches.len() / 2).copied().unwrap_or(0),
        tt: MError::from_errors(&tt),
        eg: MError::from_errors(&eg),
        true_m_rms: truths.map(|t| MError::from_errors(&t).rms),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tt_and_eg_measure_m_from_rendered_frames_of_every_camera_kind() {
        // Bounds of the RMS m error (TT, EG) per camera kind: the measured figures (perspective
        // 0.018 / 0.013, paracatadioptric 0.0002 / 0.0005, fisheye 0.0003 / 0.0033 over 12
        // frames) with a margin. Each bound is well below the RMS of the true m (about 0.065):
        // an estimator that said 0 or the opposite sign fails.
        let bounds = [
            ("perspective", 0.03, 0.025),
            ("paracatadioptric", 0.005, 0.005),
            ("fisheye", 0.005, 0.01),
        ];
        for case in builtin_cases().unwrap() {
            let f = measure_accuracy(&case, 6, EstimatorKind::Planar);
            eprintln!("{f:?}");
            let &(_, tt_bound, eg_bound) = bounds.iter().find(|b| b.0 == case.name).unwrap();
            assert!(f.median_matches >= 50, "{f:?}");
            assert!(f.tt.frames >= 5 && f.eg.frames >= 5, "{f:?}");
            assert!(f.tt.rms <= tt_bound && f.eg.rms <= eg_bound, "{f:?}");
            assert!(f.true_m_rms[0] > 1.5 * tt_bound, "{f:?}");
            assert!(f.true_m_rms[1] > 1.5 * eg_bound, "{f:?}");
        }
    }

    #[test]
    fn the_forward_camera_needs_the_affine_matches_and_the_motion_tensor() {
        // The forward perspective camera between walls, measured the way it was before
        // (translational tracks, the 12-element linear tensor): its TT error is near the spread
        // of the true m itself (0.06 against 0.065) and fails the bound the default passes.
        let case = builtin_cases()
            .unwrap()
            .into_iter()
            .find(|c| c.name == "perspective")
            .unwrap();
        let translational = FrontEndOptions {
            affine: None,
            ..FrontEndOptions::default()
        };
        let old = measure_accuracy_with(&case, 6, EstimatorKind::PlanarLinear, &translational);
        let new = measure_accuracy(&case, 6, EstimatorKind::Planar);
        eprintln!("before {:?}\nnow {:?}", old.tt, new.tt);
        assert!(old.tt.rms > 0.03, "{old:?}");
        assert!(new.tt.rms <= 0.03, "{new:?}");
        assert!(new.tt.rms < 0.5 * old.tt.rms, "{old:?} {new:?}");
    }
}
