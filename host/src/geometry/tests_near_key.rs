//! The planar-motion TT at and around the target key image (method.md §3.2): measured from
//! synthetic rays with pixel noise through the forward perspective camera of the walls world and
//! the upward paracatadioptric camera of the ceiling world, 0-0.06 m either side of the key.

use super::test_support::canonical_ray;
use super::trifocal_motion::tensor_of_motion;
use super::{EstimatorKind, Ray};
use crate::camera::{Camera, CameraIntrinsics};
use crate::geometry::planar_pose::{true_m, Pose};
use crate::vision::frontend::pixel_estimator_config;
use crate::vision::measure::{measure_rays, FrameRays};
use nalgebra::Vector4;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use vpf_protocol::MeasurementKind;

/// Distances of the current camera past the target key [m] (negative: before it).
const PAST_KEY_M: [f64; 8] = [-0.06, -0.03, -0.01, 0.0, 0.0, 0.01, 0.03, 0.06];
/// Pixel noise of every view [px].
const SIGMA_PX: f64 = 0.5;
/// Noise draws per distance.
const DRAWS: u64 = 8;

/// A camera, its scene and the key spacing of one set-up.
struct Setup {
    camera: Camera,
    world: Vec<[f64; 3]>,
    spacing_m: f64,
}

fn walls() -> Setup {
    let camera = Camera::perspective_forward(
        CameraIntrinsics::new(400.0, 400.0, 319.5, 239.5, 0.0),
        640,
        480,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let world = (0..300)
        .map(|_| {
            let side = if rng.random_bool(0.5) { 1.2 } else { -1.2 };
            [
                side,
                rng.random_range(0.5..6.0),
                rng.random_range(-0.4..2.1),
            ]
        })
        .collect();
    Setup {
        camera,
        world,
        spacing_m: 0.2,
    }
}

fn ceiling() -> Setup {
    let camera = Camera::paracatadioptric_up(
        CameraIntrinsics::new(300.0, 300.0, 319.5, 239.5, 1.0),
        640,
        480,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let world = (0..200)
        .map(|_| {
            [
                rng.random_range(-4.0..4.0),
                rng.random_range(-5.0..4.0),
                2.6,
            ]
        })
        .collect();
    Setup {
        camera,
        world,
        spacing_m: 1.55,
    }
}

/// The previous key, the target key at the origin and a current camera `past_m` past the
/// target, 3 cm to its right and turned by 0.03 rad (the keys on a bend of radius 10 m).
fn poses(spacing_m: f64, past_m: f64) -> [Pose; 3] {
    let target = Pose::new(0.0, 0.0, 0.0);
    let bend = spacing_m / 10.0;
    let previous = target.offset(-0.5 * spacing_m * bend, -spacing_m, -bend);
    let current = target.offset(0.03, past_m, 0.03);
    [target, previous, current]
}

/// The rays of the scene points all three cameras see, with `SIGMA_PX` of noise.
fn views(s: &Setup, poses: &[Pose; 3], rng: &mut ChaCha8Rng) -> [Vec<Ray>; 3] {
    let noise = Normal::new(0.0, SIGMA_PX).unwrap();
    let mut out: [Vec<Ray>; 3] = Default::default();
    for w in &s.world {
        let px = poses.map(|p| {
            s.camera
                .project(&canonical_ray([p.x_m, p.y_m, p.phi_rad], *w))
        });
        if let [Some(a), Some(b), Some(c)] = px {
            let lifted = [a, b, c].map(|p| {
                let q = [p[0] + noise.sample(rng), p[1] + noise.sample(rng)];
                s.camera.lift(q)
            });
            if let [Some(a), Some(b), Some(c)] = lifted {
                for (v, r) in out.iter_mut().zip([a, b, c]) {
                    v.push(r);
                }
            }
        }
    }
    out
}

/// Measures every distance and draw; returns the largest |m - true m|.
fn worst_m_error(name: &str, s: &Setup, bound: f64) -> f64 {
    let cfg = pixel_estimator_config(&s.camera, MeasurementKind::Tt, EstimatorKind::Planar);
    let mut worst: f64 = 0.0;
    for (k, past) in PAST_KEY_M.iter().enumerate() {
        let p = poses(s.spacing_m, *past);
        let m_true = true_m(MeasurementKind::Tt, &p[1], &p[0], &p[2]).unwrap();
        for draw in 0..DRAWS {
            let mut rng = ChaCha8Rng::seed_from_u64(100 * k as u64 + draw);
            let v = views(s, &p, &mut rng);
            assert!(v[0].len() >= 60, "{name}: {} points seen", v[0].len());
            let rays = FrameRays::Triplets {
                target: &v[0],
                previous: &v[1],
                current: &v[2],
            };
            let m = measure_rays(&cfg, 1, rays, Ok(0.0)).measurement;
            assert!(m.flags.is_valid(), "{name} {past} m past the key: {m:?}");
            let f2_true = *past / s.spacing_m;
            if past.abs() > 0.0 {
                assert_eq!(
                    m.f2 > 0.0,
                    f2_true > 0.0,
                    "{name} {past} m: f2 {} (true {f2_true})",
                    m.f2
                );
            }
            assert!(
                (f64::from(m.f2) - f2_true).abs() < 0.02,
                "{name} {past} m: f2 {} (true {f2_true})",
                m.f2
            );
            let e = (f64::from(m.m) - m_true).abs();
            assert!(e < bound, "{name} {past} m: m {} (true {m_true})", m.m);
            assert!(
                usize::from(m.inliers) * 10 >= v[0].len() * 9,
                "{name} {past} m: {} inliers of {}",
                m.inliers,
                v[0].len()
            );
            worst = worst.max(e);
        }
    }
    eprintln!("{name}: worst |m - true m| {worst:.4} over 0-0.06 m either side of the key");
    worst
}

#[test]
fn the_tt_is_valid_and_near_the_truth_at_and_around_the_key_image() {
    worst_m_error("walls, forward perspective", &walls(), 0.035);
    worst_m_error("ceiling, upward paracatadioptric", &ceiling(), 0.005);
}

#[test]
fn at_the_key_the_transfer_into_the_previous_key_rejects_true_triplets() {
    // The residual of the symmetric transfer (into views 2 and 3) under the true tensor: with
    // views 1 and 3 at one place every point transfers into view 2 at the epipole, so RANSAC
    // scoring by it (the residual of the linear planar path) finds no consensus there; the
    // transfer into view 3 alone, which the planar-motion path scores by, keeps them.
    for s in [walls(), ceiling()] {
        // The current camera exactly at the target key, turned by 0.03 rad.
        let mut p = poses(s.spacing_m, 0.0);
        p[2] = Pose::new(0.0, 0.0, 0.03);
        let threshold =
            pixel_estimator_config(&s.camera, MeasurementKind::Tt, EstimatorKind::Planar)
                .tt
                .ransac
                .map_or(0.0, |r| r.threshold_rad);
        let local = |q: &Pose| {
            let (x, y, ph) = (q.x_m, q.y_m, q.phi_rad);
            (-x * ph.cos() - y * ph.sin(), x * ph.sin() - y * ph.cos())
        };
        let (a, b) = (local(&p[1]), local(&p[2]));
        let tensor = tensor_of_motion(
            p[1].phi_rad,
            p[2].phi_rad,
            &Vector4::new(a.0, a.1, b.0, b.1),
        );
        let v = views(&s, &p, &mut ChaCha8Rng::seed_from_u64(9));
        let n = v[0].len();
        let within = |f: &dyn Fn(usize) -> f64| (0..n).filter(|&k| f(k) < threshold).count();
        let to_current =
            within(&|k| tensor.transfer_to_current_residual_rad(&v[0][k], &v[1][k], &v[2][k]));
        let symmetric = within(&|k| tensor.transfer_residual_rad(&v[0][k], &v[1][k], &v[2][k]));
        eprintln!("at the key: {to_current} / {symmetric} of {n} within the threshold");
        // The planar-motion fit itself stays determined there (the key pair's epipolar
        // constraint fixes the previous key's position, which (7) leaves to the noise).
        let direct = super::MeasurementOptions {
            estimator: EstimatorKind::PlanarMotion,
            ransac: None,
        };
        let tt = super::tt_measurement(&v[0], &v[1], &v[2], &direct).unwrap();
        let m_true = true_m(MeasurementKind::Tt, &p[1], &p[0], &p[2]).unwrap();
        eprintln!(
            "at the key: m {:.4} (true {m_true:.4}), f2 {:.4}, conditioning {:.2e}",
            tt.m, tt.f2, tt.conditioning.next_over_largest
        );
        assert!(tt.conditioning.next_over_largest > 0.05, "{tt:?}");
        assert!(tt.f2.abs() < 0.02 && (tt.m - m_true).abs() < 0.02, "{tt:?}");
        assert!(to_current * 100 >= n * 95, "{to_current} of {n}");
        assert!(symmetric * 2 < n, "{symmetric} of {n}");
    }
}
