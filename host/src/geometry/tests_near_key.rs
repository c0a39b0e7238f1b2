//! Near-key experiment.

use super::test_support::canonical_ray;
use super::Ray;
use crate::camera::{Camera, CameraIntrinsics};
use crate::geometry::planar_pose::{true_m, Pose};
use crate::vision::frontend::pixel_estimator_config;
use crate::vision::measure::{measure_rays, FrameRays};
use crate::geometry::EstimatorKind;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use vpf_protocol::MeasurementKind;

fn camera() -> Camera {
    Camera::perspective_forward(CameraIntrinsics::new(400.0, 400.0, 319.5, 239.5, 0.0), 640, 480).unwrap()
}

fn wall_points(rng: &mut ChaCha8Rng) -> Vec<[f64; 3]> {
    (0..400)
        .map(|_| {
            let side = if rng.gen_bool(0.5) { 1.2 } else { -1.2 };
            [side, rng.gen_range(0.5..6.0), rng.gen_range(-0.4..2.1)]
        })
        .collect()
}

fn pose_of(p: &Pose) -> [f64; 3] {
    [p.x_m, p.y_m, p.phi_rad]
}

#[test]
fn experiment() {
    let cam = camera();
    let cfg = pixel_estimator_config(&cam, MeasurementKind::Tt, EstimatorKind::Planar);
    let target = Pose::new(0.0, 0.0, 0.0);
    let previous = target.offset(0.0011, -0.15, -0.015);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let world = wall_points(&mut rng);
    let noise = Normal::new(0.0, 0.3).unwrap();
    for s in [-0.15, -0.1, -0.06, -0.03, -0.01, 0.0, 0.01, 0.03, 0.06] {
        let current = target.offset(0.01, s, 0.01 + s / 10.0);
        let mut views: [Vec<Ray>; 3] = Default::default();
        for w in &world {
            let r = [target, previous, current].map(|p| canonical_ray(pose_of(&p), *w));
            let px = r.map(|r| cam.project(&r));
            if let [Some(a), Some(b), Some(c)] = px {
                let lifted = [a, b, c].map(|p| {
                    cam.lift([p[0] + noise.sample(&mut rng), p[1] + noise.sample(&mut rng)]).unwrap()
                });
                for (v, l) in views.iter_mut().zip(lifted) {
                    v.push(l);
                }
            }
        }
        let m_true = true_m(MeasurementKind::Tt, &previous, &target, &current).unwrap();
        let e = measure_rays(
            &cfg,
            1,
            FrameRays::Triplets { target: &views[0], previous: &views[1], current: &views[2] },
            Ok(0.0),
        );
        let m = e.measurement;
        let direct = crate::geometry::tt_measurement(&views[0], &views[1], &views[2], &crate::geometry::MeasurementOptions { estimator: EstimatorKind::PlanarMotion, ransac: None }).unwrap();
        println!(
            "s {s:+.2}: n {} flags {:?} inliers {} m {:.4} (true {:.4}) f2 {:.4} | direct m {:.4} f2 {:.4} cond {:.2e}",
            views[0].len(), m.flags, m.inliers, m.m, m_true, m.f2, direct.m, direct.f2, direct.conditioning.next_over_largest
        );
    }
}
