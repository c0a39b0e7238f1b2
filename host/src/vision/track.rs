//! The correspondences of one segment during the replay: the features of the target key image I_i
//! that the memory matched to I_(i-1), followed into each live image.
//!
//! The first live frame of a segment is close to I_(i-1) (the robot has just passed it), so the
//! features start from their pixels in I_(i-1), tracked from that key image. After that they are
//! tracked frame to frame, which follows the slow change of viewpoint. Frame-to-frame tracking drifts
//! and loses points, so the tracker re-anchors: when fewer than a fraction of the features are still
//! tracked, or every few frames, each feature is tracked again from the target key image (seeded by
//! its current position), and from I_(i-1) where that fails; a re-anchored position replaces the
//! drifting one and lost features come back. Wrong tracks that survive the forward-backward check
//! are left to RANSAC.

use super::frontend::PixelTriplets;
use super::lk::{track, LkOptions, TrackError};
use super::pyramid::{Pyramid, DEFAULT_LEVELS};
use image::GrayImage;

/// Settings of a segment's tracker.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentTrackerOptions {
    /// Tracker.
    pub lk: LkOptions,
    /// Re-anchor against the key images when fewer than this fraction of the features are tracked.
    pub reanchor_below_fraction: f64,
    /// Re-anchor at the latest after this many frames (drift).
    pub reanchor_every_frames: usize,
}

impl Default for SegmentTrackerOptions {
    fn default() -> Self {
        SegmentTrackerOptions {
            lk: LkOptions::default(),
            reanchor_below_fraction: 0.8,
            reanchor_every_frames: 10,
        }
    }
}

/// Follows the features of one segment into the live images.
#[derive(Clone, Debug)]
pub struct SegmentTracker {
    target: Pyramid,
    previous: Pyramid,
    target_px: Vec<[f64; 2]>,
    previous_px: Vec<[f64; 2]>,
    current: Vec<Option<[f64; 2]>>,
    last: Option<Pyramid>,
    frames_since_anchor: usize,
    reanchors: usize,
    options: SegmentTrackerOptions,
}

impl SegmentTracker {
    /// A tracker for the segment from key image `previous_key` to `target_key`, with the memory's
    /// matches: `target_px[j]` in the target key is `previous_px[j]` in the previous key.
    pub fn new(
        target_key: &GrayImage,
        previous_key: &GrayImage,
        target_px: Vec<[f64; 2]>,
        previous_px: Vec<[f64; 2]>,
        options: SegmentTrackerOptions,
    ) -> SegmentTracker {
        let n = target_px.len().min(previous_px.len());
        let (mut target_px, mut previous_px) = (target_px, previous_px);
        target_px.truncate(n);
        previous_px.truncate(n);
        SegmentTracker {
            target: Pyramid::build(target_key, DEFAULT_LEVELS),
            previous: Pyramid::build(previous_key, DEFAULT_LEVELS),
            target_px,
            previous_px,
            current: vec![None; n],
            last: None,
            frames_since_anchor: 0,
            reanchors: 0,
            options,
        }
    }

    /// Number of the segment's features.
    pub fn features(&self) -> usize {
        self.target_px.len()
    }

    /// Re-anchorings so far (the first frame's start from I_(i-1) not counted).
    pub fn reanchors(&self) -> usize {
        self.reanchors
    }

    /// Indices (into the segment's features, ascending) of the features the last
    /// [`SegmentTracker::advance`] tracked: the k-th triplet it returned is feature `indices[k]`.
    pub fn tracked_indices(&self) -> Vec<usize> {
        (0..self.current.len())
            .filter(|j| self.current[*j].is_some())
            .collect()
    }

