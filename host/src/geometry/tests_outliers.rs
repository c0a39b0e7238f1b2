//! Outlier tests of the robust estimators: RANSAC rejects wrong correspondences exactly, is
//! deterministic for a seed, and its default threshold fits one pixel of noise.

use super::ransac::{ransac, RansacOptions};
use super::test_support::{canonical_ray, eg_vectors, rays, tt_vectors, TtVector};
use super::tests_noise::{direct, forward_62, noisy, tt_scene_ceiling};
use super::trifocal::{Trifocal, TrifocalProblem};
use super::{eg_measurement, tt_measurement, EstimatorKind, MeasurementOptions, Ray};
use crate::camera::Camera;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The 12 exact triplets of a vector entry plus 3 wrong correspondences (true rays in views 1 and 2,
/// the ray of another point in view 3), shuffled in at fixed places.
fn with_outliers_tt(v: &TtVector) -> ([Vec<Ray>; 3], Vec<usize>) {
    let mut views = [
        rays(v.points.iter().map(|p| p.ray_target)),
        rays(v.points.iter().map(|p| p.ray_previous)),
        rays(v.points.iter().map(|p| p.ray_current)),
    ];
    let extra = [[0.4, 3.0, 0.9], [-1.2, 2.5, -0.6], [2.0, 4.4, 0.2]];
    let wrong = [[-2.0, 5.0, 1.0], [1.5, 1.8, -1.0], [0.0, 6.0, 0.0]];
    let at = vec![2, 7, 13];
    for ((&pos, w), x) in at.iter().zip(wrong).zip(extra) {
        views[0].insert(pos, canonical_ray(v.target_pose, x));
        views[1].insert(pos, canonical_ray(v.previous_key_pose, x));
        views[2].insert(pos, canonical_ray(v.current_pose, w));
    }
    (views, at)
}

#[test]
fn ransac_rejects_wrong_triplets_exactly() {
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        for (n, v) in tt_vectors().iter().enumerate() {
            let ([a, b, c], outliers) = with_outliers_tt(v);
            assert_eq!(a.len(), 15);
            let opts = MeasurementOptions {
                estimator: kind,
                ransac: Some(RansacOptions {
                    threshold_rad: 1e-4,
                    seed: n as u64,
                    ..Default::default()
                }),
            };
            let tt = tt_measurement(&a, &b, &c, &opts).unwrap();
            let expected = Trifocal::from_array(&v.tensor_normalised_by_t232);
            for (x, y) in tt.tensor.elements().iter().zip(expected.elements()) {
                assert!((x - y).abs() < 1e-6, "{kind:?} entry {n}");
            }
            assert_eq!(tt.inliers, 12);
            // The outliers are the ones left out, and a direct fit on all 15 is visibly wrong.
            let problem = TrifocalProblem::new(kind, &a, &b, &c).unwrap();
            let out = ransac(&problem, opts.ransac.as_ref().unwrap()).unwrap();
            assert!(outliers.iter().all(|o| !out.inliers.contains(o)));
            let plain = tt_measurement(&a, &b, &c, &direct(kind)).unwrap();
            assert!(
                (plain.m - v.m_t221).abs() > 1e-3,
                "{kind:?} entry {n}: outliers had no effect"
            );
        }
    }
}

