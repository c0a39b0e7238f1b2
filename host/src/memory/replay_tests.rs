//! The replay front end on rendered frames: localisation, m against the true m along a segment,
//! the next target's measurement near the end and the tracker's hand-over at the switch.

use super::*;
use crate::geometry::planar_pose::true_m;
use crate::geometry::planar_pose::Pose;
use crate::geometry::EstimatorKind;
use crate::memory::teach::{teach, TeachFrame, TeachOptions};
use crate::memory::tests::calibration;
use crate::vision::frontend::pixel_estimator_config;
use crate::vision::render::BoxRoom;

fn taught(i: usize) -> Pose {
    Pose {
        x_m: 0.0,
        y_m: -4.0 + 0.05 * i as f64,
        phi_rad: 0.0,
    }
}

/// Keys at frames 0, 6, 12, 18 of a straight drive (0.3 m apart).
fn memory(room: &BoxRoom) -> VisualMemory {
    let cam = Camera::from_config(&calibration()).unwrap();
    let view = room.view(&cam);
    let frames = (0..19).map(|i| {
        Ok::<_, String>(TeachFrame {
            name: format!("{i}"),
            image: view.render(&taught(i)),
            odometry_m: Some(0.05 * i as f64),
        })
    });
    let o = TeachOptions {
        min_tracked_fraction: 0.0,
        max_spacing_frames: 6,
        ..TeachOptions::default()
    };
    teach(calibration(), frames, &o, |_| {}).unwrap()
}

#[test]
fn localisation_picks_the_key_image_nearest_the_live_frame() {
    let room = BoxRoom::default();
    let memory = memory(&room);
    assert_eq!(memory.keys.len(), 4);
    let cam = memory.camera().unwrap();
    let view = room.view(&cam);
    for (key, frame) in [(0usize, 1usize), (1, 6), (2, 11), (3, 18)] {
        // 4 cm to the side, slightly turned, near the key's frame.
        let p = taught(frame);
        let live = Pose {
            x_m: 0.04,
            phi_rad: 0.02,
            ..p
        };
        let got = localise(&memory, &view.render(&live));
        assert_eq!(got, Some(key), "live frame near taught frame {frame}");
    }
    assert!(
        similarity(
            &thumbnail(&memory.keys[1].image),
            &thumbnail(&memory.keys[1].image)
        ) > 0.999
    );
}

#[test]
fn the_front_end_measures_m_near_the_truth_and_the_next_target_near_the_end() {
    let room = BoxRoom::default();
    let memory = memory(&room);
    let cam = memory.camera().unwrap();
    let view = room.view(&cam);
    let cfg = pixel_estimator_config(&cam, MeasurementKind::Tt, EstimatorKind::Planar);
    let mut front = ReplayFrontEnd::new(&memory, cam, cfg, ReplayOptions::default());
    let (previous, target) = (taught(6), taught(12));
    let mut worst: f64 = 0.0;
    let mut next_seen = 0;
    let mut first_next = None;
    for k in 0..14 {
        let pose = Pose {
            x_m: 0.05,
            y_m: previous.y_m + 0.02 + 0.02 * k as f64,
            phi_rad: 0.02,
        };
        let f = front.frame(2, &view.render(&pose));
        assert!(f.measurement.flags.is_valid(), "frame {k}: {f:?}");
        assert_eq!(f.measurement.target_index, 2);
        let m_true = true_m(MeasurementKind::Tt, &previous, &target, &pose).unwrap();
        let f2_true = pose.local_of(&target).1 / -previous.local_of(&target).1;
        worst = worst.max((f64::from(f.measurement.m) - m_true).abs());
        if let Some(n) = f.next {
            assert_eq!(n.target_index, 3);
            assert!(f2_true > -0.5, "next target measured at f2 {f2_true}");
            next_seen += 1;
            first_next.get_or_insert(k);
        }
    }
    eprintln!("worst |m - m_true| {worst:.4}, next-target frames {next_seen} from {first_next:?}");
    assert!(worst < 0.05, "{worst}");
    // f2 rises above -0.4 about 6 frames before the target (0.12 m of 0.3 m).
    assert!(next_seen >= 2, "{next_seen}");
    // The switch hands the next target's tracker over: its measurement stays valid.
    let pose = Pose {
        x_m: 0.05,
        y_m: target.y_m + 0.02,
        phi_rad: 0.02,
    };
    let f = front.frame(3, &view.render(&pose));
    assert!(f.measurement.flags.is_valid(), "{f:?}");
    assert_eq!(f.measurement.target_index, 3);
    let t = front.figures();
    assert_eq!(t.frames, 15);
    assert_eq!(t.next_target_frames as usize, next_seen);
    assert!(t.reanchors >= 1, "{t:?}");
    // Outside the route: nothing to measure.
    let f = front.frame(4, &view.render(&pose));
    assert!(!f.measurement.flags.is_valid());
}

#[test]
fn the_derotated_image_error_falls_to_the_key_while_the_heading_swings_and_rises_past_it() {
    let room = BoxRoom::default();
    let memory = memory(&room);
    let cam = memory.camera().unwrap();
    let view = room.view(&cam);
    let cfg = pixel_estimator_config(&cam, MeasurementKind::Tt, EstimatorKind::Planar);
    let options = ReplayOptions {
        image_error: ImageErrorForm::Derotated,
        next_target: false,
        ..ReplayOptions::default()
    };
    let mut front = ReplayFrontEnd::new(&memory, cam, cfg, options);
    let (previous, target) = (taught(6), taught(12));
    let mut errors = Vec::new();
    for k in 0..19 {
        // From just past the previous key to 0.06 m past the target, the heading swinging.
        let pose = Pose {
            x_m: 0.01,
            y_m: previous.y_m + 0.02 * (k + 1) as f64,
            phi_rad: 0.03 * (0.9 * k as f64).sin(),
        };
        let f = front.frame(2, &view.render(&pose));
        errors.push((
            pose.y_m - target.y_m,
            f64::from(f.measurement.image_error_px),
        ));
    }
    eprintln!("(along-path offset to the key, derotated image error): {errors:?}");
    let before: Vec<f64> = errors.iter().filter(|e| e.0 < -0.03).map(|e| e.1).collect();
    for w in before.windows(2) {
        assert!(w[1] < w[0], "not falling on the way to the key: {errors:?}");
    }
    let at_key = errors
        .iter()
        .filter(|e| e.0.abs() < 0.025)
        .map(|e| e.1)
        .fold(f64::INFINITY, f64::min);
    let past = errors.last().map(|e| e.1).unwrap_or(0.0);
    assert!(past > at_key, "no rise past the key: {errors:?}");
    assert!(at_key < 0.3 * before[0], "{errors:?}");
}
