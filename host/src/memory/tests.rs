//! Teach on a rendered drive, the memory's round trip through disk, and broken memories refused
//! with the file and field named.

use super::teach::{teach, TeachFrame, TeachOptions};
use super::*;
use crate::camera::{CameraIntrinsics, Mounting};
use crate::geometry::planar_pose::Pose;
use crate::vision::render::BoxRoom;
use std::path::PathBuf;

/// The 320x240 perspective camera of the memory's tests.
pub(super) fn calibration() -> CameraConfig {
    CameraConfig {
        intrinsics: CameraIntrinsics::new(200.0, 200.0, 159.5, 119.5, 0.0),
        width_px: 320,
        height_px: 240,
        mounting: Mounting::Forward,
    }
}

/// A straight drive along +y, `n` frames `step_m` apart, odometry exact.
fn drive(n: usize, step_m: f64) -> Vec<Result<TeachFrame, String>> {
    let cam = Camera::from_config(&calibration()).unwrap();
    let room = BoxRoom::default();
    let view = room.view(&cam);
    (0..n)
        .map(|i| {
            let y = -4.0 + step_m * i as f64;
            Ok(TeachFrame {
                name: format!("frame_{i:03}.png"),
                image: view.render(&Pose {
                    x_m: 0.1,
                    y_m: y,
                    phi_rad: 0.0,
                }),
                odometry_m: Some(step_m * i as f64),
            })
        })
        .collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vpf-memory-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

#[test]
fn the_spacing_bound_gives_a_key_every_n_frames_and_m_ki_of_a_straight_drive_is_near_zero() {
    let o = TeachOptions {
        min_tracked_fraction: 0.0,
        max_spacing_frames: 4,
        ..TeachOptions::default()
    };
    let mut seen = 0;
    let m = teach(calibration(), drive(13, 0.05), &o, |_| seen += 1).unwrap();
    assert_eq!(seen, 13);
    let frames: Vec<usize> = m.keys.iter().map(|k| k.frame_index).collect();
    assert_eq!(frames, vec![0, 4, 8, 12]);
    for s in &m.segments {
        assert_eq!(s.spacing_frames, 4);
        assert!((s.spacing_m.unwrap() - 0.2).abs() < 1e-9);
        assert!(s.m_ki.abs() < 0.02, "m_ki {} on a straight drive", s.m_ki);
    }
    for k in &m.keys[1..] {
        assert!(k.matches.len() >= 100, "{} matches", k.matches.len());
    }
}

#[test]
fn keys_come_when_the_tracked_features_fall_below_the_fraction() {
    let o = TeachOptions {
        min_tracked_fraction: 0.7,
        ..TeachOptions::default()
    };
    let m = teach(calibration(), drive(40, 0.05), &o, |_| {}).unwrap();
    assert!(m.keys.len() >= 3, "{} keys", m.keys.len());
    let spacing: Vec<usize> = m.segments.iter().map(|s| s.spacing_frames).collect();
    eprintln!("key spacing in frames: {spacing:?}");
    // Constant speed on a straight drive: the fraction rule gives a steady spacing (the last
    // segment ends at the last frame and may be shorter).
    let inner = &spacing[..spacing.len() - 1];
    let (lo, hi) = (inner.iter().min().unwrap(), inner.iter().max().unwrap());
    assert!(*lo >= 2 && hi - lo <= 3, "{spacing:?}");
    for (i, k) in m.keys.iter().enumerate().skip(1) {
        let prev = m.keys[i - 1].features.len() as f64;
        // At a new key (not the last frame) fewer than 70% of the last key's features were still tracked.
        if i + 1 < m.keys.len() {
            assert!(
                (k.matches.len() as f64) < 0.7 * prev,
                "key {i}: {} of {prev}",
                k.matches.len()
            );
        }
        assert!(
            k.matches.len() >= 30,
            "key {i}: {} matches",
            k.matches.len()
        );
    }
}

#[test]
fn a_memory_round_trips_through_its_directory() {
    let o = TeachOptions {
        max_spacing_frames: 3,
        ..TeachOptions::default()
    };
    let m = teach(calibration(), drive(7, 0.05), &o, |_| {}).unwrap();
    let dir = temp_dir("round-trip");
    m.save(&dir).unwrap();
    assert!(dir.join(INDEX_FILE).exists() && dir.join(key_file_name(0)).exists());
    let back = VisualMemory::load(&dir).unwrap();
    // Everything but the last bit of a float (JSON's text form) comes back.
    assert_eq!(back.calibration, m.calibration);
    assert_eq!(back.keys.len(), m.keys.len());
    for (a, b) in back.keys.iter().zip(&m.keys) {
        assert_eq!(a.image, b.image);
        assert_eq!(
            (&a.source, a.frame_index, &a.matches),
            (&b.source, b.frame_index, &b.matches)
        );
        assert_eq!(a.features.len(), b.features.len());
        for (p, q) in a.features.iter().zip(&b.features) {
            assert!((p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9);
        }
        assert!((a.odometry_m.unwrap() - b.odometry_m.unwrap()).abs() < 1e-12);
    }
    for (a, b) in back.segments.iter().zip(&m.segments) {
        assert_eq!(
            (a.target_key, a.spacing_frames),
            (b.target_key, b.spacing_frames)
        );
        assert!((a.m_ki - b.m_ki).abs() < 1e-12);
    }
    let (t, p) = back.segment_matches(1);
    assert_eq!(t.len(), m.keys[1].matches.len());
    assert_eq!(p.len(), t.len());
    assert!(back.segment_matches(0).0.is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

/// Saves a good memory, edits memory.json with `edit`, and returns the load error.
fn broken(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let o = TeachOptions {
        max_spacing_frames: 3,
        ..TeachOptions::default()
    };
    let m = teach(calibration(), drive(4, 0.05), &o, |_| {}).unwrap();
    let dir = temp_dir(name);
    m.save(&dir).unwrap();
    let path = dir.join(INDEX_FILE);
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(&path, v.to_string()).unwrap();
    let e = VisualMemory::load(&dir).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).ok();
    e
}

/// An edit of memory.json.
type Edit = Box<dyn FnOnce(&mut serde_json::Value)>;

#[test]
fn broken_memories_name_the_file_and_field() {
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "version",
            Box::new(|v| v["format_version"] = 7.into()),
            "format_version",
        ),
        (
            "calib",
            Box::new(|v| v["calibration"]["intrinsics"]["alpha_x"] = (-3.0).into()),
            "calibration",
        ),
        (
            "shape",
            Box::new(|v| v["keys"][1]["features"][0] = "x".into()),
            "keys[1].features[0]",
        ),
        (
            "pixel",
            Box::new(|v| v["keys"][1]["features"][0] = serde_json::json!([900.0, 3.0])),
            "keys[1].features[0]",
        ),
        (
            "match",
            Box::new(|v| v["keys"][1]["matches"][0] = serde_json::json!([0, 99999])),
            "keys[1].matches[0]",
        ),
        (
            "first",
            Box::new(|v| v["keys"][0]["matches"] = serde_json::json!([[0, 0]])),
            "keys[0].matches",
        ),
        (
            "segments",
            Box::new(|v| {
                v["segments"].as_array_mut().unwrap().pop();
            }),
            "segments",
        ),
        (
            "target",
            Box::new(|v| v["segments"][0]["target_key"] = 5.into()),
            "segments[0].target_key",
        ),
        ("unknown", Box::new(|v| v["colour"] = 1.into()), "colour"),
        (
            "image",
            Box::new(|v| v["keys"][1]["image"] = "../x.png".into()),
            "keys[1].image",
        ),
        (
            "missing",
            Box::new(|v| v["keys"][1]["image"] = "nothing.png".into()),
            "nothing.png",
        ),
    ];
    for (name, edit, expect) in cases {
        let e = broken(name, edit);
        assert!(
            e.contains("memory.json") || e.contains(".png"),
            "{name}: {e}"
        );
        assert!(e.contains(expect), "{name}: {e}");
    }
    let e = VisualMemory::load(&temp_dir("absent"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("memory.json"), "{e}");
}
