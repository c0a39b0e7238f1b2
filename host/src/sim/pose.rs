//! The planar robot pose (method.md §1): the geometry's [`Pose`], used throughout the simulator.

pub use crate::geometry::planar_pose::{wrap_angle, Pose};
