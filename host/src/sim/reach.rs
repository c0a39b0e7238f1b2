//! Which key images the robot really reached, from the ground truth: key image i is reached when
//! the robot passes within the reach radius of the pose where it was taught, while the controller
//! heads for it or has just left it (target i or i + 1; key 0 is never a target, so it counts
//! while the first segment runs, from the start pose on). The window keeps a nearly closed route
//! from counting its last key at the start.
//!
//! A run is complete when the controller finished, every key image from `settled_from_key` on
//! was reached, and the robot stopped within the radius of the last key image.

use super::pose::Pose;

/// Closest approach of the robot to each key image, within the window above.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachTracker {
    keys: Vec<Pose>,
    closest_m: Vec<f64>,
}

impl ReachTracker {
    /// A tracker of the key images at `keys` (key 0 first); nothing approached yet.
    pub fn new(keys: Vec<Pose>) -> Self {
        let n = keys.len();
        Self {
            keys,
            closest_m: vec![f64::INFINITY; n],
        }
    }

    /// The robot is at `pose` while the controller targets `target_index`.
    pub fn observe(&mut self, pose: &Pose, target_index: u16) {
        let t = usize::from(target_index);
        for i in [t.wrapping_sub(1), t] {
            if let (Some(k), Some(c)) = (self.keys.get(i), self.closest_m.get_mut(i)) {
                *c = c.min(distance_m(pose, k));
            }
        }
    }

    /// Closest approach to each key image [m] (infinite for a key never in the window).
    pub fn closest_m(&self) -> &[f64] {
        &self.closest_m
    }

    /// Distance from `pose` to the last key image [m] (NaN without key images).
    pub fn distance_to_last_m(&self, pose: &Pose) -> f64 {
        self.keys.last().map_or(f64::NAN, |k| distance_m(pose, k))
    }
}

fn distance_m(a: &Pose, b: &Pose) -> f64 {
    (a.x_m - b.x_m).hypot(a.y_m - b.y_m)
}

/// Whether each key image was reached: its closest approach is within `radius_m`.
pub fn reached(closest_m: &[f64], radius_m: f64) -> Vec<bool> {
    closest_m.iter().map(|&d| d <= radius_m).collect()
}

/// The completion rule: the controller `finished`, every key from `settled_from_key` on was
/// reached, and the final distance to the last key image is within `radius_m`.
pub fn completed(
    finished: bool,
    reached: &[bool],
    settled_from_key: u16,
    final_distance_to_last_key_m: f64,
    radius_m: f64,
) -> bool {
    finished
        && !reached.is_empty()
        && reached
            .iter()
            .skip(usize::from(settled_from_key))
            .all(|&r| r)
        && final_distance_to_last_key_m <= radius_m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys() -> Vec<Pose> {
        (0..4)
            .map(|i| Pose::new(0.0, 1.5 * i as f64, 0.0))
            .collect()
    }

    #[test]
    fn a_key_counts_only_while_it_or_the_next_is_targeted() {
        let mut r = ReachTracker::new(keys());
        // At key 0 while heading for key 1: key 0 reached, key 3 (same place) not.
        let mut ks = keys();
        ks[3] = Pose::new(0.05, 0.0, 0.0);
        let mut r2 = ReachTracker::new(ks);
        r2.observe(&Pose::new(0.0, 0.0, 0.0), 1);
        assert!(r2.closest_m()[0] < 1e-12);
        assert!(r2.closest_m()[3].is_infinite());
        // Passing key 1 0.2 m off while still targeting it, key 2 1.0 m off after leaving it.
        r.observe(&Pose::new(0.2, 1.5, 0.0), 1);
        r.observe(&Pose::new(1.0, 3.0, 0.0), 3);
        let got = reached(r.closest_m(), 0.3);
        assert_eq!(got, vec![false, true, false, false]);
        assert!((r.closest_m()[2] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn completion_needs_finish_settled_keys_and_a_stop_at_the_last_key() {
        let all = [true, true, true, true];
        let early_miss = [false, true, true, true];
        let late_miss = [true, true, false, true];
        assert!(completed(true, &all, 1, 0.1, 0.3));
        // Keys before settled_from_key may be missed (an approach from off the path).
        assert!(completed(true, &early_miss, 1, 0.1, 0.3));
        assert!(!completed(true, &late_miss, 1, 0.1, 0.3));
        assert!(!completed(false, &all, 1, 0.1, 0.3));
        // Stopped too far from the last key image.
        assert!(!completed(true, &all, 1, 0.5, 0.3));
        assert!(!completed(true, &all, 1, f64::NAN, 0.3));
        assert!(!completed(true, &[], 0, 0.0, 0.3));
    }
}
