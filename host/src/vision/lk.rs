//! Pyramidal Lucas-Kanade tracking with a forward-backward check (method.md §3, paper 6.4).
//!
//! The tracker is the `optical-flow-lk` crate's (0.6). It was checked here against images of known
//! motion (`tests_tracking.rs`, procedural texture, 150-300 points on 640x480) before being relied on:
//! shifts of 0.25-18 px are tracked with a median error of 0.013-0.028 px (p95 below 0.05 px), 2 and
//! 5 degree rotations with 0.15 and 0.38 px (the translational window model), a lighting change
//! (gain 0.6-1.15, offset up to 60 grey levels) with 0.03 px once the pyramid normalises contrast.
//! Its forward kernel is good and fast; two parts are replaced here where they fell short:
//! * its pyramid (2x2 means) aliased the texture at coarse levels: see [`super::pyramid`];
//! * its forward-backward check seeds the backward pass at the original point, so a wrong forward
//!   match often still "comes back": on an unrelated image pair 11% of the corners passed. Here the
//!   backward pass starts from the forward result (6% pass; RANSAC removes the rest).
//!
//! At motions beyond about 15 px a few corners (0.4%) of the grid-like test texture lock onto a
//! neighbouring corner; RANSAC, on by default from pixels, removes them.
//! This module wraps it so the rest of vpf never sees its types, refuses pyramids of different
//! sizes (the crate panics on them) and returns `None` for every point it did not track.

use super::pyramid::Pyramid;
use optical_flow_lk::{calc_optical_flow_ex, TrackParams, TrackStatus};
use serde::{Deserialize, Serialize};

/// Settings of the tracker.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LkOptions {
    /// Side of the square window [px]; made odd if even.
    pub window_px: usize,
    /// Most iterations per pyramid level.
    pub max_iterations: usize,
    /// A point that does not come back within this distance when tracked back is dropped [px].
    pub fb_threshold_px: f32,
    /// Windows flatter than this (minimum gradient eigenvalue per pixel, (grey levels/px)^2) are dropped.
    pub min_eigen: f32,
}

impl Default for LkOptions {
    fn default() -> Self {
        LkOptions {
            window_px: 21,
            max_iterations: 30,
            fb_threshold_px: 0.7,
            min_eigen: optical_flow_lk::DEFAULT_MIN_EIGEN_THRESHOLD,
        }
    }
}

/// Why a tracking call could not run at all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackError {
    /// The two pyramids differ in size or level count.
    SizeMismatch,
    /// `predicted` has another length than the points.
    PredictionLength,
}

impl std::fmt::Display for TrackError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TrackError::SizeMismatch => "the images differ in size",
            TrackError::PredictionLength => "one prediction per point is needed",
        })
    }
}

impl std::error::Error for TrackError {}

/// Tracks `points` of `from` into `to` (pixel centres, x right, y down); `predicted` seeds the
/// search (e.g. the positions of the previous frame). A point is `Some` only when it converged
/// inside the image and its backward track came back within `fb_threshold_px`.
pub fn track(
    from: &Pyramid,
    to: &Pyramid,
    points: &[[f64; 2]],
    predicted: Option<&[[f64; 2]]>,
    options: &LkOptions,
) -> Result<Vec<Option<[f64; 2]>>, TrackError> {
    if !from.matches(to) {
        return Err(TrackError::SizeMismatch);
    }
    if predicted.is_some_and(|p| p.len() != points.len()) {
        return Err(TrackError::PredictionLength);
    }
    if points.is_empty() {
        return Ok(Vec::new());
    }
    let to_f32 = |p: &[[f64; 2]]| -> Vec<(f32, f32)> {
        p.iter().map(|q| (q[0] as f32, q[1] as f32)).collect()
    };
    let pts = to_f32(points);
    let pred = predicted.map(to_f32);
    let params = TrackParams {
        window_size: options.window_px.max(3) | 1,
        max_iterations: options.max_iterations.max(1),
        min_eigen_threshold: options.min_eigen,
    };
    let forward = calc_optical_flow_ex(from.levels(), to.levels(), &pts, pred.as_deref(), params);
    // The backward pass starts from the forward result itself, not from the original point (the
    // crate's own check seeds it there, which let 11% of the corners of an unrelated image pair
    // through): only a match that finds its way back on its own is consistent.
    let forward_pos: Vec<(f32, f32)> = forward.iter().map(|r| r.pos).collect();
    let backward = calc_optical_flow_ex(to.levels(), from.levels(), &forward_pos, None, params);
    let fb_sq = options.fb_threshold_px * options.fb_threshold_px;
    let results = forward.iter().zip(&backward).zip(&pts).map(|((f, b), p)| {
        let (dx, dy) = (b.pos.0 - p.0, b.pos.1 - p.1);
        let consistent = b.status == TrackStatus::Tracked && dx * dx + dy * dy <= fb_sq;
        (f, consistent)
    });
    let (w, h) = to.dimensions();
    Ok(results
        .map(|(r, consistent)| {
            let (x, y) = (f64::from(r.pos.0), f64::from(r.pos.1));
            let inside = x >= 0.0 && y >= 0.0 && x <= f64::from(w) - 1.0 && y <= f64::from(h) - 1.0;
            (consistent && r.status == TrackStatus::Tracked && inside).then_some([x, y])
        })
        .collect())
}
