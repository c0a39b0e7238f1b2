//! The simulator's estimator of one camera frame: the scene points seen by the target key image,
//! the previous key image and the current frame (matched by their index), measured by the shared
//! [`crate::vision::measure`] builder, whose docs list the validity rules.

use super::render::Frame;
use super::teach::{common_pixels, common_rays, KeyImage};
use crate::geometry::image_error_px;
use crate::vision::measure::{measure_rays, unmeasured, FrameRays};
pub use crate::vision::measure::{EstimatorConfig, DEFAULT_MIN_ABS_F2, MIN_POINTS};
use vpf_protocol::{Measurement, MeasurementKind};

/// The measurement of `current` against target key `target_index` (`keys[target_index]`, with
/// `keys[target_index - 1]` as the TT's previous view), built by the shared
/// [`measure_rays`] from the scene points all views see. `seq` and `age_us` are filled by the caller.
pub fn measure(
    cfg: &EstimatorConfig,
    keys: &[KeyImage],
    target_index: u16,
    current: &Frame,
) -> Measurement {
    let i = usize::from(target_index);
    let (Some(target), Some(prev)) = (keys.get(i), i.checked_sub(1).and_then(|p| keys.get(p)))
    else {
        return unmeasured(target_index);
    };
    let (cur_px, tgt_px) = common_pixels(current, &target.frame);
    let image_error = image_error_px(&cur_px, &tgt_px);
    let estimate = match cfg.kind {
        MeasurementKind::Tt => {
            let (_, r) = common_rays(&[&target.frame, &prev.frame, current]);
            let rays = FrameRays::Triplets {
                target: &r[0],
                previous: &r[1],
                current: &r[2],
            };
            measure_rays(cfg, target_index, rays, image_error)
        }
        MeasurementKind::Eg => {
            let (_, r) = common_rays(&[current, &target.frame]);
            let rays = FrameRays::Pairs {
                current: &r[0],
                target: &r[1],
            };
            measure_rays(cfg, target_index, rays, image_error)
        }
    };
    estimate.measurement
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::geometry::MeasurementOptions;
    use crate::sim::path::Path;
    use crate::sim::render::render_noise_free;
    use crate::sim::scene::Scene;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use vpf_protocol::MeasurementFlags;

    fn setup() -> (Camera, Scene, Vec<KeyImage>) {
        let cam = Camera::paper_paracatadioptric_6_2();
        let scene = Scene::paper();
        let path = Path::paper_loop();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let keys = [10.0, 11.5]
            .iter()
            .map(|&s| KeyImage::take(&path, &scene, &cam, 0.0, s, 0.0, &mut rng))
            .collect();
        (cam, scene, keys)
    }

    fn cfg(kind: MeasurementKind) -> EstimatorConfig {
        EstimatorConfig {
            kind,
            tt: MeasurementOptions::default(),
            eg: MeasurementOptions::default(),
            min_conditioning: 1e-9,
            min_inliers: 0,
            min_abs_f2: DEFAULT_MIN_ABS_F2,
            min_parallax_rad: 0.0,
        }
    }

    #[test]
    fn tt_measurement_of_a_noise_free_frame_matches_the_geometry() {
        let (cam, scene, keys) = setup();
        let path = Path::paper_loop();
        let pose = path.pose_at(10.6).offset(0.1, 0.0, 0.05);
        let f = render_noise_free(&cam, &scene, &pose, 0.0);
        let m = measure(&cfg(MeasurementKind::Tt), &keys, 1, &f);
        assert!(m.flags.is_valid());
        // m = t_x2 / (-t_y1), f2 = t_y2 / (-t_y1) (method.md §3.2), t_i the target centre in camera i:
        // t_y1 > 0 is the previous key's forward distance to the target.
        let (tx2, ty2) = pose.local_of(&keys[1].pose);
        let (_, ty1) = keys[0].pose.local_of(&keys[1].pose);
        assert!(ty1 > 1.4);
        assert!(
            (f64::from(m.m) - tx2 / -ty1).abs() < 1e-4,
            "m {} vs {}",
            m.m,
            tx2 / -ty1
        );
        assert!(
            (f64::from(m.f2) - ty2 / -ty1).abs() < 1e-4,
            "f2 {} vs {}",
            m.f2,
            ty2 / -ty1
        );
        assert!(m.image_error_px > 0.0);
        let (common, _) = common_rays(&[&keys[1].frame, &keys[0].frame, &f]);
        assert!(common.len() >= 10);
        assert_eq!(usize::from(m.inliers), common.len());
    }

    #[test]
    fn eg_measurement_is_valid_and_image_error_zero_at_the_target() {
        let (cam, scene, keys) = setup();
        let pose = keys[1].pose.offset(0.05, -0.8, 0.0);
        let f = render_noise_free(&cam, &scene, &pose, 0.0);
        let m = measure(&cfg(MeasurementKind::Eg), &keys, 1, &f);
        assert!(m.flags.is_valid(), "{m:?}");
        // e_cx = tan(bearing of the target in the current frame) = t_x / t_y for phi - psi.
        let (tx, ty) = pose.local_of(&keys[1].pose);
        assert!(
            (f64::from(m.m) - tx / ty).abs() < 1e-4,
            "{} vs {}",
            m.m,
            tx / ty
        );
        let at = measure(&cfg(MeasurementKind::Eg), &keys, 1, &keys[1].frame);
        assert!(at.image_error_px.abs() < 1e-6 || !at.flags.is_valid());
    }

    #[test]
    fn too_few_points_and_bad_targets_are_flagged_invalid() {
        let (cam, scene, keys) = setup();
        let mut f = render_noise_free(&cam, &scene, &keys[0].pose, 0.0);
        f.retain(|id| id >= 7);
        let m = measure(&cfg(MeasurementKind::Tt), &keys, 1, &f);
        assert!(!m.flags.is_valid());
        assert_ne!(m.flags.0 & MeasurementFlags::TOO_FEW_FEATURES, 0);
        let m = measure(&cfg(MeasurementKind::Tt), &keys, 0, &f);
        assert!(!m.flags.is_valid());
        let m = measure(&cfg(MeasurementKind::Tt), &keys, 5, &f);
        assert!(!m.flags.is_valid());
    }

    #[test]
    fn fewer_inliers_than_min_inliers_are_too_few_features() {
        let (cam, scene, keys) = setup();
        let path = Path::paper_loop();
        let f = render_noise_free(&cam, &scene, &path.pose_at(10.6), 0.0);
        for kind in [MeasurementKind::Tt, MeasurementKind::Eg] {
            let valid = measure(&cfg(kind), &keys, 1, &f);
            assert!(valid.flags.is_valid(), "{kind:?}: {valid:?}");
            let seen = valid.inliers;
            // The rule at exactly the count passes; one more is refused, naming the reason.
            let at = EstimatorConfig {
                min_inliers: usize::from(seen),
                ..cfg(kind)
            };
            assert!(measure(&at, &keys, 1, &f).flags.is_valid(), "{kind:?}");
            let above = EstimatorConfig {
                min_inliers: usize::from(seen) + 1,
                ..cfg(kind)
            };
            let m = measure(&above, &keys, 1, &f);
            assert!(!m.flags.is_valid(), "{kind:?}");
            assert_eq!(m.flags.0, MeasurementFlags::TOO_FEW_FEATURES, "{kind:?}");
            assert_eq!(m.inliers, seen, "{kind:?}: the count found is reported");
            // The paper's real-robot rule (30) refuses every frame of a 12-point scene.
            let paper = EstimatorConfig {
                min_inliers: 30,
                ..cfg(kind)
            };
            let m = measure(&paper, &keys, 1, &f);
            assert_eq!(m.flags.0, MeasurementFlags::TOO_FEW_FEATURES, "{kind:?}");
        }
    }

    #[test]
    fn a_tt_measurement_with_f2_near_zero_is_degenerate() {
        let (cam, scene, keys) = setup();
        // Beside the target key image: its forward distance t_y2 = 0, so f2 = 0 while m is finite.
        let pose = keys[1].pose.offset(0.3, 0.0, 0.0);
        let f = render_noise_free(&cam, &scene, &pose, 0.0);
        let m = measure(&cfg(MeasurementKind::Tt), &keys, 1, &f);
        assert!(f64::from(m.f2).abs() < DEFAULT_MIN_ABS_F2, "{m:?}");
        assert!(m.m.abs() > 0.1, "{m:?}");
        assert_eq!(m.flags.0, MeasurementFlags::DEGENERATE, "{m:?}");
        // A little ahead of the target's line it is valid again.
        let ahead = keys[1].pose.offset(0.3, -0.2, 0.0);
        let f = render_noise_free(&cam, &scene, &ahead, 0.0);
        let m = measure(&cfg(MeasurementKind::Tt), &keys, 1, &f);
        assert!(m.flags.is_valid(), "{m:?}");
    }

    #[test]
    fn an_eg_fit_without_baseline_is_degenerate() {
        let (_, _, keys) = setup();
        // The current image is the target key image itself: no baseline, E is undetermined.
        let m = measure(&cfg(MeasurementKind::Eg), &keys, 1, &keys[1].frame);
        assert!(!m.flags.is_valid(), "{m:?}");
        assert_eq!(m.flags.0, MeasurementFlags::DEGENERATE, "{m:?}");
    }

    #[test]
    fn an_eg_pair_with_a_short_baseline_and_pixel_noise_is_degenerate_by_parallax() {
        // With 1 px of noise the conditioning no longer sees the short baseline: E fits the noise.
        // The parallax rule does, and lets the same frame through 1.2 m before the key.
        let (cam, scene, keys) = setup();
        let path = Path::paper_loop();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let rule = EstimatorConfig {
            min_parallax_rad: crate::sim::scenario::DEFAULT_MIN_PARALLAX_RAD,
            ..cfg(MeasurementKind::Eg)
        };
        let (mut near_flagged, mut near_valid_without_rule) = (0, 0);
        for _ in 0..20 {
            let near = path.pose_at(11.5 - 0.02).offset(0.05, 0.0, 0.02);
            let f = crate::sim::render::render(&cam, &scene, &near, 0.0, 1.0, &mut rng);
            let m = measure(&rule, &keys, 1, &f);
            if m.flags.0 == MeasurementFlags::DEGENERATE {
                near_flagged += 1;
            }
            if measure(&cfg(MeasurementKind::Eg), &keys, 1, &f)
                .flags
                .is_valid()
            {
                near_valid_without_rule += 1;
            }
            let far = path.pose_at(11.5 - 1.2).offset(0.05, 0.0, 0.02);
            let f = crate::sim::render::render(&cam, &scene, &far, 0.0, 1.0, &mut rng);
            assert!(measure(&rule, &keys, 1, &f).flags.is_valid());
        }
        assert_eq!(
            near_valid_without_rule, 20,
            "the conditioning alone passes them"
        );
        assert!(
            near_flagged >= 5,
            "{near_flagged} of 20 flagged 2 cm before the key"
        );
    }
}
