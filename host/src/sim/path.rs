//! The taught path: a chain of primitives (or a polyline) sampled densely, with arc-length
//! queries, a windowed closest-point search and key-image placement.

use super::error::SimError;
use super::pose::{wrap_angle, Pose};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// One piece of a path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Primitive {
    /// A straight line.
    Straight {
        /// Length [m] (> 0).
        length_m: f64,
    },
    /// A circular arc; a positive angle turns left (omega > 0, method.md §1).
    Arc {
        /// Radius [m] (> 0).
        radius_m: f64,
        /// Signed turned angle [rad] (non-zero).
        angle_rad: f64,
    },
}

impl Primitive {
    /// Arc length of the piece [m].
    pub fn length_m(&self) -> f64 {
        match *self {
            Primitive::Straight { length_m } => length_m,
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => radius_m * angle_rad.abs(),
        }
    }

    /// The pose after travelling `s_m` (0 <= s_m <= length) along this piece from `start`.
    /// Closed forms of (1) with constant curvature.
    pub fn pose_after(&self, start: Pose, s_m: f64) -> Pose {
        match *self {
            Primitive::Straight { .. } => start.offset(0.0, s_m, 0.0),
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => {
                let k = angle_rad.signum() / radius_m;
                let phi = start.phi_rad + k * s_m;
                Pose::new(
                    start.x_m + (phi.cos() - start.phi_rad.cos()) / k,
                    start.y_m + (phi.sin() - start.phi_rad.sin()) / k,
                    phi,
                )
            }
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        let ok = match *self {
            Primitive::Straight { length_m } => length_m.is_finite() && length_m > 0.0,
            Primitive::Arc {
                radius_m,
                angle_rad,
            } => {
                radius_m.is_finite() && radius_m > 0.0 && angle_rad.is_finite() && angle_rad != 0.0
            }
        };
        if ok {
            Ok(())
        } else {
            Err(SimError::Path {
                problem: format!(
                    "invalid primitive {self:?}: lengths and radii must be > 0, angles non-zero"
                ),
            })
        }
    }
}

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

/// The paper's loop (Section 6, method.md §5): start at (5 m, -5 m, heading 0), an initial left curve
/// (R 6 m, 120 deg), a 13.9 m straight, a sharp U-turn (R 2 m), a straight, a right curve
/// (R 2.5 m, 45 deg), a straight and a last left curve (R 2 m) stopped 0.5 m before the loop closes:
/// 54.0 m long. The straights' lengths were solved so that the uncut loop (54.5 m) closes.
pub fn paper_loop_primitives() -> Vec<Primitive> {
    use std::f64::consts::PI;
    let deg = PI / 180.0;
    vec![
        Primitive::Arc {
            radius_m: 6.0,
            angle_rad: 120.0 * deg,
        },
        Primitive::Straight { length_m: 13.90015 },
        Primitive::Arc {
            radius_m: 2.0,
            angle_rad: 180.0 * deg,
        },
        Primitive::Straight { length_m: 9.50029 },
        Primitive::Arc {
            radius_m: 2.5,
            angle_rad: -45.0 * deg,
        },
        Primitive::Straight { length_m: 6.62132 },
        // 105 deg at R 2 m would be 3.66519 m; the loop ends 0.5 m short.
        Primitive::Arc {
            radius_m: 2.0,
            angle_rad: (3.66519 - 0.5) / 2.0,
        },
    ]
}

/// Start pose of the paper's loop: (5 m, -5 m, 0).
pub const PAPER_LOOP_START: Pose = Pose::new(5.0, -5.0, 0.0);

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
        let n = (total / step_m - 1e-9).ceil().max(1.0) as usize;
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
        let n = (total / step_m - 1e-9).ceil().max(1.0) as usize;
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

fn check_step(step_m: f64) -> Result<(), SimError> {
    if step_m.is_finite() && step_m > 0.0 {
        Ok(())
    } else {
        Err(SimError::Path {
            problem: format!("sample step {step_m} m must be > 0"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    #[test]
    fn paper_loop_is_54_m_and_nearly_closes() {
        let p = Path::paper_loop();
        assert!((p.length_m() - 54.0).abs() < 0.01, "{}", p.length_m());
        let a = p.pose_at(0.0);
        assert_eq!(a, PAPER_LOOP_START);
        let b = p.pose_at(p.length_m());
        let gap = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
        // 0.5 m of arc short of closing: a chord of just under 0.5 m.
        assert!(gap > 0.45 && gap < 0.5, "gap {gap}");
        // Total heading change just under one left turn.
        let turned = b.phi_rad - a.phi_rad;
        assert!(turned > 2.0 * PI - 0.3 && turned < 2.0 * PI, "{turned}");
    }

    #[test]
    fn arc_pose_matches_circle_geometry() {
        // Quarter left turn of radius 2 from the origin heading +y ends at (-2, 2) heading +90 deg.
        let p = Path::from_primitives(
            Pose::default(),
            &[Primitive::Arc {
                radius_m: 2.0,
                angle_rad: PI / 2.0,
            }],
            0.01,
        )
        .unwrap();
        let e = p.pose_at(p.length_m());
        assert!((e.x_m + 2.0).abs() < 1e-6 && (e.y_m - 2.0).abs() < 1e-6);
        assert!((e.phi_rad - PI / 2.0).abs() < 1e-6);
        // Every sample lies on the circle centred at (-2, 0).
        for q in p.samples() {
            assert!(((q.x_m + 2.0).hypot(q.y_m) - 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn heading_is_continuous() {
        let p = Path::paper_loop();
        for w in p.samples().windows(2) {
            // At most the curvature of the sharpest arc (1/2 m) times one step.
            assert!((w[1].phi_rad - w[0].phi_rad).abs() <= 0.5 * 0.01 + 1e-9);
        }
    }

    #[test]
    fn closest_point_recovers_offsets_and_stays_on_its_lap() {
        let p = Path::paper_loop();
        for s in [0.3, 7.0, 20.0, 31.0, 40.0, 50.0] {
            let q = p.pose_at(s).offset(0.4, 0.0, 0.0);
            let c = p.closest(q.x_m, q.y_m, s - 0.5, 3.0);
            assert!((c.s_m - s).abs() < 0.01, "s {s} -> {}", c.s_m);
            assert!((c.distance_m - 0.4).abs() < 1e-3);
            assert!((c.lateral_m - 0.4).abs() < 1e-3);
        }
        // Near the start the end of the loop is only 0.5 m away: the window keeps s near 0.
        let q = p.pose_at(0.1);
        let c = p.closest(q.x_m, q.y_m, 0.0, 3.0);
        assert!(c.s_m < 0.2);
        let end = p.length_m();
        let q = p.pose_at(end - 0.1);
        let c = p.closest(q.x_m, q.y_m, end - 0.2, 3.0);
        assert!(c.s_m > end - 0.2);
    }

    #[test]
    fn point_path_follows_polyline() {
        let pts = [[0.0, 0.0], [0.0, 5.0], [-5.0, 5.0]];
        let p = Path::from_points(&pts, 0.01, 0.05).unwrap();
        assert!((p.length_m() - 10.0).abs() < 1e-9);
        assert!(p.heading_at(2.0).abs() < 1e-9);
        assert!((p.heading_at(8.0) - PI / 2.0).abs() < 1e-9);
        let q = p.pose_at(7.5);
        assert!((q.x_m + 2.5).abs() < 1e-9 && (q.y_m - 5.0).abs() < 1e-9);
        assert!(Path::from_points(&[[1.0, 1.0]], 0.01, 0.05).is_err());
    }

    #[test]
    fn key_positions_respect_spacing_and_path() {
        let p = Path::paper_loop();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let keys = p.key_positions(&mut rng, 1.42, 1.6, 36).unwrap();
        assert_eq!(keys.len(), 36);
        assert_eq!(keys[0], 0.0);
        for w in keys.windows(2) {
            let g = w[1] - w[0];
            assert!((1.42..=1.6).contains(&g), "{g}");
        }
        assert!(keys[35] <= p.length_m());
        // More keys than fit: stops at the end of the path.
        let many = p.key_positions(&mut rng, 1.8, 2.0, 100).unwrap();
        assert!(many.len() < 31 && many.len() > 26);
        assert!(p.key_positions(&mut rng, 2.0, 1.0, 5).is_err());
    }

    #[test]
    fn bad_primitives_are_rejected() {
        assert!(Path::from_primitives(
            Pose::default(),
            &[Primitive::Straight { length_m: -1.0 }],
            0.01
        )
        .is_err());
        assert!(Path::from_primitives(Pose::default(), &[], 0.01).is_err());
    }
}