    /// Tracks the features into `frame`; returns the (target, previous, current) pixels of those
    /// tracked, in the order of their indices ([`SegmentTracker::tracked_indices`]).
    pub fn advance(&mut self, frame: &GrayImage) -> Result<PixelTriplets, TrackError> {
        let pyr = Pyramid::build(frame, DEFAULT_LEVELS);
        match self.last.take() {
            None => {
                let from_previous = track(
                    &self.previous,
                    &pyr,
                    &self.previous_px,
                    None,
                    &self.options.lk,
                )?;
                self.current = from_previous;
                self.frames_since_anchor = 0;
            }
            Some(last) => {
                let alive: Vec<usize> = (0..self.current.len())
                    .filter(|j| self.current[*j].is_some())
                    .collect();
                let pts: Vec<[f64; 2]> = alive.iter().filter_map(|j| self.current[*j]).collect();
                let moved = track(&last, &pyr, &pts, None, &self.options.lk)?;
                for (j, q) in alive.iter().zip(moved) {
                    self.current[*j] = q;
                }
                self.frames_since_anchor += 1;
                let tracked = self.current.iter().filter(|c| c.is_some()).count();
                let low = (tracked as f64)
                    < self.options.reanchor_below_fraction * self.features() as f64;
                if low || self.frames_since_anchor >= self.options.reanchor_every_frames {
                    self.reanchor(&pyr)?;
                }
            }
        }
        self.last = Some(pyr);
        let mut out = PixelTriplets::default();
        for j in 0..self.features() {
            if let Some(c) = self.current[j] {
                out.target.push(self.target_px[j]);
                out.previous.push(self.previous_px[j]);
                out.current.push(c);
            }
        }
        Ok(out)
    }

    /// Tracks every feature again from the target key image (seeded by its current position, or
    /// its previous-key pixel when lost), then from the previous key image where that fails; a
    /// feature neither key image finds keeps its frame-to-frame track.
    fn reanchor(&mut self, pyr: &Pyramid) -> Result<(), TrackError> {
        let seeds: Vec<[f64; 2]> = (0..self.features())
            .map(|j| self.current[j].unwrap_or(self.previous_px[j]))
            .collect();
        let from_target = track(
            &self.target,
            pyr,
            &self.target_px,
            Some(&seeds),
            &self.options.lk,
        )?;
        let from_previous = track(
            &self.previous,
            pyr,
            &self.previous_px,
            Some(&seeds),
            &self.options.lk,
        )?;
        // Where neither key image gives a track (in a bend the live image has turned away from
        // both keys by more than the tracker's reach), the frame-to-frame track is kept: dropping
        // it lost most features at once and, with them, the seeds to find them again.
        for j in 0..self.features() {
            self.current[j] = from_target[j].or(from_previous[j]).or(self.current[j]);
        }
        self.frames_since_anchor = 0;
        self.reanchors += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::planar_pose::true_m;
    use crate::geometry::planar_pose::Pose;
    use crate::geometry::EstimatorKind;
    use crate::vision::frontend::{measure_pixels, pixel_estimator_config};
    use crate::vision::test_support::{taught_pose, taught_room};
    use vpf_protocol::MeasurementKind;

    #[test]
    fn a_replay_off_the_taught_path_measures_m_near_the_truth_all_along_the_segment() {
        let taught = taught_room();
        let (cam, view) = (&taught.cam, taught.room.view(&taught.cam));
        assert_eq!(taught.memory.keys.len(), 3);
        let mut tracker = taught.tracker(SegmentTrackerOptions {
            reanchor_every_frames: 4,
            ..SegmentTrackerOptions::default()
        });
        let (target, previous) = (taught_pose(12), taught_pose(6));
        let cfg = pixel_estimator_config(cam, MeasurementKind::Tt, EstimatorKind::Planar);
        // Replay 6 cm to the right of the taught path, turned slightly, from key 1 towards key 2.
        let mut worst: f64 = 0.0;
        for k in 0..12 {
            let pose = Pose {
                x_m: 0.06,
                y_m: previous.y_m + 0.02 + 0.02 * k as f64,
                phi_rad: 0.02,
            };
            let px = tracker.advance(&view.render(&pose)).unwrap();
            assert!(
                px.len() * 10 >= tracker.features() * 6,
                "frame {k}: {} of {}",
                px.len(),
                tracker.features()
            );
            let est = measure_pixels(cam, &cfg, 2, &px);
            assert!(est.measurement.flags.is_valid(), "frame {k}: {est:?}");
            let m_true = true_m(MeasurementKind::Tt, &previous, &target, &pose).unwrap();
            worst = worst.max((f64::from(est.measurement.m) - m_true).abs());
        }
        eprintln!(
            "worst |m - m_true| over the segment: {worst:.4}; re-anchored {} times",
            tracker.reanchors()
        );
        assert!(worst < 0.05, "{worst}");
        assert!(tracker.reanchors() >= 2);
    }
}
