//! Noise, outlier and timing tests of the estimators (pixel noise through a real camera model).

use super::ransac::{ransac, RansacOptions};
use super::test_support::{canonical_ray, eg_vectors, rays, tt_vectors};
use super::trifocal::{Trifocal, TrifocalProblem};
use super::{eg_measurement, tt_measurement, EstimatorKind, MeasurementOptions, Ray};
use crate::camera::{Camera, CameraIntrinsics};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const SIGMAS_PX: [f64; 4] = [0.25, 0.5, 1.0, 2.0];
const SEEDS: u64 = 150;

/// Projects a ray to a pixel, or `None` if the camera does not see it.
type Project<'a> = &'a dyn Fn(&Ray) -> Option<[f64; 2]>;
/// Lifts a pixel back to a ray.
type Lift<'a> = &'a dyn Fn([f64; 2]) -> Option<Ray>;

/// Projects exact rays, adds Gaussian pixel noise, lifts back.
fn noisy(
    rays: &[Ray],
    project: Project,
    lift: Lift,
    sigma_px: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Ray> {
    let noise = Normal::new(0.0, sigma_px).unwrap();
    rays.iter()
        .map(|r| {
            let p = project(r).expect("test scene is visible");
            lift([p[0] + noise.sample(rng), p[1] + noise.sample(rng)]).expect("noisy pixel lifts")
        })
        .collect()
}

/// Error statistics of one Monte Carlo level.
#[derive(Debug, Clone, Copy)]
struct Stats {
    rms: f64,
    max_abs: f64,
    failures: usize,
}

fn stats(errors: &[f64], failures: usize) -> Stats {
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    Stats {
        rms,
        max_abs: errors.iter().fold(0.0, |a: f64, e| a.max(e.abs())),
        failures,
    }
}

/// RMS error of the TT measurement m over all vectors x seeds, for triplets of views `scene`.
fn tt_noise(
    scene: &[([Vec<Ray>; 3], f64)],
    project: Project,
    lift: Lift,
    sigma_px: f64,
    opts: &MeasurementOptions,
) -> Stats {
    let mut errors = Vec::new();
    let mut failures = 0;
    for seed in 0..SEEDS {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
        for ([v1, v2, v3], m_true) in scene {
            let [a, b, c] = [v1, v2, v3].map(|v| noisy(v, project, lift, sigma_px, &mut rng));
            match tt_measurement(&a, &b, &c, opts) {
                Ok(tt) => errors.push(tt.m - m_true),
                Err(_) => failures += 1,
            }
        }
    }
    stats(&errors, failures)
}

/// RMS error of the EG measurement m = e_cx over all vectors x seeds.
fn eg_noise(
    scene: &[([Vec<Ray>; 2], f64)],
    project: Project,
    lift: Lift,
    sigma_px: f64,
    opts: &MeasurementOptions,
) -> Stats {
    let mut errors = Vec::new();
    let mut failures = 0;
    for seed in 0..SEEDS {
        let mut rng = ChaCha8Rng::seed_from_u64(5000 + seed);
        for ([cur, tgt], m_true) in scene {
            let [a, b] = [cur, tgt].map(|v| noisy(v, project, lift, sigma_px, &mut rng));
            match eg_measurement(&a, &b, opts) {
                Ok(eg) => errors.push(eg.m - m_true),
                Err(_) => failures += 1,
            }
        }
    }
    stats(&errors, failures)
}

fn tt_scene_from_vectors() -> Vec<([Vec<Ray>; 3], f64)> {
    tt_vectors()
        .iter()
        .map(|v| {
            let views = [
                rays(v.points.iter().map(|p| p.ray_target)),
                rays(v.points.iter().map(|p| p.ray_previous)),
                rays(v.points.iter().map(|p| p.ray_current)),
            ];
            (views, v.m_t221)
        })
        .collect()
}

fn eg_scene_from_vectors() -> Vec<([Vec<Ray>; 2], f64)> {
    eg_vectors()
        .iter()
        .map(|v| {
            let views = [
                rays(v.points.iter().map(|p| p.ray_current)),
                rays(v.points.iter().map(|p| p.ray_target)),
            ];
            (views, v.e_cx)
        })
        .collect()
}

/// The 12 corners of 3 horizontal rectangles above the path (world z up, camera at z = 0): the
/// paper's kind of scene (Section 6), placed so that an upward 6.2 camera sees all of them from
/// every pose of `trifocal.json`.
fn ceiling_scene() -> Vec<[f64; 3]> {
    let rects = [
        ([-0.7, -0.5], [1.0, 0.8], 2.6),
        ([0.7, -1.3], [1.2, 1.0], 3.1),
        ([0.0, -0.9], [1.8, 1.4], 3.7),
    ];
    rects
        .iter()
        .flat_map(|&([cx, cy], [w, h], z)| {
            [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
                .map(|[a, b]| [cx + a * w, cy + b * h, z])
        })
        .collect()
}

/// The trifocal poses of the vectors with the ceiling scene instead of their points.
fn tt_scene_ceiling(cam: &Camera) -> Vec<([Vec<Ray>; 3], f64)> {
    let world = ceiling_scene();
    tt_vectors()
        .iter()
        .map(|v| {
            let views = [v.target_pose, v.previous_key_pose, v.current_pose].map(|pose| {
                let view: Vec<Ray> = world.iter().map(|w| canonical_ray(pose, *w)).collect();
                assert!(
                    view.iter().all(|r| cam.project(r).is_some()),
                    "ceiling scene outside the image at {pose:?}"
                );
                view
            });
            (views, v.m_t221)
        })
        .collect()
}

/// The 6.2 intrinsics with the sensor frame = canonical frame and no image bounds: sees the vectors'
/// forward-looking scene (their points are below and ahead of the camera, which an upward 1024x768
/// paracatadioptric image would not contain).
fn forward_62() -> CameraIntrinsics {
    *Camera::paper_paracatadioptric_6_2().intrinsics()
}

fn direct(kind: EstimatorKind) -> MeasurementOptions {
    MeasurementOptions {
        estimator: kind,
        ransac: None,
    }
}

/// Asserts the RMS grows with sigma (10 % slack) and roughly linearly (RMS / sigma within a factor 2
/// of its value at 1 px).
fn assert_smooth_growth(name: &str, levels: &[Stats]) {
    for w in levels.windows(2) {
        assert!(
            w[1].rms > 0.9 * w[0].rms,
            "{name}: RMS not monotone: {levels:?}"
        );
    }
    let per_px_at_1 = levels[2].rms / 1.0;
    for (s, st) in SIGMAS_PX.iter().zip(levels) {
        let ratio = st.rms / s / per_px_at_1;
        assert!(
            (0.5..2.0).contains(&ratio),
            "{name}: RMS/sigma at {s} px is {ratio} x that at 1 px: {levels:?}"
        );
    }
}

#[test]
fn tt_noise_on_the_vectors_scene() {
    let intr = forward_62();
    let (project, lift) = (|r: &Ray| intr.project(r), |p: [f64; 2]| intr.lift(p));
    let scene = tt_scene_from_vectors();
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        let levels: Vec<Stats> = SIGMAS_PX
            .iter()
            .map(|&s| tt_noise(&scene, &project, &lift, s, &direct(kind)))
            .collect();
        println!(
            "TT {kind:?}, vectors scene, 6.2 intrinsics forward: {:?}",
            SIGMAS_PX.iter().zip(&levels).collect::<Vec<_>>()
        );
        assert!(levels.iter().all(|l| l.failures == 0));
        assert_smooth_growth(&format!("TT {kind:?}"), &levels);
        // Measured at 1 px (150 seeds x 8 configurations): RMS 0.037 planar, 0.041 full, worst single
        // error 6.4 x the RMS. Most of it is configuration 6, whose exact system is the worst
        // conditioned (next_over_largest 0.0034 against 0.009-0.02 for the others): a forward camera sees
        // small vertical ray components, and T221 is weighted by them in (7).
        assert!(levels[2].rms < 0.06, "{levels:?}");
        assert!(
            levels.iter().all(|l| l.max_abs < 10.0 * l.rms),
            "TT {kind:?} blow-up: {levels:?}"
        );
    }
}

#[test]
fn eg_noise_on_the_vectors_scene() {
    let intr = forward_62();
    let (project, lift) = (|r: &Ray| intr.project(r), |p: [f64; 2]| intr.lift(p));
    let scene = eg_scene_from_vectors();
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        let levels: Vec<Stats> = SIGMAS_PX
            .iter()
            .map(|&s| eg_noise(&scene, &project, &lift, s, &direct(kind)))
            .collect();
        println!(
            "EG {kind:?}, vectors scene, 6.2 intrinsics forward: {:?}",
            SIGMAS_PX.iter().zip(&levels).collect::<Vec<_>>()
        );
        assert!(levels.iter().all(|l| l.failures == 0));
        // Measured at 1 px: RMS 0.015 planar, 0.033 8-point; worst single errors 4.8 and 6.4 x the RMS.
        assert_smooth_growth(&format!("EG {kind:?}"), &levels);
        assert!(
            levels[2].rms
                < if kind == EstimatorKind::Planar {
                    0.025
                } else {
                    0.05
                },
            "{levels:?}"
        );
        assert!(
            levels.iter().all(|l| l.max_abs < 10.0 * l.rms),
            "EG {kind:?} blow-up: {levels:?}"
        );
    }
}

