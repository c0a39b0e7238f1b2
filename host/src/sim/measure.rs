//! The host estimator of one camera frame: the TT or EG measurement against the current target
//! key image and the image error (19), packed as a protocol [`Measurement`]. A frame the
//! estimator cannot use is flagged invalid with the reason, never sent as valid
//! (method.md §7.13):
//!
//! * `TOO_FEW_FEATURES`: fewer matched points than the estimator needs, or fewer inliers than
//!   `min_inliers`;
//! * `DEGENERATE`: a fit whose conditioning is below `min_conditioning` (a planar or collinear
//!   scene), an EG pair with less parallax than `min_parallax_rad` (the short baseline near the
//!   target), an epipole at infinity, or a TT |f2| below `min_abs_f2`;
//! * `ESTIMATION_FAILED`: RANSAC found no consensus, or a value is not finite.

use super::render::Frame;
use super::teach::{common_pixels, common_rays, KeyImage};
use crate::geometry::{
    eg_measurement, image_error_px, tt_measurement, GeometryError, MeasurementOptions,
};
use vpf_protocol::{Measurement, MeasurementFlags, MeasurementKind};

/// Fewest points the simulator hands to an estimator (the planar TT needs 7 triplets, the 8-point
/// EG 8 pairs: the estimator itself reports the exact need).
pub const MIN_POINTS: usize = 7;

/// Estimator settings of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// TT or EG.
    pub kind: MeasurementKind,
    /// Options of the TT estimator.
    pub tt: MeasurementOptions,
    /// Options of the EG estimator.
    pub eg: MeasurementOptions,
    /// A fit whose `next_over_largest` conditioning is below this is flagged DEGENERATE.
    pub min_conditioning: f64,
    /// A measurement whose estimate rests on fewer inliers than this is flagged
    /// TOO_FEW_FEATURES (the paper's real robot stopped below 30 matches).
    pub min_inliers: usize,
    /// A TT measurement with |f2| below this is flagged DEGENERATE: (14) divides by f2.
    pub min_abs_f2: f64,
    /// An EG measurement whose derotated median parallax is below this [rad] is flagged
    /// DEGENERATE: the baseline is too short for E to describe more than the pixel noise.
    pub min_parallax_rad: f64,
}

/// Default of [`EstimatorConfig::min_abs_f2`]: far below the firmware's singularity guard
/// (`f2_guard`, 0.05), which already fades the RT term out there, so only a numerically
/// singular TT measurement is refused.
pub const DEFAULT_MIN_ABS_F2: f64 = 1e-6;

fn flag_of(e: &GeometryError) -> u8 {
    match e {
        GeometryError::TooFewPoints { .. } => MeasurementFlags::TOO_FEW_FEATURES,
        GeometryError::Degenerate => MeasurementFlags::DEGENERATE,
        _ => MeasurementFlags::ESTIMATION_FAILED,
    }
}

/// The measurement of `current` against target key `target_index` (`keys[target_index]`, with
/// `keys[target_index - 1]` as the TT's previous view). `seq` and `age_us` are filled by the caller.
pub fn measure(
    cfg: &EstimatorConfig,
    keys: &[KeyImage],
    target_index: u16,
    current: &Frame,
) -> Measurement {
    let i = usize::from(target_index);
    let mut out = Measurement {
        seq: 0,
        target_index,
        m: 0.0,
        f2: 0.0,
        f1_times_d: 0.0,
        image_error_px: 0.0,
        inliers: 0,
        age_us: 0,
        flags: MeasurementFlags::invalid(MeasurementFlags::ESTIMATION_FAILED),
    };
    let (Some(target), Some(prev)) = (keys.get(i), i.checked_sub(1).and_then(|p| keys.get(p)))
    else {
        return out;
    };
    let (cur_px, tgt_px) = common_pixels(current, &target.frame);
    let image_error = image_error_px(&cur_px, &tgt_px);
    // (m, f2, f1 d, inliers, conditioning, parallax [rad]; TT needs no baseline of its own).
    let estimate: Result<(f64, f64, f64, usize, f64, f64), GeometryError> = match cfg.kind {
        MeasurementKind::Tt => {
            let (ids, r) = common_rays(&[&target.frame, &prev.frame, current]);
            let needed = MIN_POINTS.max(cfg.min_inliers);
            if ids.len() < needed {
                Err(GeometryError::TooFewPoints {
                    needed,
                    got: ids.len(),
                })
            } else {
                tt_measurement(&r[0], &r[1], &r[2], &cfg.tt).map(|t| {
                    let cond = t.conditioning.next_over_largest;
                    (t.m, t.f2, 0.0, t.inliers, cond, f64::INFINITY)
                })
            }
        }
        MeasurementKind::Eg => {
            let (ids, r) = common_rays(&[current, &target.frame]);
            let needed = (MIN_POINTS + 1).max(cfg.min_inliers);
            if ids.len() < needed {
                Err(GeometryError::TooFewPoints {
                    needed,
                    got: ids.len(),
                })
            } else {
                eg_measurement(&r[0], &r[1], &cfg.eg).map(|e| {
                    (
                        e.m,
                        e.f2,
                        e.f1_times_d,
                        e.inliers,
                        e.conditioning.next_over_largest,
                        e.parallax_rad,
                    )
                })
            }
        }
    };
    match (estimate, image_error) {
        (Ok((m, f2, f1_times_d, inliers, cond, parallax)), Ok(err)) => {
            out.m = m as f32;
            out.f2 = f2 as f32;
            out.f1_times_d = f1_times_d as f32;
            out.image_error_px = err as f32;
            out.inliers = u16::try_from(inliers).unwrap_or(u16::MAX);
            let finite = [out.m, out.f2, out.f1_times_d, out.image_error_px]
                .iter()
                .all(|v| v.is_finite());
            let singular_f2 = cfg.kind == MeasurementKind::Tt && f2.abs() < cfg.min_abs_f2;
            out.flags = if !finite {
                MeasurementFlags::invalid(MeasurementFlags::ESTIMATION_FAILED)
            } else if inliers < cfg.min_inliers {
                MeasurementFlags::invalid(MeasurementFlags::TOO_FEW_FEATURES)
            } else if cond.is_nan()
                || cond < cfg.min_conditioning
                || singular_f2
                || parallax < cfg.min_parallax_rad
            {
                MeasurementFlags::invalid(MeasurementFlags::DEGENERATE)
            } else {
                MeasurementFlags::valid()
            };
        }
        (Err(e), _) | (_, Err(e)) => {
            if let GeometryError::TooFewPoints { got, .. } = e {
                out.inliers = u16::try_from(got).unwrap_or(u16::MAX);
            }
            out.flags = MeasurementFlags::invalid(flag_of(&e));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::sim::path::Path;
    use crate::sim::render::render_noise_free;
    use crate::sim::scene::Scene;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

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
