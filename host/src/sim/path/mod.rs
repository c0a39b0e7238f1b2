//! The taught path: a chain of primitives (or a polyline) sampled densely, with arc-length
//! queries, a windowed closest-point search and key-image placement.

use super::error::SimError;
use super::pose::{wrap_angle, Pose};
use rand::Rng;

mod primitive;
#[cfg(test)]
mod tests;

pub use primitive::{paper_loop_primitives, Primitive, Side, PAPER_LOOP_START};

/// The result of a closest-point query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// Arc length of the closest point [m].
    pub s_m: f64,
    /// Distance from the query point to the path [m] (>= 0).
    pub distance_m: f64,
    /// Signed lateral offset of the query point, positive to the right of the path [m].
    pub lateral_m: f64,
    /// Path tangent heading at the closest point [rad] (continuous, not wrapped).
    pub heading_rad: f64,
}

/// A path sampled every `step_m` of arc length. Heading is continuous (unwrapped).
#[derive(Clone, Debug)]
pub struct Path {
    step_m: f64,
    length_m: f64,
    poses: Vec<Pose>,
}

impl Path {
    /// Default sampling step [m].
    pub const DEFAULT_STEP_M: f64 = 0.01;

    /// Samples a chain of primitives from `start`.
    pub fn from_primitives(
        start: Pose,
        primitives: &[Primitive],
        step_m: f64,
    ) -> Result<Self, SimError> {
        check_step(step_m)?;
        if primitives.is_empty() {
            return Err(SimError::Path {
                problem: "no primitives".into(),
            });
        }
        for p in primitives {
            p.validate()?;
        }
        let total: f64 = primitives.iter().map(Primitive::length_m).sum();
        let n = sample_count(total, step_m)?;
        let mut poses = Vec::with_capacity(n + 1);
        let mut piece_start = start;
        let mut piece_s0 = 0.0;
        let mut it = primitives.iter().peekable();
        let mut current = it.next();
        for k in 0..=n {
            let s = (k as f64 * step_m).min(total);
            while let Some(p) = current {
                if s <= piece_s0 + p.length_m() || it.peek().is_none() {
                    break;
                }
                piece_start = p.pose_after(piece_start, p.length_m());
                piece_s0 += p.length_m();
                current = it.next();
            }
            if let Some(p) = current {
                poses.push(p.pose_after(piece_start, (s - piece_s0).clamp(0.0, p.length_m())));
            }
        }
        Self::from_poses(poses, step_m, total)
    }

    /// The paper's 54 m loop ([`paper_loop_primitives`]).
    pub fn paper_loop() -> Self {
        // The built-in primitives are valid: fall back to a straight only to stay panic-free.
        Self::from_primitives(
            PAPER_LOOP_START,
            &paper_loop_primitives(),
            Self::DEFAULT_STEP_M,
        )
        .unwrap_or_else(|_| Self {
            step_m: Self::DEFAULT_STEP_M,
            length_m: 1.0,
            poses: vec![PAPER_LOOP_START, PAPER_LOOP_START.offset(0.0, 1.0, 0.0)],
        })
    }