#[test]
fn planar_tt_beats_full_in_the_62_setup() {
    let cam = Camera::paper_paracatadioptric_6_2();
    let (project, lift) = (|r: &Ray| cam.project(r), |p: [f64; 2]| cam.lift(p));
    let scene = tt_scene_ceiling(&cam);
    let planar: Vec<Stats> = SIGMAS_PX
        .iter()
        .map(|&s| tt_noise(&scene, &project, &lift, s, &direct(EstimatorKind::Planar)))
        .collect();
    let full = tt_noise(&scene, &project, &lift, 1.0, &direct(EstimatorKind::Full));
    println!(
        "TT planar, 6.2 upward, ceiling scene: {:?}",
        SIGMAS_PX.iter().zip(&planar).collect::<Vec<_>>()
    );
    println!("TT full at 1 px, same: {full:?}");
    // Measured at 1 px: RMS 0.0031 planar, 0.021 full (SPEC 3.2's independent model: 0.0073 and 0.051).
    assert_smooth_growth("TT planar 6.2", &planar);
    assert!(planar[2].rms < 0.006, "{planar:?}");
    assert!(
        planar[2].rms < 0.3 * full.rms,
        "planar {:?} vs full {full:?}",
        planar[2]
    );
}

/// The 12 exact triplets of a vector entry plus 3 wrong correspondences (true rays in views 1 and 2,
/// the ray of another point in view 3), shuffled in at fixed places.
fn with_outliers_tt(v: &super::test_support::TtVector) -> ([Vec<Ray>; 3], Vec<usize>) {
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
            assert!((eg.f2 - v.f2).abs() < 1e-6 && (eg.f1_d / v.d - v.f1).abs() < 1e-6);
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
fn short_baseline_shows_in_the_eg_conditioning() {
    // Current camera approaching the target along the path: the EG's null space opens up as the
    // baseline shrinks (SPEC 3.1, paper 3.3.1); the TT of the same views stays determined until the
    // current camera is at the target.
    let world: Vec<[f64; 3]> = tt_vectors()[0].points.iter().map(|p| p.world).collect();
    let view = |pose: [f64; 3]| {
        world
            .iter()
            .map(|w| canonical_ray(pose, *w))
            .collect::<Vec<Ray>>()
    };
    let target = view([0.0, 0.0, 0.0]);
    let prev = view([0.1, -1.8, 0.05]);
    let mut last = f64::INFINITY;
    for dist in [2.0, 0.5, 0.1, 0.01, 0.0] {
        let current = view([0.02 * dist, -dist, 0.1]);
        let eg = eg_measurement(&current, &target, &direct(EstimatorKind::Planar)).unwrap();
        let tt = tt_measurement(&target, &prev, &current, &direct(EstimatorKind::Planar)).unwrap();
        let gap = eg.conditioning.next_over_largest;
        println!(
            "baseline {dist} m: EG next_over_largest {gap:.2e}, TT {:.2e}",
            tt.conditioning.next_over_largest
        );
        assert!(
            gap < last,
            "EG gap not shrinking at {dist} m: {gap} >= {last}"
        );
        last = gap;
        assert_eq!(
            eg.conditioning.is_degenerate(1e-6),
            dist == 0.0,
            "{dist} m: {:?}",
            eg.conditioning
        );
        // At the target itself (views 1 and 3 coincide) the TT degenerates too: f2 = 0 there (SPEC 3.2).
        assert_eq!(
            tt.conditioning.is_degenerate(1e-4),
            dist == 0.0,
            "{dist} m: {:?}",
            tt.conditioning
        );
        assert!((tt.m - tt.tensor.t221()).abs() < 1e-12);
    }
}

/// Median of a sample (sorts it).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn timing_per_estimate() {
    // Not an assertion on time: prints the median cost of one estimate with 12 points and 1 px noise
    // (`cargo test -p vpf-host --lib timing -- --nocapture`).
    let cam = Camera::paper_paracatadioptric_6_2();
    let (project, lift) = (|r: &Ray| cam.project(r), |p: [f64; 2]| cam.lift(p));
    let scene = tt_scene_ceiling(&cam);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let samples: Vec<[Vec<Ray>; 3]> = (0..64)
        .map(|n| {
            scene[n % scene.len()]
                .0
                .clone()
                .map(|v| noisy(&v, &project, &lift, 1.0, &mut rng))
        })
        .collect();
    let calls = 1500;
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        for robust in [false, true] {
            let opts = MeasurementOptions {
                estimator: kind,
                ransac: robust.then(RansacOptions::default),
            };
            let (mut tt_us, mut eg_us) = (Vec::with_capacity(calls), Vec::with_capacity(calls));
            let mut sink = 0.0;
            for n in 0..calls {
                let [a, b, c] = &samples[n % samples.len()];
                let t0 = std::time::Instant::now();
                sink += tt_measurement(a, b, c, &opts).map_or(0.0, |t| t.m);
                tt_us.push(t0.elapsed().as_secs_f64() * 1e6);
                let t0 = std::time::Instant::now();
                sink += eg_measurement(c, a, &opts).map_or(0.0, |e| e.m);
                eg_us.push(t0.elapsed().as_secs_f64() * 1e6);
            }
            assert!(sink.is_finite());
            println!(
                "timing {kind:?} ransac={robust}: TT {:.1} us, EG {:.1} us (median of {calls}, 12 points)",
                median(tt_us),
                median(eg_us)
            );
        }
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
