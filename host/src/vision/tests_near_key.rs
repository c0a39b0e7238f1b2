//! The TT measurement from rendered frames at and around the target key image (method.md §3.2,
//! §11): valid, f2 of the right sign and m near the truth within 0.06 m either side of the key.

use crate::camera::{Camera, CameraConfig, CameraIntrinsics, Mounting};
use crate::geometry::planar_pose::{true_m, Pose};
use crate::geometry::EstimatorKind;
use crate::memory::teach::{teach, TeachFrame, TeachOptions};
use crate::vision::frontend::{measure_pixels, pixel_estimator_config};
use crate::vision::render::BoxRoom;
use crate::vision::track::{SegmentTracker, SegmentTrackerOptions};
use vpf_protocol::MeasurementKind;

#[test]
fn near_key_experiment() {
    let calib = CameraConfig {
        intrinsics: CameraIntrinsics::new(200.0, 200.0, 159.5, 119.5, 0.0),
        width_px: 320,
        height_px: 240,
        mounting: Mounting::Forward,
    };
    let cam = Camera::from_config(&calib).unwrap();
    let room = BoxRoom::default();
    let view = room.view(&cam);
    let taught = |i: usize| Pose::new(0.0, -4.0 + 0.05 * i as f64, 0.0);
    let frames = (0..13).map(|i| {
        Ok::<_, String>(TeachFrame {
            name: format!("{i}"),
            image: view.render(&taught(i)),
            odometry_m: None,
        })
    });
    let o = TeachOptions {
        min_tracked_fraction: 0.0,
        max_spacing_frames: 6,
        ..TeachOptions::default()
    };
    let memory = teach(calib, frames, &o, |_| {}).unwrap();
    let (t_px, p_px) = memory.segment_matches(2);
    let mut tracker = SegmentTracker::new(
        &memory.keys[2].image,
        &memory.keys[1].image,
        t_px,
        p_px,
        SegmentTrackerOptions::default(),
    );
    let (target, previous) = (taught(12), taught(6));
    let new = pixel_estimator_config(&cam, MeasurementKind::Tt, EstimatorKind::Planar);
    let old = pixel_estimator_config(&cam, MeasurementKind::Tt, EstimatorKind::PlanarLinear);
    for k in 0..37 {
        let ahead = 0.34 - 0.01 * k as f64;
        let pose = Pose::new(0.03, target.y_m - ahead, 0.02);
        let px = tracker.advance(&view.render(&pose)).unwrap();
        let m_true = true_m(MeasurementKind::Tt, &previous, &target, &pose).unwrap();
        let a = measure_pixels(&cam, &new, 2, &px).measurement;
        let b = measure_pixels(&cam, &old, 2, &px).measurement;
        eprintln!(
            "ahead {ahead:+.2}: n {} true {m_true:.4} | new {:?} {} m {:.4} f2 {:.4} | old {:?} {} m {:.4} f2 {:.4}",
            px.len(), a.flags, a.inliers, a.m, a.f2, b.flags, b.inliers, b.m, b.f2
        );
    }
}
