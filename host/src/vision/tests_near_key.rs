//! The TT measurement from rendered frames at and around the target key image (method.md §3.2,
//! §11): valid, f2 of the right sign and m near the truth within 0.06 m either side of the key.

use crate::geometry::planar_pose::{true_m, Pose};
use crate::geometry::EstimatorKind;
use crate::vision::frontend::{measure_pixels, pixel_estimator_config};
use crate::vision::test_support::{taught_pose, taught_room};
use crate::vision::track::SegmentTrackerOptions;
use vpf_protocol::MeasurementKind;

#[test]
fn rendered_frames_measure_valid_tt_within_six_centimetres_of_the_key() {
    let taught = taught_room();
    let (cam, view) = (&taught.cam, taught.room.view(&taught.cam));
    let mut tracker = taught.tracker(SegmentTrackerOptions::default());
    let (target, previous) = (taught_pose(12), taught_pose(6));
    let cfg = pixel_estimator_config(cam, MeasurementKind::Tt, EstimatorKind::Planar);
    // From 0.34 m before the target key to 0.06 m past it, 3 cm to the right, turned 0.02 rad.
    let mut checked = 0;
    for k in 0..41 {
        let ahead = 0.34 - 0.01 * k as f64;
        let pose = Pose::new(0.03, target.y_m - ahead, 0.02);
        let px = tracker.advance(&view.render(&pose)).unwrap();
        if ahead.abs() > 0.061 {
            continue;
        }
        let m_true = true_m(MeasurementKind::Tt, &previous, &target, &pose).unwrap();
        let m = measure_pixels(cam, &cfg, 2, &px).measurement;
        assert!(m.flags.is_valid(), "{ahead:+.2} m ahead: {m:?}");
        if ahead.abs() > 0.005 {
            assert_eq!(m.f2 < 0.0, ahead > 0.0, "{ahead:+.2} m ahead: f2 {}", m.f2);
        }
        // Measured: at most 0.0016 from the truth within 0.06 m of the key.
        assert!(
            (f64::from(m.m) - m_true).abs() < 0.006,
            "{ahead:+.2} m ahead: m {} (true {m_true})",
            m.m
        );
        assert!(
            usize::from(m.inliers) * 10 >= px.len() * 9,
            "{ahead:+.2}: {m:?}"
        );
        checked += 1;
    }
    assert_eq!(checked, 13);
}
