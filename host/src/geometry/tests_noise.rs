//! Noise tests of the estimators: pixel noise through a real camera model, error growth with
//! the noise, planar against full estimators, conditioning at short baselines.

use super::test_support::{canonical_ray, eg_vectors, rays, tt_vectors};

use super::{eg_measurement, tt_measurement, EstimatorKind, MeasurementOptions, Ray};
use crate::camera::{Camera, CameraIntrinsics};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const SIGMAS_PX: [f64; 4] = [0.25, 0.5, 1.0, 2.0];
const SEEDS: u64 = 150;

/// Projects a ray to a pixel, or `None` if the camera does not see it.
pub(super) type Project<'a> = &'a dyn Fn(&Ray) -> Option<[f64; 2]>;
/// Lifts a pixel back to a ray.
pub(super) type Lift<'a> = &'a dyn Fn([f64; 2]) -> Option<Ray>;

/// Projects exact rays, adds Gaussian pixel noise, lifts back.
pub(super) fn noisy(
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

/// Error statistics of `measure` (m of one noisy view set, `None` if it fails) against each true m,
/// over all view sets of `scene` x [`SEEDS`] seeds starting at `seed_base`.
fn noise_stats<V>(
    scene: &[(V, f64)],
    seed_base: u64,
    measure: impl Fn(&V, &mut ChaCha8Rng) -> Option<f64>,
) -> Stats {
    let mut errors = Vec::new();
    let mut failures = 0;
    for seed in 0..SEEDS {
        let mut rng = ChaCha8Rng::seed_from_u64(seed_base + seed);
        for (views, m_true) in scene {
            match measure(views, &mut rng) {
                Some(m) => errors.push(m - m_true),
                None => failures += 1,
            }
        }
    }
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
    noise_stats(scene, 1000, |[v1, v2, v3], rng| {
        let [a, b, c] = [v1, v2, v3].map(|v| noisy(v, project, lift, sigma_px, rng));
        tt_measurement(&a, &b, &c, opts).ok().map(|tt| tt.m)
    })
}

/// RMS error of the EG measurement m = e_cx over all vectors x seeds.
fn eg_noise(
    scene: &[([Vec<Ray>; 2], f64)],
    project: Project,
    lift: Lift,
    sigma_px: f64,
    opts: &MeasurementOptions,
) -> Stats {
    noise_stats(scene, 5000, |[cur, tgt], rng| {
        let [a, b] = [cur, tgt].map(|v| noisy(v, project, lift, sigma_px, rng));
        eg_measurement(&a, &b, opts).ok().map(|eg| eg.m)
    })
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
pub(super) fn tt_scene_ceiling(cam: &Camera) -> Vec<([Vec<Ray>; 3], f64)> {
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
pub(super) fn forward_62() -> CameraIntrinsics {
    *Camera::paper_paracatadioptric_6_2().intrinsics()
}

pub(super) fn direct(kind: EstimatorKind) -> MeasurementOptions {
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

/// The noise levels of one estimator on the vectors' scene through the forward 6.2 intrinsics:
/// no failures, smooth growth with sigma, no blow-up (worst error under 10x the RMS).
fn levels_on_the_vectors_scene(
    name: &str,
    noise: impl Fn(Project, Lift, f64) -> Stats,
) -> Vec<Stats> {
    let intr = forward_62();
    let (project, lift) = (|r: &Ray| intr.project(r), |p: [f64; 2]| intr.lift(p));
    let levels: Vec<Stats> = SIGMAS_PX
        .iter()
        .map(|&s| noise(&project, &lift, s))
        .collect();
    println!(
        "{name}, vectors scene, 6.2 intrinsics forward: {:?}",
        SIGMAS_PX.iter().zip(&levels).collect::<Vec<_>>()
    );
    assert!(levels.iter().all(|l| l.failures == 0), "{name}: {levels:?}");
    assert_smooth_growth(name, &levels);
    assert!(
        levels.iter().all(|l| l.max_abs < 10.0 * l.rms),
        "{name} blow-up: {levels:?}"
    );
    levels
}

#[test]
fn tt_noise_on_the_vectors_scene() {
    let scene = tt_scene_from_vectors();
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        let levels = levels_on_the_vectors_scene(&format!("TT {kind:?}"), |p, l, s| {
            tt_noise(&scene, p, l, s, &direct(kind))
        });
        // Measured at 1 px (150 seeds x 8 configurations): RMS 0.037 planar, 0.041 full, worst single
        // error 6.4 x the RMS. Most of it is configuration 6, whose exact system is the worst
        // conditioned (next_over_largest 0.0034 against 0.009-0.02 for the others): a forward camera sees
        // small vertical ray components, and T221 is weighted by them in (7).
        assert!(levels[2].rms < 0.06, "{levels:?}");
    }
}

#[test]
fn eg_noise_on_the_vectors_scene() {
    let scene = eg_scene_from_vectors();
    for kind in [EstimatorKind::Planar, EstimatorKind::Full] {
        let levels = levels_on_the_vectors_scene(&format!("EG {kind:?}"), |p, l, s| {
            eg_noise(&scene, p, l, s, &direct(kind))
        });
        // Measured at 1 px: RMS 0.015 planar, 0.033 8-point; worst single errors 4.8 and 6.4 x the RMS.
        let bound = if kind == EstimatorKind::Planar {
            0.025
        } else {
            0.05
        };
        assert!(levels[2].rms < bound, "{levels:?}");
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
    // Measured at 1 px: RMS 0.0031 planar, 0.021 full (method.md §3.2's independent model: 0.0073 and 0.051).
    assert_smooth_growth("TT planar 6.2", &planar);
    assert!(planar[2].rms < 0.006, "{planar:?}");
    assert!(
        planar[2].rms < 0.3 * full.rms,
        "planar {:?} vs full {full:?}",
        planar[2]
    );
}

#[test]
fn short_baseline_shows_in_the_eg_conditioning() {
    // Current camera approaching the target along the path: the EG's null space opens up as the
    // baseline shrinks (method.md §3.1, paper 3.3.1); the TT of the same views stays determined until the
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
        // At the target itself (views 1 and 3 coincide) the TT degenerates too: f2 = 0 there (method.md §3.2).
        assert_eq!(
            tt.conditioning.is_degenerate(1e-4),
            dist == 0.0,
            "{dist} m: {:?}",
            tt.conditioning
        );
        assert!((tt.m - tt.tensor.t221()).abs() < 1e-12);
    }
}
