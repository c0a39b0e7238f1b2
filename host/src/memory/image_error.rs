//! The image error a replay reports to the controller from tracked features (method.md §11).
//!
//! * [`ImageErrorForm::Paper`]: (19) as it is, the mean |p_j - p_ij| over the features tracked in
//!   this frame.
//! * [`ImageErrorForm::CommonFeatures`], an extension of the measurement: (19) over a set of
//!   features that does not change from one frame to the next. A frame is compared with the
//!   previous one on the features both tracked: the error is the previous frame's plus the mean
//!   change of those features' distances (a new segment, or too few features in common, starts
//!   again from the frame's mean). From pixels features are lost and found again from frame to
//!   frame (re-anchoring, the image's edge), which changes the set the mean of (19) is taken
//!   over and makes it jump by several pixels: a jump down resets the switching rule's count of
//!   rises (method.md §4.6), a jump up counts as a rise.
//! * [`ImageErrorForm::Derotated`], a further extension: as `CommonFeatures`, with the rotation
//!   about the vertical that best takes the target's rays onto the current ones removed first (the
//!   target's features are turned by it and projected back), so that what is left is the part of
//!   (19) the position makes. Within a segment the heading swings by a few hundredths of a radian,
//!   and on an upward camera that moves the features by more pixels than the last tenths of a
//!   metre to the key: (19) has its minimum before the key and a second rise on the way to it; the
//!   derotated error falls to the key and rises past it.

use crate::camera::Camera;
use crate::geometry::parallax::derotated_median_parallax_rad;
use crate::geometry::Ray;
use serde::{Deserialize, Serialize};

/// Fewest features two frames must share for the derotated form to carry its value over; with
/// fewer it restarts from this frame's mean.
pub const MIN_COMMON_FEATURES: usize = 8;

/// Which image error the replay reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImageErrorForm {
    /// (19): the mean pixel distance between current and target features.
    #[default]
    Paper,
    /// (19) with consecutive frames compared on their common features (an extension,
    /// method.md §11).
    CommonFeatures,
    /// As `CommonFeatures`, the rotation about the vertical removed first (an extension,
    /// method.md §11).
    Derotated,
}

/// The image error over common features of one segment, frame after frame.
#[derive(Clone, Debug, Default)]
pub struct CommonFeatureImageError {
    /// Remove the rotation about the vertical first.
    derotate: bool,
    /// Distance of each of the segment's features in the last frame, by feature index [px].
    last_px: Vec<Option<f64>>,
    /// The value reported for the last frame [px].
    last_error_px: Option<f64>,
}

impl CommonFeatureImageError {
    /// A segment of `features` features, no frame seen yet; `derotate`: remove the rotation
    /// about the vertical first.
    pub fn new(features: usize, derotate: bool) -> Self {
        Self {
            derotate,
            last_px: vec![None; features],
            last_error_px: None,
        }
    }

    /// The image error of a frame whose feature `indices[k]` is at `current_px[k]` and at
    /// `target_px[k]` in the target key image, seen through `camera`. `None` when no feature
    /// is left (derotated: none lifts and projects); the state is then left as it was.
    pub fn observe(
        &mut self,
        camera: &Camera,
        indices: &[usize],
        current_px: &[[f64; 2]],
        target_px: &[[f64; 2]],
    ) -> Option<f64> {
        let distances = if self.derotate {
            derotated_distances_px(camera, indices, current_px, target_px)?
        } else {
            let d: Vec<(usize, f64)> = indices
                .iter()
                .zip(current_px.iter().zip(target_px))
                .map(|(j, (c, t))| (*j, (c[0] - t[0]).hypot(c[1] - t[1])))
                .collect();
            if d.is_empty() {
                return None;
            }
            d
        };
        let mut now: Vec<Option<f64>> = vec![None; self.last_px.len()];
        let (mut sum_now, mut n_now) = (0.0, 0usize);
        let (mut change, mut n_common) = (0.0, 0usize);
        for (j, d) in distances {
            if let Some(slot) = now.get_mut(j) {
                *slot = Some(d);
            }
            sum_now += d;
            n_now += 1;
            if let Some(Some(before)) = self.last_px.get(j) {
                change += d - before;
                n_common += 1;
            }
        }
        let mean_now = sum_now / n_now as f64;
        let error = match self.last_error_px {
            Some(last) if n_common >= MIN_COMMON_FEATURES => {
                (last + change / n_common as f64).max(0.0)
            }
            _ => mean_now,
        };
        self.last_px = now;
        self.last_error_px = Some(error);
        Some(error)
    }
}

/// The rotation about the canonical vertical R_y(theta) applied to `r`.
fn turned(r: &Ray, theta: f64) -> Ray {
    let (s, c) = theta.sin_cos();
    Ray::new(r.x * c + r.z * s, r.y, -r.x * s + r.z * c)
}

