//! The per-frame front end from pixels: correspondences of (target key, previous key, current)
//! images lifted through the camera and measured by the shared [`super::measure`] builder with
//! RANSAC (on by default from pixels: tracked features have outliers).

use super::affine::{refine_all, AffineOptions};
use super::corners::{detect_corners, CornerOptions};
use super::lk::{track, LkOptions, TrackError};
use super::measure::{
    measure_rays, Estimate, EstimatorConfig, FrameRays, DEFAULT_MIN_ABS_F2,
    DEFAULT_MIN_PARALLAX_RAD,
};
use super::pyramid::{Pyramid, DEFAULT_LEVELS};
use crate::camera::Camera;
use crate::geometry::ransac::RansacOptions;
use crate::geometry::{image_error_px, EstimatorKind, MeasurementOptions, Ray};
use image::GrayImage;
use vpf_protocol::MeasurementKind;

/// Pixels of the same features in the target key image, the previous key image and the current image.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PixelTriplets {
    /// In the target key image I_i.
    pub target: Vec<[f64; 2]>,
    /// In the previous key image I_(i-1).
    pub previous: Vec<[f64; 2]>,
    /// In the current image.
    pub current: Vec<[f64; 2]>,
}

impl PixelTriplets {
    /// Number of triplets.
    pub fn len(&self) -> usize {
        self.target.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.target.is_empty()
    }
}

/// Settings of the image front end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontEndOptions {
    /// Corner detector.
    pub corners: CornerOptions,
    /// Tracker.
    pub lk: LkOptions,
    /// Affine refinement of the tracks into the other two images ([`super::affine`]); `None`
    /// keeps the tracker's translational result.
    pub affine: Option<AffineOptions>,
}

impl Default for FrontEndOptions {
    fn default() -> Self {
        FrontEndOptions {
            corners: CornerOptions::default(),
            lk: LkOptions::default(),
            affine: Some(AffineOptions::default()),
        }
    }
}

/// Pyramid levels used by the front end.
pub const LEVELS: usize = DEFAULT_LEVELS;

/// Correspondences of three images: corners of the target tracked into the previous and the
/// current image (each with its forward-backward check); only features found in both are kept.
pub fn match_three(
    target: &GrayImage,
    previous: &GrayImage,
    current: &GrayImage,
    options: &FrontEndOptions,
) -> Result<PixelTriplets, TrackError> {
    let (t, p, c) = (
        Pyramid::build(target, LEVELS),
        Pyramid::build(previous, LEVELS),
        Pyramid::build(current, LEVELS),
    );
    let corners = detect_corners(target, &options.corners, &[]);
    let in_previous = track(&t, &p, &corners, None, &options.lk)?;
    let in_current = track(&t, &c, &corners, None, &options.lk)?;
    let mut out = PixelTriplets::default();
    for ((x, p), c) in corners.iter().zip(&in_previous).zip(&in_current) {
        if let (Some(p), Some(c)) = (p, c) {
            out.target.push(*x);
            out.previous.push(*p);
            out.current.push(*c);
        }
    }
    if let Some(affine) = &options.affine {
        let (t0, p0, c0) = (&t.levels()[0], &p.levels()[0], &c.levels()[0]);
        out.previous = refine_all(t0, p0, &out.target, &out.previous, affine);
        out.current = refine_all(t0, c0, &out.target, &out.current, affine);
    }
    Ok(out)
}

/// Angle of one pixel at the principal point of `camera` [rad]: (1 + xi) / alpha_x for the unified model.
pub fn rad_per_px(camera: &Camera) -> f64 {
    let k = camera.intrinsics();
    (1.0 + k.xi) / k.alpha_x.abs().max(1e-9)
}

/// Inlier threshold of RANSAC from pixels [px]: tracked features are good to a few tenths of a
/// pixel, so 2 px separates them from wrong tracks with a margin.
pub const RANSAC_THRESHOLD_PX: f64 = 2.0;

/// Fewest inliers of a consensus from pixels, as a fraction of the tracked triplets (the absolute
/// floor is `min_inliers`). In the sharpest bend of the 6.2 loop (key 19) about half the tracks of
/// a segment's first metres are wrong, and at RANSAC's default of one half the measurement came
/// and went with the tracks; at 0.3 RANSAC's 1000 samples still draw an all-inlier minimal
/// sample with a probability of 1 - (1 - 0.3^3)^1000, above 0.999.
pub const PIXEL_MIN_INLIER_FRACTION: f64 = 0.3;

/// Estimator settings for tracked features seen by `camera`: `kind` and `estimator` as given,
/// RANSAC on with a threshold of [`RANSAC_THRESHOLD_PX`] converted to an angle.
pub fn pixel_estimator_config(
    camera: &Camera,
    kind: MeasurementKind,
    estimator: EstimatorKind,
) -> EstimatorConfig {
    let ransac = RansacOptions {
        threshold_rad: RANSAC_THRESHOLD_PX * rad_per_px(camera),
        max_iterations: 1000,
        min_inlier_fraction: PIXEL_MIN_INLIER_FRACTION,
        ..RansacOptions::default()
    };
    let opts = MeasurementOptions {
        estimator,
        ransac: Some(ransac),
    };
    // From pixels the planar tensor is refitted with its 5 parameters (method.md §3.2, §11).
    let tt_estimator = match estimator {
        EstimatorKind::Planar => EstimatorKind::PlanarMotion,
        other => other,
    };
    EstimatorConfig {
        kind,
        tt: MeasurementOptions {
            estimator: tt_estimator,
            ..opts
        },
        eg: opts,
        min_conditioning: 1e-9,
        min_inliers: 8,
        min_abs_f2: DEFAULT_MIN_ABS_F2,
        min_parallax_rad: DEFAULT_MIN_PARALLAX_RAD,
    }
}