#[test]
fn ransac_rejects_wrong_pairs_exactly() {
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        for (n, v) in eg_vectors().iter().enumerate() {
            let mut cur = rays(v.points.iter().map(|p| p.ray_current));
            let mut tgt = rays(v.points.iter().map(|p| p.ray_target));
            for (pos, (x, w)) in [
                (1, ([0.4, 3.0, 0.9], [-2.0, 5.0, 1.0])),
                (6, ([-1.2, 2.5, -0.6], [1.5, 1.8, -1.0])),
                (14, ([2.0, 4.4, 0.2], [0.0, 6.0, 0.0])),
            ] {
                cur.insert(pos, canonical_ray(v.current_pose, w));
                tgt.insert(pos, canonical_ray(v.target_pose, x));
            }
            let opts = MeasurementOptions {
                estimator: kind,
                ransac: Some(RansacOptions {
                    threshold_rad: 1e-4,
                    seed: 100 + n as u64,
                    ..Default::default()
                }),
            };
            let eg = eg_measurement(&cur, &tgt, &opts).unwrap();
            assert!(
                (eg.m - v.e_cx).abs() < 1e-6,
                "{kind:?} entry {n}: {} vs {}",
                eg.m,
                v.e_cx
            );
            assert!((eg.f2 - v.f2).abs() < 1e-6 && (eg.f1_times_d / v.d - v.f1).abs() < 1e-6);
            assert_eq!(eg.inliers, 12);
            let plain = eg_measurement(&cur, &tgt, &direct(kind)).unwrap();
            assert!(
                (plain.m - v.e_cx).abs() > 1e-3,
                "{kind:?} entry {n}: outliers had no effect"
            );
        }
    }
}

#[test]
fn ransac_is_deterministic_for_a_seed() {
    let intr = forward_62();
    let (project, lift) = (|r: &Ray| intr.project(r), |p: [f64; 2]| intr.lift(p));
    let v = &tt_vectors()[1];
    let ([a, b, c], _) = with_outliers_tt(v);
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let [a, b, c] = [a, b, c].map(|r| noisy(&r, &project, &lift, 1.0, &mut rng));
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        let opts = RansacOptions {
            threshold_rad: 0.01,
            seed: 42,
            ..Default::default()
        };
        let problem = TrifocalProblem::new(kind, &a, &b, &c).unwrap();
        let first = ransac(&problem, &opts).unwrap();
        assert_eq!(first, ransac(&problem, &opts).unwrap());
        // Noise at 1 px: the three wrong triplets are still rejected.
        assert!(
            [2, 7, 13].iter().all(|o| !first.inliers.contains(o)),
            "{kind:?} {:?}",
            first.inliers
        );
        assert!(first.inliers.len() >= 10, "{kind:?} {:?}", first.inliers);
    }
}

#[test]
fn default_threshold_fits_one_pixel_on_the_62_camera() {
    // The default RANSAC threshold against the spread of the residuals of the true model at 1 px.
    use super::essential::epipolar_residual_rad;
    let cam = Camera::paper_paracatadioptric_6_2();
    let (project, lift) = (|r: &Ray| cam.project(r), |p: [f64; 2]| cam.lift(p));
    let scene = tt_scene_ceiling(&cam);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut tt_sq, mut eg_sq, mut count) = (0.0, 0.0, 0);
    for ([v1, v2, v3], _) in &scene {
        let truth = TrifocalProblem::new(EstimatorKind::Planar, v1, v2, v3)
            .unwrap()
            .fit_all()
            .unwrap()
            .model;
        let e_true = super::essential::estimate_essential(EstimatorKind::Planar, v3, v1)
            .unwrap()
            .model;
        for _ in 0..50 {
            let [a, b, c] = [v1, v2, v3].map(|v| noisy(v, &project, &lift, 1.0, &mut rng));
            for n in 0..a.len() {
                tt_sq += truth.transfer_residual_rad(&a[n], &b[n], &c[n]).powi(2);
                eg_sq += epipolar_residual_rad(&e_true, &c[n], &a[n]).powi(2);
                count += 1;
            }
        }
    }
    let (tt_rms, eg_rms) = ((tt_sq / count as f64).sqrt(), (eg_sq / count as f64).sqrt());
    println!("residual RMS at 1 px, 6.2 camera: TT transfer {tt_rms:.5} rad, EG {eg_rms:.5} rad");
    let t = RansacOptions::default().threshold_rad;
    assert!(
        t > 2.5 * tt_rms && t > 2.5 * eg_rms,
        "threshold {t} vs TT {tt_rms}, EG {eg_rms}"
    );
    assert!(
        t < 10.0 * tt_rms,
        "threshold {t} far above the noise ({tt_rms}): outliers would pass"
    );
}
