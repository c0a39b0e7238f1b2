//! The replay front end from pixels (method.md §11): a visual memory, its camera and one live image
//! in, the protocol measurement out. The simulator's pixels mode and `vpf run` share it.
//!
//! * Per target key image it keeps one [`SegmentTracker`] (the memory's matches of the target and
//!   the previous key followed into the live images); a new target rebuilds it, unless the tracker
//!   of the next target was already running (then that one carries on).
//! * Each frame's triplets go through the shared measure builder ([`measure_pixels`], RANSAC on).
//! * Near the end of a segment it also tracks and measures against the next target, so a
//!   measurement for that key is on the link when the controller switches and its new segment
//!   starts from m(0) without waiting for the host to hear of the switch. The protocol carries the
//!   key a measurement is taken against (`target_index`); the controller uses only those of its
//!   current target, so the early ones are ignored until the switch.
//! * [`localise`] finds the key image most similar to a live image before the replay.

use super::image_error::{CommonFeatureImageError, ImageErrorForm};
use super::VisualMemory;
use crate::camera::Camera;
use crate::vision::frontend::{measure_pixels, PixelTriplets};
use crate::vision::measure::{unmeasured, EstimatorConfig};
use crate::vision::track::{SegmentTracker, SegmentTrackerOptions};
use image::GrayImage;
use vpf_protocol::{Measurement, MeasurementKind};

/// Side of the thumbnails compared by [`localise`] (columns; rows keep the aspect) [px].
pub const THUMBNAIL_WIDTH_PX: u32 = 40;

/// Settings of the replay front end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayOptions {
    /// The segment tracker.
    pub tracker: SegmentTrackerOptions,
    /// TT: measure against the next target too once f2 of the current one is above this (f2 goes
    /// from -1 at the previous key to 0 at the target) [-].
    pub next_target_f2: f64,
    /// EG: measure against the next target too once the image error is below this fraction of
    /// the segment's first one [-].
    pub next_target_image_error_fraction: f64,
    /// A frame whose tracker keeps fewer triplets than this counts as a frame with too few tracks.
    pub min_tracks: usize,
    /// Measure against the next target near the end of a segment.
    pub next_target: bool,
    /// The image error reported ((19), or an extension over common features: method.md §11).
    pub image_error: ImageErrorForm,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        ReplayOptions {
            tracker: SegmentTrackerOptions::default(),
            next_target_f2: -0.4,
            next_target_image_error_fraction: 0.3,
            min_tracks: 20,
            next_target: true,
            image_error: ImageErrorForm::Paper,
        }
    }
}

/// Tracking figures of the replay so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrackingFigures {
    /// Frames measured against the current target.
    pub frames: u64,
    /// Features lost: per frame, the segment's features its tracker did not follow, summed.
    pub features_lost: u64,
    /// Re-anchorings of the trackers against their key images.
    pub reanchors: u64,
    /// Frames whose tracker kept fewer triplets than [`ReplayOptions::min_tracks`].
    pub frames_few_tracks: u64,
    /// Frames also measured against the next target.
    pub next_target_frames: u64,
}

/// What one live image gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayFrame {
    /// The measurement against the current target (seq and age_us left to the caller).
    pub measurement: Measurement,
    /// The measurement against the next target, near the end of a segment.
    pub next: Option<Measurement>,
    /// Triplets the current target's tracker followed into the image.
    pub tracked: usize,
    /// Features of the current segment.
    pub features: usize,
}

/// A tracker with the key it targets and the image error its segment started with.
struct Followed {
    target: usize,
    tracker: SegmentTracker,
    first_image_error_px: Option<f64>,
    common: CommonFeatureImageError,
}

/// The replay front end: one memory, one camera, frames in route order.
pub struct ReplayFrontEnd<'a> {
    memory: &'a VisualMemory,
    camera: Camera,
    estimator: EstimatorConfig,
    options: ReplayOptions,
    current: Option<Followed>,
    next: Option<Followed>,
    /// Re-anchorings of trackers already dropped.
    reanchors_done: u64,
    figures: TrackingFigures,
}

impl<'a> ReplayFrontEnd<'a> {
    /// A front end on `memory` seen through `camera`, measuring with `estimator` (for pixels,
    /// [`crate::vision::frontend::pixel_estimator_config`]: RANSAC on).
    pub fn new(
        memory: &'a VisualMemory,
        camera: Camera,
        estimator: EstimatorConfig,
        options: ReplayOptions,
    ) -> Self {
        ReplayFrontEnd {
            memory,
            camera,
            estimator,
            options,
            current: None,
            next: None,
            reanchors_done: 0,
            figures: TrackingFigures::default(),
        }
    }

    /// The tracking figures so far.
    pub fn figures(&self) -> TrackingFigures {
        let live: u64 = [&self.current, &self.next]
            .iter()
            .filter_map(|f| f.as_ref())
            .map(|f| f.tracker.reanchors() as u64)
            .sum();
        TrackingFigures {
            reanchors: self.reanchors_done + live,
            ..self.figures
        }
    }

    /// The tracker of the segment ending at key `target`, or `None` outside the route.
    fn tracker_for(&self, target: usize) -> Option<Followed> {
        let keys = &self.memory.keys;
        let (t, p) = (keys.get(target)?, keys.get(target.checked_sub(1)?)?);
        let (t_px, p_px) = self.memory.segment_matches(target);
        let tracker = SegmentTracker::new(&t.image, &p.image, t_px, p_px, self.options.tracker);
        Some(Followed {
            target,
            common: CommonFeatureImageError::new(
                tracker.features(),
                self.options.image_error == ImageErrorForm::Derotated,
            ),
            tracker,
            first_image_error_px: None,
        })
    }