/// The measurement of the current image against target key `target_index` from pixel triplets:
/// every triplet whose three pixels lift through `camera` is used; TT on the triplets, EG on the
/// (current, target) pairs; the image error (19) from the (current, target) pixels.
pub fn measure_pixels(
    camera: &Camera,
    cfg: &EstimatorConfig,
    target_index: u16,
    pixels: &PixelTriplets,
) -> Estimate {
    let mut rays: [Vec<Ray>; 3] = Default::default();
    let (mut cur_px, mut tgt_px) = (Vec::new(), Vec::new());
    let triplets = pixels
        .target
        .iter()
        .zip(&pixels.previous)
        .zip(&pixels.current);
    for ((t, p), c) in triplets {
        if let (Some(rt), Some(rp), Some(rc)) = (camera.lift(*t), camera.lift(*p), camera.lift(*c))
        {
            rays[0].push(rt);
            rays[1].push(rp);
            rays[2].push(rc);
            cur_px.push(*c);
            tgt_px.push(*t);
        }
    }
    let image_error = image_error_px(&cur_px, &tgt_px);
    let frame_rays = match cfg.kind {
        MeasurementKind::Tt => FrameRays::Triplets {
            target: &rays[0],
            previous: &rays[1],
            current: &rays[2],
        },
        MeasurementKind::Eg => FrameRays::Pairs {
            current: &rays[2],
            target: &rays[0],
        },
    };
    measure_rays(cfg, target_index, frame_rays, image_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::CameraIntrinsics;
    use crate::geometry::planar_pose::true_m;
    use crate::geometry::planar_pose::Pose;
    use crate::vision::render::BoxRoom;

    fn camera() -> Camera {
        let k = CameraIntrinsics::new(400.0, 400.0, 319.5, 239.5, 0.0);
        Camera::perspective_forward(k, 640, 480).unwrap()
    }

    #[test]
    fn a_rendered_triplet_gives_m_and_f2_near_the_truth_with_tt_and_eg() {
        let cam = camera();
        let room = BoxRoom::default();
        let view = room.view(&cam);
        let target = Pose {
            x_m: 0.0,
            y_m: 0.0,
            phi_rad: 0.0,
        };
        let previous = Pose {
            x_m: 0.05,
            y_m: -0.4,
            phi_rad: 0.03,
        };
        let current = Pose {
            x_m: 0.12,
            y_m: -0.22,
            phi_rad: -0.04,
        };
        let imgs: Vec<GrayImage> = [target, previous, current]
            .iter()
            .map(|p| view.render(p))
            .collect();
        let px = match_three(&imgs[0], &imgs[1], &imgs[2], &FrontEndOptions::default()).unwrap();
        assert!(px.len() >= 80, "{} triplets", px.len());
        let m_true = true_m(MeasurementKind::Tt, &previous, &target, &current).unwrap();
        let f2_true = current.local_of(&target).1 / -previous.local_of(&target).1;
        let tt = measure_pixels(
            &cam,
            &pixel_estimator_config(&cam, MeasurementKind::Tt, EstimatorKind::Planar),
            1,
            &px,
        );
        assert!(tt.measurement.flags.is_valid(), "{tt:?}");
        let (m, f2) = (f64::from(tt.measurement.m), f64::from(tt.measurement.f2));
        eprintln!(
            "TT m {m:.4} (true {m_true:.4}), f2 {f2:.4} (true {f2_true:.4}), inliers {} of {}",
            tt.measurement.inliers, tt.matches
        );
        assert!((m - m_true).abs() < 0.02, "m {m} vs {m_true}");
        assert!((f2 - f2_true).abs() < 0.03, "f2 {f2} vs {f2_true}");
        assert!(usize::from(tt.measurement.inliers) * 10 >= tt.matches * 8);
        // EG: m = e_cx = tan of the target's bearing in the current frame.
        let eg = measure_pixels(
            &cam,
            &pixel_estimator_config(&cam, MeasurementKind::Eg, EstimatorKind::Planar),
            1,
            &px,
        );
        assert!(eg.measurement.flags.is_valid(), "{eg:?}");
        let (tx, ty) = current.local_of(&target);
        let e_cx = tx / ty;
        let got = f64::from(eg.measurement.m);
        eprintln!("EG e_cx {got:.4} (true {e_cx:.4})");
        // The bearing seen in a frame turned by phi: e_cx is x/z of the epipole in the current camera.
        assert!((got - e_cx).abs() < 0.1, "e_cx {got} vs {e_cx}");
        assert!(eg.measurement.image_error_px > 1.0);
    }
}
