//! The controller's plan from a visual memory: one protocol [`Segment`] per segment of the
//! memory, with its m_ki (method.md §3.3), its taught spacing by the teach odometry (0, "not
//! known", without odometry) and the rotation between its two key images from their matches
//! (the key-rotation feedforward, method.md §7.5). The simulator's pixels mode and `vpf run` from
//! a memory both stream this plan.

use super::VisualMemory;
use crate::camera::Camera;
use crate::geometry::measurement::key_rotation_rad;
use crate::geometry::{MeasurementOptions, Ray};
use std::fmt;
use vpf_protocol::Segment;

/// Why a memory gives no plan.
#[derive(Clone, Debug, PartialEq)]
pub enum PlanError {
    /// The memory has fewer than two key images.
    TooFewKeys(usize),
    /// More key images than the protocol's u16 key index holds.
    TooManyKeys(usize),
    /// The rotation between a segment's key images has no estimate from their matches.
    KeyRotation {
        /// The segment's target key image.
        target_key: usize,
        /// The estimator's reason.
        problem: String,
    },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewKeys(n) => write!(f, "{n} key images: a route needs at least 2"),
            Self::TooManyKeys(n) => write!(f, "{n} key images: at most {} fit", u16::MAX),
            Self::KeyRotation {
                target_key,
                problem,
            } => write!(
                f,
                "segment to key image {target_key}: no rotation between its key images: {problem}"
            ),
        }
    }
}

impl std::error::Error for PlanError {}

/// The plan of `memory` seen through `camera`; `eg` are the options of the key rotations' EG
/// fit. `taught_distance_m` is the segment's spacing by odometry, 0 (not known) without one.
pub fn plan_segments(
    memory: &VisualMemory,
    camera: &Camera,
    eg: &MeasurementOptions,
) -> Result<Vec<Segment>, PlanError> {
    let keys = memory.keys.len();
    if keys < 2 {
        return Err(PlanError::TooFewKeys(keys));
    }
    if keys > usize::from(u16::MAX) {
        return Err(PlanError::TooManyKeys(keys));
    }
    let last = keys - 1;
    let mut segments = Vec::with_capacity(last);
    for (n, info) in memory.segments.iter().enumerate() {
        let i = n + 1;
        let (target_px, previous_px) = memory.segment_matches(i);
        let (target, previous): (Vec<Ray>, Vec<Ray>) = target_px
            .iter()
            .zip(&previous_px)
            .filter_map(|(t, p)| Some((camera.lift(*t)?, camera.lift(*p)?)))
            .unzip();
        let rotation_rad =
            key_rotation_rad(&previous, &target, eg).map_err(|e| PlanError::KeyRotation {
                target_key: i,
                problem: e.to_string(),
            })?;
        segments.push(Segment {
            index: u16::try_from(i).map_err(|_| PlanError::TooManyKeys(keys))?,
            m_ki: info.m_ki as f32,
            taught_distance_m: info.spacing_m.unwrap_or(0.0) as f32,
            rotation_rad: rotation_rad as f32,
            last: i == last,
        });
    }
    Ok(segments)
}

/// The segments of `plan` the host streams when the replay starts at key image `start_key`
/// (the first target is the next key image).
pub fn plan_from(plan: &[Segment], start_key: usize) -> Vec<Segment> {
    plan.iter()
        .filter(|s| usize::from(s.index) > start_key)
        .copied()
        .collect()
}