    fn drop_tracker(&mut self, f: Option<Followed>) {
        if let Some(f) = f {
            self.reanchors_done += f.tracker.reanchors() as u64;
        }
    }

    /// Measures `image` against key `target` (the controller's target, 1..keys), and against the
    /// next key near the end of the segment.
    pub fn frame(&mut self, target: u16, image: &GrayImage) -> ReplayFrame {
        let t = usize::from(target);
        if self.current.as_ref().map(|f| f.target) != Some(t) {
            let old = self.current.take();
            self.drop_tracker(old);
            self.current = match self.next.take() {
                Some(n) if n.target == t => Some(n),
                other => {
                    self.drop_tracker(other);
                    self.tracker_for(t)
                }
            };
        }
        let Some(mut cur) = self.current.take() else {
            return ReplayFrame {
                measurement: unmeasured(target),
                next: None,
                tracked: 0,
                features: 0,
            };
        };
        let (measurement, tracked) = self.measure(&mut cur, image);
        let features = cur.tracker.features();
        self.figures.frames += 1;
        self.figures.features_lost += (features - tracked.min(features)) as u64;
        if tracked < self.options.min_tracks {
            self.figures.frames_few_tracks += 1;
        }
        let near_end = self.options.next_target && self.near_end(&cur, &measurement);
        self.current = Some(cur);
        let next = if near_end || self.next.is_some() {
            self.measure_next(t + 1, image)
        } else {
            None
        };
        ReplayFrame {
            measurement,
            next,
            tracked,
            features,
        }
    }

    /// Whether `m`, a measurement of segment `f`, says the target key is close.
    fn near_end(&self, f: &Followed, m: &Measurement) -> bool {
        if !m.flags.is_valid() {
            return false;
        }
        match self.estimator.kind {
            MeasurementKind::Tt => f64::from(m.f2) > self.options.next_target_f2,
            MeasurementKind::Eg => f.first_image_error_px.is_some_and(|e0| {
                f64::from(m.image_error_px) < self.options.next_target_image_error_fraction * e0
            }),
        }
    }

    fn measure_next(&mut self, target: usize, image: &GrayImage) -> Option<Measurement> {
        if self.next.as_ref().map(|f| f.target) != Some(target) {
            let old = self.next.take();
            self.drop_tracker(old);
            self.next = self.tracker_for(target);
        }
        let mut n = self.next.take()?;
        let (m, _) = self.measure(&mut n, image);
        self.next = Some(n);
        self.figures.next_target_frames += 1;
        Some(m)
    }

    /// Tracks segment `f` into `image` and measures; returns the measurement and the triplets.
    fn measure(&self, f: &mut Followed, image: &GrayImage) -> (Measurement, usize) {
        let index = u16::try_from(f.target).unwrap_or(u16::MAX);
        let pixels = f
            .tracker
            .advance(image)
            .unwrap_or_else(|_| PixelTriplets::default());
        let estimate = measure_pixels(&self.camera, &self.estimator, index, &pixels);
        let mut m = estimate.measurement;
        if self.options.image_error != ImageErrorForm::Paper && !pixels.is_empty() {
            let indices = f.tracker.tracked_indices();
            if indices.len() == pixels.len() {
                let common =
                    f.common
                        .observe(&self.camera, &indices, &pixels.current, &pixels.target);
                if let Some(e) = common {
                    m.image_error_px = e as f32;
                }
            }
        }
        if m.flags.is_valid() && f.first_image_error_px.is_none() {
            f.first_image_error_px = Some(f64::from(m.image_error_px));
        }
        (m, pixels.len())
    }
}

/// A small grey thumbnail of `image` by block means, `THUMBNAIL_WIDTH_PX` wide, zero mean and
/// unit norm (for [`similarity`]).
pub fn thumbnail(image: &GrayImage) -> Vec<f64> {
    let (w, h) = image.dimensions();
    let tw = THUMBNAIL_WIDTH_PX.min(w.max(1));
    let th = ((u64::from(h) * u64::from(tw)) / u64::from(w.max(1))).max(1) as u32;
    let mut out = Vec::with_capacity((tw * th) as usize);
    for ty in 0..th {
        let (y0, y1) = (ty * h / th, ((ty + 1) * h / th).max(ty * h / th + 1));
        for tx in 0..tw {
            let (x0, x1) = (tx * w / tw, ((tx + 1) * w / tw).max(tx * w / tw + 1));
            let mut sum = 0.0;
            let mut n = 0u32;
            for y in y0..y1.min(h) {
                for x in x0..x1.min(w) {
                    sum += f64::from(image.get_pixel(x, y).0[0]);
                    n += 1;
                }
            }
            out.push(sum / f64::from(n.max(1)));
        }
    }
    let mean = out.iter().sum::<f64>() / out.len().max(1) as f64;
    out.iter_mut().for_each(|v| *v -= mean);
    let norm = out.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-9);
    out.iter_mut().for_each(|v| *v /= norm);
    out
}

/// Zero-mean normalised cross-correlation of two [`thumbnail`]s, in [-1, 1] (1: the same image up
/// to brightness and contrast).
pub fn similarity(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The key image of `memory` most similar to `image` ([`similarity`] of their thumbnails): where
/// the replay starts (its first target is the next key). `None` without keys.
pub fn localise(memory: &VisualMemory, image: &GrayImage) -> Option<usize> {
    let live = thumbnail(image);
    memory
        .keys
        .iter()
        .enumerate()
        .map(|(i, k)| (i, similarity(&live, &thumbnail(&k.image))))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

#[cfg(test)]
#[path = "replay_tests.rs"]
mod tests;
