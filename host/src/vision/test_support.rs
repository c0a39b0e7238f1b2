//! A taught drive through the default box room, shared by the tests of the image front end: a
//! forward 320x240 camera, 13 frames 5 cm apart along y, key images at frames 0, 6 and 12.

use super::render::BoxRoom;
use super::track::{SegmentTracker, SegmentTrackerOptions};
use crate::camera::{Camera, CameraConfig, CameraIntrinsics, Mounting};
use crate::geometry::planar_pose::Pose;
use crate::memory::teach::{teach, TeachFrame, TeachOptions};
use crate::memory::VisualMemory;

/// The camera, the room and the memory taught in it.
pub(crate) struct TaughtRoom {
    /// The camera.
    pub cam: Camera,
    /// The room the frames are rendered in.
    pub room: BoxRoom,
    /// The memory taught from the 13 frames.
    pub memory: VisualMemory,
}

/// Pose of the taught frame `i`.
pub(crate) fn taught_pose(i: usize) -> Pose {
    Pose::new(0.0, -4.0 + 0.05 * i as f64, 0.0)
}

/// Renders the taught drive and teaches it (a key image every 6 frames).
pub(crate) fn taught_room() -> TaughtRoom {
    let calib = CameraConfig {
        intrinsics: CameraIntrinsics::new(200.0, 200.0, 159.5, 119.5, 0.0),
        width_px: 320,
        height_px: 240,
        mounting: Mounting::Forward,
    };
    let cam = Camera::from_config(&calib).unwrap();
    let room = BoxRoom::default();
    let view = room.view(&cam);
    let frames = (0..13).map(|i| {
        Ok::<_, String>(TeachFrame {
            name: format!("{i}"),
            image: view.render(&taught_pose(i)),
            odometry_m: None,
        })
    });
    let o = TeachOptions {
        min_tracked_fraction: 0.0,
        max_spacing_frames: 6,
        ..TeachOptions::default()
    };
    let memory = teach(calib, frames, &o, |_| {}).unwrap();
    TaughtRoom { cam, room, memory }
}

impl TaughtRoom {
    /// A tracker of segment 2 (key image 1 to key image 2).
    pub(crate) fn tracker(&self, options: SegmentTrackerOptions) -> SegmentTracker {
        let (t_px, p_px) = self.memory.segment_matches(2);
        SegmentTracker::new(
            &self.memory.keys[2].image,
            &self.memory.keys[1].image,
            t_px,
            p_px,
            options,
        )
    }
}