/// Per feature (index, pixel distance) between its current pixel and its target pixel once the
/// best rotation about the vertical is removed; features that do not lift or whose turned ray
/// leaves the image are left out. `None` when none is left.
pub fn derotated_distances_px(
    camera: &Camera,
    indices: &[usize],
    current_px: &[[f64; 2]],
    target_px: &[[f64; 2]],
) -> Option<Vec<(usize, f64)>> {
    let mut lifted = Vec::with_capacity(indices.len());
    for ((j, c), t) in indices.iter().zip(current_px).zip(target_px) {
        if let (Some(rc), Some(rt)) = (camera.lift(*c), camera.lift(*t)) {
            lifted.push((*j, *c, rc, rt));
        }
    }
    let current: Vec<Ray> = lifted.iter().map(|l| l.2).collect();
    let target: Vec<Ray> = lifted.iter().map(|l| l.3).collect();
    let (theta, _) = derotated_median_parallax_rad(&current, &target)?;
    let out: Vec<(usize, f64)> = lifted
        .iter()
        .filter_map(|(j, c, _, rt)| {
            let p = camera.project(&turned(rt, theta))?;
            Some((*j, (c[0] - p[0]).hypot(c[1] - p[1])))
        })
        .collect();
    (!out.is_empty()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::CameraIntrinsics;

    fn camera() -> Camera {
        let k = CameraIntrinsics::new(300.0, 300.0, 319.5, 239.5, 1.0);
        Camera::paracatadioptric_up(k, 640, 480).unwrap()
    }

    /// Pixels of ceiling points 3 m above (canonical Y is down) a camera at (x, z) turned by `phi` about the vertical.
    fn view(cam: &Camera, x_m: f64, z_m: f64, phi: f64) -> Vec<[f64; 2]> {
        let mut px = Vec::new();
        for i in 0..15 {
            for k in 0..15 {
                let p = Ray::new(
                    -4.0 + 0.55 * f64::from(i) - x_m,
                    -3.0,
                    -4.0 + 0.55 * f64::from(k) - z_m,
                );
                px.push(cam.project(&turned(&p.normalize(), -phi)));
            }
        }
        px.into_iter().map(|p| p.unwrap_or([-1.0, -1.0])).collect()
    }

    fn pairs(cur: &[[f64; 2]], tgt: &[[f64; 2]]) -> (Vec<usize>, Vec<[f64; 2]>, Vec<[f64; 2]>) {
        let mut out = (Vec::new(), Vec::new(), Vec::new());
        for (j, (c, t)) in cur.iter().zip(tgt).enumerate() {
            if c[0] >= 0.0 && t[0] >= 0.0 {
                out.0.push(j);
                out.1.push(*c);
                out.2.push(*t);
            }
        }
        out
    }

    #[test]
    fn a_pure_turn_gives_no_derotated_error_but_a_large_paper_one() {
        let cam = camera();
        let tgt = view(&cam, 0.0, 0.0, 0.0);
        let cur = view(&cam, 0.0, 0.0, 0.05);
        let (j, c, t) = pairs(&cur, &tgt);
        let d = derotated_distances_px(&cam, &j, &c, &t).unwrap();
        let mean = d.iter().map(|x| x.1).sum::<f64>() / d.len() as f64;
        let paper = crate::geometry::image_error_px(&c, &t).unwrap();
        assert!(mean < 0.05, "{mean}");
        assert!(paper > 3.0, "{paper}");
    }

    #[test]
    fn the_derotated_error_falls_to_the_key_and_rises_past_it_whatever_the_heading() {
        let cam = camera();
        let tgt = view(&cam, 0.0, 0.0, 0.0);
        let mut e = CommonFeatureImageError::new(tgt.len(), true);
        let mut values = Vec::new();
        for k in 0..9 {
            let z = -0.4 + 0.1 * f64::from(k);
            // The heading swings as it does within a segment.
            let phi = 0.05 * (1.3 * f64::from(k)).sin();
            let (j, c, t) = pairs(&view(&cam, 0.01, z, phi), &tgt);
            values.push(e.observe(&cam, &j, &c, &t).unwrap());
        }
        for w in values[..5].windows(2) {
            assert!(w[1] < w[0], "{values:?}");
        }
        for w in values[4..].windows(2) {
            assert!(w[1] > w[0], "{values:?}");
        }
        assert!(values[4] < 0.5, "{values:?}");
    }

    #[test]
    fn losing_the_features_far_from_their_target_does_not_make_the_error_jump() {
        let cam = camera();
        let tgt = view(&cam, 0.0, 0.0, 0.0);
        let cur = view(&cam, 0.0, -0.3, 0.0);
        let (j, c, t) = pairs(&cur, &tgt);
        let mut e = CommonFeatureImageError::new(tgt.len(), false);
        let first = e.observe(&cam, &j, &c, &t).unwrap();
        // The same frame again with the half of the features farthest from their target lost.
        let d: Vec<(usize, f64)> = j
            .iter()
            .zip(c.iter().zip(&t))
            .map(|(j, (c, t))| (*j, (c[0] - t[0]).hypot(c[1] - t[1])))
            .collect();
        let mut sorted: Vec<f64> = d.iter().map(|x| x.1).collect();
        sorted.sort_by(f64::total_cmp);
        let cut = sorted[sorted.len() / 2];
        let keep: Vec<usize> = (0..j.len()).filter(|k| d[*k].1 <= cut).collect();
        let pick = |v: &Vec<[f64; 2]>| keep.iter().map(|k| v[*k]).collect::<Vec<_>>();
        let jj: Vec<usize> = keep.iter().map(|k| j[*k]).collect();
        let second = e.observe(&cam, &jj, &pick(&c), &pick(&t)).unwrap();
        let half_mean: f64 = keep.iter().map(|k| d[*k].1).sum::<f64>() / keep.len() as f64;
        assert!((second - first).abs() < 1e-9, "{first} {second}");
        assert!(
            half_mean < first - 1.0,
            "the paper form would have jumped by over 1 px: {half_mean} {first}"
        );
    }
}