    /// A path through the polyline `points` (x, y), resampled every `step_m`; the heading is the
    /// central-difference tangent over +-`smooth_m`, unwrapped.
    pub fn from_points(points: &[[f64; 2]], step_m: f64, smooth_m: f64) -> Result<Self, SimError> {
        check_step(step_m)?;
        if points.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SimError::Path {
                problem: "non-finite coordinate".into(),
            });
        }
        // Drop repeated points, accumulate chord length.
        let mut pts: Vec<[f64; 2]> = Vec::with_capacity(points.len());
        let mut cum = Vec::with_capacity(points.len());
        for p in points {
            match pts.last() {
                Some(q) => {
                    let d = (p[0] - q[0]).hypot(p[1] - q[1]);
                    if d > 1e-9 {
                        cum.push(cum.last().copied().unwrap_or(0.0) + d);
                        pts.push(*p);
                    }
                }
                None => {
                    cum.push(0.0);
                    pts.push(*p);
                }
            }
        }
        if pts.len() < 2 {
            return Err(SimError::Path {
                problem: "a point path needs at least two distinct points".into(),
            });
        }
        let total = cum[cum.len() - 1];
        let n = sample_count(total, step_m)?;
        let mut xy = Vec::with_capacity(n + 1);
        let mut j = 0;
        for k in 0..=n {
            let s = (k as f64 * step_m).min(total);
            while j + 2 < pts.len() && cum[j + 1] < s {
                j += 1;
            }
            let t = ((s - cum[j]) / (cum[j + 1] - cum[j])).clamp(0.0, 1.0);
            xy.push([
                pts[j][0] + t * (pts[j + 1][0] - pts[j][0]),
                pts[j][1] + t * (pts[j + 1][1] - pts[j][1]),
            ]);
        }
        let h = ((smooth_m / step_m).round() as usize).max(1);
        let last = xy.len() - 1;
        let mut poses = Vec::with_capacity(xy.len());
        let mut prev_phi: Option<f64> = None;
        for k in 0..=last {
            let a = xy[k.saturating_sub(h)];
            let b = xy[(k + h).min(last)];
            // Forward (-sin phi, cos phi) (1): phi = atan2(-dx, dy).
            let raw = (-(b[0] - a[0])).atan2(b[1] - a[1]);
            let phi = match prev_phi {
                Some(p) => p + wrap_angle(raw - p),
                None => raw,
            };
            prev_phi = Some(phi);
            poses.push(Pose::new(xy[k][0], xy[k][1], phi));
        }
        Self::from_poses(poses, step_m, total)
    }

    fn from_poses(poses: Vec<Pose>, step_m: f64, length_m: f64) -> Result<Self, SimError> {
        if poses.len() < 2 || length_m.is_nan() || length_m <= 0.0 {
            return Err(SimError::Path {
                problem: "path shorter than one sample step".into(),
            });
        }
        Ok(Self {
            step_m,
            length_m,
            poses,
        })
    }

    /// Sampling step [m].
    pub fn step_m(&self) -> f64 {
        self.step_m
    }

    /// Total arc length [m].
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// The samples, every `step_m`.
    pub fn samples(&self) -> &[Pose] {
        &self.poses
    }

    fn s_of(&self, k: usize) -> f64 {
        if k + 1 >= self.poses.len() {
            self.length_m
        } else {
            (k as f64 * self.step_m).min(self.length_m)
        }
    }

    /// Pose at arc length `s_m` (clamped to the path), linearly interpolated between samples.
    pub fn pose_at(&self, s_m: f64) -> Pose {
        let s = s_m.clamp(0.0, self.length_m());
        let last = self.poses.len() - 1;
        let k = ((s / self.step_m).floor() as usize).min(last - 1);
        let s0 = self.s_of(k);
        let s1 = self.s_of(k + 1);
        let t = if s1 > s0 {
            ((s - s0) / (s1 - s0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let a = self.poses[k];
        let b = self.poses[k + 1];
        Pose::new(
            a.x_m + t * (b.x_m - a.x_m),
            a.y_m + t * (b.y_m - a.y_m),
            a.phi_rad + t * (b.phi_rad - a.phi_rad),
        )
    }

    /// Tangent heading at arc length `s_m` [rad] (continuous).
    pub fn heading_at(&self, s_m: f64) -> f64 {
        self.pose_at(s_m).phi_rad
    }

    /// Closest point to (x, y) among arc lengths within `window_m` of `s_hint_m`. A windowed search
    /// keeps the answer on the right lap where the loop nearly closes.
    pub fn closest(&self, x_m: f64, y_m: f64, s_hint_m: f64, window_m: f64) -> Closest {
        let last = self.poses.len() - 1;
        let lo_s = (s_hint_m - window_m).max(0.0);
        let hi_s = (s_hint_m + window_m).min(self.length_m());
        let lo = ((lo_s / self.step_m).floor() as usize).min(last);
        let hi = ((hi_s / self.step_m).ceil() as usize).clamp(lo, last);
        let mut best_k = lo;
        let mut best_d2 = f64::INFINITY;
        for k in lo..=hi {
            let p = self.poses[k];
            let d2 = (p.x_m - x_m).powi(2) + (p.y_m - y_m).powi(2);
            if d2 < best_d2 {
                best_d2 = d2;
                best_k = k;
            }
        }
        // Refine on the two segments around the best sample.
        let mut best_s = self.s_of(best_k);
        for k in [best_k.saturating_sub(1), best_k] {
            if k + 1 > last {
                continue;
            }
            let a = self.poses[k];
            let b = self.poses[k + 1];
            let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
            let len2 = dx * dx + dy * dy;
            if len2 <= 0.0 {
                continue;
            }
            let t = (((x_m - a.x_m) * dx + (y_m - a.y_m) * dy) / len2).clamp(0.0, 1.0);
            let (px, py) = (a.x_m + t * dx, a.y_m + t * dy);
            let d2 = (px - x_m).powi(2) + (py - y_m).powi(2);
            if d2 < best_d2 {
                best_d2 = d2;
                best_s = self.s_of(k) + t * (self.s_of(k + 1) - self.s_of(k));
            }
        }
        let p = self.pose_at(best_s);
        let r = p.right();
        Closest {
            s_m: best_s,
            distance_m: best_d2.sqrt(),
            lateral_m: (x_m - p.x_m) * r[0] + (y_m - p.y_m) * r[1],
            heading_rad: p.phi_rad,
        }
    }

    /// Arc lengths of key images: key 0 at s = 0, then spacings drawn uniformly in
    /// [min_spacing_m, max_spacing_m], up to `count` keys while they fit on the path.
    pub fn key_positions<R: Rng>(
        &self,
        rng: &mut R,
        min_spacing_m: f64,
        max_spacing_m: f64,
        count: usize,
    ) -> Result<Vec<f64>, SimError> {
        if !(min_spacing_m.is_finite()
            && max_spacing_m.is_finite()
            && min_spacing_m > 0.0
            && max_spacing_m >= min_spacing_m)
        {
            return Err(SimError::Keys {
                problem: format!(
                    "key spacing [{min_spacing_m}, {max_spacing_m}] m must satisfy 0 < min <= max"
                ),
            });
        }
        if count < 2 {
            return Err(SimError::Keys {
                problem: "at least two key images are needed".into(),
            });
        }
        if min_spacing_m < self.step_m {
            return Err(SimError::Keys {
                problem: format!(
                    "key spacing {min_spacing_m} m is below the path's sample step {} m",
                    self.step_m
                ),
            });
        }
        let mut s = vec![0.0];
        while s.len() < count {
            let gap = if max_spacing_m > min_spacing_m {
                rng.random_range(min_spacing_m..=max_spacing_m)
            } else {
                min_spacing_m
            };
            let next = s[s.len() - 1] + gap;
            if next > self.length_m() {
                break;
            }
            s.push(next);
        }
        if s.len() < 2 {
            return Err(SimError::Keys {
                problem: format!(
                    "no key image fits: the path is {:.2} m, spacing at least {min_spacing_m} m",
                    self.length_m()
                ),
            });
        }
        Ok(s)
    }
}

/// Most samples a path may have: 50 km at the default 1 cm step (120 MB of poses).
pub const MAX_SAMPLES: usize = 5_000_000;

/// Sample steps of a path `length_m` long at `step_m`, refused past [`MAX_SAMPLES`].
fn sample_count(length_m: f64, step_m: f64) -> Result<usize, SimError> {
    let n = (length_m / step_m - 1e-9).ceil().max(1.0);
    if n.is_finite() && n <= MAX_SAMPLES as f64 {
        Ok(n as usize)
    } else {
        Err(SimError::Path {
            problem: format!(
                "{length_m} m at a sample step of {step_m} m is more than {MAX_SAMPLES} samples"
            ),
        })
    }
}

fn check_step(step_m: f64) -> Result<(), SimError> {
    if step_m.is_finite() && step_m > 0.0 {
        Ok(())
    } else {
        Err(SimError::Path {
            problem: format!("sample step {step_m} m must be > 0"),
        })
    }
}
